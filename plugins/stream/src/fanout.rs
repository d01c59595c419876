//! Sending each sample to every continuous client, from a few sender threads: one per
//! core, at most [`MAX_SENDERS`]. With hundreds of clients this is most of the stream's
//! latency, so each choice here was measured (`cargo bench -p shapestudio-capture
//! --bench stream`, 256 clients on a 2-core VM):
//!
//! - **A chain.** Publishing wakes only the first sender, and each sender wakes the next
//!   before it starts sending. Woken at once by one thread, senders were often queued
//!   behind each other.
//! - **Pinned.** Each sender keeps to a core of its own. Unpinned, the scheduler now and
//!   then queued the second sender behind the first on one core while the other core
//!   sat idle for a millisecond (seen with `perf sched`).
//! - **Shared work.** The senders take the clients [`CHUNK`] at a time from one cursor,
//!   so a sender whose core is busy delays nobody: the others take its share.
//! - **Batches.** On Linux one `sendmmsg` call sends a chunk, about a fifth cheaper per
//!   datagram than a `send_to` each.
//!
//! Datagrams go out from the server's own socket, so they come from the address and port
//! that the clients sent their requests to.

use crate::server::ServerCounters;
use crossbeam_channel::{Receiver, Sender};
use std::net::{SocketAddrV4, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

/// Sender threads at most, however many cores there are.
pub const MAX_SENDERS: usize = 4;
/// Clients a sender takes at a time.
const CHUNK: usize = 16;
/// Samples a sender may fall behind by before it drops them.
const QUEUE: usize = 64;

/// One sample, the clients it goes to, and how far the senders have got.
pub(crate) struct Sample {
    line: Arc<[u8]>,
    clients: Vec<SocketAddrV4>,
    next: AtomicUsize,
}

impl Sample {
    pub fn new(line: Arc<[u8]>, clients: Vec<SocketAddrV4>) -> Self {
        Sample {
            line,
            clients,
            next: AtomicUsize::new(0),
        }
    }

    /// The next clients no sender has taken yet.
    fn take(&self) -> Option<&[SocketAddrV4]> {
        let start = self.next.fetch_add(CHUNK, Ordering::Relaxed);
        let end = (start + CHUNK).min(self.clients.len());
        self.clients.get(start..end).filter(|c| !c.is_empty())
    }
}

/// The chain of senders; they stop when it is dropped.
pub(crate) struct Fanout {
    first: Sender<Arc<Sample>>,
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<()>>,
}

impl Fanout {
    /// Senders that send from `socket` and count into `counters`.
    pub fn start(socket: &UdpSocket, counters: Arc<ServerCounters>) -> std::io::Result<Fanout> {
        let stop = Arc::new(AtomicBool::new(false));
        let senders = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .clamp(1, MAX_SENDERS);
        let (first, mut queue) = crossbeam_channel::bounded(QUEUE);
        let mut threads = Vec::new();
        for index in 0..senders {
            let (to_next, next_queue) = if index + 1 < senders {
                let (tx, rx) = crossbeam_channel::bounded(QUEUE);
                (Some(tx), rx)
            } else {
                (None, crossbeam_channel::never())
            };
            let sender = ChunkSender {
                socket: socket.try_clone()?,
                to_next,
            };
            let own_queue = std::mem::replace(&mut queue, next_queue);
            let (counters, stop) = (counters.clone(), stop.clone());
            threads.push(
                std::thread::Builder::new()
                    .name(format!("output sender {index}"))
                    .spawn(move || {
                        pin_to_own_core(index, senders);
                        sender.run(&own_queue, &counters, &stop)
                    })?,
            );
        }
        Ok(Fanout {
            first,
            stop,
            threads,
        })
    }

    /// Hands a sample to the senders; never blocks. False when the first is behind.
    pub fn send(&self, sample: Sample) -> bool {
        self.first.try_send(Arc::new(sample)).is_ok()
    }
}

impl Drop for Fanout {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for thread in self.threads.drain(..) {
            let _ = thread.join();
        }
    }
}

struct ChunkSender {
    socket: UdpSocket,
    to_next: Option<Sender<Arc<Sample>>>,
}

