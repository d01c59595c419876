//! The trigger port's reader: a thread that opens the port (again when it fails) and
//! turns what the line carries into [`TriggerEvent`]s.
//!
//! A break is told apart from line noise: on a real serial port the reader sets
//! `PARMRK` (with `IGNBRK` and `BRKINT` off, `ISTRIP` off), so that Linux delivers a
//! break as `\377 \0 \0`, a data byte 0xFF as `\377 \377` and a framing or parity error
//! as `\377 \0 X` (dropped anyway, since `IGNPAR` stays on), and [`BreakParser`] reads
//! that stream: a data NUL is not a trigger. A pseudo-terminal (the simulated trigger
//! line) cannot carry a break, and its line discipline would escape a 0xFF that the
//! simulator writes, so on a pty `PARMRK` is left off and the simulator writes the
//! marker bytes themselves, which the same parser reads. Breaks less than [`DEBOUNCE`]
//! after the last trigger are ignored (a bouncing contact, a noisy line); the gap is
//! timed from when the reader reads each break.
//!
//! What the line carries is counted ([`TriggerCounters`]: breaks, triggers, breaks
//! debounced, data bytes, framing/parity errors) and shown on the status line; data bytes
//! on a line that has had no break are told of ([`PortProblem::Noise`], at most every
//! [`TELL_NOISE_EVERY`]), since some USB serial adapters deliver a break as a plain 0x00
//! byte, which is no trigger.

use crossbeam_channel::{Receiver, Sender};
use std::fmt;
use std::io::{self, Read};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The trigger port's speed, as ShapeRecorder sets it.
pub const TRIGGER_BAUD: u32 = 115_200;
/// How often a port that failed is tried again.
pub const REOPEN_EVERY: Duration = Duration::from_millis(250);
/// The shortest gap between two triggers: a break sooner after the last trigger is
/// the same one bouncing. Far shorter than any take (5 samples at 100 Hz).
pub const DEBOUNCE: Duration = Duration::from_millis(50);
/// Data bytes on a line that has had no break are told of at most this often.
pub const TELL_NOISE_EVERY: Duration = Duration::from_secs(10);
/// How Linux delivers a break with `PARMRK` set; what the simulated line writes.
pub use shapewrap::sim::trigger::BREAK_MARKER;

/// What the trigger port reports.
#[derive(Clone, Debug, PartialEq)]
pub enum TriggerEvent {
    /// A break: the receive line went low.
    Pulse,
    Connected(PathBuf),
    /// The port cannot be opened or read, or carries noise: what to tell the user.
    Problem(PortProblem),
}

/// What is wrong with the trigger port.
#[derive(Clone, Debug, PartialEq)]
pub enum PortProblem {
    /// It could not be opened; it is tried again every [`REOPEN_EVERY`].
    CannotOpen { path: PathBuf, why: String },
    /// Reading it failed; it is opened again.
    Lost { path: PathBuf, why: String },
    /// `data` data bytes so far on a line that has had no break.
    Noise { path: PathBuf, data: u64 },
}

impl fmt::Display for PortProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PortProblem::CannotOpen { path, why } | PortProblem::Lost { path, why } => {
                write!(f, "trigger port {}: {why}", path.display())
            }
            PortProblem::Noise { path, data } => write!(
                f,
                "trigger port {}: {data} data bytes and no break — a trigger must hold the \
                 line low ≥ 10 bit times (some USB adapters deliver a break as a plain 0x00 \
                 byte)",
                path.display()
            ),
        }
    }
}

/// What the trigger line has carried since it was started (over reopens).
#[derive(Debug, Default)]
pub struct TriggerCounters {
    /// Breaks read.
    pub breaks: AtomicU64,
    /// Breaks that were triggers.
    pub triggers: AtomicU64,
    /// Breaks less than [`DEBOUNCE`] after the last trigger, ignored.
    pub debounced: AtomicU64,
    /// Data bytes (noise, or a device talking on the line): no triggers.
    pub data: AtomicU64,
    /// Framing or parity errors.
    pub errors: AtomicU64,
}

