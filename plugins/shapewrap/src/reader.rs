//! Serial ports and their reader threads: one thread per tape polls at a set rate,
//! decodes and checks the frames, and sends them over a channel. A port that fails is
//! reported, closed and opened again every [`ReaderConfig::reopen_interval`] until it
//! comes back; the other tapes never wait for it.

use crate::protocol::{DecodeStats, FrameDecoder, TapeFrame, POLL};
use crate::skeleton::BodyPart;
use crossbeam_channel::{Receiver, Sender, TrySendError};
use std::io::{self, Read, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, OnceLock};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Which port carries which tape.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PortConfig {
    pub part: BodyPart,
    pub path: PathBuf,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ReaderConfig {
    /// Polls per second per tape (the SDK's default is 100).
    pub poll_hz: f64,
    pub baud: u32,
    /// How long to wait for a poll's answer before polling again.
    pub response_timeout: Duration,
    pub reopen_interval: Duration,
    /// Frames held for the ECS before new ones are dropped (and counted).
    pub queue: usize,
    /// Run each reader thread at a raised priority ([`raise_thread_priority`]), where
    /// the system allows it and the thread sleeps between polls (`poll_hz` above 0).
    pub raise_priority: bool,
}

/// The longest time between polls: a rate too small for a `Duration` (`1e-300` Hz) must
/// not stop the thread, and a stop is noticed between polls.
pub const MAX_POLL_PERIOD: Duration = Duration::from_secs(1);

impl ReaderConfig {
    /// The time from one poll to the next: none at 0 Hz (poll as fast as the tape
    /// answers), at most [`MAX_POLL_PERIOD`].
    pub fn poll_period(&self) -> Duration {
        if self.poll_hz.is_nan() {
            return Self::default().poll_period();
        }
        if self.poll_hz <= 0.0 {
            return Duration::ZERO;
        }
        Duration::try_from_secs_f64(1.0 / self.poll_hz)
            .unwrap_or(MAX_POLL_PERIOD)
            .min(MAX_POLL_PERIOD)
    }
}

/// The real-time priority the reader threads (and the capture thread) ask for: low
/// (of 1 to 99), above every ordinary thread and below the system's own real-time ones.
pub const RAISED_RT_PRIORITY: i32 = 10;

/// The niceness asked for where the real-time class is not allowed.
pub const RAISED_NICE: i32 = -10;

/// How [`raise_thread_priority`] raised a thread.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Raised {
    /// `SCHED_RR` at [`RAISED_RT_PRIORITY`].
    RealTime,
    /// Niceness [`RAISED_NICE`].
    Nice,
}

/// Raises the calling thread's scheduling priority, for threads that must run on time
/// (a tape's poll, the capture's update) while a build, a renderer or a game engine
/// keeps the cores busy. On Linux: `SCHED_RR` at a low real-time priority, which runs
/// the thread as soon as it wakes, ahead of every ordinary thread (measured by
/// `benches/load.rs`: a niceness of -10 still left 50 to 90 Hz of 100 under 4 to 8
/// busy processes, the real-time class kept 100 Hz). These threads sleep between polls
/// and frames, and the kernel's real-time throttling keeps a share of every second for
/// the rest even if one looped. With `SCHED_RESET_ON_FORK`, so that the threads and
/// processes it starts do not inherit the class. Where the real-time class is not allowed
/// (`CAP_SYS_NICE` or `RLIMIT_RTPRIO`), niceness [`RAISED_NICE`] (`RLIMIT_NICE`);
/// where neither is, an error saying so, and the thread runs at normal priority.
pub fn raise_thread_priority() -> Result<Raised, String> {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param {
            sched_priority: RAISED_RT_PRIORITY,
        };
        // reset on fork: threads and processes started from a raised thread (a task
        // pool, a child) run at normal priority unless they raise themselves
        let policy = libc::SCHED_RR | libc::SCHED_RESET_ON_FORK;
        // SAFETY: `param` is a valid sched_param that outlives the call; pid 0 is the
        // calling thread.
        if unsafe { libc::sched_setscheduler(0, policy, &param) } == 0 {
            return Ok(Raised::RealTime);
        }
        let real_time = io::Error::last_os_error();
        // SAFETY: gettid takes nothing and cannot fail.
        let tid = unsafe { libc::gettid() };
        // SAFETY: plain integers (PRIO_PROCESS with a thread id sets that thread alone
        // on Linux); no memory of ours is touched.
        if unsafe { libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, RAISED_NICE) } == 0 {
            return Ok(Raised::Nice);
        }
        Err(format!(
            "normal priority: neither real-time ({real_time}) nor nice {RAISED_NICE} ({}) \
             is permitted; CAP_SYS_NICE, or an RLIMIT_RTPRIO of {RAISED_RT_PRIORITY}, \
             allows it",
            io::Error::last_os_error()
        ))
    }
    #[cfg(not(target_os = "linux"))]
    {
        Err("normal priority: raising a thread's priority is done on Linux only".into())
    }
}

