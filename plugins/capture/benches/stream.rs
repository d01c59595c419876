//! The output server under load: the simulated suit on ptys, the whole live pipeline,
//! and 256 continuous clients on loopback for 10 s at 100 Hz. Prints datagrams lost,
//! the CPU each thread used, and the latency from a sample's arrival on the serial
//! port (its newest frame read by the host) to its datagram's receipt, p50 and p99.
//! `cargo bench -p shapestudio-capture --bench stream [-- CLIENTS SECONDS]` (Linux)
//!
//! Receipt is when the datagram lands in the client's socket: the kernel time-stamps
//! each one (`SO_TIMESTAMPNS`), for all the clients, whenever they read it. The clients
//! share the server's cores here, unlike in the field, so they read as cheaply as they
//! can. Steal time is printed too: on a shared VM the host's load moves the tail.

use capture::app::{headless_app, LiveOptions, Source};
use capture::outputs::Outputs;
use nix::sys::epoll::{Epoll, EpollCreateFlags, EpollEvent, EpollFlags, EpollTimeout};
use nix::sys::socket::{recvmsg, setsockopt, sockopt, ControlMessageOwned, MsgFlags};
use nix::sys::time::TimeSpec;
use settings::OutputSettings;
use shapewrap::sim::Motion;
use std::io::IoSliceMut;
use std::net::{SocketAddr, SocketAddrV4, UdpSocket};
use std::os::fd::AsRawFd;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use stream::{encode_request, OutputStream, ServerCounters};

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

