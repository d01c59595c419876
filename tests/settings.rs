//! The Output Settings: toggling an option changes what the stream sends, at once, and
//! the settings survive a restart through their file.

use bevy::prelude::*;
use capture::follow_settings::{FollowSettingsPlugin, StreamedSuit};
use shapestudio::settings::{Format, OutputSettings};
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyModel, BodyPart, BodyPose, ShapeWrapPlugin, Subject};
use std::net::{SocketAddr, UdpSocket};
use std::time::Duration;
use stream::{encode_request, OutputStream, StreamPlugin};
use takes::TakesPlugin;

mod common;
use common::free_port;

fn studio(settings: OutputSettings) -> App {
    let mut app = App::new();
    app.add_plugins((
        ShapeWrapPlugin,
        TakesPlugin,
        StreamPlugin,
        FollowSettingsPlugin,
    ))
    .insert_resource(BodyModel::new(Subject::default(), 5))
    .insert_resource(StreamedSuit {
        parts: BodyPart::ALL.to_vec(),
        rate_hz: 100.0,
    })
    .insert_resource(settings);
    app.update();
    app
}

/// Asks the server for data from a fresh client, sends one pose through the app, and
/// returns the line that client gets.
fn one_line(app: &mut App, server: SocketAddr, k: u64) -> Option<String> {
    let client = UdpSocket::bind("127.0.0.1:0").unwrap();
    client
        .set_read_timeout(Some(Duration::from_millis(500)))
        .unwrap();
    let SocketAddr::V4(own) = client.local_addr().unwrap() else {
        unreachable!()
    };
    client.send_to(&encode_request(own), server).unwrap();
    std::thread::sleep(Duration::from_millis(50));
    let mut pose: BodyPose =
        SimPerformer::new(Subject::default(), 1).truth(Motion::Walk, k as f32 / 10.0);
    pose.sequence = k;
    app.insert_resource(pose);
    app.update();
    let mut buffer = vec![0u8; 65_536];
    let (len, _) = client.recv_from(&mut buffer).ok()?;
    Some(String::from_utf8_lossy(&buffer[..len]).into_owned())
}