impl Default for ReaderConfig {
    fn default() -> Self {
        ReaderConfig {
            poll_hz: 100.0,
            baud: 115_200,
            response_timeout: Duration::from_millis(50),
            reopen_interval: Duration::from_millis(250),
            queue: 4096,
            raise_priority: true,
        }
    }
}

/// A frame and when the host received it.
#[derive(Clone, Copy, Debug)]
pub struct ReceivedFrame {
    pub part: BodyPart,
    pub frame: TapeFrame,
    pub received: Instant,
    /// The decoder's running totals for this connection.
    pub decode: DecodeStats,
}

#[derive(Clone, Debug)]
pub enum ReaderEvent {
    Connected { part: BodyPart, path: PathBuf },
    Disconnected { part: BodyPart, reason: PortProblem },
    Frame(ReceivedFrame),
}

/// Why a tape's port is not delivering.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PortProblem {
    /// The port could not be opened (it is tried again every
    /// [`ReaderConfig::reopen_interval`]).
    CannotOpen { path: PathBuf, error: String },
    /// The port failed while open (unplugged, its device gone).
    Lost { path: PathBuf, error: String },
}

impl std::fmt::Display for PortProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PortProblem::CannotOpen { path, error } => {
                write!(f, "cannot open {}: {error}", path.display())
            }
            PortProblem::Lost { path, error } => write!(f, "{} lost: {error}", path.display()),
        }
    }
}

/// The running reader threads of a suit.
pub struct SuitReader {
    events: Receiver<ReaderEvent>,
    stop: Arc<AtomicBool>,
    queue_drops: Arc<AtomicU64>,
    /// Each port's thread's [`raise_thread_priority`], once it has run.
    priorities: Arc<Vec<OnceLock<Result<Raised, String>>>>,
    threads: Vec<JoinHandle<()>>,
    ports: Vec<PortConfig>,
}

impl SuitReader {
    pub fn start(ports: Vec<PortConfig>, config: ReaderConfig) -> SuitReader {
        let (tx, events) = crossbeam_channel::bounded(config.queue.max(1));
        let stop = Arc::new(AtomicBool::new(false));
        let queue_drops = Arc::new(AtomicU64::new(0));
        let priorities: Arc<Vec<_>> = Arc::new(ports.iter().map(|_| OnceLock::new()).collect());
        let threads = ports
            .iter()
            .enumerate()
            .map(|(index, port)| {
                let reader = TapeReader {
                    port: port.clone(),
                    config: config.clone(),
                    tx: tx.clone(),
                    stop: stop.clone(),
                    queue_drops: queue_drops.clone(),
                    priorities: priorities.clone(),
                    index,
                };
                std::thread::Builder::new()
                    .name(format!("tape-{}", port.part))
                    .spawn(move || reader.run())
                    .expect("spawning a reader thread")
            })
            .collect();
        SuitReader {
            events,
            stop,
            queue_drops,
            priorities,
            threads,
            ports,
        }
    }

    /// Whether the `part` tape's reader thread runs at a raised priority (`Err`: why
    /// not); `None` until the thread has tried, or if no port carries that tape.
    pub fn priority(&self, part: BodyPart) -> Option<Result<Raised, String>> {
        let index = self.ports.iter().position(|p| p.part == part)?;
        self.priorities[index].get().cloned()
    }

    pub fn events(&self) -> &Receiver<ReaderEvent> {
        &self.events
    }

    pub fn ports(&self) -> &[PortConfig] {
        &self.ports
    }

    /// Frames thrown away because nobody took them off the queue in time.
    pub fn queue_drops(&self) -> u64 {
        self.queue_drops.load(Ordering::Relaxed)
    }
}

impl Drop for SuitReader {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for thread in self.threads.drain(..) {
            let _ = thread.join();
        }
    }
}

struct TapeReader {
    port: PortConfig,
    config: ReaderConfig,
    tx: Sender<ReaderEvent>,
    stop: Arc<AtomicBool>,
    queue_drops: Arc<AtomicU64>,
    priorities: Arc<Vec<OnceLock<Result<Raised, String>>>>,
    index: usize,
}

impl TapeReader {
    fn run(self) {
        let part = self.port.part;
        // a poll late is a frame late: ahead of whatever else keeps the cores busy
        let priority = if !self.config.raise_priority {
            Err("normal priority: not asked for".into())
        } else if self.config.poll_period().is_zero() {
            // never sleeping, it would take the cores from everything else
            Err("normal priority: polling as fast as the tape answers".into())
        } else {
            raise_thread_priority()
        };
        let _ = self.priorities[self.index].set(priority);
        let mut last_error: Option<PortProblem> = None;
        while !self.stopped() {
            let opened = serialport::new(self.port.path.to_string_lossy(), self.config.baud)
                .timeout(Duration::from_millis(5))
                .open();
            let port = match opened {
                Ok(port) => port,
                Err(e) => {
                    let reason = PortProblem::CannotOpen {
                        path: self.port.path.clone(),
                        error: e.to_string(),
                    };
                    if last_error.as_ref() != Some(&reason) {
                        self.status(ReaderEvent::Disconnected {
                            part,
                            reason: reason.clone(),
                        });
                        last_error = Some(reason);
                    }
                    self.sleep(self.config.reopen_interval);
                    continue;
                }
            };
            self.status(ReaderEvent::Connected {
                part,
                path: self.port.path.clone(),
            });
            let error = self.poll(port);
            if self.stopped() {
                break;
            }
            let reason = PortProblem::Lost {
                path: self.port.path.clone(),
                error: error.to_string(),
            };
            self.status(ReaderEvent::Disconnected {
                part,
                reason: reason.clone(),
            });
            last_error = Some(reason);
            self.sleep(self.config.reopen_interval);
        }
    }