impl ChunkSender {
    fn run(self, queue: &Receiver<Arc<Sample>>, counters: &ServerCounters, stop: &AtomicBool) {
        let mut batch = Batch::default();
        while !stop.load(Ordering::Relaxed) {
            let Ok(sample) = queue.recv_timeout(Duration::from_millis(50)) else {
                continue;
            };
            if let Some(next) = &self.to_next {
                // a sender that is behind misses the sample: the others send it all
                let _ = next.try_send(sample.clone());
            }
            let (mut sent, mut errors) = (0, 0);
            while let Some(chunk) = sample.take() {
                let (s, e) = batch.send(&self.socket, &sample.line, chunk);
                (sent, errors) = (sent + s, errors + e);
            }
            counters.datagrams.fetch_add(sent, Ordering::Relaxed);
            counters.send_errors.fetch_add(errors, Ordering::Relaxed);
        }
    }
}

/// Keeps sender `index` of `senders` to a core of its own, spread over the cores this
/// process may use. Where that cannot be done, the sender runs wherever it is put.
#[cfg(target_os = "linux")]
fn pin_to_own_core(index: usize, senders: usize) {
    use nix::sched::{sched_getaffinity, sched_setaffinity, CpuSet};
    use nix::unistd::Pid;
    let this_thread = Pid::from_raw(0);
    let Ok(allowed) = sched_getaffinity(this_thread) else {
        return;
    };
    let cores: Vec<usize> = (0..CpuSet::count())
        .filter(|&core| allowed.is_set(core).unwrap_or(false))
        .collect();
    if cores.len() < senders {
        return;
    }
    let mut own = CpuSet::new();
    if own.set(cores[index * cores.len() / senders]).is_ok() {
        let _ = sched_setaffinity(this_thread, &own);
    }
}

#[cfg(not(target_os = "linux"))]
fn pin_to_own_core(_index: usize, _senders: usize) {}

/// `sendmmsg`, with its headers kept from one chunk to the next.
#[cfg(target_os = "linux")]
struct Batch {
    headers: nix::sys::socket::MultiHeaders<nix::sys::socket::SockaddrIn>,
    addresses: Vec<Option<nix::sys::socket::SockaddrIn>>,
}

#[cfg(target_os = "linux")]
impl Default for Batch {
    fn default() -> Self {
        Batch {
            headers: nix::sys::socket::MultiHeaders::preallocate(CHUNK, None),
            addresses: Vec::with_capacity(CHUNK),
        }
    }
}

#[cfg(target_os = "linux")]
impl Batch {
    /// Sends `line` to each of at most [`CHUNK`] targets: how many went, how many failed.
    fn send(&mut self, socket: &UdpSocket, line: &[u8], targets: &[SocketAddrV4]) -> (u64, u64) {
        use nix::sys::socket::{sendmmsg, MsgFlags, SockaddrIn};
        use std::os::fd::AsRawFd;
        let iov = [std::io::IoSlice::new(line)];
        let (mut sent, mut errors) = (0, 0);
        let mut rest = targets;
        while !rest.is_empty() {
            self.addresses.clear();
            self.addresses
                .extend(rest.iter().map(|t| Some(SockaddrIn::from(*t))));
            let went = sendmmsg(
                socket.as_raw_fd(),
                &mut self.headers,
                std::iter::repeat_n(&iov, rest.len()),
                &self.addresses,
                [],
                MsgFlags::empty(),
            )
            .map(|results| results.count());
            match went {
                Ok(went) if went > 0 => {
                    sent += went as u64;
                    rest = &rest[went..];
                }
                // the first datagram failed: count it and go on after it
                _ => {
                    errors += 1;
                    rest = &rest[1..];
                }
            }
        }
        (sent, errors)
    }
}

/// A `send_to` each where there is no `sendmmsg`.
#[cfg(not(target_os = "linux"))]
#[derive(Default)]
struct Batch;

#[cfg(not(target_os = "linux"))]
impl Batch {
    fn send(&mut self, socket: &UdpSocket, line: &[u8], targets: &[SocketAddrV4]) -> (u64, u64) {
        let sent = targets
            .iter()
            .filter(|t| socket.send_to(line, *t).is_ok())
            .count() as u64;
        (sent, targets.len() as u64 - sent)
    }
}
