//! The output server: UDP, one datagram per sample holding one line of text, sent to
//! the address a client's 6-byte request names; in "request per sample" mode each
//! request is answered with the latest sample, otherwise one request starts a stream
//! that the client renews.
//!
//! A server that sends wherever a request says is a reflection weapon, so by default:
//! it binds loopback; a request may only name the address it came from (forwarding to
//! another host is an explicit option); a continuous client that does not renew within
//! `client_timeout` is dropped; there is a cap on continuous clients and a rate limit on
//! requests from each source address. Malformed requests are counted and dropped.
//!
//! One thread takes requests. Sender threads, one per core, share out each published
//! sample's clients between them, so that the last of hundreds of clients does not wait
//! for all the others' datagrams ([`crate::fanout`]).

use crate::fanout::{Fanout, Sample};
use crate::request::decode_request;
use crossbeam_channel::{Receiver, Sender};
use std::collections::HashMap;
use std::io;
use std::net::{IpAddr, SocketAddr, SocketAddrV4, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The port the server binds unless told otherwise.
pub const DEFAULT_PORT: u16 = 7_000;
/// Source addresses the rate limiter keeps track of; more, and it starts over (a flood
/// of forged sources cannot grow it without bound).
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
    /// A continuous client is dropped unless it sends its request again within this.
    pub client_timeout: Duration,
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
            client_timeout: Duration::from_secs(10),
            requests_per_second: 1_000.0,
            request_burst: 200.0,
        }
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
    pub expired: AtomicU64,
    pub datagrams: AtomicU64,
    pub send_errors: AtomicU64,
    /// Samples not sent because the sender threads were behind.
    pub samples_dropped: AtomicU64,
}

impl ServerCounters {
    pub fn get(counter: &AtomicU64) -> u64 {
        counter.load(Ordering::Relaxed)
    }
}

struct Shared {
    config: ServerConfig,
    latest: Mutex<Option<Arc<[u8]>>>,
    /// Continuous clients and when each last asked.
    clients: Mutex<HashMap<SocketAddrV4, Instant>>,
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
        let socket = UdpSocket::bind(config.bind)?;
        socket.set_read_timeout(Some(Duration::from_millis(50)))?;
        let address = socket.local_addr()?;
        let (log_tx, log) = crossbeam_channel::bounded(256);
        let shared = Arc::new(Shared {
            config,
            latest: Mutex::new(None),
            clients: Mutex::new(HashMap::new()),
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
        self.shared.clients.lock().expect("not poisoned").len()
    }

    /// A new sample (one line of text) for the clients; never blocks. Continuous
    /// clients that did not renew in time are dropped here.
    pub fn publish(&self, line: Vec<u8>) {
        let line: Arc<[u8]> = line.into();
        *self.shared.latest.lock().expect("not poisoned") = Some(line.clone());
        if self.shared.config.per_sample {
            return;
        }
        let clients: Vec<SocketAddrV4> = {
            let mut clients = self.shared.clients.lock().expect("not poisoned");
            let (now, timeout) = (Instant::now(), self.shared.config.client_timeout);
            let before = clients.len();
            clients.retain(|_, renewed| now.duration_since(*renewed) < timeout);
            let expired = (before - clients.len()) as u64;
            let counters = &self.shared.counters;
            counters.expired.fetch_add(expired, Ordering::Relaxed);
            clients.keys().copied().collect()
        };
        if !clients.is_empty() && !self.fanout.send(Sample::new(line, clients)) {
            let counters = &self.shared.counters;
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

/// A token bucket per source address.
struct RateLimiter {
    rate: f64,
    burst: f64,
    sources: HashMap<IpAddr, (f64, Instant)>,
}

impl RateLimiter {
    fn allow(&mut self, source: IpAddr, now: Instant) -> bool {
        if self.sources.len() >= MAX_TRACKED_SOURCES && !self.sources.contains_key(&source) {
            self.sources.clear();
        }
        let (tokens, since) = self.sources.entry(source).or_insert((self.burst, now));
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
    let mut limiter = RateLimiter {
        rate: config.requests_per_second,
        burst: config.request_burst.max(1.0),
        sources: HashMap::new(),
    };
    let mut logger = Logger {
        tx: log,
        window: Instant::now(),
        said: 0,
    };
    let mut buffer = [0u8; 64];
    while !shared.stop.load(Ordering::Relaxed) {
        let Ok((len, source)) = socket.recv_from(&mut buffer) else {
            continue;
        };
        let now = Instant::now();
        count(&counters.requests);
        if !limiter.allow(source.ip(), now) {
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
        if !config.allow_forwarding && IpAddr::V4(*target.ip()) != source.ip() {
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
            if let Some(line) = latest {
                send(socket, &line, target, counters);
            }
            continue;
        }
        let mut clients = shared.clients.lock().expect("not poisoned");
        if !clients.contains_key(&target) && clients.len() >= config.max_clients {
            count(&counters.refused_full);
            logger.say(now, || {
                format!(
                    "output server: refused {target}: {} clients already",
                    config.max_clients
                )
            });
            continue;
        }
        clients.insert(target, now);
    }
}

fn send(socket: &UdpSocket, line: &[u8], target: SocketAddrV4, counters: &ServerCounters) {
    match socket.send_to(line, target) {
        Ok(_) => counters.datagrams.fetch_add(1, Ordering::Relaxed),
        Err(_) => counters.send_errors.fetch_add(1, Ordering::Relaxed),
    };
}