    /// Polls until the port fails (returns why) or the reader is stopped.
    fn poll(&self, mut port: Box<dyn serialport::SerialPort>) -> io::Error {
        let _ = port.clear(serialport::ClearBuffer::All);
        let mut decoder = FrameDecoder::new();
        let period = self.config.poll_period();
        let mut next_poll = Instant::now();
        let mut buf = [0u8; 512];
        while !self.stopped() {
            let now = Instant::now();
            if next_poll > now {
                std::thread::sleep(next_poll - now);
            }
            next_poll = (next_poll + period).max(Instant::now());
            if let Err(e) = port.write_all(&[POLL]) {
                return e;
            }
            let deadline = Instant::now() + self.config.response_timeout;
            loop {
                match port.read(&mut buf) {
                    Ok(0) => return io::Error::new(io::ErrorKind::UnexpectedEof, "end of file"),
                    Ok(n) => {
                        decoder.push(&buf[..n]);
                        let mut got = false;
                        while let Some(frame) = decoder.next_frame() {
                            got = true;
                            self.frame(ReceivedFrame {
                                part: self.port.part,
                                frame,
                                received: Instant::now(),
                                decode: decoder.stats(),
                            });
                        }
                        if got {
                            break;
                        }
                    }
                    Err(e) if e.kind() == io::ErrorKind::TimedOut => {}
                    Err(e) => return e,
                }
                if Instant::now() >= deadline || self.stopped() {
                    break; // no answer: poll again
                }
            }
        }
        io::Error::new(io::ErrorKind::Interrupted, "stopped")
    }

    fn frame(&self, frame: ReceivedFrame) {
        if let Err(TrySendError::Full(_)) = self.tx.try_send(ReaderEvent::Frame(frame)) {
            self.queue_drops.fetch_add(1, Ordering::Relaxed);
        }
    }

    fn status(&self, event: ReaderEvent) {
        let _ = self.tx.send_timeout(event, Duration::from_millis(200));
    }

    fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    fn sleep(&self, total: Duration) {
        let until = Instant::now() + total;
        while !self.stopped() && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(10).min(total));
        }
    }
}

/// The serial ports this machine has, as `(name, description)`.
pub fn list_ports() -> Result<Vec<(String, String)>, serialport::Error> {
    Ok(serialport::available_ports()?
        .into_iter()
        .map(|p| {
            let kind = match p.port_type {
                serialport::SerialPortType::UsbPort(usb) => format!(
                    "USB {:04x}:{:04x}{}",
                    usb.vid,
                    usb.pid,
                    usb.product.map(|s| format!(" {s}")).unwrap_or_default()
                ),
                serialport::SerialPortType::PciPort => "PCI".into(),
                serialport::SerialPortType::BluetoothPort => "Bluetooth".into(),
                serialport::SerialPortType::Unknown => "serial".into(),
            };
            (p.port_name, kind)
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(target_os = "linux")]
    #[test]
    fn threads_started_from_a_raised_thread_do_not_inherit_the_real_time_class() {
        std::thread::spawn(|| {
            if raise_thread_priority() != Ok(Raised::RealTime) {
                // not permitted here (no CAP_SYS_NICE nor RLIMIT_RTPRIO): nothing to check
                return;
            }
            // SAFETY: pid 0 is the calling thread; no memory is touched
            let raised = unsafe { libc::sched_getscheduler(0) };
            assert_eq!(raised, libc::SCHED_RR | libc::SCHED_RESET_ON_FORK);
            let child = std::thread::spawn(|| {
                // SAFETY: as above
                unsafe { libc::sched_getscheduler(0) }
            })
            .join()
            .unwrap();
            assert_eq!(child, libc::SCHED_OTHER, "the child thread's policy");
        })
        .join()
        .unwrap();
    }

    #[test]
    fn any_rate_gives_a_poll_period_a_thread_can_wait() {
        let period = |poll_hz| {
            ReaderConfig {
                poll_hz,
                ..ReaderConfig::default()
            }
            .poll_period()
        };
        assert_eq!(period(100.0), Duration::from_millis(10));
        assert_eq!(period(0.0), Duration::ZERO, "as fast as the tape answers");
        assert_eq!(period(-5.0), Duration::ZERO);
        assert_eq!(period(1e-300), MAX_POLL_PERIOD);
        assert_eq!(period(0.01), MAX_POLL_PERIOD);
        assert_eq!(period(f64::INFINITY), Duration::ZERO);
        assert_eq!(period(f64::NAN), Duration::from_millis(10));
    }
}