/// CPU seconds the host took from this VM (steal time), all cores together.
fn stolen() -> f64 {
    let stat = std::fs::read_to_string("/proc/stat").unwrap_or_default();
    let steal = stat
        .lines()
        .next()
        .and_then(|cpu| cpu.split_whitespace().nth(8))
        .and_then(|ticks| ticks.parse::<f64>().ok());
    steal.unwrap_or(0.0) / 100.0 // USER_HZ
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn report(what: &str, latency_ms: impl Iterator<Item = f64>) {
    let mut latency_ms: Vec<f64> = latency_ms.collect();
    latency_ms.sort_by(f64::total_cmp);
    println!(
        "latency, {what} ({} datagrams): p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms",
        latency_ms.len(),
        percentile(&latency_ms, 0.5),
        percentile(&latency_ms, 0.99),
        latency_ms.last().unwrap()
    );
}

fn since_ms(later: Instant, earlier: Instant) -> f64 {
    later.saturating_duration_since(earlier).as_secs_f64() * 1000.0
}

/// The wall clock, which the kernel's receive time stamps are on.
fn since_epoch() -> Duration {
    SystemTime::now().duration_since(UNIX_EPOCH).unwrap()
}

/// One datagram received: when it landed in the socket (the kernel's time stamp, on
/// the wall clock) and the time stamp its line carries (the data clock).
struct Receipt {
    landed: Duration,
    time_ms: f64,
}

/// A client socket on loopback whose datagrams the kernel time-stamps.
fn stamped_socket() -> (UdpSocket, SocketAddrV4) {
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    setsockopt(&socket, sockopt::ReceiveTimestampns, &true).unwrap();
    let SocketAddr::V4(own) = socket.local_addr().unwrap() else {
        unreachable!()
    };
    (socket, own)
}

/// Buffers for [`receive_stamped`], kept from one datagram to the next.
struct Receiving {
    buffer: Vec<u8>,
    control: Vec<u8>,
}

impl Receiving {
    fn new() -> Self {
        Receiving {
            buffer: vec![0; 8_192],
            control: nix::cmsg_space!(TimeSpec),
        }
    }
}

fn receive_stamped(socket: &UdpSocket, flags: MsgFlags, with: &mut Receiving) -> Option<Receipt> {
    let Receiving { buffer, control } = with;
    let (len, landed) = {
        let mut iov = [IoSliceMut::new(buffer)];
        let message = recvmsg::<()>(socket.as_raw_fd(), &mut iov, Some(control), flags).ok()?;
        let landed = message.cmsgs().ok()?.find_map(|c| match c {
            ControlMessageOwned::ScmTimestampns(at) => Some(Duration::from(at)),
            _ => None,
        })?;
        (message.bytes, landed)
    };
    let line = std::str::from_utf8(&buffer[..len]).ok()?;
    let time_ms = line.trim_end().rsplit(' ').next()?.parse().ok()?;
    Some(Receipt { landed, time_ms })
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
        interval: None,
        // calibration takes about a second; then the measured window
        run_for: Some(Duration::from_secs(seconds + 3)),
        record: Default::default(),
        take: None,
        remote_trigger: None,
        remote_trigger_from: None,
        takes_dir: "takes".into(),
        outputs: Outputs::Fixed(OutputSettings {
            output_server: true,
            server_address: "127.0.0.1:0".parse().unwrap(),
            max_clients: clients + 1,
            // every client here shares one address: let all their requests in (a burst
            // is a fifth of the rate)
            max_request_rate: 20.0 * (clients as f64 + 1.0),
            ..OutputSettings::default()
        }),
    };
    let mut app = headless_app(options).expect("the live app");
    let server = app.world().resource::<OutputStream>().server.address();
    let stop = Arc::new(AtomicBool::new(false));
    let received = Arc::new(AtomicU64::new(0));

    // the load: clients drained by two threads every 5 ms (epoll says which sockets have
    // a datagram), renewing every 2 s
    let mut threads = Vec::new();
    for group in 0..2 {
        let (stop, received) = (stop.clone(), received.clone());
        let sockets: Vec<(UdpSocket, SocketAddrV4)> = (0..clients / 2 + group * (clients % 2))
            .map(|_| stamped_socket())
            .collect();
        threads.push(
            std::thread::Builder::new()
                .name(format!("clients {group}"))
                .spawn(move || {
                    let mut receipts = Vec::new();
                    let mut receiving = Receiving::new();
                    let ready_sockets = Epoll::new(EpollCreateFlags::empty()).unwrap();
                    for (i, (socket, _)) in sockets.iter().enumerate() {
                        let readable = EpollEvent::new(EpollFlags::EPOLLIN, i as u64);
                        ready_sockets.add(socket, readable).unwrap();
                    }
                    let mut events = vec![EpollEvent::empty(); sockets.len().max(1)];
                    let mut renewed = Instant::now() - Duration::from_secs(10);
                    while !stop.load(Ordering::Relaxed) {
                        if renewed.elapsed() >= Duration::from_secs(2) {
                            renewed = Instant::now();
                            for (socket, own) in &sockets {
                                let _ = socket.send_to(&encode_request(*own), server);
                            }
                        }
                        let before = receipts.len();
                        // only the sockets with a datagram waiting
                        let ready = ready_sockets.wait(&mut events, EpollTimeout::ZERO).unwrap();
                        for event in &events[..ready] {
                            let (socket, _) = &sockets[event.data() as usize];
                            if let Some(receipt) =
                                receive_stamped(socket, MsgFlags::MSG_DONTWAIT, &mut receiving)
                            {
                                receipts.push(receipt);
                            }
                        }
                        received.fetch_add((receipts.len() - before) as u64, Ordering::Relaxed);
                        if receipts.len() == before {
                            std::thread::sleep(Duration::from_millis(5));
                        }
                    }
                    receipts
                })
                .unwrap(),
        );
    }
    // the latency probe: one more client, its thread waiting on its socket, to see
    // when a line is read as well as when it landed
    let probe = {
        let stop = stop.clone();
        std::thread::Builder::new()
            .name("latency probe".into())
            .spawn(move || {
                let (socket, own) = stamped_socket();
                socket
                    .set_read_timeout(Some(Duration::from_millis(100)))
                    .unwrap();
                let mut receipts = Vec::new();
                let mut receiving = Receiving::new();
                let mut renewed = Instant::now() - Duration::from_secs(10);
                while !stop.load(Ordering::Relaxed) {
                    if renewed.elapsed() >= Duration::from_secs(2) {
                        renewed = Instant::now();
                        socket.send_to(&encode_request(own), server).unwrap();
                    }
                    if let Some(receipt) =
                        receive_stamped(&socket, MsgFlags::empty(), &mut receiving)
                    {
                        receipts.push((Instant::now(), receipt));
                    }
                }
                receipts
            })
            .unwrap()
    };

    let clocks = (since_epoch(), Instant::now());
    let cpu_before = thread_cpu();
    let stolen_before = stolen();
    let started = Instant::now();
    app.finish();
    app.cleanup();
    capture::runner::update_on_frames(&mut app);
    let wall = started.elapsed().as_secs_f64();
    let cpu_after = thread_cpu();
    let stolen_during = stolen() - stolen_before;
    std::thread::sleep(Duration::from_millis(300)); // the last datagrams in flight
    stop.store(true, Ordering::Relaxed);
    let landed: Vec<Receipt> = threads
        .into_iter()
        .flat_map(|thread| thread.join().unwrap())
        .collect();
    let probe = probe.join().unwrap();

    let stream = app.world().resource::<OutputStream>();
    let counters = stream.server.counters();
    let sent = ServerCounters::get(&counters.datagrams);
    let got = received.load(Ordering::Relaxed) + probe.len() as u64;
    println!(
        "{clients} clients (+1 probe), {wall:.1} s: {sent} datagrams sent, {got} received, {} lost ({} send errors, {} samples dropped)",
        sent.saturating_sub(got),
        ServerCounters::get(&counters.send_errors),
        ServerCounters::get(&counters.samples_dropped),
    );
    let clock = stream.clock_start().expect("samples were sent");
    let (real, mono) = clocks;
    // a line's time stamp on the data clock → when its newest frame was read
    let arrival = |time_ms: f64| clock + Duration::from_secs_f64(time_ms / 1000.0);
    let landed_at = |receipt: &Receipt| mono + receipt.landed.saturating_sub(real);
    let landed_ms = landed
        .iter()
        .chain(probe.iter().map(|(_, receipt)| receipt))
        .map(|r| since_ms(landed_at(r), arrival(r.time_ms)));
    report(
        "the newest frame read → its datagram in a client's socket, all clients",
        landed_ms,
    );
    let read_ms = probe
        .iter()
        .map(|(read, r)| since_ms(*read, arrival(r.time_ms)));
    report(
        "the newest frame read → its line read by the waiting probe",
        read_ms,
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
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "taken by the host (steal): {:.1} % of the {cores} cores",
        stolen_during / (wall * cores as f64) * 100.0
    );
}
