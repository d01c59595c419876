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
use std::sync::Arc;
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
}

impl Default for ReaderConfig {
    fn default() -> Self {
        ReaderConfig {
            poll_hz: 100.0,
            baud: 115_200,
            response_timeout: Duration::from_millis(50),
            reopen_interval: Duration::from_millis(250),
            queue: 4096,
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
    Disconnected { part: BodyPart, reason: String },
    Frame(ReceivedFrame),
}

/// The running reader threads of a suit.
pub struct SuitReader {
    events: Receiver<ReaderEvent>,
    stop: Arc<AtomicBool>,
    queue_drops: Arc<AtomicU64>,
    threads: Vec<JoinHandle<()>>,
    ports: Vec<PortConfig>,
}

impl SuitReader {
    pub fn start(ports: Vec<PortConfig>, config: ReaderConfig) -> SuitReader {
        let (tx, events) = crossbeam_channel::bounded(config.queue.max(1));
        let stop = Arc::new(AtomicBool::new(false));
        let queue_drops = Arc::new(AtomicU64::new(0));
        let threads = ports
            .iter()
            .map(|port| {
                let reader = TapeReader {
                    port: port.clone(),
                    config: config.clone(),
                    tx: tx.clone(),
                    stop: stop.clone(),
                    queue_drops: queue_drops.clone(),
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
            threads,
            ports,
        }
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
}

impl TapeReader {
    fn run(self) {
        let part = self.port.part;
        let mut last_error: Option<String> = None;
        while !self.stopped() {
            let opened = serialport::new(self.port.path.to_string_lossy(), self.config.baud)
                .timeout(Duration::from_millis(5))
                .open();
            let port = match opened {
                Ok(port) => port,
                Err(e) => {
                    let reason = format!("cannot open {}: {e}", self.port.path.display());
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
            let reason = format!("{} lost: {error}", self.port.path.display());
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
        let period = if self.config.poll_hz > 0.0 {
            Duration::from_secs_f64(1.0 / self.config.poll_hz)
        } else {
            Duration::ZERO
        };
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
