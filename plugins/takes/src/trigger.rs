//! Serial-port triggered recording (ShapeRecorder's "Serial Port Triggered" and its
//! Triggered Output Properties). A trigger is a break on a serial port's receive line
//! (low for at least 10 bit times, 87 µs at 115200 baud); the tapes' own
//! external-trigger bit going high counts too. The first trigger starts a raw
//! recording; it closes at whichever checked stop rule comes first: N samples, a time
//! limit, the next trigger. Each take is a new folder `BASE1`, `BASE2`, … numbered on
//! from the last one there, or, appending, every trigger adds to `BASE`.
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
//! on a line that has had no break are told of ([`TriggerEvent::Noise`], at most every
//! [`TELL_NOISE_EVERY`]), since some USB serial adapters deliver a break as a plain 0x00
//! byte, which is no trigger.

use crossbeam_channel::{Receiver, Sender};
use shapewrap::reader::ReceivedFrame;
use shapewrap::BodyPart;
use std::io::{self, Read};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The trigger port's speed, as ShapeRecorder sets it.
pub const TRIGGER_BAUD: u32 = 115_200;
const REOPEN_EVERY: Duration = Duration::from_millis(250);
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
    Disconnected(String),
    /// Data bytes on a line that has had no break: what to tell the user.
    Noise(String),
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

/// The reader's count of one read's bytes, and the notice of data on a line without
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
    /// debounced: the triggers to send, and a notice of noise if one is due.
    fn read(
        &mut self,
        before: &BreakParser,
        parser: &BreakParser,
        breaks: u32,
        now: Instant,
    ) -> (u32, Option<String>) {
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
        let notice = (breakless && due).then(|| {
            self.noise_told = Some((now, data));
            noise_notice(self.path, data)
        });
        (triggers, notice)
    }
}

/// What data bytes on a line that has had no break mean.
pub fn noise_notice(path: &Path, data: u64) -> String {
    format!(
        "trigger port {}: {data} data bytes and no break — a trigger must hold the line \
         low ≥ 10 bit times (some USB adapters deliver a break as a plain 0x00 byte)",
        path.display()
    )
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
                let problem = format!("trigger port {}: {e}", path.display());
                if last_problem.as_ref() != Some(&problem) {
                    let _ = tx.send(TriggerEvent::Disconnected(problem.clone()));
                    last_problem = Some(problem);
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
                    let (triggers, notice) = line.read(&before, &parser, breaks, now);
                    for _ in 0..triggers {
                        let _ = tx.send(TriggerEvent::Pulse);
                    }
                    if let Some(notice) = notice {
                        let _ = tx.send(TriggerEvent::Noise(notice));
                    }
                }
                Err(e) if e.kind() == io::ErrorKind::TimedOut => {}
                Err(e) => {
                    let problem = format!("trigger port {}: {e}", path.display());
                    let _ = tx.send(TriggerEvent::Disconnected(problem.clone()));
                    last_problem = Some(problem);
                    break;
                }
            }
        }
        std::thread::sleep(REOPEN_EVERY);
    }
}

/// When a triggered take closes: at whichever checked rule comes first, as the
/// manual's Triggered Output Properties say ("after N samples (if checked), after a
/// time limit (if checked) or after a second low pulse (if checked)").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StopRules {
    /// After this many samples (frames of a tape).
    pub samples: Option<u64>,
    /// After this long.
    pub time: Option<Duration>,
    /// At the next trigger ("2nd high to low transition on RX line").
    pub second_pulse: bool,
}

impl StopRules {
    /// Only the next trigger closes the take (the default).
    pub const SECOND_PULSE: StopRules = StopRules {
        samples: None,
        time: None,
        second_pulse: true,
    };

    /// The rules as applied: with none checked a take could never close, so the next
    /// trigger closes it.
    pub fn effective(self) -> StopRules {
        if self.samples.is_none() && self.time.is_none() {
            StopRules {
                second_pulse: true,
                ..self
            }
        } else {
            self
        }
    }
}

impl Default for StopRules {
    fn default() -> Self {
        StopRules::SECOND_PULSE
    }
}

/// The Triggered Output Properties.
#[derive(Clone, Debug, PartialEq)]
pub struct TriggerSettings {
    pub stop: StopRules,
    /// Every trigger adds to the take `base` instead of making `base1`, `base2`, …
    pub append: bool,
    pub base: PathBuf,
    /// The tapes' external-trigger input counts as a trigger too.
    pub from_tapes: bool,
}

