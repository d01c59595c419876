//! Finding the tapes (issue 14, point 5): a `.mst`'s `com port` is a Windows name, so
//! each serial port of this machine is opened, polled, and matched to its tape by the
//! serial number in its frames; tapes plugged into any ports just work.
//!
//! 1. **Where to look** ([`ports_to_probe`]): the ports `serialport` lists, and paths
//!    given by hand (a pseudo-terminal, which no listing shows); one device once, however
//!    many names it has.
//! 2. **Probing** ([`probe_port`], [`probe_ports`]): the port opened as the reader opens
//!    it (DTR and RTS held off), at 115200 baud, polled with [`POLL`] until two frames
//!    agree on a serial number and LED group count ([`Answer::Tape`]). One frame could be
//!    a lucky run of garbage; two of the same tape cannot. A port that stays silent or
//!    answers garbage may hold an old 57600-baud tape, whose frames carry no serial
//!    number: given the suit's old tapes, it is polled as each of their sensor counts in
//!    turn, the largest first (a tape polled for fewer LED groups than it has answers
//!    every poll and would pass for the smaller tape; polled for more, the extra group's
//!    poll goes unanswered). What answers there is known by its sensor count alone
//!    ([`Answer::OldTape`]). Many ports are probed at once, a thread each, all within
//!    [`ProbeConfig::total`].
//! 3. **Matching** ([`match_tapes`]): the answers against the suit's tapes, into each
//!    tape's [`PortConfig`] (its body part from `tapetype`, its protocol from its `baud
//!    rate`) and the [`FindProblem`]s; `--port PART=PATH` overrides come first.
//!
//! [`find_tape_ports`] does all three for a suit's tapes (those of a folder's `.mst`
//! files: [`read_mst_folder`]).

mod matching;

pub use matching::{match_tapes, FindProblem, Matched, PlacedTape};

use super::old::OldPoller;
use super::{open_port, PortConfig};
use crate::protocol::{FrameDecoder, OldTape, Protocol, POLL};
use crate::vendor::container::VendorFileError;
use crate::vendor::tape_settings::{SettingsFile, TapeSettings};
use serialport::{ClearBuffer, SerialPort};
use std::io;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How long a probe waits, and how often it asks.
#[derive(Clone, Debug, PartialEq)]
pub struct ProbeConfig {
    /// How long one poll's answer is waited for (at 57600 baud: each LED group's).
    pub response_timeout: Duration,
    /// Polls per protocol (and per old tape's sensor count) before a port is given up.
    pub tries: usize,
    /// The most the whole probe may take, however many ports.
    pub total: Duration,
}

impl Default for ProbeConfig {
    fn default() -> Self {
        ProbeConfig {
            // a 48-sensor frame takes 10 ms at 115200 baud; the SDK's own read waits 80 ms
            // between bytes
            response_timeout: Duration::from_millis(250),
            tries: 4,
            total: Duration::from_secs(6),
        }
    }
}

/// What answered on a port.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Answer {
    /// A tape whose frames name it: serial number and sensors.
    Tape {
        serial: u16,
        sensors: usize,
        protocol: Protocol,
    },
    /// A 57600-baud tape of `sensors` sensors; its frames carry no serial number, so it
    /// is one of `candidates`, the serials of the suit's old tapes of that size (it can
    /// be matched only where there is one).
    OldTape {
        sensors: usize,
        candidates: Vec<u16>,
    },
    /// Nothing came back.
    Nothing,
    /// Bytes came back, but no two frames of one tape.
    Garbage {
        bytes: u64,
    },
    CannotOpen {
        error: String,
    },
    /// The port failed while it was polled.
    Failed {
        error: String,
    },
}

/// A port and what answered on it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Probed {
    pub path: PathBuf,
    pub answer: Answer,
}

/// How long one read waits: short, so that a probe notices its deadlines.
const READ_SLICE: Duration = Duration::from_millis(20);
/// How long after [`ProbeConfig::total`] the probe waits for a thread still reading.
const GRACE: Duration = Duration::from_millis(200);

/// Probes one port (see the module doc); `old_tapes`: the suit's 57600-baud tapes.
pub fn probe_port(path: &Path, old_tapes: &[OldTape], config: &ProbeConfig) -> Answer {
    probe_until(path, old_tapes, config, Instant::now() + config.total)
}

