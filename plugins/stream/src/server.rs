//! The output server: UDP, one datagram per sample holding one line of text, sent to
//! the address a client's 6-byte request names; in "request per sample" mode each
//! request is answered with the latest sample, otherwise one request starts a stream.
//!
//! A server that sends wherever a request says is a reflection weapon, and a UDP
//! source address can be forged, so by default: it binds loopback; a request may only
//! name the address it came from (forwarding to another host is an explicit option);
//! bound off loopback, a target address gets at most [`DEFAULT_CLIENTS_PER_HOST`]
//! continuous clients and [`DEFAULT_BYTES_PER_HOST`] bytes a second, and a continuous
//! client that does not renew within `client_timeout` is dropped (unless the network is
//! trusted); a target that answers "unreachable" is dropped at once; there is a cap on
//! continuous clients and a rate limit on requests from each source address. Bound to
//! loopback, where a request cannot come from outside, continuous clients stay until
//! the server stops, as the manual says, and there is no cap per target. Every refusal
//! is counted.
//!
//! One thread takes requests. Sender threads, one per core, share out each published
//! sample's clients between them, so that the last of hundreds of clients does not wait
//! for all the others' datagrams ([`crate::fanout`]).

use crate::clients::{Clients, Refused};
pub use crate::counters::ServerCounters;
use crate::fanout::{Fanout, Sample};
use crate::icmp::{self, Unreachable};
use crate::limits::RateLimiter;
use crate::notice::StreamNotice;
use crate::request::decode_request;
use crossbeam_channel::{Receiver, Sender};
use std::io;
use std::net::{IpAddr, SocketAddr, SocketAddrV4, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

pub use crate::config::{
    ServerConfig, DEFAULT_BYTES_PER_HOST, DEFAULT_CLIENTS_PER_HOST, DEFAULT_PORT,
};

/// Refusals logged per second, at most (the counters count them all).
const LOG_PER_SECOND: u32 = 5;

struct Shared {
    config: ServerConfig,
    latest: Mutex<Option<Arc<[u8]>>>,
    clients: Mutex<Clients>,
    counters: Arc<ServerCounters>,
    stop: AtomicBool,
}

/// The running server.
pub struct OutputServer {
    shared: Arc<Shared>,
    fanout: Fanout,
    log: Receiver<StreamNotice>,
    address: SocketAddr,
    requests: Option<JoinHandle<()>>,
}

impl OutputServer {
    pub fn start(config: ServerConfig) -> io::Result<OutputServer> {
        if let IpAddr::V6(ip) = config.bind.ip() {
            // an IPv6 address of its own could never send to an IPv4 client
            if !ip.is_unspecified() && ip.to_ipv4_mapped().is_none() {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidInput,
                    format!(
                        "{}: the output server's clients are IPv4 (a request names an \
                         IPv4 address): bind an IPv4 address, or [::] (dual-stack, which \
                         serves them too)",
                        config.bind
                    ),
                ));
            }
        }
        let socket = UdpSocket::bind(config.bind)?;
        socket.set_read_timeout(Some(Duration::from_millis(50)))?;
        icmp::report_errors(&socket)?;
        let address = socket.local_addr()?;
        let (log_tx, log) = crossbeam_channel::bounded(256);
        let shared = Arc::new(Shared {
            config,
            latest: Mutex::new(None),
            clients: Mutex::default(),
            counters: Arc::default(),
            stop: AtomicBool::new(false),
        });
        let fanout = Fanout::start(&socket, shared.counters.clone())?;
        let requests = {
            let shared = shared.clone();
            std::thread::Builder::new()
                .name("output server requests".into())
                .spawn(move || take_requests(&socket, &shared, &log_tx))?
        };
        Ok(OutputServer {
            shared,
            fanout,
            log,
            address,
            requests: Some(requests),
        })
    }

    /// Where it listens for requests.
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    pub fn config(&self) -> &ServerConfig {
        &self.shared.config
    }

    pub fn counters(&self) -> &ServerCounters {
        &self.shared.counters
    }

    /// Continuous clients now.
    pub fn clients(&self) -> usize {
        self.shared.clients.lock().expect("not poisoned").count()
    }

    /// A new sample (one line of text) for the clients; never blocks. Continuous
    /// clients that did not renew in time are dropped here, and an address's
    /// datagrams past its byte cap are not sent.
    pub fn publish(&self, line: Vec<u8>) {
        let line: Arc<[u8]> = line.into();
        *self.shared.latest.lock().expect("not poisoned") = Some(line.clone());
        let config = &self.shared.config;
        if config.per_sample {
            return;
        }
        let counters = &self.shared.counters;
        let targets = {
            let mut clients = self.shared.clients.lock().expect("not poisoned");
            let now = Instant::now();
            if let Some(timeout) = config.client_expiry() {
                let expired = clients.expire(now, timeout) as u64;
                counters.expired.fetch_add(expired, Ordering::Relaxed);
            }
            let (targets, throttled) = clients.targets(line.len(), config.bytes_per_host(), now);
            counters.throttled.fetch_add(throttled, Ordering::Relaxed);
            targets
        };
        if !targets.is_empty() && !self.fanout.send(Sample::new(line, targets)) {
            counters.samples_dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Refusals worth telling the operator (a few a second at most).
    pub fn log(&self) -> &Receiver<StreamNotice> {
        &self.log
    }
}

impl Drop for OutputServer {
    fn drop(&mut self) {
        // the senders stop when `fanout` is dropped, after this
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(requests) = self.requests.take() {
            let _ = requests.join();
        }
    }
}

/// A few notices a second.
struct Logger<'a> {
    tx: &'a Sender<StreamNotice>,
    window: Instant,
    said: u32,
}