/// What a trigger asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum TriggerAction {
    /// Record into this take: a new one, or (appending) the existing one added to.
    Start(PathBuf),
    Stop,
    /// The trigger cannot start a take: why.
    Refused(String),
}

/// Why triggered recording cannot begin.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TriggerError {
    #[error(
        "{}: the highest take number there is {}, the last a take can have; \
         choose another base name or move those takes away (the next trigger looks again)",
        base.display(),
        u32::MAX
    )]
    NumbersUsedUp { base: PathBuf },
}

/// The triggered-recording state machine: triggers and frames in, actions out.
pub struct TriggeredTakes {
    settings: TriggerSettings,
    /// The recording's start and frames per tape, while one runs.
    recording: Option<(Instant, [u64; BodyPart::ALL.len()])>,
    tape_trigger: [bool; BodyPart::ALL.len()],
    /// The next take's number; none once `u32::MAX` was used.
    next_number: Option<u32>,
}

impl TriggeredTakes {
    /// Refuses numbered takes when `BASE4294967295` is there already: numbers would
    /// wrap and takes collide.
    pub fn new(settings: TriggerSettings) -> Result<Self, TriggerError> {
        let next_number = first_free_number(&settings.base);
        if next_number.is_none() && !settings.append {
            return Err(TriggerError::NumbersUsedUp {
                base: settings.base.clone(),
            });
        }
        Ok(TriggeredTakes {
            settings: TriggerSettings {
                stop: settings.stop.effective(),
                ..settings
            },
            recording: None,
            tape_trigger: [false; BodyPart::ALL.len()],
            next_number,
        })
    }

    pub fn settings(&self) -> &TriggerSettings {
        &self.settings
    }

    pub fn is_recording(&self) -> bool {
        self.recording.is_some()
    }

    /// A trigger arrived.
    pub fn pulse(&mut self, now: Instant) -> Option<TriggerAction> {
        match self.recording {
            None => {
                let dir = if self.settings.append {
                    self.settings.base.clone()
                } else {
                    // used up: look again (the takes may have been moved away since)
                    if self.next_number.is_none() {
                        self.next_number = first_free_number(&self.settings.base);
                    }
                    let Some(number) = self.next_number else {
                        let error = TriggerError::NumbersUsedUp {
                            base: self.settings.base.clone(),
                        };
                        return Some(TriggerAction::Refused(error.to_string()));
                    };
                    self.next_number = number.checked_add(1);
                    numbered(&self.settings.base, number)
                };
                self.recording = Some((now, [0; BodyPart::ALL.len()]));
                Some(TriggerAction::Start(dir))
            }
            Some(_) if self.settings.stop.second_pulse => self.stop(),
            Some(_) => None,
        }
    }

    /// The frames the pipeline took in this update: tape triggers, and the stop rules.
    pub fn frames(&mut self, received: &[ReceivedFrame], now: Instant) -> Vec<TriggerAction> {
        let mut actions = Vec::new();
        for frame in received {
            // the tapes' inputs are one line wired to all of them: a trigger is the
            // first tape seeing it go high
            let was_high = self.tape_trigger.iter().any(|h| *h);
            let i = frame.part.index();
            self.tape_trigger[i] = frame.frame.inputs.trigger;
            if let Some((_, frames)) = &mut self.recording {
                frames[i] += 1;
            }
            if frame.frame.inputs.trigger && !was_high && self.settings.from_tapes {
                actions.extend(self.pulse(now));
            }
        }
        if let Some((since, frames)) = &self.recording {
            let stop = self.settings.stop;
            let samples = stop.samples.is_some_and(|n| frames.iter().any(|f| *f >= n));
            let time = stop
                .time
                .is_some_and(|limit| now.saturating_duration_since(*since) >= limit);
            if samples || time {
                actions.extend(self.stop());
            }
        }
        actions
    }

    /// The recording ended for another reason (the user stopped it).
    pub fn stopped(&mut self) {
        self.recording = None;
    }

    fn stop(&mut self) -> Option<TriggerAction> {
        self.recording.take().map(|_| TriggerAction::Stop)
    }
}

/// `base` with a number: `takes/shot` and 3 make `takes/shot3`.
pub fn numbered(base: &Path, number: u32) -> PathBuf {
    let mut name = base.file_name().unwrap_or_default().to_os_string();
    name.push(number.to_string());
    base.with_file_name(name)
}