#[test]
fn toggling_options_changes_the_stream_and_they_survive_a_restart() {
    let server: SocketAddr = format!("127.0.0.1:{}", free_port()).parse().unwrap();
    let mut app = studio(OutputSettings {
        output_server: true,
        server_address: server,
        ..OutputSettings::default()
    });
    let line = one_line(&mut app, server, 1).expect("a line");
    assert_eq!(line.split(' ').count(), 223, "GPO, spaces");

    // "Comma delimited", applied live
    app.world_mut()
        .resource_mut::<OutputSettings>()
        .comma_delimited = true;
    app.update();
    let line = one_line(&mut app, server, 2).expect("a line");
    assert_eq!(line.split(',').count(), 223, "GPO, commas: {line}");

    // "MotionBuilder": the server sends its lines instead
    app.world_mut()
        .resource_mut::<OutputSettings>()
        .set_checked(Format::Mobu, true);
    app.update();
    let line = one_line(&mut app, server, 3).expect("a line");
    // (always spaced: "Comma delimited" names the GPO and PBT files only)
    assert_eq!(
        line.split(' ').count(),
        256,
        "MotionBuilder, spaces: {line}"
    );

    // the server off: nothing
    app.world_mut()
        .resource_mut::<OutputSettings>()
        .output_server = false;
    app.update();
    assert!(app.world().get_resource::<OutputStream>().is_none());
    assert!(one_line(&mut app, server, 4).is_none());

    // saved, and read back by the next session
    let dir = std::env::temp_dir().join(format!("settings-{}", std::process::id()));
    let path = dir.join("output-settings.toml");
    let mut settings = app.world().resource::<OutputSettings>().clone();
    settings.output_server = true;
    settings.trigger.append = true;
    settings.save(&path).unwrap();
    drop(app);
    let restored = OutputSettings::load(&path).unwrap();
    assert_eq!(restored, settings);
    let mut app = studio(restored);
    let line = one_line(&mut app, server, 5).expect("a line");
    assert_eq!(
        line.split(' ').count(),
        256,
        "MotionBuilder after the restart, spaces despite the commas"
    );

    // no file yet: the defaults; a damaged file: an error naming it
    assert_eq!(
        OutputSettings::load(&dir.join("none.toml")).unwrap(),
        OutputSettings::default()
    );
    std::fs::write(&path, "output_server = maybe").unwrap();
    let error = format!("{:#}", OutputSettings::load(&path).unwrap_err());
    assert!(error.contains("output-settings.toml"), "{error}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_settings_command_shows_and_changes_the_file() {
    let dir = std::env::temp_dir().join(format!("settings-cli-{}", std::process::id()));
    let file = dir.join("output-settings.toml");
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_shapestudio"))
            .arg("settings")
            .arg("--file")
            .arg(&file)
            .args(args)
            .output()
            .unwrap()
    };
    let out = run(&[
        "comma_delimited=true",
        "output_server=true",
        "trigger.stop_after_samples=500",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let saved = OutputSettings::load(&file).unwrap();
    assert!(saved.comma_delimited && saved.output_server);
    assert_eq!(saved.trigger.stop_after_samples, Some(500));
    let shown = String::from_utf8_lossy(&run(&[]).stdout).into_owned();
    assert!(shown.contains("comma_delimited = true"), "{shown}");
    for (bad, says) in [
        ("nonsense=1", "no setting `nonsense`"),
        ("bvh=7", "does not fit"),
    ] {
        let out = run(&[bad]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && stderr.contains(says),
            "{bad}: {stderr}"
        );
    }
    assert_eq!(
        OutputSettings::load(&file).unwrap(),
        saved,
        "a refused change saves nothing"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_servers_caps_and_expiry_are_settings_the_server_follows() {
    let server: SocketAddr = format!("127.0.0.1:{}", free_port()).parse().unwrap();
    // one client per host, and a client timeout that loopback ignores
    let mut app = studio(OutputSettings {
        output_server: true,
        server_address: server,
        max_clients_per_host: Some(1),
        client_timeout: 0.2,
        ..OutputSettings::default()
    });
    assert!(one_line(&mut app, server, 1).is_some(), "the first client");
    std::thread::sleep(Duration::from_millis(300));
    // the first is still a client (on loopback none expires): the second is refused
    assert!(one_line(&mut app, server, 2).is_none(), "a second client");
    let stream = app.world().resource::<OutputStream>();
    let counters = stream.server.counters();
    assert_eq!(stream::ServerCounters::get(&counters.refused_host_full), 1);
    assert_eq!(stream::ServerCounters::get(&counters.expired), 0);
    let status = capture::status::stream_status(&stream.server);
    assert!(
        status.contains("1 requests refused (1 host full)"),
        "{status}"
    );

    // the settings command takes them, and refuses what the server cannot use
    let dir = std::env::temp_dir().join(format!("settings-server-{}", std::process::id()));
    let file = dir.join("output-settings.toml");
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_shapestudio"))
            .arg("settings")
            .arg("--file")
            .arg(&file)
            .args(args)
            .output()
            .unwrap()
    };
    let out = run(&[
        "trusted_network=true",
        "max_clients_per_host=2",
        "max_bytes_per_host=500000",
        "client_timeout=30",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let saved = OutputSettings::load(&file).unwrap();
    assert!(saved.trusted_network);
    assert_eq!(saved.max_clients_per_host, Some(2));
    assert_eq!(saved.max_bytes_per_host, Some(500_000));
    assert_eq!(saved.client_timeout, 30.0);
    for (bad, says) in [
        ("client_timeout=1e300", "client_timeout = 1e300"),
        ("client_timeout=0", "client_timeout = 0"),
        ("max_clients_per_host=0", "max_clients_per_host = 0"),
        ("max_bytes_per_host=10", "max_bytes_per_host = 10"),
    ] {
        let out = run(&[bad]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && stderr.contains(says),
            "{bad}: {stderr}"
        );
    }
    assert_eq!(OutputSettings::load(&file).unwrap(), saved, "nothing saved");
    // a file edited by hand is refused as clearly, naming the file
    std::fs::write(&file, "client_timeout = inf\n").unwrap();
    let error = format!("{:#}", OutputSettings::load(&file).unwrap_err());
    assert!(
        error.contains("output-settings.toml") && error.contains("client_timeout = inf"),
        "{error}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
