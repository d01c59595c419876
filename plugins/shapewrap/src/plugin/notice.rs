//! [`SuitNotice`]: what the suit tells the user, as data. Its `Display` is the line a
//! person reads (the command line prints it as is, the studio lists it); decisions and
//! tests match on the variant.

use crate::calibration::MAX_FLAT_SPREAD;
use crate::reader::PortProblem;
use crate::skeleton::BodyPart;
use bevy_ecs::message::Message;
use std::fmt;
use std::path::PathBuf;
use std::time::Duration;

/// What the suit tells the user: a tape come or gone, a calibration step done or
/// refused, a file saved, a thread at normal priority.
#[derive(Message, Clone, Debug, PartialEq)]
pub enum SuitNotice {
    /// A tape's port opened.
    Connected { part: BodyPart, path: PathBuf },
    /// A connected tape's port failed.
    Disconnected { part: BodyPart, reason: PortProblem },
    /// These tapes' reader threads run at normal priority (said once: a capture under
    /// load may then drop polls); `why` is the last of their reasons.
    ReaderPriority { parts: Vec<BodyPart>, why: String },
    /// The capture's own thread (the one that updates the app) runs at normal priority.
    CaptureThreadPriority { why: String },
    /// A flat capture or restore asked for while a take is open: its tapes are not the
    /// live ones, and its calibrations are its own.
    FlatNotChangedTakeOpen,
    /// A flat capture asked for while one is under way: the new one is ignored.
    FlatCaptureUnderWay,
    /// A flat capture under way stopped before it saved anything.
    FlatCaptureCancelled { why: FlatCancel },
    /// A tape in a flat capture gave no frame for `limit`, after `got` of the `wanted`
    /// frames. Followed by [`SuitNotice::FlatNotCaptured`].
    TapeSilent {
        part: BodyPart,
        limit: Duration,
        got: usize,
        wanted: usize,
    },
    /// Why one tape's frames could not be taken. Followed by
    /// [`SuitNotice::FlatNotCaptured`]: a capture is all or nothing.
    FlatTapeRefused { part: BodyPart, why: TapeRefusal },
    /// A flat capture refused as a whole: every calibration file left as it was.
    FlatNotCaptured { why: FlatRefusal },
    /// One tape's flat offsets captured from `frames` frames (one notice per tape).
    FlatCaptured {
        part: BodyPart,
        frames: usize,
        saved: FlatSaved,
    },
    /// Homing was found with other flat offsets: the pose is off until it is captured
    /// again.
    HomingStale { why: CalibrationChange },
    /// One tape's previous calibration put back from `from` into `into`.
    PreviousFlatRestored {
        part: BodyPart,
        from: PathBuf,
        into: PathBuf,
    },
    /// One tape's previous calibration could not be put back.
    PreviousFlatNotRestored { part: BodyPart, error: String },
    /// These tapes have no previous calibration to put back.
    NoPreviousFlat { parts: Vec<BodyPart> },
    /// A restore asked for with no calibration folder to restore from.
    RestoreWithoutFolder,
    /// Homing captured for these tapes (those with angles when it was asked for).
    HomingCaptured { parts: Vec<BodyPart> },
    /// Homing asked for while no tape gave angles (none connected, or each with a
    /// problem): nothing captured.
    HomingWithoutTapes,
    /// Homing forgotten.
    HomingCleared,
}

/// Why a flat capture under way was cancelled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FlatCancel {
    /// Its frames are no longer the live tapes'.
    TakeOpened,
    /// The folder it was to save into is no longer the one in use.
    FolderChanged,
}

/// Why one tape's frames in a flat capture could not be taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TapeRefusal {
    NoCalibration,
    Disconnected,
    /// A sensor's count wandered by more than [`MAX_FLAT_SPREAD`] over the frames.
    NotStill {
        sensor: usize,
        spread: u16,
        frames: usize,
    },
    /// The frames carry fewer sensors than the calibration.
    FramesDoNotFit,
}

