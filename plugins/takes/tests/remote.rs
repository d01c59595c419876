//! The remote trigger with real UDP packets: garbage and duplicates among them, and
//! forged packets from a source that is not allowed.

use bevy_app::App;
use bevy_ecs::message::Messages;
use shapewrap::ShapeWrapPlugin;
use std::net::UdpSocket;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};
use takes::remote::{AllowedSources, RemoteTrigger};
use takes::{RemoteTakes, TakeNotice, Takes, TakesPlugin};

fn update_until(app: &mut App, what: &str, done: impl Fn(&App) -> bool) -> Vec<String> {
    let started = Instant::now();
    let mut notices = Vec::new();
    while !done(app) {
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "never: {what} ({notices:?})"
        );
        std::thread::sleep(Duration::from_millis(5));
        app.update();
        let mut messages = app.world_mut().resource_mut::<Messages<TakeNotice>>();
        notices.extend(messages.drain().map(|n| n.0));
    }
    notices
}

#[test]
fn capture_start_and_stop_packets_drive_takes() {
    let dir = std::env::temp_dir().join(format!("remote-takes-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let trigger = RemoteTrigger::start("127.0.0.1:0".parse().unwrap(), None).unwrap();
    let to = trigger.address();
    let mut app = App::new();
    app.add_plugins((ShapeWrapPlugin, TakesPlugin))
        .insert_resource(RemoteTakes::new(trigger, dir.clone()));
    let client = UdpSocket::bind("127.0.0.1:0").unwrap();
    let send = |text: &[u8]| {
        client.send_to(text, to).unwrap();
    };
    let recording = |app: &App| app.world().resource::<Takes>().is_recording();

    let garbage: [&[u8]; 4] = [b"hello", b"<CaptureStart>", &[0xff; 300], b"<CaptureStop/>"];
    for packet in garbage {
        send(packet);
    }
    // a name that would leave the takes folder is refused
    send(br#"<CaptureStart><Name VALUE="../escape"/><PacketID VALUE="1"/></CaptureStart>"#);
    let start = br#"<?xml version="1.0" encoding="UTF-8" standalone="no" ?><CaptureStart><Name VALUE="take-a"/><DatabasePath VALUE="C:/vicon"/><Delay VALUE="20"/><PacketID VALUE="2"/></CaptureStart>"#;
    for _ in 0..3 {
        send(start);
    }
    let notices = update_until(&mut app, "recording", recording);
    assert!(
        notices
            .iter()
            .any(|n| n.contains("`../escape` is not a take name")),
        "{notices:?}"
    );
    assert!(dir.join("take-a").join("take.toml").exists());
    assert!(!dir.join("escape").exists() && !dir.parent().unwrap().join("escape").exists());

    let stop = br#"<CaptureStop><Name VALUE="take-a"/><PacketID VALUE="3"/></CaptureStop>"#;
    send(stop);
    send(stop);
    let notices = update_until(&mut app, "stopped", |app| !recording(app));
    assert!(
        notices
            .iter()
            .any(|n| n.contains("take-a") && n.contains("raw frames")),
        "{notices:?}"
    );
    // a duplicate start (an id seen already) does not start a new take
    send(start);
    for _ in 0..20 {
        std::thread::sleep(Duration::from_millis(5));
        app.update();
    }
    assert!(!recording(&app));

    let remote = app.world().resource::<RemoteTakes>();
    let counters = remote.trigger.counters();
    assert_eq!(counters.packets.load(Ordering::Relaxed), 4 + 1 + 3 + 2 + 1);
    assert_eq!(counters.malformed.load(Ordering::Relaxed), 4);
    assert_eq!(counters.duplicates.load(Ordering::Relaxed), 2 + 1 + 1);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn packets_from_a_source_not_allowed_are_refused_and_counted() {
    let dir = std::env::temp_dir().join(format!("remote-forged-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let allowed: AllowedSources = "127.0.0.1/32".parse().unwrap();
    let trigger = RemoteTrigger::start("127.0.0.1:0".parse().unwrap(), Some(allowed)).unwrap();
    let to = trigger.address();
    let mut app = App::new();
    app.add_plugins((ShapeWrapPlugin, TakesPlugin))
        .insert_resource(RemoteTakes::new(trigger, dir.clone()));
    let optical = UdpSocket::bind("127.0.0.1:0").unwrap();
    // another host on the network, as far as the filter can tell
    let forger = UdpSocket::bind("127.0.0.2:0").unwrap();
    let recording = |app: &App| app.world().resource::<Takes>().is_recording();
    let refused = |app: &App| app.world().resource::<RemoteTakes>().refused();

    // a forged start does not start a take
    let forged_start =
        br#"<CaptureStart><Name VALUE="forged"/><PacketID VALUE="1"/></CaptureStart>"#;
    forger.send_to(forged_start, to).unwrap();
    let mut notices = update_until(&mut app, "the forged start refused", |app| {
        refused(app) == 1
    });
    optical
        .send_to(
            br#"<CaptureStart><Name VALUE="real"/><PacketID VALUE="1"/></CaptureStart>"#,
            to,
        )
        .unwrap();
    notices.extend(update_until(&mut app, "the real start", recording));
    assert!(dir.join("real").join("take.toml").exists());
    assert!(!dir.join("forged").exists());

    // a forged stop does not end it
    let forged_stop = br#"<CaptureStop><Name VALUE="real"/><PacketID VALUE="2"/></CaptureStop>"#;
    for _ in 0..3 {
        forger.send_to(forged_stop, to).unwrap();
    }
    notices.extend(update_until(&mut app, "the forged stops refused", |app| {
        refused(app) == 4
    }));
    for _ in 0..10 {
        std::thread::sleep(Duration::from_millis(5));
        app.update();
    }
    assert!(recording(&app), "a forged CaptureStop ended the take");
    // refusals are told, with where they came from
    assert!(
        notices.iter().any(|n| n.contains("refused")
            && n.contains("127.0.0.1/32")
            && n.contains("127.0.0.2")),
        "{notices:?}"
    );

    // the allowed source still stops it (its packet id 2 was never taken from the forger)
    optical.send_to(forged_stop, to).unwrap();
    update_until(&mut app, "the real stop", |app| !recording(app));
    let remote = app.world().resource::<RemoteTakes>();
    let counters = remote.trigger.counters();
    assert_eq!(counters.refused.load(Ordering::Relaxed), 4);
    assert_eq!(counters.duplicates.load(Ordering::Relaxed), 0);
    assert_eq!(counters.packets.load(Ordering::Relaxed), 6);
    let _ = std::fs::remove_dir_all(&dir);
}