impl Logger<'_> {
    fn say(&mut self, now: Instant, notice: impl FnOnce() -> StreamNotice) {
        if now.duration_since(self.window) >= Duration::from_secs(1) {
            self.window = now;
            self.said = 0;
        }
        if self.said < LOG_PER_SECOND {
            self.said += 1;
            let _ = self.tx.try_send(notice());
        }
    }
}

fn take_requests(socket: &UdpSocket, shared: &Shared, log: &Sender<StreamNotice>) {
    let config = &shared.config;
    let counters = &shared.counters;
    let count = |counter: &AtomicU64| {
        counter.fetch_add(1, Ordering::Relaxed);
    };
    let mut limiter = RateLimiter::new(config.requests_per_second, config.request_burst.max(1.0));
    let mut logger = Logger {
        tx: log,
        window: Instant::now(),
        said: 0,
    };
    let per_host = config.clients_per_host();
    let dual_stack = socket.local_addr().is_ok_and(|a| a.is_ipv6());
    let mut buffer = [0u8; 64];
    while !shared.stop.load(Ordering::Relaxed) {
        let ready = icmp::wait(socket, Duration::from_millis(50));
        if ready.errors {
            drop_unreachable(socket, shared, &mut logger);
            // and the pending error that came with them, so that the next wait does not
            // wake for it again (its datagram's answer was just read off the queue)
            let _ = socket.take_error();
        }
        if !ready.request {
            continue;
        }
        // an error reported for a datagram sent earlier comes back here once: skip it
        let Ok((len, source)) = socket.recv_from(&mut buffer) else {
            continue;
        };
        let now = Instant::now();
        // a dual-stack socket sees IPv4 clients as ::ffff:a.b.c.d
        let source_ip = source.ip().to_canonical();
        count(&counters.requests);
        if !limiter.allow(source_ip, now) {
            count(&counters.rate_limited);
            continue;
        }
        let target = match decode_request(&buffer[..len]) {
            Ok(target) => target,
            Err(_) => {
                count(&counters.malformed);
                continue;
            }
        };
        if !config.allow_forwarding && IpAddr::V4(*target.ip()) != source_ip {
            count(&counters.refused_forwarding);
            logger.say(now, || StreamNotice::RefusedForwarding { source, target });
            continue;
        }
        if config.per_sample {
            let latest = shared.latest.lock().expect("not poisoned").clone();
            let Some(line) = latest else {
                continue;
            };
            let allowed = match config.bytes_per_host() {
                None => true,
                Some(cap) => {
                    let mut clients = shared.clients.lock().expect("not poisoned");
                    let budget = clients.budget(*target.ip(), cap, now);
                    budget.take(1, line.len(), cap, now) == 1
                }
            };
            if allowed {
                send(socket, dual_stack, &line, target, counters);
            } else {
                count(&counters.throttled);
            }
            continue;
        }
        let mut clients = shared.clients.lock().expect("not poisoned");
        match clients.admit(target, now, config.max_clients, per_host) {
            Ok(()) => {}
            Err(Refused::Full) => {
                count(&counters.refused_full);
                logger.say(now, || StreamNotice::ServerFull {
                    target,
                    max_clients: config.max_clients,
                });
            }
            Err(Refused::HostFull) => {
                count(&counters.refused_host_full);
                logger.say(now, || StreamNotice::HostFull { target, per_host });
            }
        }
    }
}

/// Drops the continuous clients whose address answered "unreachable".
fn drop_unreachable(socket: &UdpSocket, shared: &Shared, logger: &mut Logger) {
    let mut clients = shared.clients.lock().expect("not poisoned");
    let mut dropped = 0;
    icmp::drain(socket, |unreachable| {
        let gone = match unreachable {
            Unreachable::Port(target) => clients.remove_port(target),
            Unreachable::Host(ip) => clients.remove_host(ip),
        };
        if gone > 0 {
            logger.say(Instant::now(), || match unreachable {
                Unreachable::Port(target) => StreamNotice::PortUnreachable { target },
                Unreachable::Host(ip) => StreamNotice::HostUnreachable { ip, dropped: gone },
            });
        }
        dropped += gone as u64;
    });
    let counters = &shared.counters;
    counters.unreachable.fetch_add(dropped, Ordering::Relaxed);
}

/// One datagram from the requests thread (request per sample); on a dual-stack socket
/// to the IPv4 client's IPv4-mapped address.
fn send(
    socket: &UdpSocket,
    dual_stack: bool,
    line: &[u8],
    target: SocketAddrV4,
    counters: &ServerCounters,
) {
    let to: SocketAddr = if dual_stack {
        (target.ip().to_ipv6_mapped(), target.port()).into()
    } else {
        target.into()
    };
    let mut tries = 0;
    let sent = loop {
        match socket.send_to(line, to) {
            // an error reported for an earlier datagram: this one is sent again
            Err(e) if icmp::send_again(&e, tries) => tries += 1,
            sent => break sent,
        }
    };
    match sent {
        Ok(_) => counters.datagrams.fetch_add(1, Ordering::Relaxed),
        Err(_) => counters.send_errors.fetch_add(1, Ordering::Relaxed),
    };
}
