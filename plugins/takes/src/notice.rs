//! What the takes tell the user ([`TakeNotice`]) and what a raw recording met
//! ([`RecordProblem`]): data that systems decide on and tests match, each with a
//! `Display` that is the line a person reads (the command line prints it word for word).

use crate::messages::TakeCommand;
use crate::remote::SourceFilter;
use crate::take::TakeError;
use crate::trigger::{PortProblem, TriggerError};
use bevy_ecs::message::Message;
use shapewrap::BodyPart;
use std::fmt;
use std::net::IpAddr;
use std::ops::Deref;
use std::path::PathBuf;
use std::sync::Arc;

/// What the takes tell the user.
#[derive(Message, Clone, Debug, PartialEq)]
pub enum TakeNotice {
    /// Raw data is being recorded into the new take `dir`.
    Recording { dir: PathBuf },
    /// Raw data is being recorded on at the end of the take `dir`.
    Appending { dir: PathBuf },
    /// A recording into `dir` could not start.
    CannotRecord { dir: PathBuf, why: TakeFailure },
    /// Recording was asked for while a take is open for playback.
    CloseTheTakeFirst,
    /// A command other than [`TakeCommand::Stop`] while recording.
    Refused { command: TakeCommand },
    /// A transport command with no take open.
    NoTakeOpen { command: TakeCommand },
    /// A take was opened for playback: `frames` frames of `tapes` tapes. `cut_short`:
    /// each tape file whose last record was cut short, and its bytes; `damaged`: the
    /// damaged records skipped, and the first one's error.
    Opened {
        name: String,
        dir: PathBuf,
        frames: usize,
        tapes: usize,
        cut_short: Vec<(PathBuf, u64)>,
        damaged: Option<(u64, String)>,
    },
    /// The take `dir` could not be opened.
    CannotOpen { dir: PathBuf, why: TakeFailure },
    /// The open take was closed: the live tapes again.
    Closed,
    /// A raw recording was closed: its take, the frames recorded over all tapes, and
    /// what closing it met.
    Finished {
        dir: PathBuf,
        frames: u64,
        problems: Vec<RecordProblem>,
    },
    /// A raw recording met a problem; its other tapes go on.
    Recorder(RecordProblem),
    /// A trigger could not start a take.
    TriggerRefused(TriggerError),
    /// A trigger came before homing was captured.
    TriggerIgnoredNotArmed,
    /// The trigger port is open.
    TriggerPortOpen { path: PathBuf },
    /// The trigger port cannot be opened or read, or carries noise.
    TriggerPort(PortProblem),
    /// Serial-port triggered recording is on: where its takes go, and the port that
    /// triggers them (none: the tapes' trigger input alone).
    Triggered {
        base: PathBuf,
        port: Option<PathBuf>,
    },
    /// Serial-port triggered recording cannot begin.
    CannotTrigger(TriggerError),
    /// The remote trigger has refused `refused` packets so far for their source, the
    /// last from `last`.
    RemoteRefused {
        refused: u64,
        allowed: SourceFilter,
        last: Option<IpAddr>,
    },
    /// A remote `CaptureStart` named a take that could leave the takes folder.
    RemoteNotATakeName { name: String },
    /// The remote trigger takes packets from these sources from now on.
    RemoteSources { allowed: SourceFilter },
}

