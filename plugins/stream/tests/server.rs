//! The output server with real UDP sockets on loopback.

use bevy_app::App;
use export::{Delimiter, Format, GpoLayout, GpoWriter, MobuWriter};
use rand::{Rng, SeedableRng};
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyModel, BodyPart, ShapeWrapPlugin, Subject};
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4, UdpSocket};
use std::time::{Duration, Instant};
use stream::{
    encode_request, OutputServer, OutputStream, ServerConfig, ServerCounters, StreamNotice,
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
    socket.set_read_timeout(Some(PATIENCE)).unwrap();
    let SocketAddr::V4(address) = socket.local_addr().unwrap() else {
        panic!("IPv4")
    };
    (socket, address)
}

/// What arrives next, if anything comes within 200 ms: for what should not come (or
/// has stopped coming).
fn receive_soon(socket: &UdpSocket) -> Option<Vec<u8>> {
    socket
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let got = receive(socket);
    socket.set_read_timeout(Some(PATIENCE)).unwrap();
    got
}

/// How long a client waits for a datagram that should come (the machine may be busy).
const PATIENCE: Duration = Duration::from_secs(2);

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
    clients_become(&server, 2);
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
    let clients_before = server.clients();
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
    clients_become(server, clients_before + n);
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
    clients_become(&server, 41);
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
    assert!(receive_soon(&a).is_none());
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
    assert!(receive_soon(&victim).is_none(), "reflected to another host");
    assert_eq!(get(&server.counters().refused_forwarding), 1);
    assert_eq!(server.clients(), 0);
    let logged: Vec<StreamNotice> = server.log().try_iter().collect();
    assert!(
        matches!(logged[0], StreamNotice::RefusedForwarding { target, .. }
            if *target.ip() == Ipv4Addr::new(127, 0, 0, 2)),
        "{logged:?}"
    );

    // forwarding, when a legacy setup asks for it
    let forwarding = self::server(ServerConfig {
        allow_forwarding: true,
        ..ServerConfig::default()
    });
    attacker
        .send_to(&encode_request(victim_address), forwarding.address())
        .unwrap();
    requests_taken(&forwarding, 1);
    clients_become(&forwarding, 1);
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

/// A server bound to every address (off loopback, where requests can be forged), for a
/// moment, on a port of the system's choosing; the tests' clients reach it on loopback.
fn exposed_server(config: ServerConfig) -> OutputServer {
    OutputServer::start(ServerConfig {
        bind: "0.0.0.0:0".parse().unwrap(),
        ..config
    })
    .unwrap()
}

/// The server's port on 127.0.0.1 (it may be bound to 0.0.0.0 or [::]).
fn on_loopback(server: &OutputServer) -> SocketAddr {
    SocketAddr::from(([127, 0, 0, 1], server.address().port()))
}