impl TriggerCounters {
    /// For the status line: "3 triggers (1 debounced), 12 data bytes, 0 framing/parity
    /// errors".
    pub fn summary(&self) -> String {
        let n = |c: &AtomicU64| c.load(Ordering::Relaxed);
        format!(
            "{} triggers ({} debounced), {} data bytes, {} framing/parity errors",
            n(&self.triggers),
            n(&self.debounced),
            n(&self.data),
            n(&self.errors)
        )
    }
}

/// Where [`BreakParser`] is in a `PARMRK` escape.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
enum Escape {
    #[default]
    None,
    /// After `\377`.
    Mark,
    /// After `\377 \0`.
    MarkNul,
}

/// Reads the bytes of a port with `PARMRK` set: counts breaks (`\377 \0 \0`), and
/// tells them apart from data bytes (a NUL among them, or 0xFF as `\377 \377`) and
/// from framing or parity errors (`\377 \0 X`). A marker may be split across reads.
#[derive(Clone, Debug, Default)]
pub struct BreakParser {
    escape: Escape,
    /// Framing or parity errors seen.
    pub errors: u64,
    /// Data bytes seen (noise on a trigger line).
    pub data: u64,
}

impl BreakParser {
    /// The breaks that `bytes` complete.
    pub fn feed(&mut self, bytes: &[u8]) -> u32 {
        let mut breaks = 0;
        for &byte in bytes {
            self.escape = match (self.escape, byte) {
                (Escape::None, 0xFF) => Escape::Mark,
                (Escape::None, _) => {
                    self.data += 1;
                    Escape::None
                }
                (Escape::Mark, 0x00) => Escape::MarkNul,
                (Escape::Mark, 0xFF) => {
                    // an escaped data byte 0xFF
                    self.data += 1;
                    Escape::None
                }
                (Escape::Mark, _) => {
                    // not an escape (a port without PARMRK): a 0xFF and a byte of data
                    self.data += 2;
                    Escape::None
                }
                (Escape::MarkNul, 0x00) => {
                    breaks += 1;
                    Escape::None
                }
                (Escape::MarkNul, _) => {
                    self.errors += 1;
                    Escape::None
                }
            };
        }
        breaks
    }
}

/// Triggers at least [`DEBOUNCE`] apart (or another gap): one pass per trigger.
#[derive(Clone, Debug)]
pub struct Debounce {
    gap: Duration,
    last: Option<Instant>,
}

impl Debounce {
    pub fn new(gap: Duration) -> Self {
        Debounce { gap, last: None }
    }

    /// Whether a break at `at` is a trigger: it is unless the last trigger was less
    /// than the gap before it.
    pub fn accept(&mut self, at: Instant) -> bool {
        let bounce = self
            .last
            .is_some_and(|last| at.saturating_duration_since(last) < self.gap);
        if !bounce {
            self.last = Some(at);
        }
        !bounce
    }
}