impl fmt::Display for TakeNotice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TakeNotice::Recording { dir } => write!(f, "recording raw data to {}", dir.display()),
            TakeNotice::Appending { dir } => {
                write!(f, "recording raw data on at the end of {}", dir.display())
            }
            TakeNotice::CannotRecord { why, .. } => write!(f, "cannot record: {why}"),
            TakeNotice::CloseTheTakeFirst => f.write_str("close the open take before recording"),
            TakeNotice::Refused { command } => {
                write!(f, "{command:?} refused: recording (only stop works)")
            }
            TakeNotice::NoTakeOpen { command } => write!(f, "{command:?}: no take is open"),
            TakeNotice::Opened {
                name,
                dir,
                frames,
                tapes,
                cut_short,
                damaged,
            } => {
                write!(
                    f,
                    "opened take {name} ({}): {frames} frames of {tapes} tapes",
                    dir.display()
                )?;
                for (path, bytes) in cut_short {
                    write!(
                        f,
                        "; {}: the last record was cut short ({bytes} bytes), as a recording that was killed leaves it",
                        path.display()
                    )?;
                }
                if let Some((count, first)) = damaged {
                    write!(f, "; {count} damaged records skipped, the first: {first}")?;
                }
                Ok(())
            }
            TakeNotice::CannotOpen { why, .. } => write!(f, "cannot open the take: {why}"),
            TakeNotice::Closed => f.write_str("take closed: the live tapes again"),
            TakeNotice::Finished {
                dir,
                frames,
                problems,
            } => {
                write!(f, "take {}: {frames} raw frames", dir.display())?;
                for problem in problems {
                    write!(f, "; {problem}")?;
                }
                Ok(())
            }
            TakeNotice::Recorder(problem) => problem.fmt(f),
            TakeNotice::TriggerRefused(why) => write!(f, "trigger refused: {why}"),
            TakeNotice::TriggerIgnoredNotArmed => {
                f.write_str("trigger ignored: not armed yet (homing)")
            }
            TakeNotice::TriggerPortOpen { path } => {
                write!(f, "trigger port {} open", path.display())
            }
            TakeNotice::TriggerPort(problem) => problem.fmt(f),
            TakeNotice::Triggered { base, port } => {
                write!(
                    f,
                    "serial-port triggered: takes go to {}, triggered by ",
                    base.display()
                )?;
                match port {
                    Some(port) => write!(f, "{}", port.display()),
                    None => f.write_str("the tapes' trigger input"),
                }
            }
            TakeNotice::CannotTrigger(why) => write!(f, "serial-port triggered: {why}"),
            TakeNotice::RemoteRefused {
                refused,
                allowed,
                last,
            } => {
                write!(
                    f,
                    "remote trigger: {refused} packets refused from sources outside {allowed}"
                )?;
                if let Some(ip) = last {
                    write!(f, ", the last from {ip}")?;
                }
                f.write_str(
                    "; name the optical system's address or network in Output Settings › \
                     \"Remote trigger accepted from\" (or --remote-trigger-from ADDR[/PREFIX])",
                )
            }
            TakeNotice::RemoteNotATakeName { name } => {
                write!(
                    f,
                    "remote CaptureStart refused: `{name}` is not a take name"
                )
            }
            TakeNotice::RemoteSources { allowed } => {
                write!(f, "remote trigger: capture packets taken from {allowed}")
            }
        }
    }
}

/// A [`TakeError`] in a notice, shared so that the notice clones (an I/O error does
/// not). Errors cannot be compared (an I/O error has no equality), so two are equal only
/// when they are the one error: a notice and its clones.
#[derive(Clone, Debug)]
pub struct TakeFailure(pub Arc<TakeError>);

impl From<TakeError> for TakeFailure {
    fn from(error: TakeError) -> Self {
        TakeFailure(Arc::new(error))
    }
}

impl Deref for TakeFailure {
    type Target = TakeError;

    fn deref(&self) -> &TakeError {
        &self.0
    }
}