#[test]
fn clients_expire_unless_they_renew_and_the_cap_holds() {
    // bound off loopback: a client must renew
    let server = exposed_server(ServerConfig {
        client_timeout: Duration::from_millis(500),
        max_clients: 2,
        ..ServerConfig::default()
    });
    let (lapsing, lapsing_address) = client("127.0.0.1");
    let (renewing, renewing_address) = client("127.0.0.1");
    let (third, third_address) = client("127.0.0.1");
    lapsing
        .send_to(&encode_request(lapsing_address), on_loopback(&server))
        .unwrap();
    renewing
        .send_to(&encode_request(renewing_address), on_loopback(&server))
        .unwrap();
    third
        .send_to(&encode_request(third_address), on_loopback(&server))
        .unwrap();
    requests_taken(&server, 3);
    counted(&server.counters().refused_full, 1, "refused");
    server.publish(b"0\n".to_vec());
    assert!(receive(&lapsing).is_some() && receive(&renewing).is_some());
    assert!(receive_soon(&third).is_none());
    // one renews every 100 ms for 1.5 s; the other does not
    for _ in 0..15 {
        std::thread::sleep(Duration::from_millis(100));
        renewing
            .send_to(&encode_request(renewing_address), on_loopback(&server))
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
    while receive_soon(&lapsing).is_some() {
        lapsing_got += 1;
    }
    assert!(lapsing_got < 15, "{lapsing_got}: it never lapsed");
    assert_eq!(get(&server.counters().expired), 1);
    assert_eq!(server.clients(), 1);
}

/// Through the plugin: the lines received are the file writers' lines for the same
/// poses.
fn lines_equal_the_writers(format: Format) {
    let parts = BodyPart::ALL;
    let model = BodyModel::new(Subject::default(), 5);
    let server = server(ServerConfig::default());
    let address = server.address();
    let mut app = App::new();
    app.add_plugins((ShapeWrapPlugin, StreamPlugin))
        .insert_resource(
            OutputStream::new(server, format, &parts, &model, Delimiter::Comma, 100.0).unwrap(),
        );
    let (socket, own) = client("127.0.0.1");
    socket.send_to(&encode_request(own), address).unwrap();
    clients_become(&app.world().resource::<OutputStream>().server, 1);
    let performer = SimPerformer::new(Subject::default(), 1);
    let mut gpo = GpoWriter::new(Vec::new(), GpoLayout::new(&parts), Delimiter::Comma);
    // "Comma delimited" is on: GPO lines have commas, MotionBuilder lines spaces
    let mut mobu = MobuWriter::new(Vec::new(), &model);
    for k in 1..=30u64 {
        let mut pose = performer.truth(Motion::Walk, k as f32 / 100.0);
        pose.sequence = k;
        app.insert_resource(pose.clone());
        // one sample a period: the test's poses are a period apart
        std::thread::sleep(Duration::from_millis(10));
        app.update();
        let line = String::from_utf8(receive(&socket).expect("a line a sample")).unwrap();
        let delimiter = match format {
            Format::Gpo => ',',
            Format::Mobu => ' ',
            other => unreachable!("{other:?} is not streamed"),
        };
        assert_eq!(line.contains(','), format == Format::Gpo, "{line}");
        let time_ms: f64 = line
            .trim_end()
            .rsplit(delimiter)
            .next()
            .unwrap()
            .parse()
            .unwrap();
        let expected = match format {
            Format::Gpo => {
                gpo.write_pose(&pose, time_ms).unwrap();
                std::mem::take(gpo.get_mut())
            }
            Format::Mobu => {
                mobu.write_pose(&pose, time_ms).unwrap();
                std::mem::take(mobu.get_mut())
            }
            other => unreachable!("{other:?} is not streamed"),
        };
        assert_eq!(line.as_bytes(), expected, "sample {k}");
    }
    // an unchanged pose is not sent again
    app.update();
    assert!(receive_soon(&socket).is_none());
}

#[test]
fn gpo_lines_equal_the_gpo_writers() {
    lines_equal_the_writers(Format::Gpo);
}

#[test]
fn mobu_lines_equal_the_motionbuilder_writers() {
    lines_equal_the_writers(Format::Mobu);
}

/// Sends each request from `socket` to `to`, a few at a time, waiting until the server
/// has taken them (so that none is lost in its socket buffer).
fn send_paced(server: &OutputServer, socket: &UdpSocket, to: SocketAddr, requests: &[Vec<u8>]) {
    for group in requests.chunks(50) {
        let before = get(&server.counters().requests);
        for request in group {
            socket.send_to(request, to).unwrap();
        }
        requests_taken(server, before + group.len() as u64);
    }
}

/// Waits until the server has `n` continuous clients (its requests thread takes them
/// in just after counting them).
fn clients_become(server: &OutputServer, n: usize) {
    let started = Instant::now();
    while server.clients() != n {
        assert!(
            started.elapsed() < Duration::from_secs(5),
            "{} clients, not {n}",
            server.clients()
        );
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Every datagram that arrives at `socket` until none comes for a while.
fn drain(socket: &UdpSocket) -> Vec<Vec<u8>> {
    std::iter::from_fn(|| receive_soon(socket)).collect()
}

#[test]
fn a_forged_flood_naming_300_ports_of_one_host_gets_4_clients_and_other_hosts_are_served() {
    let server = server(ServerConfig {
        max_clients_per_host: Some(4),
        request_burst: 1_000.0,
        ..ServerConfig::default()
    });
    // one source naming 300 ports of one address (its own: a forged source passes the
    // "only your own address" check just so)
    let (flooder, _) = client("127.0.0.1");
    let requests: Vec<Vec<u8>> = (20_001..=20_300u16)
        .map(|port| encode_request(SocketAddrV4::new([127, 0, 0, 1].into(), port)).to_vec())
        .collect();
    send_paced(&server, &flooder, server.address(), &requests);
    counted(&server.counters().refused_host_full, 296, "refused");
    assert_eq!(server.clients(), 4);
    assert_eq!(get(&server.counters().refused_host_full), 296);
    assert_eq!(get(&server.counters().refused_full), 0);
    let logged: Vec<StreamNotice> = server.log().try_iter().collect();
    assert!(
        logged.iter().any(
            |l| matches!(l, StreamNotice::HostFull { target, per_host: 4 }
            if *target.ip() == Ipv4Addr::LOCALHOST)
        ),
        "{logged:?}"
    );
    // a client at another address is still served
    let (other, other_address) = client("127.0.0.2");
    other
        .send_to(&encode_request(other_address), server.address())
        .unwrap();
    requests_taken(&server, 301);
    clients_become(&server, 5);
    server.publish(b"pose\n".to_vec());
    assert_eq!(receive(&other).unwrap(), b"pose\n");
}

#[test]
fn a_client_whose_port_closes_is_dropped_at_once_and_the_rest_get_every_line() {
    // on loopback clients never expire: only the "port unreachable" answer can drop it
    let server = server(ServerConfig::default());
    let live = streaming_clients(&server, 3);
    let (gone, gone_address) = client("127.0.0.1");
    gone.send_to(&encode_request(gone_address), server.address())
        .unwrap();
    requests_taken(&server, 4);
    clients_become(&server, 4);
    // its port closes: the next datagram there is answered "port unreachable" (ICMP)
    drop(gone);
    let started = Instant::now();
    let mut lines = 0;
    while server.clients() == 4 {
        assert!(started.elapsed() < Duration::from_secs(5), "never dropped");
        server.publish(format!("line {lines}\n").into_bytes());
        // each live client gets each line meanwhile (taken at once, so that none
        // overflows its socket buffer however long the answer takes)
        for socket in &live {
            assert_eq!(
                receive(socket).unwrap(),
                format!("line {lines}\n").as_bytes()
            );
        }
        lines += 1;
    }
    assert_eq!(server.clients(), 3);
    assert_eq!(get(&server.counters().unreachable), 1);
    let logged: Vec<StreamNotice> = server.log().try_iter().collect();
    assert!(
        logged.contains(&StreamNotice::PortUnreachable {
            target: gone_address
        }),
        "{logged:?}"
    );
    // the error reported for the dead client made no other client's datagram fail
    let sent_before = get(&server.counters().datagrams);
    for k in lines..lines + 10 {
        server.publish(format!("line {k}\n").into_bytes());
    }
    counted(
        &server.counters().datagrams,
        sent_before + 30,
        "datagrams sent",
    );
    for socket in &live {
        for k in lines..lines + 10 {
            assert_eq!(receive(socket).unwrap(), format!("line {k}\n").as_bytes());
        }
    }
    assert_eq!(get(&server.counters().send_errors), 0);
}

/// `publish`es `n` lines of `len` bytes, and waits until each went or was held back.
fn publish_padded(server: &OutputServer, n: usize, len: usize, clients: u64) -> Duration {
    let started = Instant::now();
    for k in 0..n {
        let mut line = format!("line {k} ").into_bytes();
        line.resize(len - 1, b'.');
        line.push(b'\n');
        server.publish(line);
    }
    let elapsed = started.elapsed();
    let throttled = get(&server.counters().throttled);
    counted(
        &server.counters().datagrams,
        n as u64 * clients - throttled,
        "datagrams sent or held back",
    );
    elapsed
}

#[test]
fn the_bytes_a_second_to_one_host_are_capped_and_each_host_has_its_own_cap() {
    // 20 lines of 1,000 bytes in the first second, then 20 a second
    let server = server(ServerConfig {
        max_bytes_per_host: Some(20_000),
        ..ServerConfig::default()
    });
    let same_host = streaming_clients(&server, 2);
    let (other, other_address) = client("127.0.0.2");
    other
        .send_to(&encode_request(other_address), server.address())
        .unwrap();
    requests_taken(&server, 3);
    clients_become(&server, 3);
    let elapsed = publish_padded(&server, 60, 1_000, 3).as_secs_f64();
    // what the cap allows in that time, at most
    let allowed = 20.0 + 20.0 * elapsed;
    let to_host: usize = same_host.iter().map(|s| drain(s).len()).sum();
    let to_other = drain(&other).len();
    assert!(
        (20..=allowed as usize).contains(&to_host),
        "{to_host} lines to two clients of one host in {elapsed} s"
    );
    assert!(
        (20..=allowed as usize).contains(&to_other),
        "{to_other} lines to the other host"
    );
    let c = server.counters();
    assert_eq!(get(&c.throttled), 180 - get(&c.datagrams));
    assert_eq!(get(&c.datagrams), (to_host + to_other) as u64);
}

#[test]
fn what_a_hosts_byte_cap_lets_through_goes_round_its_clients() {
    // a second's worth (4 lines of 1,000 bytes) at once, then one line every 100 ms
    let server = server(ServerConfig {
        max_bytes_per_host: Some(4_000),
        ..ServerConfig::default()
    });
    let clients = streaming_clients(&server, 4);
    for k in 0..200 {
        let mut line = format!("line {k} ").into_bytes();
        line.resize(999, b'.');
        line.push(b'\n');
        server.publish(line);
        // samples at about 200 Hz, so that most find room for one line or none
        std::thread::sleep(Duration::from_millis(5));
    }
    let each: Vec<usize> = clients.iter().map(|s| drain(s).len()).collect();
    let (least, most) = (each.iter().min().unwrap(), each.iter().max().unwrap());
    assert!(
        each.iter().sum::<usize>() >= 6 && most - least <= 1,
        "{each:?} lines to four clients of one host"
    );
}

#[test]
fn answers_to_requests_per_sample_are_capped_too() {
    let server = server(ServerConfig {
        per_sample: true,
        max_bytes_per_host: Some(10_000),
        ..ServerConfig::default()
    });
    let mut line = b"pose ".to_vec();
    line.resize(999, b'.');
    line.push(b'\n');
    server.publish(line);
    let (asker, address) = client("127.0.0.1");
    let started = Instant::now();
    send_paced(
        &server,
        &asker,
        server.address(),
        &vec![encode_request(address).to_vec(); 100],
    );
    let allowed = 10.0 + 10.0 * started.elapsed().as_secs_f64();
    let answered = drain(&asker).len();
    assert!(
        (10..=allowed as usize).contains(&answered),
        "{answered} answers to 100 requests"
    );
    assert_eq!(get(&server.counters().throttled), 100 - answered as u64);
}

#[test]
fn thousands_of_new_sources_do_not_reset_the_rate_limit_of_one_that_keeps_sending() {
    // one request in the burst, then (practically) none
    let server = server(ServerConfig {
        requests_per_second: 0.001,
        request_burst: 1.0,
        ..ServerConfig::default()
    });
    let (flooder, address) = client("127.0.0.1");
    let request = encode_request(address);
    flooder.send_to(&request, server.address()).unwrap();
    requests_taken(&server, 1);
    clients_become(&server, 1);
    // 5,000 new sources (every 127.x address is this machine), more than the limiter
    // tracks, with the flooder sending between them
    let mut taken = 1;
    for group in 0..50u32 {
        for k in 0..100u32 {
            let n = group * 100 + k;
            let (source, _) = client(&format!("127.1.{}.{}", n >> 8, n & 255));
            source.send_to(b"?", server.address()).unwrap();
        }
        flooder.send_to(&request, server.address()).unwrap();
        taken += 101;
        requests_taken(&server, taken);
    }
    // each counted just after the request: wait for the last
    let c = server.counters();
    counted(&c.malformed, 5_000, "each new source has its burst");
    counted(&c.rate_limited, 50, "the flooder never had a new one");
    assert_eq!(get(&c.malformed), 5_000);
    assert_eq!(get(&c.rate_limited), 50);
}

/// Whether an IPv4 datagram reaches a socket bound to `[::]` here (an IPv6 stack, and
/// dual-stack binds, which Linux makes unless `net.ipv6.bindv6only` is set).
fn dual_stack_works() -> bool {
    let Ok(v6) = UdpSocket::bind("[::]:0") else {
        return false;
    };
    v6.set_read_timeout(Some(PATIENCE)).unwrap();
    let (v4, _) = client("127.0.0.1");
    let port = v6.local_addr().unwrap().port();
    v4.send_to(b"?", ("127.0.0.1", port)).is_ok() && receive(&v6).is_some()
}

#[test]
fn ipv4_clients_are_served_on_a_dual_stack_bind() {
    // an IPv6 address of its own ([::1]) could never reach them: refused, saying why
    let error = OutputServer::start(ServerConfig {
        bind: "[::1]:0".parse().unwrap(),
        ..ServerConfig::default()
    })
    .err()
    .expect("refused");
    assert_eq!(error.kind(), std::io::ErrorKind::InvalidInput, "{error}");
    // an I/O error's only data is its text: what the user reads
    assert_eq!(
        error.to_string(),
        "[::1]:0: the output server's clients are IPv4 (a request names an IPv4 address): \
         bind an IPv4 address, or [::] (dual-stack, which serves them too)"
    );
    if !dual_stack_works() {
        eprintln!("skipped: no dual-stack sockets on this machine");
        return;
    }
    let dual = |per_sample| {
        OutputServer::start(ServerConfig {
            bind: "[::]:0".parse().unwrap(),
            per_sample,
            ..ServerConfig::default()
        })
        .unwrap()
    };
    // continuous: the request comes from ::ffff:127.0.0.1, naming 127.0.0.1
    let server = dual(false);
    let (a, a_address) = client("127.0.0.1");
    a.send_to(&encode_request(a_address), on_loopback(&server))
        .unwrap();
    requests_taken(&server, 1);
    clients_become(&server, 1);
    assert_eq!(get(&server.counters().refused_forwarding), 0);
    server.publish(b"pose\n".to_vec());
    assert_eq!(receive(&a).unwrap(), b"pose\n");
    // a client that goes away is dropped as on an IPv4 socket
    let (gone, gone_address) = client("127.0.0.1");
    gone.send_to(&encode_request(gone_address), on_loopback(&server))
        .unwrap();
    requests_taken(&server, 2);
    clients_become(&server, 2);
    drop(gone);
    let started = Instant::now();
    while server.clients() == 2 {
        assert!(started.elapsed() < Duration::from_secs(5), "never dropped");
        server.publish(b"pose\n".to_vec());
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(get(&server.counters().unreachable), 1);

    // a request per sample
    let server = dual(true);
    server.publish(b"latest\n".to_vec());
    let (b, b_address) = client("127.0.0.1");
    b.send_to(&encode_request(b_address), on_loopback(&server))
        .unwrap();
    assert_eq!(receive(&b).unwrap(), b"latest\n");
}

#[test]
fn on_loopback_a_client_that_never_renews_streams_until_the_server_stops() {
    // the manual: one request, and data "until the server is shut down"
    let server = server(ServerConfig {
        client_timeout: Duration::from_millis(100),
        ..ServerConfig::default()
    });
    let (socket, address) = client("127.0.0.1");
    socket
        .send_to(&encode_request(address), server.address())
        .unwrap();
    requests_taken(&server, 1);
    // five timeouts go by, and it never asks again
    for k in 0..5 {
        std::thread::sleep(Duration::from_millis(100));
        server.publish(format!("line {k}\n").into_bytes());
    }
    lines_received(&socket, 5);
    assert_eq!(get(&server.counters().expired), 0);
    assert_eq!(server.clients(), 1);
}

#[test]
fn off_loopback_a_trusted_network_keeps_clients_that_never_renew() {
    let server = exposed_server(ServerConfig {
        client_timeout: Duration::from_millis(100),
        trusted_network: true,
        ..ServerConfig::default()
    });
    let (socket, address) = client("127.0.0.1");
    socket
        .send_to(&encode_request(address), on_loopback(&server))
        .unwrap();
    requests_taken(&server, 1);
    for k in 0..5 {
        std::thread::sleep(Duration::from_millis(100));
        server.publish(format!("line {k}\n").into_bytes());
    }
    lines_received(&socket, 5);
    assert_eq!(get(&server.counters().expired), 0);
}

#[test]
fn the_answers_of_many_dead_clients_never_cost_a_live_one_a_line() {
    // each "port unreachable" is reported to the next send on the server's socket,
    // whichever client that send is for: that datagram must be sent again, not lost
    let server = server(ServerConfig {
        request_burst: 1_000.0,
        ..ServerConfig::default()
    });
    let (asker, _) = client("127.0.0.1");
    let dead: Vec<Vec<u8>> = (0..100u16)
        .map(|k| encode_request(SocketAddrV4::new([127, 0, 0, 1].into(), 20_001 + k)).to_vec())
        .collect();
    send_paced(&server, &asker, server.address(), &dead);
    let live = streaming_clients(&server, 3);
    clients_become(&server, 103);
    for k in 0..20 {
        server.publish(format!("line {k}\n").into_bytes());
    }
    for socket in &live {
        lines_received(socket, 20);
    }
    assert_eq!(get(&server.counters().send_errors), 0);
}
