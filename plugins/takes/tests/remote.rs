//! The remote trigger with real UDP packets: garbage and duplicates among them, and
//! forged packets from a source that is not allowed.

use bevy_app::App;
use bevy_ecs::message::Messages;
use shapewrap::ShapeWrapPlugin;
use std::net::{IpAddr, SocketAddr, UdpSocket};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};
use takes::remote::{AllowedSources, RemoteTrigger, SourceFilter};
use takes::{RemoteTakes, TakeNotice, Takes, TakesPlugin};

fn update_until(app: &mut App, what: &str, done: impl Fn(&App) -> bool) -> Vec<TakeNotice> {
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
        notices.extend(messages.drain());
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
            .any(|n| matches!(n, TakeNotice::RemoteNotATakeName { name } if name == "../escape")),
        "{notices:?}"
    );
    assert!(dir.join("take-a").join("take.toml").exists());
    assert!(!dir.join("escape").exists() && !dir.parent().unwrap().join("escape").exists());

    let stop = br#"<CaptureStop><Name VALUE="take-a"/><PacketID VALUE="3"/></CaptureStop>"#;
    send(stop);
    send(stop);
    let notices = update_until(&mut app, "stopped", |app| !recording(app));
    assert!(
        notices.iter().any(
            |n| matches!(n, TakeNotice::Finished { dir: take, .. } if take.ends_with("take-a"))
        ),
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
    // (its text says where to change that, the dialog's field and the flag: the notice's
    // own test reads it)
    assert!(
        notices.iter().any(|n| {
            matches!(n, TakeNotice::RemoteRefused { allowed: from, last: Some(ip), .. }
                if *from == SourceFilter::from(allowed)
                    && *ip == "127.0.0.2".parse::<IpAddr>().unwrap())
        }),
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

/// This machine's interface addresses with their prefix lengths, as `ip -o addr` lists
/// them (read independently of the trigger's own getifaddrs); none without `ip`.
fn interface_addresses() -> Vec<(IpAddr, u8)> {
    let Ok(out) = std::process::Command::new("ip")
        .args(["-o", "addr"])
        .output()
    else {
        return Vec::new();
    };
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|line| {
            // "4: eth0    inet 192.0.2.2/24 brd ..."
            let mut fields = line.split_whitespace();
            fields.find(|f| *f == "inet" || *f == "inet6")?;
            let (address, prefix) = fields.next()?.split_once('/')?;
            Some((address.parse().ok()?, prefix.parse().ok()?))
        })
        .collect()
}

#[test]
fn by_default_every_local_address_and_subnet_is_taken_and_others_refused() {
    let all = SourceFilter::default_for("0.0.0.0:30000".parse().unwrap());
    let v6 = SourceFilter::default_for("[::]:30000".parse().unwrap());
    let localhost: IpAddr = "127.0.0.1".parse().unwrap();
    assert!(all.contains(localhost) && v6.contains(localhost), "{all}");
    let interfaces = interface_addresses();
    if interfaces.is_empty() {
        eprintln!("no `ip -o addr` here: only loopback checked");
    }
    let in_a_subnet = |ip: IpAddr| {
        interfaces.iter().any(|(address, prefix)| {
            AllowedSources::new(*address, *prefix).is_ok_and(|net| net.contains(ip))
        })
    };
    for (address, prefix) in &interfaces {
        assert!(all.contains(*address), "{address} not in {all}");
        assert!(v6.contains(*address), "{address} not in {v6}");
        // the address's own subnet, with its real prefix
        let subnet = AllowedSources::new(*address, *prefix).unwrap();
        assert!(all.networks().contains(&subnet), "{subnet} not in {all}");
        // bound to that address: its subnet and loopback
        let one = SourceFilter::default_for(SocketAddr::new(*address, 30000));
        assert!(one.contains(*address) && one.contains(localhost), "{one}");
        assert!(one.networks().contains(&subnet), "{subnet} not in {one}");
    }
    let outside: IpAddr = "203.0.113.7".parse().unwrap();
    if !in_a_subnet(outside) {
        assert!(!all.contains(outside), "{all}");
        assert!(!v6.contains(outside), "{v6}");
    }
}

/// Bound to every address (as for an optical system's broadcasts), a packet from this
/// host's own LAN address starts a take by default.
#[test]
fn bound_to_every_address_a_lan_source_is_taken_by_default() {
    let Some(lan) = interface_addresses()
        .into_iter()
        .map(|(address, _)| address)
        .find(|a| a.is_ipv4() && !a.is_loopback())
    else {
        eprintln!("no IPv4 LAN address here: nothing to check");
        return;
    };
    let dir = std::env::temp_dir().join(format!("remote-lan-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let trigger = RemoteTrigger::start("0.0.0.0:0".parse().unwrap(), None).unwrap();
    let to = SocketAddr::new(lan, trigger.address().port());
    let mut app = App::new();
    app.add_plugins((ShapeWrapPlugin, TakesPlugin))
        .insert_resource(RemoteTakes::new(trigger, dir.clone()));
    let optical = UdpSocket::bind(SocketAddr::new(lan, 0)).unwrap();
    optical
        .send_to(
            br#"<CaptureStart><Name VALUE="lan"/><PacketID VALUE="1"/></CaptureStart>"#,
            to,
        )
        .unwrap();
    update_until(&mut app, "the LAN source's start", |app| {
        app.world().resource::<Takes>().is_recording()
    });
    assert_eq!(app.world().resource::<RemoteTakes>().refused(), 0);
    assert!(dir.join("lan").join("take.toml").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
