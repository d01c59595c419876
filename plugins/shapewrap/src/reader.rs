//! Serial ports and their reader threads: one thread per tape polls at a set rate,
//! decodes and checks the frames, and sends them over a channel. A port that fails is
//! reported, closed and opened again every [`ReaderConfig::reopen_interval`] until it
//! comes back; the other tapes never wait for it.
//!
//! Each port speaks its tape's [`Protocol`] at that protocol's baud rate: at 115200 a
//! poll per frame into a [`FrameDecoder`]; at 57600 a poll per LED group, read by
//! [`old`](self::old), the tape's serial number taken from its [`PortConfig`]. Either way
//! the frames go out as [`ReaderEvent::Frame`].
//!
//! Which port carries which tape is found by [`probe`]: each port polled once, its
//! tape's serial number matched to the suit's `.mst` files.

mod old;
mod priority;
pub mod probe;

pub use priority::{raise_thread_priority, Raised, RAISED_NICE, RAISED_RT_PRIORITY};

use crate::protocol::{DecodeStats, FrameDecoder, Protocol, TapeFrame, POLL};
use crate::skeleton::BodyPart;
use crossbeam_channel::{Receiver, Sender, TrySendError};
use serialport::SerialPort;
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, OnceLock};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Which port carries which tape, and how that tape talks.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PortConfig {
    pub part: BodyPart,
    pub path: PathBuf,
    /// The tape's protocol, from its settings' `baud rate`; the port is opened at its
    /// [`Protocol::baud`].
    pub protocol: Protocol,
}

impl PortConfig {
    /// A 115200-baud tape on this port.
    pub fn new(part: BodyPart, path: impl Into<PathBuf>) -> PortConfig {
        PortConfig {
            part,
            path: path.into(),
            protocol: Protocol::New115200,
        }
    }

    /// The same port, its tape speaking `protocol`.
    pub fn with_protocol(self, protocol: Protocol) -> PortConfig {
        PortConfig { protocol, ..self }
    }