/// Probes every port at once, a thread each, in [`ProbeConfig::total`] at most: the
/// answers in the order of `paths`. A port still reading then did not answer in time:
/// [`Answer::Nothing`].
pub fn probe_ports(paths: &[PathBuf], old_tapes: &[OldTape], config: &ProbeConfig) -> Vec<Probed> {
    let deadline = Instant::now() + config.total;
    let (tx, rx) = crossbeam_channel::unbounded();
    let mut answers: Vec<Option<Answer>> = vec![None; paths.len()];
    for (index, path) in paths.iter().enumerate() {
        let (tx, path, old, config) =
            (tx.clone(), path.clone(), old_tapes.to_vec(), config.clone());
        let spawned = std::thread::Builder::new()
            .name(format!("probe-{index}"))
            .spawn(move || {
                let _ = tx.send((index, probe_until(&path, &old, &config, deadline)));
            });
        if let Err(e) = spawned {
            answers[index] = Some(Answer::Failed {
                error: format!("no thread to probe it: {e}"),
            });
        }
    }
    drop(tx);
    while let Ok((index, answer)) = rx.recv_deadline(deadline + GRACE) {
        answers[index] = Some(answer);
    }
    paths
        .iter()
        .zip(answers)
        .map(|(path, answer)| Probed {
            path: path.clone(),
            answer: answer.unwrap_or(Answer::Nothing),
        })
        .collect()
}

fn probe_until(
    path: &Path,
    old_tapes: &[OldTape],
    config: &ProbeConfig,
    deadline: Instant,
) -> Answer {
    let mut port = match open_port(path, Protocol::New115200.baud(), READ_SLICE) {
        Ok(port) => port,
        Err(e) => {
            return Answer::CannotOpen {
                error: e.to_string(),
            }
        }
    };
    let failed = |e: io::Error| Answer::Failed {
        error: e.to_string(),
    };
    let new = match poll_new(port.as_mut(), config, deadline) {
        Ok(answer) => answer,
        Err(e) => return failed(e),
    };
    if matches!(new, Answer::Tape { .. }) || old_tapes.is_empty() {
        return new;
    }
    if let Err(e) = port.set_baud_rate(Protocol::Old57600(old_tapes[0]).baud()) {
        return failed(e.into());
    }
    let mut sizes: Vec<OldTape> = Vec::new();
    for tape in old_tapes {
        if !sizes.iter().any(|t| t.sensors() == tape.sensors()) {
            sizes.push(*tape);
        }
    }
    sizes.sort_by_key(|t| std::cmp::Reverse(t.sensors()));
    for tape in sizes {
        match poll_old(port.as_mut(), tape, config, deadline) {
            Ok(OldAnswer::Frames) => {
                let sensors = tape.sensors();
                let candidates = old_tapes
                    .iter()
                    .filter(|t| t.sensors() == sensors)
                    .map(|t| t.serial())
                    .collect();
                return Answer::OldTape {
                    sensors,
                    candidates,
                };
            }
            // a smaller tape may answer all of its groups
            Ok(OldAnswer::CutShort) => {}
            // every size starts with the same first poll
            Ok(OldAnswer::Silent) => break,
            Err(e) => return failed(e),
        }
    }
    new
}

/// 115200 baud: [`POLL`] up to [`ProbeConfig::tries`] times, until two frames of one
/// tape (a [`FrameDecoder`] locks on to them).
fn poll_new(
    port: &mut dyn SerialPort,
    config: &ProbeConfig,
    deadline: Instant,
) -> io::Result<Answer> {
    let _ = port.clear(ClearBuffer::All);
    let mut decoder = FrameDecoder::new();
    let mut bytes = 0u64;
    let mut buf = [0u8; 512];
    for _ in 0..config.tries {
        if Instant::now() >= deadline {
            break;
        }
        port.write_all(&[POLL])?;
        let until = (Instant::now() + config.response_timeout).min(deadline);
        loop {
            match port.read(&mut buf) {
                Ok(0) => return Err(io::Error::new(io::ErrorKind::UnexpectedEof, "end of file")),
                Ok(n) => {
                    bytes += n as u64;
                    decoder.push(&buf[..n]);
                    let mut got = None;
                    while let Some(frame) = decoder.next_frame() {
                        got = Some(frame);
                    }
                    if let (Some(frame), Some(_)) = (got, decoder.locked_to()) {
                        return Ok(Answer::Tape {
                            serial: frame.serial,
                            sensors: frame.sensor_count(),
                            protocol: Protocol::New115200,
                        });
                    }
                    if got.is_some() {
                        break; // this poll's frame: the next poll
                    }
                }
                Err(e) if e.kind() == io::ErrorKind::TimedOut => {}
                Err(e) => return Err(e),
            }
            if Instant::now() >= until {
                break;
            }
        }
    }
    Ok(match bytes {
        0 => Answer::Nothing,
        bytes => Answer::Garbage { bytes },
    })
}

/// How a port answered as one old tape.
enum OldAnswer {
    /// Two whole frames.
    Frames,
    /// Something answered, but not as this tape.
    CutShort,
    /// Not a byte.
    Silent,
}