impl PartialEq for TakeFailure {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

impl fmt::Display for TakeFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

/// What a raw recording met. A tape whose file failed stops being recorded; the
/// others go on.
#[derive(Clone, Debug, PartialEq)]
pub enum RecordProblem {
    /// The tape on `part` has no calibration, so it is not recorded: a take's tapes are
    /// solved with the calibrations copied into it. Told once per tape.
    Uncalibrated { part: BodyPart, serial: u16 },
    /// A frame of another tape (its serial, or its sensor count) on `part`'s line was
    /// skipped: why it does not fit. Told at the first; the others are counted.
    ForeignFrame {
        part: BodyPart,
        serial: u16,
        why: String,
    },
    /// `part`'s file failed: the tape is no longer recorded.
    TapeStopped { part: BodyPart, why: String },
    /// The tick `tick`, the last a take can number, was used: nothing more is recorded.
    OutOfTicks { dir: PathBuf, tick: u32 },
    /// What was written could not be forced onto the disk.
    NotSynced { why: String },
    /// At the close: `frames` frames of another tape were skipped on `part`'s line.
    ForeignSkipped { part: BodyPart, frames: u64 },
}

impl fmt::Display for RecordProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RecordProblem::Uncalibrated { part, serial } => write!(
                f,
                "{part}: not recorded: the tape (serial {serial}) has no calibration, and a \
                 take's tapes are solved with the calibrations copied into it"
            ),
            RecordProblem::ForeignFrame { part, why, .. } => write!(
                f,
                "{part}: a frame skipped: {why}; this tape's own go on being recorded"
            ),
            RecordProblem::TapeStopped { part, why } => {
                write!(f, "{part}: raw recording stopped: {why}")
            }
            RecordProblem::OutOfTicks { dir, tick } => write!(
                f,
                "{}: raw recording stopped: tick {tick} was the last a take can number",
                dir.display()
            ),
            RecordProblem::NotSynced { why } => f.write_str(why),
            RecordProblem::ForeignSkipped { part, frames } => {
                write!(f, "{part}: {frames} frames of another tape skipped")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// The lines are the ones the command line has always printed.
    #[test]
    fn notices_read_as_before() {
        let dir = PathBuf::from("takes/walk");
        let lines = [
            (
                TakeNotice::Recording { dir: dir.clone() },
                "recording raw data to takes/walk",
            ),
            (
                TakeNotice::Refused {
                    command: TakeCommand::Play,
                },
                "Play refused: recording (only stop works)",
            ),
            (
                TakeNotice::NoTakeOpen {
                    command: TakeCommand::Seek(3),
                },
                "Seek(3): no take is open",
            ),
            (
                TakeNotice::Opened {
                    name: "walk".into(),
                    dir: dir.clone(),
                    frames: 50,
                    tapes: 2,
                    cut_short: vec![(dir.join("head.rsd"), 7)],
                    damaged: Some((
                        3,
                        "head.rsd: record 4 (byte 64) is damaged: checksum mismatch".into(),
                    )),
                },
                "opened take walk (takes/walk): 50 frames of 2 tapes; takes/walk/head.rsd: the \
                 last record was cut short (7 bytes), as a recording that was killed leaves it; \
                 3 damaged records skipped, the first: head.rsd: record 4 (byte 64) is \
                 damaged: checksum mismatch",
            ),
            (
                TakeNotice::Finished {
                    dir: dir.clone(),
                    frames: 12,
                    problems: vec![RecordProblem::ForeignSkipped {
                        part: BodyPart::Head,
                        frames: 2,
                    }],
                },
                "take takes/walk: 12 raw frames; head: 2 frames of another tape skipped",
            ),
            (
                TakeNotice::Triggered {
                    base: dir.join("shot"),
                    port: None,
                },
                "serial-port triggered: takes go to takes/walk/shot, triggered by the tapes' \
                 trigger input",
            ),
            (
                TakeNotice::RemoteRefused {
                    refused: 3,
                    allowed: crate::remote::AllowedSources::loopback().into(),
                    last: Some("10.0.0.9".parse().unwrap()),
                },
                "remote trigger: 3 packets refused from sources outside 127.0.0.0/8, the last \
                 from 10.0.0.9; name the optical system's address or network in Output \
                 Settings › \"Remote trigger accepted from\" (or --remote-trigger-from \
                 ADDR[/PREFIX])",
            ),
            (
                TakeNotice::TriggerPortOpen {
                    path: Path::new("/dev/ttyS0").into(),
                },
                "trigger port /dev/ttyS0 open",
            ),
        ];
        for (notice, line) in lines {
            assert_eq!(notice.to_string(), line);
        }
    }

    /// The notices not above, and each raw-recording problem and trigger-port problem,
    /// word for word.
    #[test]
    fn the_other_notices_read_as_before() {
        let dir = PathBuf::from("takes/walk");
        let base = PathBuf::from("takes/shot");
        let port = PathBuf::from("/dev/ttyS0");
        let used_up = || TriggerError::NumbersUsedUp { base: base.clone() };
        let lines = [
            (
                TakeNotice::Appending { dir: dir.clone() },
                "recording raw data on at the end of takes/walk",
            ),
            (
                TakeNotice::CannotRecord {
                    dir: dir.clone(),
                    why: TakeError::Exists { path: dir.clone() }.into(),
                },
                "cannot record: takes/walk: the take already exists; takes are never overwritten",
            ),
            (
                TakeNotice::CloseTheTakeFirst,
                "close the open take before recording",
            ),
            (
                TakeNotice::Opened {
                    name: "walk".into(),
                    dir: dir.clone(),
                    frames: 50,
                    tapes: 2,
                    cut_short: Vec::new(),
                    damaged: None,
                },
                "opened take walk (takes/walk): 50 frames of 2 tapes",
            ),
            (
                TakeNotice::CannotOpen {
                    dir: dir.clone(),
                    why: TakeError::NoTapes { path: dir.clone() }.into(),
                },
                "cannot open the take: takes/walk: no .rsd files: not a take",
            ),
            (TakeNotice::Closed, "take closed: the live tapes again"),
            (
                TakeNotice::Finished {
                    dir: dir.clone(),
                    frames: 0,
                    problems: Vec::new(),
                },
                "take takes/walk: 0 raw frames",
            ),
            (
                TakeNotice::Recorder(RecordProblem::Uncalibrated {
                    part: BodyPart::Head,
                    serial: 5006,
                }),
                "head: not recorded: the tape (serial 5006) has no calibration, and a take's \
                 tapes are solved with the calibrations copied into it",
            ),
            (
                TakeNotice::Recorder(RecordProblem::ForeignFrame {
                    part: BodyPart::Head,
                    serial: 9,
                    why: "tape 9 is not the head tape".into(),
                }),
                "head: a frame skipped: tape 9 is not the head tape; this tape's own go on \
                 being recorded",
            ),
            (
                TakeNotice::Recorder(RecordProblem::TapeStopped {
                    part: BodyPart::Back,
                    why: "disk full".into(),
                }),
                "back: raw recording stopped: disk full",
            ),
            (
                TakeNotice::Recorder(RecordProblem::OutOfTicks {
                    dir: dir.clone(),
                    tick: u32::MAX,
                }),
                "takes/walk: raw recording stopped: tick 4294967295 was the last a take can \
                 number",
            ),
            (
                TakeNotice::Recorder(RecordProblem::NotSynced {
                    why: "takes/walk: cannot sync".into(),
                }),
                "takes/walk: cannot sync",
            ),
            (
                TakeNotice::TriggerRefused(used_up()),
                "trigger refused: takes/shot: the highest take number there is 4294967295, the \
                 last a take can have; choose another base name or move those takes away (the \
                 next trigger looks again)",
            ),
            (
                TakeNotice::TriggerIgnoredNotArmed,
                "trigger ignored: not armed yet (homing)",
            ),
            (
                TakeNotice::TriggerPort(PortProblem::CannotOpen {
                    path: port.clone(),
                    why: "No such file or directory".into(),
                }),
                "trigger port /dev/ttyS0: No such file or directory",
            ),
            (
                TakeNotice::TriggerPort(PortProblem::Lost {
                    path: port.clone(),
                    why: "broken pipe".into(),
                }),
                "trigger port /dev/ttyS0: broken pipe",
            ),
            (
                TakeNotice::TriggerPort(PortProblem::Noise {
                    path: port.clone(),
                    data: 12,
                }),
                "trigger port /dev/ttyS0: 12 data bytes and no break — a trigger must hold the \
                 line low ≥ 10 bit times (some USB adapters deliver a break as a plain 0x00 \
                 byte)",
            ),
            (
                TakeNotice::Triggered {
                    base: base.clone(),
                    port: Some(port.clone()),
                },
                "serial-port triggered: takes go to takes/shot, triggered by /dev/ttyS0",
            ),
            (
                TakeNotice::CannotTrigger(used_up()),
                "serial-port triggered: takes/shot: the highest take number there is \
                 4294967295, the last a take can have; choose another base name or move those \
                 takes away (the next trigger looks again)",
            ),
            (
                TakeNotice::RemoteRefused {
                    refused: 1,
                    allowed: crate::remote::AllowedSources::loopback().into(),
                    last: None,
                },
                "remote trigger: 1 packets refused from sources outside 127.0.0.0/8; name the \
                 optical system's address or network in Output Settings › \"Remote trigger \
                 accepted from\" (or --remote-trigger-from ADDR[/PREFIX])",
            ),
            (
                TakeNotice::RemoteNotATakeName {
                    name: "../escape".into(),
                },
                "remote CaptureStart refused: `../escape` is not a take name",
            ),
            (
                TakeNotice::RemoteSources {
                    allowed: crate::remote::AllowedSources::loopback().into(),
                },
                "remote trigger: capture packets taken from 127.0.0.0/8",
            ),
        ];
        for (notice, line) in lines {
            assert_eq!(notice.to_string(), line, "{notice:?}");
        }
    }

    /// A notice's error is equal in its clones only: errors themselves cannot be compared.
    #[test]
    fn a_failure_equals_its_clones_only() {
        let failure = || {
            TakeFailure::from(TakeError::Exists {
                path: "walk".into(),
            })
        };
        let one = failure();
        assert_eq!(one, one.clone());
        assert_ne!(one, failure());
        assert!(matches!(*one, TakeError::Exists { .. }));
    }
}
