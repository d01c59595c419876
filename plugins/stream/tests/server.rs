//! The output server with real UDP sockets on loopback.

use bevy_app::App;
use export::{Delimiter, GpoLayout, GpoWriter, MobuLayout, MobuWriter};
use rand::{Rng, SeedableRng};
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyModel, BodyPart, ShapeWrapPlugin, Subject};
use std::net::{SocketAddr, SocketAddrV4, UdpSocket};
use std::time::{Duration, Instant};
use stream::{
    encode_request, OutputServer, OutputStream, ServerConfig, ServerCounters, StreamFormat,
    StreamPlugin,
};

fn server(config: ServerConfig) -> OutputServer {
    OutputServer::start(ServerConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        ..config
    })
    .unwrap()
}

fn client(ip: &str) -> (UdpSocket, SocketAddrV4) {
    let socket = UdpSocket::bind(format!("{ip}:0")).unwrap();
    socket
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let SocketAddr::V4(address) = socket.local_addr().unwrap() else {
        panic!("IPv4")
    };
    (socket, address)
}

fn receive(socket: &UdpSocket) -> Option<Vec<u8>> {
    let mut buffer = vec![0u8; 65_536];
    let (len, _) = socket.recv_from(&mut buffer).ok()?;
    buffer.truncate(len);
    Some(buffer)
}

fn get(counter: &std::sync::atomic::AtomicU64) -> u64 {
    ServerCounters::get(counter)
}

