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

use crate::fanout::{Fanout, Sample};
use crate::icmp::{self, Unreachable};
use crate::recent::Recent;
use crate::request::decode_request;
use crossbeam_channel::{Receiver, Sender};
use std::collections::HashMap;
use std::io;
use std::net::{IpAddr, Ipv4Addr, SocketAddr, SocketAddrV4, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The port the server binds unless told otherwise.
pub const DEFAULT_PORT: u16 = 7_000;
/// Continuous clients one target IP address may have, bound off loopback, unless told
/// otherwise: a forged flood naming hundreds of ports of one victim gets this many.
pub const DEFAULT_CLIENTS_PER_HOST: usize = 4;
/// Bytes a second sent to one target IP address, bound off loopback, unless told
/// otherwise: four clients of the longest lines (a full suit's MotionBuilder line,
/// 2,336 bytes; its GPO line is 1,836) at 200 Hz, twice the default poll rate.
pub const DEFAULT_BYTES_PER_HOST: u64 = 2_000_000;
/// Source addresses the rate limiter keeps track of, and target addresses the byte cap
/// does; past that, the one seen least recently is forgotten (a flood of forged
/// addresses cannot grow them without bound, nor reset the sources that keep sending).
const MAX_TRACKED_SOURCES: usize = 4_096;
/// Refusals logged per second, at most (the counters count them all).
const LOG_PER_SECOND: u32 = 5;

#[derive(Clone, Debug, PartialEq)]
pub struct ServerConfig {
    pub bind: SocketAddr,
    /// Each request is answered with the latest sample (otherwise one request starts a
    /// stream).
    pub per_sample: bool,
    /// Let a request name another host than the one it came from (legacy setups).
    pub allow_forwarding: bool,
    pub max_clients: usize,
    /// Continuous clients per target IP address at most; `None`:
    /// [`DEFAULT_CLIENTS_PER_HOST`] bound off loopback, no cap on loopback.
    pub max_clients_per_host: Option<usize>,
    /// Bytes a second sent to one target IP address at most (the datagrams past it are
    /// not sent); `None`: [`DEFAULT_BYTES_PER_HOST`] bound off loopback, no cap on
    /// loopback.
    pub max_bytes_per_host: Option<u64>,
    /// Bound off loopback, a continuous client is dropped unless it sends its request
    /// again within this (see [`ServerConfig::client_expiry`]).
    pub client_timeout: Duration,
    /// The network is trusted (nobody on it forges requests): continuous clients stay
    /// until the server stops, off loopback too.
    pub trusted_network: bool,
    /// Requests per second from one source address, on average, and in a burst.
    pub requests_per_second: f64,
    pub request_burst: f64,
}

impl Default for ServerConfig {
    fn default() -> Self {
        ServerConfig {
            bind: SocketAddr::from(([127, 0, 0, 1], DEFAULT_PORT)),
            per_sample: false,
            allow_forwarding: false,
            max_clients: 256,
            max_clients_per_host: None,
            max_bytes_per_host: None,
            client_timeout: Duration::from_secs(10),
            trusted_network: false,
            requests_per_second: 1_000.0,
            request_burst: 200.0,
        }
    }
}

impl ServerConfig {
    /// Bound to a loopback address, where only this machine can send it requests.
    pub fn on_loopback(&self) -> bool {
        match self.bind.ip().to_canonical() {
            IpAddr::V4(ip) => ip.is_loopback(),
            IpAddr::V6(ip) => ip.is_loopback(),
        }
    }

    /// Continuous clients one target IP address may have.
    pub fn clients_per_host(&self) -> usize {
        match self.max_clients_per_host {
            Some(n) => n,
            None if self.on_loopback() => usize::MAX,
            None => DEFAULT_CLIENTS_PER_HOST,
        }
    }

    /// Bytes a second one target IP address may be sent, if there is a cap.
    pub fn bytes_per_host(&self) -> Option<u64> {
        match self.max_bytes_per_host {
            Some(n) => Some(n),
            None if self.on_loopback() => None,
            None => Some(DEFAULT_BYTES_PER_HOST),
        }
    }

    /// How long a continuous client is kept without renewing: for ever (until the
    /// server stops, as the manual has it) on loopback or a trusted network, otherwise
    /// `client_timeout`, since a forged request must not start a stream without end.
    pub fn client_expiry(&self) -> Option<Duration> {
        (!self.on_loopback() && !self.trusted_network).then_some(self.client_timeout)
    }
}

/// What the server has done, for the status line and the tests.
#[derive(Debug, Default)]
pub struct ServerCounters {
    pub requests: AtomicU64,
    pub malformed: AtomicU64,
    /// Requests naming another host than their source, refused.
    pub refused_forwarding: AtomicU64,
    pub rate_limited: AtomicU64,
    /// New continuous clients refused because the cap was reached.
    pub refused_full: AtomicU64,
    /// New continuous clients refused because their address had as many as it may.
    pub refused_host_full: AtomicU64,
    /// Continuous clients dropped because their address answered "unreachable".
    pub unreachable: AtomicU64,
    pub expired: AtomicU64,
    pub datagrams: AtomicU64,
    /// Datagrams not sent because their address had been sent its bytes for now.
    pub throttled: AtomicU64,
    pub send_errors: AtomicU64,
    /// Samples not sent because the sender threads were behind.
    pub samples_dropped: AtomicU64,
}

impl ServerCounters {
    pub fn get(counter: &AtomicU64) -> u64 {
        counter.load(Ordering::Relaxed)
    }

    /// The requests refused, by reason, in the words the status line uses.
    pub fn refusals(&self) -> [(&'static str, u64); 5] {
        let get = Self::get;
        [
            ("malformed", get(&self.malformed)),
            ("naming another host", get(&self.refused_forwarding)),
            ("rate-limited", get(&self.rate_limited)),
            ("server full", get(&self.refused_full)),
            ("host full", get(&self.refused_host_full)),
        ]
    }
}

/// The continuous clients, by target address, and the byte budgets of target
/// addresses.
#[derive(Default)]
struct Clients {
    /// Each address's ports and when each last asked.
    hosts: HashMap<Ipv4Addr, HashMap<u16, Instant>>,
    count: usize,
    budgets: Option<Recent<Ipv4Addr, Budget>>,
}

impl Clients {
    fn remove_port(&mut self, target: SocketAddrV4) -> usize {
        let Some(ports) = self.hosts.get_mut(target.ip()) else {
            return 0;
        };
        let removed = usize::from(ports.remove(&target.port()).is_some());
        if ports.is_empty() {
            self.hosts.remove(target.ip());
        }
        self.count -= removed;
        removed
    }

    fn remove_host(&mut self, ip: Ipv4Addr) -> usize {
        let removed = self.hosts.remove(&ip).map_or(0, |ports| ports.len());
        self.count -= removed;
        removed
    }

    /// Drops those that did not renew within `timeout`: how many.
    fn expire(&mut self, now: Instant, timeout: Duration) -> usize {
        let before = self.count;
        self.hosts.retain(|_, ports| {
            ports.retain(|_, renewed| now.duration_since(*renewed) < timeout);
            !ports.is_empty()
        });
        self.count = self.hosts.values().map(HashMap::len).sum();
        before - self.count
    }

    /// The byte budget of `ip`, under a cap of `cap` bytes a second.
    fn budget(&mut self, ip: Ipv4Addr, cap: u64, now: Instant) -> &mut Budget {
        self.budgets
            .get_or_insert_with(|| Recent::new(MAX_TRACKED_SOURCES))
            .touch(ip, || Budget::full(cap, now))
    }
}

/// A token bucket of bytes: it refills at the cap a second, up to a second's worth.
struct Budget {
    bytes: f64,
    since: Instant,
    /// Where the next sample's datagrams start among the host's clients.
    next_client: usize,
}

impl Budget {
    fn full(cap: u64, now: Instant) -> Self {
        Budget {
            bytes: cap as f64,
            since: now,
            next_client: 0,
        }
    }

    /// How many of `wanted` datagrams of `len` bytes may go now (taken from it).
    fn take(&mut self, wanted: usize, len: usize, cap: u64, now: Instant) -> usize {
        let len = len.max(1) as f64;
        // a line longer than a second's worth still goes, at that average
        let room = (cap as f64).max(len);
        let refill = now.duration_since(self.since).as_secs_f64() * cap as f64;
        self.bytes = (self.bytes + refill).min(room);
        self.since = now;
        let allowed = ((self.bytes / len) as usize).min(wanted);
        self.bytes -= allowed as f64 * len;
        allowed
    }
}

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
    log: Receiver<String>,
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
        self.shared.clients.lock().expect("not poisoned").count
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
        let targets: Vec<SocketAddrV4> = {
            let mut clients = self.shared.clients.lock().expect("not poisoned");
            let now = Instant::now();
            if let Some(timeout) = config.client_expiry() {
                let expired = clients.expire(now, timeout) as u64;
                counters.expired.fetch_add(expired, Ordering::Relaxed);
            }
            let mut targets = Vec::with_capacity(clients.count);
            let Clients { hosts, budgets, .. } = &mut *clients;
            match config.bytes_per_host() {
                None => {
                    for (ip, ports) in hosts.iter() {
                        targets.extend(ports.keys().map(|&port| SocketAddrV4::new(*ip, port)));
                    }
                }
                Some(cap) => {
                    let budgets = budgets.get_or_insert_with(|| Recent::new(MAX_TRACKED_SOURCES));
                    let mut throttled = 0;
                    for (ip, ports) in hosts.iter() {
                        let budget = budgets.touch(*ip, || Budget::full(cap, now));
                        let allowed = budget.take(ports.len(), line.len(), cap, now);
                        throttled += (ports.len() - allowed) as u64;
                        // the datagrams the cap allows go round the host's clients,
                        // rather than always to the same ones
                        let start = budget.next_client % ports.len().max(1);
                        budget.next_client = start + allowed;
                        targets.extend(
                            ports
                                .keys()
                                .cycle()
                                .skip(start)
                                .take(allowed)
                                .map(|&port| SocketAddrV4::new(*ip, port)),
                        );
                    }
                    counters.throttled.fetch_add(throttled, Ordering::Relaxed);
                }
            }
            targets
        };
        if !targets.is_empty() && !self.fanout.send(Sample::new(line, targets)) {
            counters.samples_dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Refusals worth telling the operator (a few a second at most).
    pub fn log(&self) -> &Receiver<String> {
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

/// A token bucket per source address, for the sources seen most recently.
struct RateLimiter {
    rate: f64,
    burst: f64,
    sources: Recent<IpAddr, (f64, Instant)>,
}

impl RateLimiter {
    fn new(rate: f64, burst: f64) -> Self {
        RateLimiter {
            rate,
            burst,
            sources: Recent::new(MAX_TRACKED_SOURCES),
        }
    }

    fn allow(&mut self, source: IpAddr, now: Instant) -> bool {
        let (tokens, since) = self.sources.touch(source, || (self.burst, now));
        *tokens = (*tokens + now.duration_since(*since).as_secs_f64() * self.rate).min(self.burst);
        *since = now;
        if *tokens >= 1.0 {
            *tokens -= 1.0;
            true
        } else {
            false
        }
    }
}

/// A few log lines a second.
struct Logger<'a> {
    tx: &'a Sender<String>,
    window: Instant,
    said: u32,
}

impl Logger<'_> {
    fn say(&mut self, now: Instant, text: impl FnOnce() -> String) {
        if now.duration_since(self.window) >= Duration::from_secs(1) {
            self.window = now;
            self.said = 0;
        }
        if self.said < LOG_PER_SECOND {
            self.said += 1;
            let _ = self.tx.try_send(text());
        }
    }
}

fn take_requests(socket: &UdpSocket, shared: &Shared, log: &Sender<String>) {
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
            logger.say(now, || {
                format!(
                    "output server: refused a request from {source} naming {target} (another host)"
                )
            });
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
        let of_host = clients.hosts.get(target.ip()).map_or(0, HashMap::len);
        let known = clients
            .hosts
            .get(target.ip())
            .is_some_and(|ports| ports.contains_key(&target.port()));
        if !known {
            if clients.count >= config.max_clients {
                count(&counters.refused_full);
                logger.say(now, || {
                    format!(
                        "output server: refused {target}: {} clients already",
                        config.max_clients
                    )
                });
                continue;
            }
            if of_host >= per_host {
                count(&counters.refused_host_full);
                logger.say(now, || {
                    format!(
                        "output server: refused {target}: {per_host} clients at {} already",
                        target.ip()
                    )
                });
                continue;
            }
            clients.count += 1;
        }
        clients
            .hosts
            .entry(*target.ip())
            .or_default()
            .insert(target.port(), now);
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
                Unreachable::Port(target) => {
                    format!("output server: dropped {target}: port unreachable")
                }
                Unreachable::Host(ip) => {
                    format!("output server: dropped {gone} clients at {ip}: host unreachable")
                }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_follow_the_bind_address() {
        let at = |bind: &str| ServerConfig {
            bind: bind.parse().unwrap(),
            ..ServerConfig::default()
        };
        for loopback in [
            "127.0.0.1:7000",
            "127.3.2.1:7000",
            "[::1]:7000",
            "[::ffff:127.0.0.1]:7000",
        ] {
            let config = at(loopback);
            assert!(config.on_loopback(), "{loopback}");
            assert_eq!(config.clients_per_host(), usize::MAX, "{loopback}");
            assert_eq!(config.bytes_per_host(), None, "{loopback}");
            assert_eq!(config.client_expiry(), None, "{loopback}");
        }
        for exposed in ["0.0.0.0:7000", "192.168.1.20:7000", "[::]:7000"] {
            let config = at(exposed);
            assert!(!config.on_loopback(), "{exposed}");
            assert_eq!(config.clients_per_host(), DEFAULT_CLIENTS_PER_HOST);
            assert_eq!(config.bytes_per_host(), Some(DEFAULT_BYTES_PER_HOST));
            assert_eq!(config.client_expiry(), Some(Duration::from_secs(10)));
            let trusted = ServerConfig {
                trusted_network: true,
                max_clients_per_host: Some(9),
                max_bytes_per_host: Some(50_000),
                ..config
            };
            assert_eq!(trusted.client_expiry(), None);
            assert_eq!(trusted.clients_per_host(), 9);
            assert_eq!(trusted.bytes_per_host(), Some(50_000));
        }
    }

    #[test]
    fn a_source_that_keeps_sending_stays_limited_however_many_others_come() {
        // the old table emptied itself at 4,096 sources, giving every source a new burst
        let mut limiter = RateLimiter::new(1e-6, 1.0);
        let now = Instant::now();
        let flooder = IpAddr::from([10, 0, 0, 1]);
        assert!(limiter.allow(flooder, now));
        for k in 0..20_000u32 {
            let other = IpAddr::from(Ipv4Addr::from(0x0b00_0000 + k));
            assert!(limiter.allow(other, now), "a new source gets its burst");
            if k % 100 == 0 {
                assert!(!limiter.allow(flooder, now), "reset after {k} others");
            }
            assert!(limiter.sources.len() <= MAX_TRACKED_SOURCES);
        }
    }

    #[test]
    fn a_source_gone_quiet_is_the_one_forgotten() {
        let mut limiter = RateLimiter::new(1e-6, 1.0);
        let now = Instant::now();
        let quiet = IpAddr::from([10, 0, 0, 1]);
        assert!(limiter.allow(quiet, now));
        for k in 0..MAX_TRACKED_SOURCES as u32 - 1 {
            limiter.allow(IpAddr::from(Ipv4Addr::from(0x0b00_0000 + k)), now);
        }
        assert!(!limiter.allow(quiet, now), "still tracked");
        for k in 0..MAX_TRACKED_SOURCES as u32 {
            limiter.allow(IpAddr::from(Ipv4Addr::from(0x0c00_0000 + k)), now);
        }
        assert!(
            limiter.allow(quiet, now),
            "forgotten: the least recently seen"
        );
    }

    #[test]
    fn a_byte_budget_allows_a_seconds_worth_then_the_cap_a_second() {
        let start = Instant::now();
        let mut budget = Budget::full(10_000, start);
        assert_eq!(budget.take(100, 1_000, 10_000, start), 10);
        assert_eq!(budget.take(100, 1_000, 10_000, start), 0);
        let later = start + Duration::from_millis(500);
        assert_eq!(budget.take(100, 1_000, 10_000, later), 5);
        // never more than a second's worth saved up
        let much_later = later + Duration::from_secs(60);
        assert_eq!(budget.take(100, 1_000, 10_000, much_later), 10);
    }
}