    /// The line speed the port is opened at, bits per second.
    pub fn baud(&self) -> u32 {
        self.protocol.baud()
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct ReaderConfig {
    /// Frames asked for per second per tape (100 by default; the vendor's SDK polls when
    /// its application asks).
    pub poll_hz: f64,
    /// How long to wait for a poll's answer before polling again (at 57600 baud: for
    /// each LED group's answer).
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

impl Default for ReaderConfig {
    fn default() -> Self {
        ReaderConfig {
            poll_hz: 100.0,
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
            let opened = open_port(&self.port.path, self.port.baud(), Duration::from_millis(5));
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
    fn poll(&self, port: Box<dyn SerialPort>) -> io::Error {
        let _ = port.clear(serialport::ClearBuffer::All);
        match self.port.protocol {
            Protocol::New115200 => self.poll_new(port),
            Protocol::Old57600(tape) => self.poll_old(port, old::OldPoller::new(tape)),
        }
    }

    /// 115200 baud: a [`POLL`] per frame, the answer into a [`FrameDecoder`].
    fn poll_new(&self, mut port: Box<dyn SerialPort>) -> io::Error {
        let mut decoder = FrameDecoder::new();
        let mut pace = Pace::new(self.config.poll_period());
        let mut buf = [0u8; 512];
        while !self.stopped() {
            pace.wait();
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

    /// 57600 baud: a frame at a time, a poll per LED group ([`old::OldPoller`]).
    fn poll_old(&self, mut port: Box<dyn SerialPort>, mut poller: old::OldPoller) -> io::Error {
        let mut pace = Pace::new(self.config.poll_period());
        let stopped = || self.stopped();
        while !self.stopped() {
            pace.wait();
            match poller.read_frame(port.as_mut(), self.config.response_timeout, &stopped) {
                Ok(Some(frame)) => self.frame(ReceivedFrame {
                    part: self.port.part,
                    frame,
                    received: Instant::now(),
                    decode: poller.stats(),
                }),
                Ok(None) => {} // no whole frame: the next poll starts a new one
                Err(e) => return e,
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

/// When the next poll is due: every `period`, never bunching up after a late one.
struct Pace {
    period: Duration,
    next: Instant,
}

impl Pace {
    fn new(period: Duration) -> Pace {
        Pace {
            period,
            next: Instant::now(),
        }
    }

    /// Sleeps until the poll is due, and sets the next one.
    fn wait(&mut self) {
        let now = Instant::now();
        if self.next > now {
            std::thread::sleep(self.next - now);
        }
        self.next = (self.next + self.period).max(Instant::now());
    }
}

/// Opens a tape's port at `baud`, reads waiting at most `timeout`, as the vendor's SDK
/// opens one: DTR and RTS held off. The reader and the probe ([`probe`]) both open here.
fn open_port(path: &Path, baud: u32, timeout: Duration) -> serialport::Result<Box<dyn SerialPort>> {
    let mut port = serialport::new(path.to_string_lossy(), baud)
        .timeout(timeout)
        .open()?;
    hold_modem_lines_off(port.as_mut(), path);
    Ok(port)
}

/// Holds the port's DTR and RTS lines off (low), as the vendor's SDK opens a tape's port
/// (`serial.cpp:initialize`: DTR and RTS control disabled, §4), where the OS raises both
/// when a port is opened. The SDK says not why; a tape has only ever been driven with
/// them off, and what one does with a raised line (power, a reset) is not known, so we
/// do as the vendor does. A pseudo-terminal (the simulated suit) has no modem lines and
/// refuses; that is no reason not to read it, so a refusal is only logged.
fn hold_modem_lines_off(port: &mut dyn SerialPort, path: &Path) {
    if let Err(e) = port.write_data_terminal_ready(false) {
        tracing::debug!("{}: DTR not held off: {e}", path.display());
    }
    if let Err(e) = port.write_request_to_send(false) {
        tracing::debug!("{}: RTS not held off: {e}", path.display());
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

    /// A port that only records what is done to its modem lines, and may refuse it as a
    /// pseudo-terminal does.
    struct ModemLines {
        dtr: Option<bool>,
        rts: Option<bool>,
        refuse: bool,
    }

    impl ModemLines {
        fn refused(&self) -> serialport::Result<()> {
            match self.refuse {
                true => Err(serialport::Error::new(
                    serialport::ErrorKind::Io(io::ErrorKind::Unsupported),
                    "Inappropriate ioctl for device",
                )),
                false => Ok(()),
            }
        }
    }

    impl Read for ModemLines {
        fn read(&mut self, _: &mut [u8]) -> io::Result<usize> {
            unimplemented!()
        }
    }

    impl Write for ModemLines {
        fn write(&mut self, _: &[u8]) -> io::Result<usize> {
            unimplemented!()
        }
        fn flush(&mut self) -> io::Result<()> {
            unimplemented!()
        }
    }

    impl SerialPort for ModemLines {
        fn write_request_to_send(&mut self, level: bool) -> serialport::Result<()> {
            self.refused()?;
            self.rts = Some(level);
            Ok(())
        }
        fn write_data_terminal_ready(&mut self, level: bool) -> serialport::Result<()> {
            self.refused()?;
            self.dtr = Some(level);
            Ok(())
        }
        fn name(&self) -> Option<String> {
            unimplemented!()
        }
        fn baud_rate(&self) -> serialport::Result<u32> {
            unimplemented!()
        }
        fn data_bits(&self) -> serialport::Result<serialport::DataBits> {
            unimplemented!()
        }
        fn flow_control(&self) -> serialport::Result<serialport::FlowControl> {
            unimplemented!()
        }
        fn parity(&self) -> serialport::Result<serialport::Parity> {
            unimplemented!()
        }
        fn stop_bits(&self) -> serialport::Result<serialport::StopBits> {
            unimplemented!()
        }
        fn timeout(&self) -> Duration {
            unimplemented!()
        }
        fn set_baud_rate(&mut self, _: u32) -> serialport::Result<()> {
            unimplemented!()
        }
        fn set_data_bits(&mut self, _: serialport::DataBits) -> serialport::Result<()> {
            unimplemented!()
        }
        fn set_flow_control(&mut self, _: serialport::FlowControl) -> serialport::Result<()> {
            unimplemented!()
        }
        fn set_parity(&mut self, _: serialport::Parity) -> serialport::Result<()> {
            unimplemented!()
        }
        fn set_stop_bits(&mut self, _: serialport::StopBits) -> serialport::Result<()> {
            unimplemented!()
        }
        fn set_timeout(&mut self, _: Duration) -> serialport::Result<()> {
            unimplemented!()
        }
        fn read_clear_to_send(&mut self) -> serialport::Result<bool> {
            unimplemented!()
        }
        fn read_data_set_ready(&mut self) -> serialport::Result<bool> {
            unimplemented!()
        }
        fn read_ring_indicator(&mut self) -> serialport::Result<bool> {
            unimplemented!()
        }
        fn read_carrier_detect(&mut self) -> serialport::Result<bool> {
            unimplemented!()
        }
        fn bytes_to_read(&self) -> serialport::Result<u32> {
            unimplemented!()
        }
        fn bytes_to_write(&self) -> serialport::Result<u32> {
            unimplemented!()
        }
        fn clear(&self, _: serialport::ClearBuffer) -> serialport::Result<()> {
            unimplemented!()
        }
        fn try_clone(&self) -> serialport::Result<Box<dyn SerialPort>> {
            unimplemented!()
        }
        fn set_break(&self) -> serialport::Result<()> {
            unimplemented!()
        }
        fn clear_break(&self) -> serialport::Result<()> {
            unimplemented!()
        }
    }

    #[test]
    fn dtr_and_rts_are_held_off_where_the_port_has_them() {
        let mut port = ModemLines {
            dtr: None,
            rts: None,
            refuse: false,
        };
        hold_modem_lines_off(&mut port, Path::new("/dev/ttyUSB0"));
        assert_eq!((port.dtr, port.rts), (Some(false), Some(false)));
        // a pty refuses both: nothing is set, and nothing fails
        let mut pty = ModemLines {
            dtr: None,
            rts: None,
            refuse: true,
        };
        hold_modem_lines_off(&mut pty, Path::new("/dev/pts/3"));
        assert_eq!((pty.dtr, pty.rts), (None, None));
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
