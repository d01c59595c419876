//! The output server under load: the simulated suit on ptys, the whole live pipeline,
//! and 256 continuous clients on loopback for 10 s at 100 Hz. Prints datagrams lost,
//! the CPU each thread used, and the latency from a sample's arrival on the serial
//! port (its newest frame read by the host) to its datagram's receipt, p50 and p99.
//! `cargo bench -p shapestudio-capture --bench stream [-- CLIENTS SECONDS]`

use capture::app::{headless_app, LiveOptions, Source, StreamOptions};
use shapewrap::sim::Motion;
use std::net::{SocketAddr, SocketAddrV4, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use stream::{encode_request, OutputStream, ServerConfig, ServerCounters, StreamFormat};

/// CPU seconds of each of this process's threads, by name.
fn thread_cpu() -> Vec<(String, f64)> {
    let ticks = 100.0; // USER_HZ on Linux
    let mut out = Vec::new();
    for task in std::fs::read_dir("/proc/self/task")
        .into_iter()
        .flatten()
        .flatten()
    {
        let Ok(stat) = std::fs::read_to_string(task.path().join("stat")) else {
            continue;
        };
        let (Some(open), Some(close)) = (stat.find('('), stat.rfind(')')) else {
            continue;
        };
        let name = stat[open + 1..close].to_string();
        let fields: Vec<&str> = stat[close + 2..].split(' ').collect();
        let (user, system): (f64, f64) = (
            fields[11].parse().unwrap_or(0.0),
            fields[12].parse().unwrap_or(0.0),
        );
        out.push((name, (user + system) / ticks));
    }
    out
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    let args: Vec<u64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let clients = args.first().copied().unwrap_or(256) as usize;
    let seconds = args.get(1).copied().unwrap_or(10);
    let options = LiveOptions {
        source: Source::Simulated {
            motion: Motion::Walk,
        },
        subject: Default::default(),
        calibration_dir: None,
        poll_hz: 100.0,
        interval: 5,
        // calibration takes about a second; then the measured window
        run_for: Some(Duration::from_secs(seconds + 3)),
        record: Default::default(),
        take: None,
        remote_trigger: None,
        takes_dir: "takes".into(),
        trigger: None,
        stream: Some(StreamOptions {
            server: ServerConfig {
                bind: "127.0.0.1:0".parse().unwrap(),
                max_clients: clients + 1,
                // every client here shares one address: let all their requests in
                request_burst: 4.0 * (clients as f64 + 1.0),
                ..ServerConfig::default()
            },
            format: StreamFormat::Gpo,
            delimiter: export::Delimiter::Space,
            vmc: None,
        }),
        output_settings: None,
    };
    let mut app = headless_app(options).expect("the live app");
    let server = app.world().resource::<OutputStream>().server.address();
    let stop = Arc::new(AtomicBool::new(false));
    let received = Arc::new(AtomicU64::new(0));

    // the load: clients polled by two threads, renewing every 2 s
    let mut threads = Vec::new();
    for group in 0..2 {
        let (stop, received) = (stop.clone(), received.clone());
        let sockets: Vec<(UdpSocket, SocketAddrV4)> = (0..clients / 2 + group * (clients % 2))
            .map(|_| {
                let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
                socket.set_nonblocking(true).unwrap();
                let SocketAddr::V4(own) = socket.local_addr().unwrap() else {
                    unreachable!()
                };
                (socket, own)
            })
            .collect();
        threads.push(
            std::thread::Builder::new()
                .name(format!("clients {group}"))
                .spawn(move || {
                    let mut buffer = vec![0u8; 65_536];
                    let mut renewed = Instant::now() - Duration::from_secs(10);
                    while !stop.load(Ordering::Relaxed) {
                        if renewed.elapsed() >= Duration::from_secs(2) {
                            renewed = Instant::now();
                            for (socket, own) in &sockets {
                                let _ = socket.send_to(&encode_request(*own), server);
                            }
                        }
                        let mut any = false;
                        for (socket, _) in &sockets {
                            while socket.recv_from(&mut buffer).is_ok() {
                                received.fetch_add(1, Ordering::Relaxed);
                                any = true;
                            }
                        }
                        if !any {
                            std::thread::sleep(Duration::from_millis(5));
                        }
                    }
                })
                .unwrap(),
        );
    }
    // the latency probe: one more client, blocking, time-stamping each receipt
    let probe = {
        let stop = stop.clone();
        std::thread::Builder::new()
            .name("latency probe".into())
            .spawn(move || {
                let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
                socket
                    .set_read_timeout(Some(Duration::from_millis(100)))
                    .unwrap();
                let SocketAddr::V4(own) = socket.local_addr().unwrap() else {
                    unreachable!()
                };
                let mut buffer = vec![0u8; 65_536];
                let mut receipts = Vec::new();
                let mut renewed = Instant::now() - Duration::from_secs(10);
                while !stop.load(Ordering::Relaxed) {
                    if renewed.elapsed() >= Duration::from_secs(2) {
                        renewed = Instant::now();
                        socket.send_to(&encode_request(own), server).unwrap();
                    }
                    if let Ok((len, _)) = socket.recv_from(&mut buffer) {
                        let at = Instant::now();
                        let line = std::str::from_utf8(&buffer[..len]).unwrap();
                        let time_ms: f64 =
                            line.trim_end().rsplit(' ').next().unwrap().parse().unwrap();
                        receipts.push((at, time_ms));
                    }
                }
                receipts
            })
            .unwrap()
    };

    let cpu_before = thread_cpu();
    let started = Instant::now();
    app.finish();
    app.cleanup();
    capture::app::update_on_frames(&mut app);
    let wall = started.elapsed().as_secs_f64();
    let cpu_after = thread_cpu();
    std::thread::sleep(Duration::from_millis(300)); // the last datagrams in flight
    stop.store(true, Ordering::Relaxed);
    for thread in threads {
        thread.join().unwrap();
    }
    let receipts = probe.join().unwrap();

    let stream = app.world().resource::<OutputStream>();
    let counters = stream.server.counters();
    let sent = ServerCounters::get(&counters.datagrams);
    let probe_count = receipts.len() as u64;
    let got = received.load(Ordering::Relaxed) + probe_count;
    println!(
        "{clients} clients (+1 probe), {wall:.1} s: {sent} datagrams sent, {got} received, {} lost ({} send errors, {} samples dropped)",
        sent.saturating_sub(got),
        ServerCounters::get(&counters.send_errors),
        ServerCounters::get(&counters.samples_dropped),
    );
    let clock = stream.clock_start().expect("samples were sent");
    let mut latency_ms: Vec<f64> = receipts
        .iter()
        .map(|(at, time_ms)| {
            let arrival = clock + Duration::from_secs_f64(time_ms / 1000.0);
            at.saturating_duration_since(arrival).as_secs_f64() * 1000.0
        })
        .collect();
    latency_ms.sort_by(f64::total_cmp);
    println!(
        "latency, the newest frame read → its datagram received ({} samples): p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms",
        latency_ms.len(),
        percentile(&latency_ms, 0.5),
        percentile(&latency_ms, 0.99),
        latency_ms.last().unwrap()
    );
    let mut by_name: std::collections::BTreeMap<String, f64> = Default::default();
    for (name, after) in &cpu_after {
        let before = cpu_before
            .iter()
            .find(|(n, _)| n == name)
            .map_or(0.0, |(_, b)| *b);
        *by_name.entry(name.clone()).or_default() += after - before;
    }
    let line: Vec<String> = by_name
        .iter()
        .filter(|(_, cpu)| **cpu > 0.0)
        .map(|(name, cpu)| format!("{name} {:.0} %", cpu / wall * 100.0))
        .collect();
    println!("CPU of one core, by thread: {}", line.join(", "));
}