/// Waits until a counter (which the server's threads bump) reaches `n`.
fn counted(counter: &std::sync::atomic::AtomicU64, n: u64, what: &str) {
    let started = Instant::now();
    while get(counter) < n {
        assert!(
            started.elapsed() < Duration::from_secs(5),
            "{what}: {}",
            get(counter)
        );
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Waits until the server has taken `n` requests in all.
fn requests_taken(server: &OutputServer, n: u64) {
    counted(&server.counters().requests, n, "requests taken");
}

#[test]
fn continuous_mode_streams_every_sample_to_each_client() {
    let server = server(ServerConfig::default());
    let (a, a_address) = client("127.0.0.1");
    let (b, b_address) = client("127.0.0.1");
    a.send_to(&encode_request(a_address), server.address())
        .unwrap();
    b.send_to(&encode_request(b_address), server.address())
        .unwrap();
    requests_taken(&server, 2);
    assert_eq!(server.clients(), 2);
    for k in 0..20 {
        server.publish(format!("line {k}\n").into_bytes());
        for socket in [&a, &b] {
            assert_eq!(receive(socket).unwrap(), format!("line {k}\n").as_bytes());
        }
    }
    // counted just after each send
    let started = Instant::now();
    while get(&server.counters().datagrams) < 40 {
        assert!(started.elapsed() < Duration::from_secs(5));
        std::thread::sleep(Duration::from_millis(1));
    }
    assert_eq!(get(&server.counters().datagrams), 40);
}

/// Clients on loopback, each having asked for the stream.
fn streaming_clients(server: &OutputServer, n: usize) -> Vec<UdpSocket> {
    let before = get(&server.counters().requests);
    let clients: Vec<UdpSocket> = (0..n)
        .map(|_| {
            let (socket, address) = client("127.0.0.1");
            socket
                .send_to(&encode_request(address), server.address())
                .unwrap();
            socket
        })
        .collect();
    requests_taken(server, before + n as u64);
    clients
}

/// Publishes `line 0` … `line n-1` and waits until they are sent to every client.
fn publish_lines(server: &OutputServer, n: usize) {
    for k in 0..n {
        server.publish(format!("line {k}\n").into_bytes());
    }
    let datagrams = (n * server.clients()) as u64;
    counted(&server.counters().datagrams, datagrams, "datagrams sent");
}

/// `line 0` … `line n-1` arrived at this client, in order.
fn lines_received(socket: &UdpSocket, n: usize) {
    for k in 0..n {
        assert_eq!(receive(socket).unwrap(), format!("line {k}\n").as_bytes());
    }
}

#[test]
fn hundreds_of_clients_get_every_sample_once_and_in_order() {
    // the senders share out the clients a few at a time: none may be missed or served
    // twice, whichever sender takes it
    let server = server(ServerConfig {
        request_burst: 1_000.0,
        ..ServerConfig::default()
    });
    let clients = streaming_clients(&server, 200);
    publish_lines(&server, 10);
    for socket in &clients {
        lines_received(socket, 10);
        socket.set_nonblocking(true).unwrap();
        assert!(receive(socket).is_none(), "a sample sent twice");
    }
    assert_eq!(get(&server.counters().datagrams), 2_000);
    assert_eq!(get(&server.counters().samples_dropped), 0);
}

#[test]
fn a_client_that_cannot_be_sent_to_is_counted_and_the_rest_are_served() {
    let server = server(ServerConfig {
        allow_forwarding: true,
        request_burst: 1_000.0,
        ..ServerConfig::default()
    });
    let clients = streaming_clients(&server, 40);
    // a loopback-bound socket cannot send to another network: every send there fails
    let (asker, _) = client("127.0.0.1");
    let unreachable: SocketAddrV4 = "192.0.2.1:9".parse().unwrap();
    asker
        .send_to(&encode_request(unreachable), server.address())
        .unwrap();
    requests_taken(&server, 41);
    assert_eq!(server.clients(), 41);
    for k in 0..5 {
        server.publish(format!("line {k}\n").into_bytes());
    }
    counted(&server.counters().send_errors, 5, "send errors");
    counted(&server.counters().datagrams, 200, "datagrams sent");
    for socket in &clients {
        lines_received(socket, 5);
    }
    assert_eq!(get(&server.counters().send_errors), 5);
    assert_eq!(get(&server.counters().datagrams), 200);
}

#[test]
fn per_sample_mode_answers_each_request_with_the_latest() {
    let server = server(ServerConfig {
        per_sample: true,
        ..ServerConfig::default()
    });
    let (a, address) = client("127.0.0.1");
    server.publish(b"first\n".to_vec());
    server.publish(b"second\n".to_vec());
    for _ in 0..3 {
        a.send_to(&encode_request(address), server.address())
            .unwrap();
        assert_eq!(receive(&a).unwrap(), b"second\n");
    }
    // samples alone go nowhere
    server.publish(b"third\n".to_vec());
    assert!(receive(&a).is_none());
    a.send_to(&encode_request(address), server.address())
        .unwrap();
    assert_eq!(receive(&a).unwrap(), b"third\n");
}

#[test]
fn a_request_naming_another_host_gets_it_nothing() {
    let server = server(ServerConfig::default());
    let (attacker, _) = client("127.0.0.1");
    // the victim listens on another loopback address: another host, as far as IP goes
    let (victim, victim_address) = client("127.0.0.2");
    attacker
        .send_to(&encode_request(victim_address), server.address())
        .unwrap();
    requests_taken(&server, 1);
    for _ in 0..5 {
        server.publish(b"pose\n".to_vec());
    }
    assert!(receive(&victim).is_none(), "reflected to another host");
    assert_eq!(get(&server.counters().refused_forwarding), 1);
    assert_eq!(server.clients(), 0);
    let logged: Vec<String> = server.log().try_iter().collect();
    assert!(logged[0].contains("127.0.0.2"), "{logged:?}");

    // forwarding, when a legacy setup asks for it
    let forwarding = self::server(ServerConfig {
        allow_forwarding: true,
        ..ServerConfig::default()
    });
    attacker
        .send_to(&encode_request(victim_address), forwarding.address())
        .unwrap();
    requests_taken(&forwarding, 1);
    forwarding.publish(b"pose\n".to_vec());
    assert_eq!(receive(&victim).unwrap(), b"pose\n");
}

#[test]
fn a_flood_of_bad_requests_leaves_a_good_client_served() {
    let server = server(ServerConfig::default());
    let (flooder, _) = client("127.0.0.1");
    let mut rng = rand::rngs::SmallRng::seed_from_u64(5);
    for k in 0..100_000u32 {
        let len = if k % 4 == 0 {
            6
        } else {
            rng.random_range(0..40)
        };
        let bytes: Vec<u8> = (0..len).map(|_| rng.random()).collect();
        let _ = flooder.send_to(&bytes, server.address());
    }
    let (good, address) = client("127.0.0.1");
    let started = Instant::now();
    // the flood's source address is throttled; a good client gets in once it has refilled
    let served = loop {
        good.send_to(&encode_request(address), server.address())
            .unwrap();
        server.publish(b"pose\n".to_vec());
        if let Some(line) = receive(&good) {
            break line;
        }
        assert!(started.elapsed() < Duration::from_secs(10), "never served");
    };
    assert_eq!(served, b"pose\n");
    let c = server.counters();
    let taken = get(&c.requests);
    let refused = get(&c.malformed)
        + get(&c.refused_forwarding)
        + get(&c.rate_limited)
        + get(&c.refused_full);
    println!(
        "{taken} requests taken (the rest lost in the socket buffer): {} malformed, {} naming other hosts, {} rate-limited",
        get(&c.malformed),
        get(&c.refused_forwarding),
        get(&c.rate_limited)
    );
    assert!(taken > 1000 && get(&c.malformed) > 0 && get(&c.rate_limited) > 0);
    // every request taken is refused but the good client's (and random ones that
    // happened to name this host)
    assert!(taken - refused < 1000, "{taken} taken, {refused} refused");
}

#[test]
fn clients_expire_unless_they_renew_and_the_cap_holds() {
    let server = server(ServerConfig {
        client_timeout: Duration::from_millis(500),
        max_clients: 2,
        ..ServerConfig::default()
    });
    let (lapsing, lapsing_address) = client("127.0.0.1");
    let (renewing, renewing_address) = client("127.0.0.1");
    let (third, third_address) = client("127.0.0.1");
    lapsing
        .send_to(&encode_request(lapsing_address), server.address())
        .unwrap();
    renewing
        .send_to(&encode_request(renewing_address), server.address())
        .unwrap();
    third
        .send_to(&encode_request(third_address), server.address())
        .unwrap();
    requests_taken(&server, 3);
    assert_eq!(get(&server.counters().refused_full), 1);
    server.publish(b"0\n".to_vec());
    assert!(receive(&lapsing).is_some() && receive(&renewing).is_some());
    assert!(receive(&third).is_none());
    // one renews every 100 ms for 1.5 s; the other does not
    for _ in 0..15 {
        std::thread::sleep(Duration::from_millis(100));
        renewing
            .send_to(&encode_request(renewing_address), server.address())
            .unwrap();
        server.publish(b"k\n".to_vec());
    }
    requests_taken(&server, 18);
    server.publish(b"last\n".to_vec());
    let mut renewing_got = 0;
    while let Some(line) = receive(&renewing) {
        renewing_got += 1;
        if line == b"last\n" {
            break;
        }
    }
    assert_eq!(renewing_got, 16);
    let mut lapsing_got = 0;
    while receive(&lapsing).is_some() {
        lapsing_got += 1;
    }
    assert!(lapsing_got < 15, "{lapsing_got}: it never lapsed");
    assert_eq!(get(&server.counters().expired), 1);
    assert_eq!(server.clients(), 1);
}

/// Through the plugin: the lines received are the file writers' lines for the same
/// poses.
fn lines_equal_the_writers(format: StreamFormat) {
    let parts = BodyPart::ALL;
    let model = BodyModel::new(Subject::default(), 5);
    let server = server(ServerConfig::default());
    let address = server.address();
    let mut app = App::new();
    app.add_plugins((ShapeWrapPlugin, StreamPlugin))
        .insert_resource(OutputStream::new(
            server,
            format,
            &parts,
            &model,
            Delimiter::Comma,
            100.0,
        ));
    let (socket, own) = client("127.0.0.1");
    socket.send_to(&encode_request(own), address).unwrap();
    std::thread::sleep(Duration::from_millis(100));
    let performer = SimPerformer::new(Subject::default(), 1);
    let mut gpo = GpoWriter::new(Vec::new(), GpoLayout::new(&parts), Delimiter::Comma);
    let mut mobu = MobuWriter::new(
        Vec::new(),
        MobuLayout::new(&parts),
        &model,
        Delimiter::Comma,
    );
    for k in 1..=30u64 {
        let mut pose = performer.truth(Motion::Walk, k as f32 / 100.0);
        pose.sequence = k;
        app.insert_resource(pose.clone());
        // one sample a period: the test's poses are a period apart
        std::thread::sleep(Duration::from_millis(10));
        app.update();
        let line = String::from_utf8(receive(&socket).expect("a line a sample")).unwrap();
        let time_ms: f64 = line.trim_end().rsplit(',').next().unwrap().parse().unwrap();
        let expected = match format {
            StreamFormat::Gpo => {
                gpo.write_pose(&pose, time_ms).unwrap();
                std::mem::take(gpo.get_mut())
            }
            StreamFormat::Mobu => {
                mobu.write_pose(&pose, time_ms).unwrap();
                std::mem::take(mobu.get_mut())
            }
        };
        assert_eq!(line.as_bytes(), expected, "sample {k}");
    }
    // an unchanged pose is not sent again
    app.update();
    assert!(receive(&socket).is_none());
}

#[test]
fn gpo_lines_equal_the_gpo_writers() {
    lines_equal_the_writers(StreamFormat::Gpo);
}

#[test]
fn mobu_lines_equal_the_motionbuilder_writers() {
    lines_equal_the_writers(StreamFormat::Mobu);
}
