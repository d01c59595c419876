//! A take: a folder the user names, holding one `<part>.rsd` per tape, the calibration
//! of each tape (`tape-<serial>.toml`) and `take.toml` with what else the solve needs:
//! the subject, the poll rate, the interpolation interval and the homing counts.

use crate::rsd::{RsdError, RsdReader};
use serde::{Deserialize, Serialize};
use shapewrap::{BodyPart, Subject, TapeCalibration};
use std::path::{Path, PathBuf};

pub const META_FILE: &str = "take.toml";

/// `take.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TakeMeta {
    pub name: String,
    /// When the take's host time stamps start, ns since the Unix epoch.
    pub started_unix_ns: u64,
    pub rate_hz: f64,
    pub interval: u32,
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
}

/// The file of a tape's raw frames in a take.
pub fn rsd_path(dir: &Path, part: BodyPart) -> PathBuf {
    dir.join(format!("{}.rsd", part.name()))
}

/// Makes the take folder (which must not exist yet) with its metadata and calibrations.
pub fn create_take(
    dir: &Path,
    meta: &TakeMeta,
    calibrations: &[&TapeCalibration],
) -> Result<(), TakeError> {
    if dir.exists() {
        return Err(TakeError::Exists {
            path: dir.to_path_buf(),
        });
    }
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| TakeError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let meta_path = dir.join(META_FILE);
    let text = toml::to_string(meta).map_err(|e| TakeError::Meta {
        path: meta_path.clone(),
        reason: e.to_string(),
    })?;
    std::fs::write(&meta_path, text).map_err(io(&meta_path))?;
    for calibration in calibrations {
        calibration.save(dir)?;
    }
    Ok(())
}

/// An open take: its metadata, calibrations and one reader per tape, in body-part order.
pub struct Take {
    pub dir: PathBuf,
    pub meta: TakeMeta,
    pub tapes: Vec<RsdReader>,
    pub calibrations: Vec<TapeCalibration>,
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
        if !(meta.rate_hz > 0.0 && meta.rate_hz.is_finite()) || meta.interval == 0 {
            return Err(TakeError::Meta {
                path: meta_path,
                reason: format!(
                    "rate {} Hz and interval {} are not usable",
                    meta.rate_hz, meta.interval
                ),
            });
        }
        let mut tapes = Vec::new();
        let mut calibrations = Vec::new();
        for part in BodyPart::ALL {
            let path = rsd_path(dir, part);
            if !path.exists() {
                continue;
            }
            let reader = RsdReader::open(&path)?;
            if reader.header().part != part {
                return Err(TakeError::Meta {
                    path,
                    reason: format!("it holds the {} tape", reader.header().part),
                });
            }
            calibrations.push(TapeCalibration::load_for(dir, reader.header().serial)?);
            tapes.push(reader);
        }
        if tapes.is_empty() {
            return Err(TakeError::NoTapes {
                path: dir.to_path_buf(),
            });
        }
        Ok(Take {
            dir: dir.to_path_buf(),
            meta,
            tapes,
            calibrations,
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