/// 57600 baud, polled as `tape` (its LED groups) until two whole frames.
fn poll_old(
    port: &mut dyn SerialPort,
    tape: OldTape,
    config: &ProbeConfig,
    deadline: Instant,
) -> io::Result<OldAnswer> {
    let _ = port.clear(ClearBuffer::All);
    let mut poller = OldPoller::new(tape);
    let stopped = || Instant::now() >= deadline;
    let mut frames = 0;
    for _ in 0..config.tries {
        if stopped() {
            break;
        }
        if poller
            .read_frame(port, config.response_timeout, &stopped)?
            .is_some()
        {
            frames += 1;
            if frames == 2 {
                return Ok(OldAnswer::Frames);
            }
        } else if poller.stats().dropped_frames > 0 {
            return Ok(OldAnswer::CutShort);
        }
    }
    let stats = poller.stats();
    Ok(match stats.frames + stats.skipped_bytes {
        0 => OldAnswer::Silent,
        _ => OldAnswer::CutShort,
    })
}

/// The ports to probe, and why the system's list is missing if it is.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PortsToProbe {
    pub paths: Vec<PathBuf>,
    /// Why `serialport` could not list the system's ports (then only the given paths).
    pub listing_error: Option<String>,
}

/// The ports `serialport` lists, then `extra` (a pseudo-terminal, which no listing
/// shows), leaving out `skip` (ports given by hand) and any name of a device already in
/// (a link to a port, a port given twice).
pub fn ports_to_probe(extra: &[PathBuf], skip: &[PathBuf]) -> PortsToProbe {
    let (listed, listing_error) = match serialport::available_ports() {
        Ok(ports) => (
            ports
                .into_iter()
                .map(|p| PathBuf::from(p.port_name))
                .collect(),
            None,
        ),
        Err(e) => (Vec::new(), Some(e.to_string())),
    };
    PortsToProbe {
        paths: distinct_devices(listed.into_iter().chain(extra.iter().cloned()), skip),
        listing_error,
    }
}

/// `paths` in order, each device once (by where its links lead), none of `skip`'s.
fn distinct_devices(paths: impl IntoIterator<Item = PathBuf>, skip: &[PathBuf]) -> Vec<PathBuf> {
    let device = |path: &Path| std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    let mut seen: Vec<PathBuf> = skip.iter().map(|p| device(p)).collect();
    let mut out = Vec::new();
    for path in paths {
        let dev = device(&path);
        if !seen.contains(&dev) {
            seen.push(dev);
            out.push(path);
        }
    }
    out
}

/// The `.mst` files of a folder, by name: those read, and those that could not be.
#[derive(Debug, Default)]
pub struct MstFolder {
    pub tapes: Vec<SettingsFile>,
    pub unreadable: Vec<VendorFileError>,
}

/// Reads every `*.mst` (any case) in `dir`, in the order of their names.
pub fn read_mst_folder(dir: &Path) -> Result<MstFolder, VendorFileError> {
    let read_error = |source| VendorFileError::Read {
        path: dir.to_path_buf(),
        source,
    };
    let paths = crate::vendor::suit::settings_files(dir).map_err(read_error)?;
    let mut folder = MstFolder::default();
    for path in paths {
        match SettingsFile::read(&path) {
            Ok(file) => folder.tapes.push(file),
            Err(e) => folder.unreadable.push(e),
        }
    }
    Ok(folder)
}

/// Tapes found on this machine's ports.
#[derive(Clone, Debug)]
pub struct FoundPorts {
    /// Each port probed, in order.
    pub probed: Vec<Probed>,
    /// Why the system's ports could not be listed, if they could not.
    pub listing_error: Option<String>,
    pub matched: Matched,
}