/// Why a flat capture was refused as a whole.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FlatRefusal {
    NoTapeConnected,
    /// A tape stopped giving frames ([`SuitNotice::TapeSilent`] names it).
    TapeSilent,
    /// A tape moved or did not fit ([`SuitNotice::FlatTapeRefused`] says which).
    NotFlatAndStill,
}

/// Where a captured calibration went.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FlatSaved {
    /// Saved to `file`, the calibration it replaced kept in `previous`.
    To { file: PathBuf, previous: PathBuf },
    /// In use, but not saved: why.
    Failed(String),
    /// In use only: there is no calibration folder.
    NoFolder,
}

/// What changed in the calibration since homing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CalibrationChange {
    FlatOffsetsCaptured,
    PreviousRestored,
}

/// `left-arm, back`: the parts' names as the notices list them.
fn names(parts: &[BodyPart]) -> String {
    let names: Vec<&str> = parts.iter().map(|p| p.name()).collect();
    names.join(", ")
}

impl fmt::Display for SuitNotice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SuitNotice::Connected { part, path } => {
                write!(f, "{part}: connected on {}", path.display())
            }
            SuitNotice::Disconnected { part, reason } => write!(f, "{part}: {reason}"),
            SuitNotice::ReaderPriority { parts, why } => {
                write!(f, "reader threads of {}: {why}", names(parts))
            }
            SuitNotice::CaptureThreadPriority { why } => write!(f, "capture thread: {why}"),
            SuitNotice::FlatNotChangedTakeOpen => f.write_str(
                "flat offsets not changed: a take is open; close it to calibrate the live tapes",
            ),
            SuitNotice::FlatCaptureUnderWay => f.write_str("a flat capture is under way already"),
            SuitNotice::FlatCaptureCancelled { why } => {
                let why = match why {
                    FlatCancel::TakeOpened => "a take was opened",
                    FlatCancel::FolderChanged => "the calibration folder changed",
                };
                write!(
                    f,
                    "flat capture cancelled: {why}; the calibration files are unchanged"
                )
            }
            SuitNotice::TapeSilent {
                part,
                limit,
                got,
                wanted,
            } => {
                let secs = limit.as_secs_f64();
                match got {
                    0 => write!(f, "{part}: no frames in {secs} s"),
                    got => write!(f, "{part}: no frames in {secs} s after {got} of {wanted}"),
                }?;
                f.write_str(" (is the tape switched on?)")
            }
            SuitNotice::FlatTapeRefused { part, why } => {
                write!(f, "{part}: ")?;
                match why {
                    TapeRefusal::NoCalibration => f.write_str("the tape has no calibration file"),
                    TapeRefusal::Disconnected => f.write_str("disconnected during the capture"),
                    TapeRefusal::NotStill {
                        sensor,
                        spread,
                        frames,
                    } => write!(
                        f,
                        "not still: sensor {sensor} changed by {spread} counts over {frames} \
                         frames (at most {MAX_FLAT_SPREAD} when the tape lies still)"
                    ),
                    TapeRefusal::FramesDoNotFit => {
                        f.write_str("the frames do not fit the calibration")
                    }
                }
            }
            SuitNotice::FlatNotCaptured { why } => {
                f.write_str("flat offsets not captured: ")?;
                f.write_str(match why {
                    FlatRefusal::NoTapeConnected => "no tape is connected",
                    FlatRefusal::TapeSilent => {
                        "a tape gave no frames; check that every configured tape is switched \
                         on and on its port, then capture again; the calibration files are \
                         unchanged"
                    }
                    FlatRefusal::NotFlatAndStill => {
                        "lay every tape flat and still, then capture again; the calibration \
                         files are unchanged"
                    }
                })
            }
            SuitNotice::FlatCaptured {
                part,
                frames,
                saved,
            } => {
                write!(f, "{part}: flat offsets captured from {frames} frames")?;
                match saved {
                    FlatSaved::To { file, previous } => write!(
                        f,
                        ", saved to {} (the previous ones kept in {})",
                        file.display(),
                        previous.display()
                    ),
                    FlatSaved::Failed(error) => write!(f, ", but {error}"),
                    FlatSaved::NoFolder => Ok(()),
                }
            }
            SuitNotice::HomingStale { why } => {
                let why = match why {
                    CalibrationChange::FlatOffsetsCaptured => "the flat offsets changed",
                    CalibrationChange::PreviousRestored => "the calibration changed",
                };
                write!(f, "homing is stale: {why}; capture homing again")
            }
            SuitNotice::PreviousFlatRestored { part, from, into } => write!(
                f,
                "{part}: previous flat offsets restored from {} into {}",
                from.display(),
                into.display()
            ),
            SuitNotice::PreviousFlatNotRestored { part, error } => {
                write!(f, "{part}: not restored: {error}")
            }
            SuitNotice::NoPreviousFlat { parts } => {
                write!(f, "no previous flat offsets for {}", names(parts))
            }
            SuitNotice::RestoreWithoutFolder => {
                f.write_str("no previous flat offsets: there is no calibration folder")
            }
            SuitNotice::HomingCaptured { parts } => {
                write!(f, "homing captured for {}", names(parts))
            }
            SuitNotice::HomingWithoutTapes => {
                f.write_str("homing not captured: no tape gives angles (see each tape's problem)")
            }
            SuitNotice::HomingCleared => f.write_str("homing cleared"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lines people read, word for word as they were when notices were text.
    #[test]
    fn every_notice_reads_as_before() {
        let path = PathBuf::from("/cal/tape-101.toml");
        let kept = PathBuf::from("/cal/tape-101.toml.previous");
        let part = BodyPart::LeftArm;
        let cases = [
            (
                SuitNotice::Connected {
                    part,
                    path: "/dev/ttyUSB0".into(),
                },
                "left-arm: connected on /dev/ttyUSB0",
            ),
            (
                SuitNotice::Disconnected {
                    part,
                    reason: PortProblem::Lost {
                        path: "/dev/ttyUSB0".into(),
                        error: "broken pipe".into(),
                    },
                },
                "left-arm: /dev/ttyUSB0 lost: broken pipe",
            ),
            (
                SuitNotice::Disconnected {
                    part,
                    reason: PortProblem::CannotOpen {
                        path: "/dev/ttyUSB0".into(),
                        error: "No such file or directory".into(),
                    },
                },
                "left-arm: cannot open /dev/ttyUSB0: No such file or directory",
            ),
            (
                SuitNotice::ReaderPriority {
                    parts: vec![BodyPart::LeftArm, BodyPart::Back],
                    why: "normal priority: not asked for".into(),
                },
                "reader threads of left-arm, back: normal priority: not asked for",
            ),
            (
                SuitNotice::CaptureThreadPriority {
                    why: "normal priority: x".into(),
                },
                "capture thread: normal priority: x",
            ),
            (
                SuitNotice::FlatNotChangedTakeOpen,
                "flat offsets not changed: a take is open; close it to calibrate the live tapes",
            ),
            (
                SuitNotice::FlatCaptureUnderWay,
                "a flat capture is under way already",
            ),
            (
                SuitNotice::FlatCaptureCancelled {
                    why: FlatCancel::TakeOpened,
                },
                "flat capture cancelled: a take was opened; the calibration files are unchanged",
            ),
            (
                SuitNotice::FlatCaptureCancelled {
                    why: FlatCancel::FolderChanged,
                },
                "flat capture cancelled: the calibration folder changed; the calibration files \
                 are unchanged",
            ),
            (
                SuitNotice::TapeSilent {
                    part: BodyPart::RightLeg,
                    limit: Duration::from_millis(500),
                    got: 0,
                    wanted: 20,
                },
                "right-leg: no frames in 0.5 s (is the tape switched on?)",
            ),
            (
                SuitNotice::TapeSilent {
                    part: BodyPart::RightLeg,
                    limit: Duration::from_secs(3),
                    got: 4,
                    wanted: 20,
                },
                "right-leg: no frames in 3 s after 4 of 20 (is the tape switched on?)",
            ),
            (
                SuitNotice::FlatTapeRefused {
                    part,
                    why: TapeRefusal::NoCalibration,
                },
                "left-arm: the tape has no calibration file",
            ),
            (
                SuitNotice::FlatTapeRefused {
                    part,
                    why: TapeRefusal::Disconnected,
                },
                "left-arm: disconnected during the capture",
            ),
            (
                SuitNotice::FlatTapeRefused {
                    part,
                    why: TapeRefusal::NotStill {
                        sensor: 7,
                        spread: 250,
                        frames: 20,
                    },
                },
                "left-arm: not still: sensor 7 changed by 250 counts over 20 frames (at most \
                 100 when the tape lies still)",
            ),
            (
                SuitNotice::FlatTapeRefused {
                    part,
                    why: TapeRefusal::FramesDoNotFit,
                },
                "left-arm: the frames do not fit the calibration",
            ),
            (
                SuitNotice::FlatNotCaptured {
                    why: FlatRefusal::NoTapeConnected,
                },
                "flat offsets not captured: no tape is connected",
            ),
            (
                SuitNotice::FlatNotCaptured {
                    why: FlatRefusal::TapeSilent,
                },
                "flat offsets not captured: a tape gave no frames; check that every configured \
                 tape is switched on and on its port, then capture again; the calibration files \
                 are unchanged",
            ),
            (
                SuitNotice::FlatNotCaptured {
                    why: FlatRefusal::NotFlatAndStill,
                },
                "flat offsets not captured: lay every tape flat and still, then capture again; \
                 the calibration files are unchanged",
            ),
            (
                SuitNotice::FlatCaptured {
                    part,
                    frames: 20,
                    saved: FlatSaved::To {
                        file: path.clone(),
                        previous: kept.clone(),
                    },
                },
                "left-arm: flat offsets captured from 20 frames, saved to /cal/tape-101.toml \
                 (the previous ones kept in /cal/tape-101.toml.previous)",
            ),
            (
                SuitNotice::FlatCaptured {
                    part,
                    frames: 20,
                    saved: FlatSaved::Failed("cannot write calibration file x: denied".into()),
                },
                "left-arm: flat offsets captured from 20 frames, but cannot write calibration \
                 file x: denied",
            ),
            (
                SuitNotice::FlatCaptured {
                    part,
                    frames: 1,
                    saved: FlatSaved::NoFolder,
                },
                "left-arm: flat offsets captured from 1 frames",
            ),
            (
                SuitNotice::HomingStale {
                    why: CalibrationChange::FlatOffsetsCaptured,
                },
                "homing is stale: the flat offsets changed; capture homing again",
            ),
            (
                SuitNotice::HomingStale {
                    why: CalibrationChange::PreviousRestored,
                },
                "homing is stale: the calibration changed; capture homing again",
            ),
            (
                SuitNotice::PreviousFlatRestored {
                    part,
                    from: kept.clone(),
                    into: path.clone(),
                },
                "left-arm: previous flat offsets restored from /cal/tape-101.toml.previous into \
                 /cal/tape-101.toml",
            ),
            (
                SuitNotice::PreviousFlatNotRestored {
                    part,
                    error: "denied".into(),
                },
                "left-arm: not restored: denied",
            ),
            (
                SuitNotice::NoPreviousFlat {
                    parts: vec![BodyPart::Back, BodyPart::Head],
                },
                "no previous flat offsets for back, head",
            ),
            (
                SuitNotice::RestoreWithoutFolder,
                "no previous flat offsets: there is no calibration folder",
            ),
            (
                SuitNotice::HomingCaptured {
                    parts: vec![BodyPart::LeftArm, BodyPart::RightArm],
                },
                "homing captured for left-arm, right-arm",
            ),
            (SuitNotice::HomingCleared, "homing cleared"),
        ];
        for (notice, text) in cases {
            assert_eq!(notice.to_string(), text, "{notice:?}");
        }
    }
}