/// One past the highest number already taken: numbers stay consecutive across runs.
/// None when `u32::MAX` is taken.
fn first_free_number(base: &Path) -> Option<u32> {
    let (Some(parent), Some(stem)) = (base.parent(), base.file_name()) else {
        return Some(1);
    };
    let parent = if parent.as_os_str().is_empty() {
        Path::new(".")
    } else {
        parent
    };
    let stem = stem.to_string_lossy();
    let highest = std::fs::read_dir(parent)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|entry| {
            let name = entry.file_name().to_string_lossy().into_owned();
            name.strip_prefix(stem.as_ref())?.parse::<u32>().ok()
        })
        .max()
        .unwrap_or(0);
    highest.checked_add(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use shapewrap::protocol::{DecodeStats, TapeFrame};

    fn frame(part: BodyPart, trigger: bool) -> ReceivedFrame {
        let mut frame = TapeFrame::new(5001, &[0; 32]);
        frame.inputs.trigger = trigger;
        ReceivedFrame {
            part,
            frame,
            received: Instant::now(),
            decode: DecodeStats::default(),
        }
    }

    fn settings(stop: StopRules, append: bool, base: &Path) -> TriggerSettings {
        TriggerSettings {
            stop,
            append,
            base: base.to_path_buf(),
            from_tapes: true,
        }
    }

    /// An empty folder of this test's own.
    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("trigger-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn rules(samples: Option<u64>, time: Option<Duration>, second_pulse: bool) -> StopRules {
        StopRules {
            samples,
            time,
            second_pulse,
        }
    }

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
        assert!(
            notice.starts_with("trigger port /dev/ttyS0: 12 data bytes and no break")
                && notice.contains("≥ 10 bit times")
                && notice.contains("0x00"),
            "{notice}"
        );
        // not again until TELL_NOISE_EVERY has passed, and then only if more came
        assert_eq!(read(&[0; 3], t + TELL_NOISE_EVERY / 2), (0, None));
        let (_, again) = read(&[0; 1], t + TELL_NOISE_EVERY);
        assert!(again.unwrap().contains(": 16 data bytes"));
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

    #[test]
    fn numbered_takes_continue_from_the_highest_there() {
        let dir = &scratch("numbers");
        std::fs::create_dir_all(dir.join("shot2")).unwrap();
        std::fs::create_dir_all(dir.join("shot7")).unwrap();
        std::fs::create_dir_all(dir.join("other9")).unwrap();
        let base = dir.join("shot");
        let mut machine =
            TriggeredTakes::new(settings(StopRules::SECOND_PULSE, false, &base)).unwrap();
        let now = Instant::now();
        assert_eq!(
            machine.pulse(now),
            Some(TriggerAction::Start(dir.join("shot8")))
        );
        assert_eq!(machine.pulse(now), Some(TriggerAction::Stop));
        assert_eq!(
            machine.pulse(now),
            Some(TriggerAction::Start(dir.join("shot9")))
        );
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn the_last_take_number_is_refused_not_wrapped() {
        let dir = &scratch("last-number");
        std::fs::create_dir_all(dir.join("take4294967295")).unwrap();
        let base = dir.join("take");
        let error = TriggeredTakes::new(settings(StopRules::SECOND_PULSE, false, &base));
        let error = error.err().expect("no number is left");
        assert!(error.to_string().contains("4294967295"), "{error}");
        // appending needs no number
        assert!(TriggeredTakes::new(settings(StopRules::SECOND_PULSE, true, &base)).is_ok());

        // the last number is used, then the next trigger is refused
        std::fs::remove_dir(dir.join("take4294967295")).unwrap();
        std::fs::create_dir_all(dir.join("take4294967294")).unwrap();
        let mut machine =
            TriggeredTakes::new(settings(StopRules::SECOND_PULSE, false, &base)).unwrap();
        let now = Instant::now();
        assert_eq!(
            machine.pulse(now),
            Some(TriggerAction::Start(dir.join("take4294967295")))
        );
        // as the recorder makes it
        std::fs::create_dir_all(dir.join("take4294967295")).unwrap();
        assert_eq!(machine.pulse(now), Some(TriggerAction::Stop));
        match machine.pulse(now) {
            Some(TriggerAction::Refused(why)) => assert!(why.contains("4294967295"), "{why}"),
            other => panic!("{other:?}"),
        }
        assert!(!machine.is_recording());
        // still there: refused again; moved away: the next trigger numbers on from
        // what is left
        assert!(matches!(
            machine.pulse(now),
            Some(TriggerAction::Refused(_))
        ));
        std::fs::remove_dir(dir.join("take4294967295")).unwrap();
        std::fs::remove_dir(dir.join("take4294967294")).unwrap();
        std::fs::create_dir_all(dir.join("take12")).unwrap();
        assert_eq!(
            machine.pulse(now),
            Some(TriggerAction::Start(dir.join("take13")))
        );
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn stop_rules() {
        let base = PathBuf::from("/nowhere/take");
        let now = Instant::now();
        let arm = BodyPart::LeftArm;

        let mut samples =
            TriggeredTakes::new(settings(rules(Some(3), None, false), true, &base)).unwrap();
        assert_eq!(samples.pulse(now), Some(TriggerAction::Start(base.clone())));
        assert_eq!(
            samples.pulse(now),
            None,
            "a trigger while recording is not a stop here"
        );
        assert!(samples
            .frames(&[frame(arm, false), frame(arm, false)], now)
            .is_empty());
        assert_eq!(
            samples.frames(&[frame(arm, false)], now),
            vec![TriggerAction::Stop]
        );
        assert_eq!(
            samples.pulse(now),
            Some(TriggerAction::Start(base.clone())),
            "appends"
        );

        let two_seconds = Some(Duration::from_secs(2));
        let mut time =
            TriggeredTakes::new(settings(rules(None, two_seconds, false), true, &base)).unwrap();
        time.pulse(now);
        assert!(time
            .frames(&[], now + Duration::from_millis(1999))
            .is_empty());
        assert_eq!(
            time.frames(&[], now + Duration::from_secs(2)),
            vec![TriggerAction::Stop]
        );

        // the tapes' trigger bit: its rising edges are triggers
        let mut tapes =
            TriggeredTakes::new(settings(StopRules::SECOND_PULSE, true, &base)).unwrap();
        assert_eq!(
            tapes.frames(&[frame(arm, true), frame(arm, true)], now),
            vec![TriggerAction::Start(base.clone())]
        );
        assert!(tapes.frames(&[frame(arm, false)], now).is_empty());
        assert_eq!(
            tapes.frames(&[frame(arm, true)], now),
            vec![TriggerAction::Stop]
        );
    }

    #[test]
    fn any_checked_stop_rule_closes_the_take() {
        let base = PathBuf::from("/nowhere/take");
        let now = Instant::now();
        let arm = BodyPart::LeftArm;
        let hour = Some(Duration::from_secs(3600));

        // samples and the second pulse: the pulse comes first
        let mut machine =
            TriggeredTakes::new(settings(rules(Some(100), None, true), true, &base)).unwrap();
        machine.pulse(now);
        assert!(machine.frames(&[frame(arm, false)], now).is_empty());
        assert_eq!(machine.pulse(now), Some(TriggerAction::Stop));
        // … and the samples come first
        machine.pulse(now);
        for _ in 0..99 {
            assert!(machine.frames(&[frame(arm, false)], now).is_empty());
        }
        assert_eq!(
            machine.frames(&[frame(arm, false)], now),
            vec![TriggerAction::Stop]
        );

        // samples and time: whichever comes first
        let mut machine =
            TriggeredTakes::new(settings(rules(Some(3), hour, false), true, &base)).unwrap();
        machine.pulse(now);
        let three = [frame(arm, false), frame(arm, false), frame(arm, false)];
        assert_eq!(machine.frames(&three, now), vec![TriggerAction::Stop]);
        let second = Some(Duration::from_secs(1));
        let mut machine =
            TriggeredTakes::new(settings(rules(Some(1000), second, false), true, &base)).unwrap();
        machine.pulse(now);
        assert!(machine.frames(&three, now).is_empty());
        assert_eq!(
            machine.frames(&three, now + Duration::from_secs(1)),
            vec![TriggerAction::Stop]
        );

        // time and the second pulse
        let mut machine =
            TriggeredTakes::new(settings(rules(None, hour, true), true, &base)).unwrap();
        machine.pulse(now);
        assert_eq!(machine.pulse(now), Some(TriggerAction::Stop));

        // none checked: the second pulse, or a take could never close
        let mut machine =
            TriggeredTakes::new(settings(rules(None, None, false), true, &base)).unwrap();
        machine.pulse(now);
        assert_eq!(machine.pulse(now), Some(TriggerAction::Stop));
    }
}
