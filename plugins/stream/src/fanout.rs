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
//! - **In order.** No sender takes a chunk of a sample before the one before it has gone
//!   to every client: otherwise a sender held up between taking a chunk and sending it
//!   let another send those clients the next sample first.
//!
//! Datagrams go out from the server's own socket, so they come from the address and port
//! that the clients sent their requests to.

use crate::counters::ServerCounters;
use crossbeam_channel::{Receiver, Sender};
use std::net::{SocketAddrV4, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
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
    /// Its place among the samples handed to the senders, from 0.
    sequence: u64,
    /// Chunks sent (or failed) so far.
    done: AtomicUsize,
}

impl Sample {
    pub fn new(line: Arc<[u8]>, clients: Vec<SocketAddrV4>) -> Self {
        Sample {
            line,
            clients,
            next: AtomicUsize::new(0),
            sequence: 0,
            done: AtomicUsize::new(0),
        }
    }

    fn chunks(&self) -> usize {
        self.clients.len().div_ceil(CHUNK)
    }

    /// Every chunk already taken (by this sender or another).
    fn all_taken(&self) -> bool {
        self.next.load(Ordering::Relaxed) >= self.clients.len()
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
    /// The next sample's sequence number, held while it is handed over.
    sequence: Mutex<u64>,
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<()>>,
}

/// Samples that have gone to every client, counted in order: sample `n` may be sent
/// once this is `n`.
type Completed = AtomicU64;

impl Fanout {
    /// Senders that send from `socket` and count into `counters`.
    pub fn start(socket: &UdpSocket, counters: Arc<ServerCounters>) -> std::io::Result<Fanout> {
        let stop = Arc::new(AtomicBool::new(false));
        let completed = Arc::new(Completed::new(0));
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
            let (counters, stop, completed) = (counters.clone(), stop.clone(), completed.clone());
            threads.push(
                std::thread::Builder::new()
                    .name(format!("output sender {index}"))
                    .spawn(move || {
                        pin_to_own_core(index, senders);
                        sender.run(&own_queue, &counters, &completed, &stop)
                    })?,
            );
        }
        Ok(Fanout {
            first,
            sequence: Mutex::new(0),
            stop,
            threads,
        })
    }

