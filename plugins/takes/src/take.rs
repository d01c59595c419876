//! A take: a folder the user names, holding one `<part>.rsd` per tape, each tape's
//! vendor files as they were when it was recorded (`tape-<serial>.mst` and the
//! calibration file it names, `tape-<serial>.cal`: the take folder is a suit folder) and
//! `take.toml` with what else the solve needs: the subject, the poll rate, the
//! interpolation interval and the homing counts. A take of an earlier shapestudio, with
//! `tape-<serial>.toml` calibrations, is refused naming the command that converts them.

use crate::rsd::{RsdError, RsdHeader, RsdReader};
use serde::{Deserialize, Serialize};
use shapewrap::body::{fit_calibration, TapeLayout};
use shapewrap::durable;
use shapewrap::protocol::MAX_SENSORS;
use shapewrap::{BodyPart, Subject, TapeCalibration};
use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};

pub const META_FILE: &str = "take.toml";

/// `take.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TakeMeta {
    pub name: String,
    /// When the take's host time stamps start, ns since the Unix epoch.
    pub started_unix_ns: u64,
    pub rate_hz: f64,
    /// The interpolation sub-steps every tape was solved in (`--interval`); none: each
    /// tape's own, from its `.mst`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interval: Option<u32>,
    pub subject: Subject,
    /// Each tape's raw counts when homing was captured; empty if it was not.
    #[serde(default)]
    pub homing: Vec<HomingCounts>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HomingCounts {
    pub part: String,
    pub counts: Vec<u16>,
}

#[derive(Debug, thiserror::Error)]
pub enum TakeError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: {reason}", path.display())]
    Meta { path: PathBuf, reason: String },
    #[error("{}: the take already exists; takes are never overwritten", path.display())]
    Exists { path: PathBuf },
    #[error("{}: no .rsd files: not a take", path.display())]
    NoTapes { path: PathBuf },
    #[error(transparent)]
    Rsd(#[from] RsdError),
    #[error(transparent)]
    Calibration(#[from] shapewrap::calibration::CalibrationError),
    /// A tape's files give no layout the body can use.
    #[error("{}: {source}", path.display())]
    Layout {
        path: PathBuf,
        source: shapewrap::body::FitError,
    },
}

/// Poll rates a take may have: what the command line's `--rate` takes.
pub const RATE_HZ: RangeInclusive<f64> = 1.0..=1000.0;
/// Interpolation intervals a take may have: what the command line's `--interval` takes.
pub const INTERVAL: RangeInclusive<u32> = 1..=64;

impl TakeMeta {
    /// Every field within what the command line and the subject files allow, so that a
    /// hand-edited or damaged `take.toml` is refused here rather than making the solve
    /// run for an hour (`interval = 4294967295`) or poses of NaN.
    pub fn validate(&self, path: &Path) -> Result<(), TakeError> {
        let invalid = |reason: String| TakeError::Meta {
            path: path.to_path_buf(),
            reason,
        };
        if !RATE_HZ.contains(&self.rate_hz) {
            return Err(invalid(format!(
                "rate_hz is {:?} (a poll rate is {} to {} Hz)",
                self.rate_hz,
                RATE_HZ.start(),
                RATE_HZ.end()
            )));
        }
        if let Some(interval) = self.interval.filter(|i| !INTERVAL.contains(i)) {
            return Err(invalid(format!(
                "interval is {} (the interpolation interval is {} to {})",
                interval,
                INTERVAL.start(),
                INTERVAL.end()
            )));
        }
        // the subject gets the check a subject file gets
        if let Some(reason) = self.subject.problem() {
            return Err(invalid(format!("subject: {reason}")));
        }
        let mut seen = Vec::new();
        for homing in &self.homing {
            let Some(part) = BodyPart::from_name(&homing.part) else {
                return Err(invalid(format!(
                    "homing: `{}` is not a tape (left-arm, right-arm, left-leg, right-leg, back, head, left-hand, right-hand)",
                    homing.part
                )));
            };
            if seen.contains(&part) {
                return Err(invalid(format!("homing: {} appears twice", homing.part)));
            }
            seen.push(part);
            let n = homing.counts.len();
            if n == 0 || n > MAX_SENSORS || !n.is_multiple_of(8) {
                return Err(invalid(format!(
                    "homing of {}: {n} counts (a tape sends 8 to {MAX_SENSORS}, in eights)",
                    homing.part
                )));
            }
        }
        Ok(())
    }
}

/// A tape's file belongs in the take: its tape, the take's rate and start.
fn check_tape_file(
    path: &Path,
    header: &RsdHeader,
    meta: &TakeMeta,
    part: BodyPart,
) -> Result<(), TakeError> {
    let invalid = |reason: String| TakeError::Meta {
        path: path.to_path_buf(),
        reason,
    };
    if header.part != part {
        return Err(invalid(format!("it holds the {} tape", header.part)));
    }
    if !RATE_HZ.contains(&header.rate_hz) || header.rate_hz != meta.rate_hz {
        return Err(invalid(format!(
            "its header's rate is {} Hz, the take's {} Hz",
            header.rate_hz, meta.rate_hz
        )));
    }
    if header.started_unix_ns != meta.started_unix_ns {
        return Err(invalid(format!(
            "its header's start is {} ns since the epoch, the take's {}: it is from another take",
            header.started_unix_ns, meta.started_unix_ns
        )));
    }
    Ok(())
}

/// The file of a tape's raw frames in a take.
pub fn rsd_path(dir: &Path, part: BodyPart) -> PathBuf {
    dir.join(format!("{}.rsd", part.name()))
}

/// Makes the take folder (which must not exist yet) with its metadata and calibrations.
/// The folder is made exclusively, so of two recorders after one name only one gets it
/// (the other an [`TakeError::Exists`]) and neither overwrites the other's files; the
/// metadata, the calibrations and the folder's own entry are forced to disk, so that a
/// crash in a take's first seconds leaves a take that opens.
pub fn create_take(
    dir: &Path,
    meta: &TakeMeta,
    calibrations: &[&TapeCalibration],
) -> Result<(), TakeError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| TakeError::Io { path, source }
    };
    let meta_path = dir.join(META_FILE);
    // a take that could not be opened again is not made
    meta.validate(&meta_path)?;
    let text = toml::to_string(meta).map_err(|e| TakeError::Meta {
        path: meta_path.clone(),
        reason: e.to_string(),
    })?;
    let parent = match dir.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(parent).map_err(io(parent))?;
    match std::fs::create_dir(dir) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            return Err(TakeError::Exists {
                path: dir.to_path_buf(),
            })
        }
        Err(e) => return Err(io(dir)(e)),
    }
    durable::create_file(&meta_path, text.as_bytes()).map_err(io(&meta_path))?;
    for calibration in calibrations {
        // each forced to disk with the folder's entry for it
        calibration.write_into(dir)?;
    }
    durable::sync_dir(parent).map_err(io(parent))
}

