//! The remote trigger with real UDP packets: garbage and duplicates among them.

use bevy_app::App;
use bevy_ecs::message::Messages;
use shapewrap::ShapeWrapPlugin;
use std::net::UdpSocket;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};
use takes::remote::RemoteTrigger;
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
    let trigger = RemoteTrigger::start("127.0.0.1:0".parse().unwrap()).unwrap();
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