    /// Hands a sample to the senders; never blocks. False when the first is behind.
    pub fn send(&self, mut sample: Sample) -> bool {
        // numbered under the lock, and the number used only if the sample was taken,
        // so that the senders never wait for a sample that does not come
        let mut sequence = self.sequence.lock().expect("not poisoned");
        sample.sequence = *sequence;
        let taken = self.first.try_send(Arc::new(sample)).is_ok();
        if taken {
            *sequence += 1;
        }
        taken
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
    fn run(
        self,
        queue: &Receiver<Arc<Sample>>,
        counters: &ServerCounters,
        completed: &Completed,
        stop: &AtomicBool,
    ) {
        let mut batch = Batch::new(&self.socket);
        while !stop.load(Ordering::Relaxed) {
            let Ok(sample) = queue.recv_timeout(Duration::from_millis(50)) else {
                continue;
            };
            if let Some(next) = &self.to_next {
                // a sender that is behind misses the sample: the others send it all
                let _ = next.try_send(sample.clone());
            }
            if sample.all_taken() || !wait_for_turn(&sample, completed, stop) {
                continue;
            }
            let (mut sent, mut errors) = (0, 0);
            while let Some(chunk) = sample.take() {
                let (s, e) = batch.send(&self.socket, &sample.line, chunk);
                (sent, errors) = (sent + s, errors + e);
                if sample.done.fetch_add(1, Ordering::AcqRel) + 1 == sample.chunks() {
                    completed.fetch_max(sample.sequence + 1, Ordering::Release);
                }
            }
            counters.datagrams.fetch_add(sent, Ordering::Relaxed);
            counters.send_errors.fetch_add(errors, Ordering::Relaxed);
        }
    }
}

/// Waits until the sample before `sample` has gone to every client (at once, unless
/// another sender is still sending it); false if the senders are stopping.
fn wait_for_turn(sample: &Sample, completed: &Completed, stop: &AtomicBool) -> bool {
    let mut tries = 0u32;
    while completed.load(Ordering::Acquire) < sample.sequence {
        if stop.load(Ordering::Relaxed) {
            return false;
        }
        // the other sender is in the middle of a chunk: a few microseconds, unless its
        // core was taken from it
        if tries < 64 {
            std::thread::yield_now();
        } else {
            std::thread::sleep(Duration::from_micros(50));
        }
        tries += 1;
    }
    true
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

/// `sendmmsg`, with its address and header buffers kept from one chunk to the next.
/// Called through `libc` directly: nix's results read back every message's address,
/// which `sendmmsg` never writes (uninitialised memory taken as initialised).
#[cfg(target_os = "linux")]
struct Batch {
    /// The socket is IPv6 (bound to `[::]`, say): IPv4 clients are sent to at their
    /// IPv4-mapped addresses.
    dual_stack: bool,
    /// The targets' addresses: IPv4, or IPv4-mapped IPv6 on a dual-stack socket.
    v4: Vec<libc::sockaddr_in>,
    v6: Vec<libc::sockaddr_in6>,
    headers: Vec<libc::mmsghdr>,
}

#[cfg(target_os = "linux")]
impl Batch {
    fn new(socket: &UdpSocket) -> Self {
        Batch {
            dual_stack: is_ipv6(socket),
            v4: Vec::with_capacity(CHUNK),
            v6: Vec::with_capacity(CHUNK),
            headers: Vec::with_capacity(CHUNK),
        }
    }

    /// Sends `line` to each of at most [`CHUNK`] targets: how many went, how many failed.
    fn send(&mut self, socket: &UdpSocket, line: &[u8], targets: &[SocketAddrV4]) -> (u64, u64) {
        use std::os::fd::AsRawFd;
        let mut iov = libc::iovec {
            iov_base: line.as_ptr().cast_mut().cast(),
            iov_len: line.len(),
        };
        let (mut sent, mut errors) = (0, 0);
        let mut rest = targets;
        // sends again of the first datagram of `rest`
        let mut tries = 0;
        while !rest.is_empty() {
            let chunk = &rest[..rest.len().min(CHUNK)];
            self.fill(chunk, &mut iov);
            // SAFETY: `headers` holds `chunk.len()` initialised mmsghdrs. Each one's
            // msg_name points at its own address in `v4` or `v6`, with that address's
            // length, and its msg_iov at `iov`, one iovec over `line`; none of those
            // buffers is touched (or moved) until the call returns, and `line`
            // outlives it. The kernel only reads the addresses, the iovec and the bytes
            // of `line`, and writes each header's `msg_len`, which is ours to write. Of
            // the result only the count is read: nothing the kernel did not write is
            // read back.
            let went = unsafe {
                libc::sendmmsg(
                    socket.as_raw_fd(),
                    self.headers.as_mut_ptr(),
                    chunk.len() as _,
                    0,
                )
            };
            if went > 0 {
                let went = (went as usize).min(chunk.len());
                sent += went as u64;
                rest = &rest[went..];
                tries = 0;
                continue;
            }
            // the first datagram failed, maybe for an error reported for another
            if crate::icmp::send_again(&std::io::Error::last_os_error(), tries) {
                tries += 1;
                continue;
            }
            // its own failure: count it and go on after it
            errors += 1;
            rest = &rest[1..];
            tries = 0;
        }
        (sent, errors)
    }

    /// Addresses and headers for `chunk`, each header pointing at its address and `iov`.
    fn fill(&mut self, chunk: &[SocketAddrV4], iov: &mut libc::iovec) {
        let dual_stack = self.dual_stack;
        self.v4.clear();
        self.v6.clear();
        self.headers.clear();
        if dual_stack {
            self.v6.extend(chunk.iter().map(|t| {
                // SAFETY: all-zero is a valid sockaddr_in6 (plain integers).
                let mut a: libc::sockaddr_in6 = unsafe { std::mem::zeroed() };
                a.sin6_family = libc::AF_INET6 as libc::sa_family_t;
                a.sin6_port = t.port().to_be();
                a.sin6_addr.s6_addr = t.ip().to_ipv6_mapped().octets();
                a
            }));
        } else {
            self.v4.extend(chunk.iter().map(|t| {
                // SAFETY: all-zero is a valid sockaddr_in (plain integers).
                let mut a: libc::sockaddr_in = unsafe { std::mem::zeroed() };
                a.sin_family = libc::AF_INET as libc::sa_family_t;
                a.sin_port = t.port().to_be();
                a.sin_addr.s_addr = u32::from(*t.ip()).to_be();
                a
            }));
        }
        // pointers from the buffers' own, so that none is derived from a borrow that a
        // later one ends
        let (v4, v6) = (self.v4.as_mut_ptr(), self.v6.as_mut_ptr());
        for k in 0..chunk.len() {
            let (name, len): (*mut libc::c_void, usize) = if dual_stack {
                (
                    v6.wrapping_add(k).cast(),
                    std::mem::size_of::<libc::sockaddr_in6>(),
                )
            } else {
                (
                    v4.wrapping_add(k).cast(),
                    std::mem::size_of::<libc::sockaddr_in>(),
                )
            };
            // SAFETY: all-zero is a valid mmsghdr (null pointers, zero lengths).
            let mut header: libc::mmsghdr = unsafe { std::mem::zeroed() };
            header.msg_hdr.msg_name = name;
            header.msg_hdr.msg_namelen = len as libc::socklen_t;
            header.msg_hdr.msg_iov = iov;
            header.msg_hdr.msg_iovlen = 1;
            self.headers.push(header);
        }
    }
}

/// Whether `socket` is IPv6 (then IPv4 clients are reached at IPv4-mapped addresses).
fn is_ipv6(socket: &UdpSocket) -> bool {
    socket.local_addr().is_ok_and(|a| a.is_ipv6())
}

/// A `send_to` each where there is no `sendmmsg`.
#[cfg(not(target_os = "linux"))]
struct Batch {
    dual_stack: bool,
}

#[cfg(not(target_os = "linux"))]
impl Batch {
    fn new(socket: &UdpSocket) -> Self {
        Batch {
            dual_stack: is_ipv6(socket),
        }
    }

    fn send(&mut self, socket: &UdpSocket, line: &[u8], targets: &[SocketAddrV4]) -> (u64, u64) {
        let sent = targets
            .iter()
            .filter(|t| {
                let to: std::net::SocketAddr = if self.dual_stack {
                    (t.ip().to_ipv6_mapped(), t.port()).into()
                } else {
                    (**t).into()
                };
                socket.send_to(line, to).is_ok()
            })
            .count() as u64;
        (sent, targets.len() as u64 - sent)
    }
}