/// The thread reading the trigger port; reopens it when it fails.
pub struct TriggerLine {
    events: Receiver<TriggerEvent>,
    counters: Arc<TriggerCounters>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl TriggerLine {
    pub fn start(path: PathBuf) -> TriggerLine {
        let (tx, events) = crossbeam_channel::bounded(256);
        let stop = Arc::new(AtomicBool::new(false));
        let counters = Arc::new(TriggerCounters::default());
        let thread = {
            let (stop, counters) = (stop.clone(), counters.clone());
            std::thread::Builder::new()
                .name("trigger port".into())
                .spawn(move || watch(&path, &tx, &stop, &counters))
                .expect("spawning the trigger thread")
        };
        TriggerLine {
            events,
            counters,
            stop,
            thread: Some(thread),
        }
    }

    pub fn events(&self) -> &Receiver<TriggerEvent> {
        &self.events
    }

    /// What the line has carried so far.
    pub fn counters(&self) -> &TriggerCounters {
        &self.counters
    }
}

impl Drop for TriggerLine {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

#[cfg(unix)]
fn open_trigger_port(path: &Path) -> io::Result<Box<dyn Read + Send>> {
    let port = serialport::new(path.to_string_lossy(), TRIGGER_BAUD)
        .timeout(Duration::from_millis(50))
        .open_native()
        .map_err(io::Error::other)?;
    mark_breaks(&port)?;
    Ok(Box::new(port))
}

#[cfg(not(unix))]
fn open_trigger_port(path: &Path) -> io::Result<Box<dyn Read + Send>> {
    Err(io::Error::other(format!(
        "{}: telling a break from a NUL byte needs a POSIX serial port",
        path.display()
    )))
}

/// Sets `PARMRK` (and `IGNBRK`, `BRKINT`, `ISTRIP` off) so that a break reads as
/// [`BREAK_MARKER`]; not on a pseudo-terminal, which has no breaks and would escape the
/// simulator's marker.
#[cfg(unix)]
fn mark_breaks(port: &serialport::TTYPort) -> io::Result<()> {
    use std::os::fd::AsRawFd;
    let fd = port.as_raw_fd();
    if is_pty(fd)? {
        return Ok(());
    }
    set_parmrk(fd)
}

/// The termios input flags that make the line discipline mark breaks and escape 0xFF.
#[cfg(unix)]
fn set_parmrk(fd: std::os::fd::RawFd) -> io::Result<()> {
    // SAFETY: `fd` is an open terminal's descriptor for the whole block, and `termios`
    // is a plain C struct that tcgetattr fills in completely before it is read.
    unsafe {
        let mut termios: libc::termios = std::mem::zeroed();
        if libc::tcgetattr(fd, &mut termios) != 0 {
            return Err(io::Error::last_os_error());
        }
        termios.c_iflag &= !(libc::IGNBRK | libc::BRKINT | libc::ISTRIP);
        termios.c_iflag |= libc::PARMRK;
        if libc::tcsetattr(fd, libc::TCSANOW, &termios) != 0 {
            return Err(io::Error::last_os_error());
        }
    }
    Ok(())
}

/// Whether `fd` is a pseudo-terminal's slave (Linux: majors 136–143, and 3 for the
/// old BSD ones; elsewhere never taken for one).
#[cfg(unix)]
fn is_pty(fd: std::os::fd::RawFd) -> io::Result<bool> {
    // SAFETY: fstat writes the whole struct for an open descriptor; it is read only
    // when the call succeeded.
    let stat = unsafe {
        let mut stat: libc::stat = std::mem::zeroed();
        if libc::fstat(fd, &mut stat) != 0 {
            return Err(io::Error::last_os_error());
        }
        stat
    };
    let major = libc::major(stat.st_rdev);
    Ok(cfg!(target_os = "linux") && ((136..144).contains(&major) || major == 3))
}

/// The reader's count of one read's bytes, and the problem of data on a line without
/// breaks.
struct LineWatch<'a> {
    path: &'a Path,
    counters: &'a TriggerCounters,
    debounce: Debounce,
    /// When the noise was last told of, and the data count then.
    noise_told: Option<(Instant, u64)>,
}

impl LineWatch<'_> {
    /// Counts what `parser` made of a read at `now`, the breaks it completed (`breaks`)
    /// debounced: the triggers to send, and the noise to tell of if that is due.
    fn read(
        &mut self,
        before: &BreakParser,
        parser: &BreakParser,
        breaks: u32,
        now: Instant,
    ) -> (u32, Option<PortProblem>) {
        let counters = self.counters;
        counters
            .data
            .fetch_add(parser.data - before.data, Ordering::Relaxed);
        counters
            .errors
            .fetch_add(parser.errors - before.errors, Ordering::Relaxed);
        let mut triggers = 0;
        for _ in 0..breaks {
            if self.debounce.accept(now) {
                triggers += 1;
                counters.triggers.fetch_add(1, Ordering::Relaxed);
            } else {
                counters.debounced.fetch_add(1, Ordering::Relaxed);
            }
            counters.breaks.fetch_add(1, Ordering::Relaxed);
        }
        let data = counters.data.load(Ordering::Relaxed);
        let breakless = counters.breaks.load(Ordering::Relaxed) == 0;
        let due = match self.noise_told {
            None => data > 0,
            Some((at, told)) => {
                data > told && now.saturating_duration_since(at) >= TELL_NOISE_EVERY
            }
        };
        let noise = (breakless && due).then(|| {
            self.noise_told = Some((now, data));
            PortProblem::Noise {
                path: self.path.to_path_buf(),
                data,
            }
        });
        (triggers, noise)
    }
}