/// The `tapes` on this machine's ports (and `extra`'s): what `live --suit DIR` reads.
/// `overrides` (`--port PART=PATH`) win for their parts, and their ports are not
/// probed. [`Matched::port_configs`] is what the readers take.
pub fn find_tape_ports(
    tapes: &[TapeSettings],
    extra: &[PathBuf],
    overrides: &[PortConfig],
    config: &ProbeConfig,
) -> FoundPorts {
    let skip: Vec<PathBuf> = overrides.iter().map(|p| p.path.clone()).collect();
    let ports = ports_to_probe(extra, &skip);
    let old: Vec<OldTape> = tapes
        .iter()
        .filter_map(|t| match Protocol::for_tape(t) {
            Ok(Protocol::Old57600(tape)) => Some(tape),
            _ => None,
        })
        .collect();
    let probed = probe_ports(&ports.paths, &old, config);
    let matched = match_tapes(tapes, &probed, overrides);
    FoundPorts {
        probed,
        listing_error: ports.listing_error,
        matched,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{SimConfig, SimSuit};
    use crate::BodyPart;

    fn quick() -> ProbeConfig {
        ProbeConfig {
            response_timeout: Duration::from_millis(100),
            tries: 3,
            total: Duration::from_secs(5),
        }
    }

    #[test]
    fn a_simulated_tape_answers_with_its_serial_and_sensors() {
        let sim = SimSuit::start(SimConfig {
            parts: vec![BodyPart::Back],
            pace_baud: None,
            ..SimConfig::default()
        })
        .unwrap();
        let serial = sim.performer().calibration(BodyPart::Back).serial;
        let path = sim.port_path(BodyPart::Back);
        for _ in 0..2 {
            // and again: the probe leaves the port as it found it
            match probe_port(&path, &[], &quick()) {
                Answer::Tape {
                    serial: s,
                    sensors,
                    protocol: Protocol::New115200,
                } => assert_eq!((s, sensors % 8), (serial, 0)),
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn an_old_tape_is_known_by_its_size_and_no_port_is_left_unsaid() {
        let sim = SimSuit::start(SimConfig {
            parts: vec![BodyPart::Back, BodyPart::Head],
            old_protocol: vec![BodyPart::Back, BodyPart::Head],
            pace_baud: None,
            ..SimConfig::default()
        })
        .unwrap();
        let tape = |part| match sim.protocol(part) {
            Protocol::Old57600(tape) => tape,
            other => panic!("{other:?}"),
        };
        let (back, head) = (tape(BodyPart::Back), tape(BodyPart::Head));
        // a smaller and a larger tape of the suit besides the back's own size, where
        // there are such sizes
        let mut suit = vec![back, head];
        suit.extend(OldTape::new(back.sensors().wrapping_sub(8), 9001).ok());
        suit.extend(OldTape::new(back.sensors() + 8, 9002).ok());
        let paths = [
            sim.port_path(BodyPart::Back),
            PathBuf::from("/nonexistent/tty"),
        ];
        let probed = probe_ports(&paths, &suit, &quick());
        let Answer::OldTape {
            sensors,
            candidates,
        } = &probed[0].answer
        else {
            panic!("{probed:?}")
        };
        assert_eq!(*sensors, back.sensors());
        let mut want: Vec<u16> = suit
            .iter()
            .filter(|t| t.sensors() == back.sensors())
            .map(|t| t.serial())
            .collect();
        want.sort();
        let mut got = candidates.clone();
        got.sort();
        assert_eq!(got, want);
        assert!(
            matches!(probed[1].answer, Answer::CannotOpen { .. }),
            "{probed:?}"
        );
        // without the suit's old tapes, nothing answers a 115200-baud poll there
        assert_eq!(probe_port(&paths[0], &[], &quick()), Answer::Nothing);
    }

    #[test]
    fn a_folder_gives_its_mst_files_in_name_order_and_those_it_cannot_read() {
        let dir = tempfile::tempdir().unwrap();
        let mst = |serial| {
            format!(
                "[settings]\ncalibration file t.cal\nserial number {serial}\ninterp interval 2\n\
                 num regions 4\nlength (mm) 240\nnumber of sensors 8\nbaud rate 115200\n"
            )
        };
        std::fs::write(dir.path().join("b.mst"), mst(2)).unwrap();
        std::fs::write(dir.path().join("A.MST"), mst(1)).unwrap();
        std::fs::write(dir.path().join("broken.mst"), "[settings]\n").unwrap();
        std::fs::write(dir.path().join("notes.txt"), mst(3)).unwrap();
        std::fs::create_dir(dir.path().join("folder.mst")).unwrap();
        let folder = read_mst_folder(dir.path()).unwrap();
        let serials: Vec<u16> = folder.tapes.iter().map(|f| f.settings.serial).collect();
        assert_eq!(serials, [1, 2]);
        assert!(
            matches!(&folder.unreadable[..], [VendorFileError::MissingField(_)]),
            "{:?}",
            folder.unreadable
        );
        assert!(matches!(
            read_mst_folder(&dir.path().join("none")),
            Err(VendorFileError::Read { .. })
        ));
    }

    #[test]
    fn each_device_is_probed_once_whatever_its_names() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a"), dir.path().join("b"));
        std::fs::write(&a, b"").unwrap();
        std::os::unix::fs::symlink(&a, &b).unwrap();
        let c = dir.path().join("c");
        std::fs::write(&c, b"").unwrap();
        let got = distinct_devices([a.clone(), b.clone(), c.clone(), a.clone()], &[]);
        assert_eq!(got, [a.clone(), c.clone()]);
        assert_eq!(
            distinct_devices([a, b, c.clone()], &[dir.path().join("b")]),
            [c]
        );
    }
}
