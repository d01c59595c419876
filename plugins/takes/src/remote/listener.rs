//! The remote trigger's listener: a thread on a UDP socket that refuses packets from
//! sources not allowed (unread), parses the others, drops duplicates (a packet is often
//! sent more than once) and the malformed, and counts each.

use super::packet::{parse_packet, RemoteCapture};
use super::sources::{AllowedSources, SourceFilter};
use crossbeam_channel::{Receiver, Sender};
use std::collections::VecDeque;
use std::net::{IpAddr, SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// The optical system's port for these packets in Vicon's default setup.
pub const DEFAULT_PORT: u16 = 30_000;
/// Packet ids remembered for spotting duplicates.
const REMEMBERED_IDS: usize = 64;
/// The longest datagram read whole; a longer one is cut to this, and so malformed.
pub const MAX_PACKET: usize = 2048;

/// Counters of the listener.
#[derive(Debug, Default)]
pub struct RemoteCounters {
    /// Every datagram received, refused ones included.
    pub packets: AtomicU64,
    pub malformed: AtomicU64,
    pub duplicates: AtomicU64,
    /// From a source outside the allowed ones.
    pub refused: AtomicU64,
}

/// The listening thread.
pub struct RemoteTrigger {
    events: Receiver<RemoteCapture>,
    counters: Arc<RemoteCounters>,
    allowed: Arc<Mutex<SourceFilter>>,
    /// The last refused packet's source.
    last_refused: Arc<Mutex<Option<IpAddr>>>,
    stop: Arc<AtomicBool>,
    address: SocketAddr,
    thread: Option<JoinHandle<()>>,
}

impl RemoteTrigger {
    /// Listens on `bind` (for broadcasts, `0.0.0.0:PORT`), taking packets from
    /// `allowed` (by default [`SourceFilter::default_for`] the address bound).
    pub fn start(
        bind: SocketAddr,
        allowed: Option<AllowedSources>,
    ) -> std::io::Result<RemoteTrigger> {
        let socket = UdpSocket::bind(bind)?;
        socket.set_read_timeout(Some(Duration::from_millis(100)))?;
        let address = socket.local_addr()?;
        let allowed =
            allowed.map_or_else(|| SourceFilter::default_for(address), SourceFilter::from);
        let allowed = Arc::new(Mutex::new(allowed));
        let last_refused = Arc::new(Mutex::new(None));
        let (tx, events) = crossbeam_channel::bounded(256);
        let counters = Arc::new(RemoteCounters::default());
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let listener = Listener {
                counters: counters.clone(),
                allowed: allowed.clone(),
                last_refused: last_refused.clone(),
                stop: stop.clone(),
            };
            std::thread::Builder::new()
                .name("remote trigger".into())
                .spawn(move || listener.listen(socket, tx))?
        };
        Ok(RemoteTrigger {
            events,
            counters,
            allowed,
            last_refused,
            stop,
            address,
            thread: Some(thread),
        })
    }

    pub fn address(&self) -> SocketAddr {
        self.address
    }

    pub fn events(&self) -> &Receiver<RemoteCapture> {
        &self.events
    }

    pub fn counters(&self) -> &RemoteCounters {
        &self.counters
    }

    /// The sources whose packets are taken.
    pub fn allowed(&self) -> SourceFilter {
        lock(&self.allowed).clone()
    }

    /// Takes packets from these sources from now on.
    pub fn set_allowed(&self, allowed: impl Into<SourceFilter>) {
        *lock(&self.allowed) = allowed.into();
    }

    /// The source of the last packet refused, if any was.
    pub fn last_refused(&self) -> Option<IpAddr> {
        *lock(&self.last_refused)
    }
}

/// A lock whose holder cannot leave it inconsistent (a value written whole).
fn lock<T>(mutex: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

impl Drop for RemoteTrigger {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// The listening thread's share of the trigger.
struct Listener {
    counters: Arc<RemoteCounters>,
    allowed: Arc<Mutex<SourceFilter>>,
    last_refused: Arc<Mutex<Option<IpAddr>>>,
    stop: Arc<AtomicBool>,
}

impl Listener {
    fn listen(self, socket: UdpSocket, tx: Sender<RemoteCapture>) {
        let mut buffer = [0u8; MAX_PACKET];
        let mut seen: VecDeque<u64> = VecDeque::new();
        while !self.stop.load(Ordering::Relaxed) {
            let Ok((len, from)) = socket.recv_from(&mut buffer) else {
                continue;
            };
            self.counters.packets.fetch_add(1, Ordering::Relaxed);
            // refused unread: a forger's packet ids never reach the duplicates list
            if !lock(&self.allowed).contains(from.ip()) {
                *lock(&self.last_refused) = Some(from.ip().to_canonical());
                self.counters.refused.fetch_add(1, Ordering::Relaxed);
                continue;
            }
            accept(&buffer[..len], &tx, &self.counters, &mut seen);
        }
    }
}

/// A packet from an allowed source: parsed, duplicates and malformed ones counted.
fn accept(
    packet: &[u8],
    tx: &Sender<RemoteCapture>,
    counters: &RemoteCounters,
    seen: &mut VecDeque<u64>,
) {
    match parse_packet(packet) {
        Ok((_, Some(id))) if seen.contains(&id) => {
            counters.duplicates.fetch_add(1, Ordering::Relaxed);
        }
        Ok((event, id)) => {
            if let Some(id) = id {
                if seen.len() == REMEMBERED_IDS {
                    seen.pop_front();
                }
                seen.push_back(id);
            }
            let _ = tx.try_send(event);
        }
        Err(_) => {
            counters.malformed.fetch_add(1, Ordering::Relaxed);
        }
    }
}