fn watch(path: &Path, tx: &Sender<TriggerEvent>, stop: &AtomicBool, counters: &TriggerCounters) {
    let mut last_problem = None;
    let mut line = LineWatch {
        path,
        counters,
        debounce: Debounce::new(DEBOUNCE),
        noise_told: None,
    };
    while !stop.load(Ordering::Relaxed) {
        let mut port = match open_trigger_port(path) {
            Ok(port) => port,
            Err(e) => {
                let problem = PortProblem::CannotOpen {
                    path: path.to_path_buf(),
                    why: e.to_string(),
                };
                // told once, not at every try (nor when it is what reading last said)
                let text = problem.to_string();
                if last_problem.as_ref() != Some(&text) {
                    let _ = tx.send(TriggerEvent::Problem(problem));
                    last_problem = Some(text);
                }
                std::thread::sleep(REOPEN_EVERY);
                continue;
            }
        };
        last_problem = None;
        let _ = tx.send(TriggerEvent::Connected(path.to_path_buf()));
        let mut parser = BreakParser::default();
        let mut buffer = [0u8; 64];
        while !stop.load(Ordering::Relaxed) {
            match port.read(&mut buffer) {
                Ok(0) => {}
                Ok(n) => {
                    let now = Instant::now();
                    let before = parser.clone();
                    let breaks = parser.feed(&buffer[..n]);
                    let (triggers, noise) = line.read(&before, &parser, breaks, now);
                    for _ in 0..triggers {
                        let _ = tx.send(TriggerEvent::Pulse);
                    }
                    if let Some(noise) = noise {
                        let _ = tx.send(TriggerEvent::Problem(noise));
                    }
                }
                Err(e) if e.kind() == io::ErrorKind::TimedOut => {}
                Err(e) => {
                    let problem = PortProblem::Lost {
                        path: path.to_path_buf(),
                        why: e.to_string(),
                    };
                    last_problem = Some(problem.to_string());
                    let _ = tx.send(TriggerEvent::Problem(problem));
                    break;
                }
            }
        }
        std::thread::sleep(REOPEN_EVERY);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nul_bytes_are_not_breaks() {
        let mut parser = BreakParser::default();
        assert_eq!(parser.feed(&[0; 64]), 0);
        assert_eq!(parser.data, 64);
    }

    #[test]
    fn a_break_marker_is_one_break() {
        let mut parser = BreakParser::default();
        assert_eq!(parser.feed(&BREAK_MARKER), 1);
        assert_eq!(parser.feed(b"\0\0ab\xff\0\0\0"), 1);
        assert_eq!((parser.errors, parser.data), (0, 5));
    }

    #[test]
    fn data_0xff_and_framing_errors_are_not_breaks() {
        let mut parser = BreakParser::default();
        // an escaped 0xFF followed by two data NULs
        assert_eq!(parser.feed(&[0xFF, 0xFF, 0, 0]), 0);
        // a framing or parity error on the byte 'X'
        assert_eq!(parser.feed(&[0xFF, 0, b'X']), 0);
        assert_eq!(parser.errors, 1);
        assert_eq!(
            parser.feed(&[0xFF, 0xFF, 0xFF, 0, 0]),
            1,
            "0xFF, then a break"
        );
    }

    #[test]
    fn markers_split_across_reads() {
        let mut parser = BreakParser::default();
        assert_eq!(parser.feed(&[0xFF]), 0);
        assert_eq!(parser.feed(&[0]), 0);
        assert_eq!(parser.feed(&[0, 0xFF, 0]), 1);
        assert_eq!(parser.feed(&[0]), 1);
    }

    /// On a terminal with `PARMRK` set (a pty here, forced), the line discipline
    /// escapes a data 0xFF and passes NULs as data: neither reads as a break.
    #[cfg(target_os = "linux")]
    #[test]
    fn with_parmrk_data_0xff_and_nuls_are_not_breaks() {
        use std::io::Write;
        use std::os::fd::AsRawFd;
        let (mut master, mut slave) = serialport::TTYPort::pair().unwrap();
        assert!(is_pty(slave.as_raw_fd()).unwrap(), "a pty is told apart");
        set_parmrk(slave.as_raw_fd()).unwrap();
        master.write_all(&[0xFF, 0, 0, 0, 0xFF]).unwrap();
        master.flush().unwrap();
        let mut read = Vec::new();
        let mut buffer = [0u8; 16];
        let started = Instant::now();
        while read.len() < 7 && started.elapsed() < Duration::from_secs(5) {
            match slave.read(&mut buffer) {
                Ok(n) => read.extend_from_slice(&buffer[..n]),
                Err(e) if e.kind() == io::ErrorKind::TimedOut => {}
                Err(e) => panic!("{e}"),
            }
        }
        assert_eq!(read, [0xFF, 0xFF, 0, 0, 0, 0xFF, 0xFF], "0xFF escaped");
        let mut parser = BreakParser::default();
        assert_eq!(parser.feed(&read), 0);
        assert_eq!(parser.data, 5);
    }

    #[test]
    fn the_line_is_counted_and_noise_without_breaks_told_of_now_and_then() {
        let counters = TriggerCounters::default();
        let mut line = LineWatch {
            path: Path::new("/dev/ttyS0"),
            counters: &counters,
            debounce: Debounce::new(DEBOUNCE),
            noise_told: None,
        };
        let mut parser = BreakParser::default();
        let mut read = |bytes: &[u8], at: Instant| {
            let before = parser.clone();
            let breaks = parser.feed(bytes);
            line.read(&before, &parser, breaks, at)
        };
        let t = Instant::now();
        let (triggers, notice) = read(&[0; 12], t);
        assert_eq!(triggers, 0);
        let notice = notice.expect("told at the first data bytes");
        let noise = |data| PortProblem::Noise {
            path: PathBuf::from("/dev/ttyS0"),
            data,
        };
        assert_eq!(notice, noise(12));
        // what the user reads: why data bytes are no trigger
        assert_eq!(
            notice.to_string(),
            "trigger port /dev/ttyS0: 12 data bytes and no break — a trigger must hold the \
             line low ≥ 10 bit times (some USB adapters deliver a break as a plain 0x00 byte)"
        );
        // not again until TELL_NOISE_EVERY has passed, and then only if more came
        assert_eq!(read(&[0; 3], t + TELL_NOISE_EVERY / 2), (0, None));
        let (_, again) = read(&[0; 1], t + TELL_NOISE_EVERY);
        assert_eq!(again, Some(noise(16)));
        assert_eq!(read(&[], t + 3 * TELL_NOISE_EVERY), (0, None));
        // a framing error, two breaks at once (one debounced), then noise: not told
        // (the line has breaks)
        let (triggers, notice) = read(
            &[0xFF, 0, b'X', 0xFF, 0, 0, 0xFF, 0, 0],
            t + 4 * TELL_NOISE_EVERY,
        );
        assert_eq!((triggers, notice), (1, None));
        assert_eq!(read(&[0; 5], t + 6 * TELL_NOISE_EVERY), (0, None));
        let n = |c: &AtomicU64| c.load(Ordering::Relaxed);
        assert_eq!(
            [
                &counters.breaks,
                &counters.triggers,
                &counters.debounced,
                &counters.data,
                &counters.errors
            ]
            .map(n),
            [2, 1, 1, 21, 1]
        );
        assert_eq!(
            counters.summary(),
            "1 triggers (1 debounced), 21 data bytes, 1 framing/parity errors"
        );
    }

    #[test]
    fn triggers_closer_than_the_gap_are_one() {
        let mut debounce = Debounce::new(DEBOUNCE);
        let t = Instant::now();
        assert!(debounce.accept(t));
        assert!(!debounce.accept(t));
        assert!(!debounce.accept(t + DEBOUNCE / 2));
        // measured from the last trigger, not the last bounce
        assert!(debounce.accept(t + DEBOUNCE));
        assert!(!debounce.accept(t + DEBOUNCE + DEBOUNCE / 2));
    }
}