/// An open take: its metadata, calibrations, the layouts they give and one reader per
/// tape, in body-part order.
pub struct Take {
    pub dir: PathBuf,
    pub meta: TakeMeta,
    pub tapes: Vec<RsdReader>,
    pub calibrations: Vec<TapeCalibration>,
    /// Each tape's layout, fitted from its files with the take's subject and interval.
    pub layouts: Vec<TapeLayout>,
}

impl Take {
    pub fn open(dir: &Path) -> Result<Take, TakeError> {
        let meta_path = dir.join(META_FILE);
        let text = std::fs::read_to_string(&meta_path).map_err(|source| TakeError::Io {
            path: meta_path.clone(),
            source,
        })?;
        let meta: TakeMeta = toml::from_str(&text).map_err(|e| TakeError::Meta {
            path: meta_path.clone(),
            reason: e.to_string(),
        })?;
        meta.validate(&meta_path)?;
        let mut tapes = Vec::new();
        let mut calibrations = Vec::new();
        let mut layouts = Vec::new();
        for part in BodyPart::ALL {
            let path = rsd_path(dir, part);
            if !path.exists() {
                continue;
            }
            let reader = RsdReader::open(&path)?;
            check_tape_file(&path, reader.header(), &meta, part)?;
            // refused unless its files give the tape a layout
            let calibration = TapeCalibration::load_for(dir, reader.header().serial)?;
            let layout = fit_calibration(part, &calibration, &meta.subject, meta.interval)
                .map_err(|source| TakeError::Layout {
                    path: calibration.settings.settings.path.clone(),
                    source,
                })?;
            calibrations.push(calibration);
            layouts.push(layout);
            tapes.push(reader);
        }
        if tapes.is_empty() {
            return Err(TakeError::NoTapes {
                path: dir.to_path_buf(),
            });
        }
        for homing in &meta.homing {
            let part = BodyPart::from_name(&homing.part).expect("validated above");
            let tape = tapes.iter().find(|t| t.header().part == part);
            if let Some(tape) = tape.filter(|t| t.header().sensors as usize != homing.counts.len())
            {
                return Err(TakeError::Meta {
                    path: meta_path,
                    reason: format!(
                        "homing of {}: {} counts, but its tape ({}) sends {}",
                        homing.part,
                        homing.counts.len(),
                        tape.path().display(),
                        tape.header().sensors
                    ),
                });
            }
        }
        Ok(Take {
            dir: dir.to_path_buf(),
            meta,
            tapes,
            calibrations,
            layouts,
        })
    }

    pub fn parts(&self) -> Vec<BodyPart> {
        self.tapes.iter().map(|t| t.header().part).collect()
    }

    /// The homing counts of a tape, if homing was captured with it.
    pub fn homing_counts(&self, part: BodyPart) -> Option<&[u16]> {
        self.meta
            .homing
            .iter()
            .find(|h| h.part == part.name())
            .map(|h| h.counts.as_slice())
    }
}
