//! Each tape's connection, counters and problem: what the status line and the Suit panel
//! show.

use crate::body::FitError;
use crate::calibration::CalibrationError;
use crate::protocol::{DecodeStats, Inputs};
use crate::reader::{PortProblem, Raised};
use crate::skeleton::BodyPart;
use bevy_ecs::resource::Resource;
use std::fmt;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Why a tape is not delivering angles. `Display` is the text people read.
#[derive(Clone, Debug)]
pub enum TapeProblem {
    /// Its port cannot be opened, or failed.
    Port(PortProblem),
    /// Its frames arrive, but there is no folder to find its calibration in.
    NoCalibrationDir { serial: u16 },
    /// Its calibration cannot be loaded, does not fit its layout, or does not fit its
    /// frames.
    Calibration(Arc<CalibrationError>),
    /// Its files give no layout the body can use (its bones cannot be placed).
    Layout(FitError),
}

impl From<CalibrationError> for TapeProblem {
    fn from(error: CalibrationError) -> Self {
        TapeProblem::Calibration(Arc::new(error))
    }
}

impl fmt::Display for TapeProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TapeProblem::Port(problem) => problem.fmt(f),
            TapeProblem::NoCalibrationDir { serial } => {
                write!(f, "no calibration directory for tape {serial}")
            }
            TapeProblem::Calibration(error) => error.fmt(f),
            TapeProblem::Layout(error) => error.fmt(f),
        }
    }
}

/// One tape's connection and counters.
#[derive(Clone, Debug, Default)]
pub struct TapeStatus {
    pub connected: bool,
    pub path: Option<PathBuf>,
    pub serial: Option<u16>,
    pub frames: u64,
    /// Frames lost to bad checksums or cut short, over every connection.
    pub dropped: u64,
    pub skipped_bytes: u64,
    /// Frames per second over the last second.
    pub rate_hz: f32,
    pub inputs: Inputs,
    /// Why the tape is not delivering (port gone, no calibration, …).
    pub problem: Option<TapeProblem>,
    /// Whether its reader thread runs at a raised priority (`Err`: why not; see
    /// [`crate::reader::raise_thread_priority`]); `None` until the thread has tried.
    pub priority: Option<Result<Raised, String>>,
    earlier_connections: DecodeStats,
    this_connection: DecodeStats,
    window: Option<(Instant, u64)>,
}

impl TapeStatus {
    pub(super) fn decoded(&mut self, stats: DecodeStats) {
        self.this_connection = stats;
        self.dropped = self.earlier_connections.dropped_frames + stats.dropped_frames;
        self.skipped_bytes = self.earlier_connections.skipped_bytes + stats.skipped_bytes;
    }

    pub(super) fn connected_on(&mut self, path: PathBuf) {
        let done = self.this_connection;
        self.earlier_connections.dropped_frames += done.dropped_frames;
        self.earlier_connections.skipped_bytes += done.skipped_bytes;
        self.this_connection = DecodeStats::default();
        self.connected = true;
        self.problem = None;
        self.path = Some(path);
    }

    pub(super) fn disconnected(&mut self, reason: PortProblem) {
        self.connected = false;
        self.rate_hz = 0.0;
        self.window = None;
        self.problem = Some(TapeProblem::Port(reason));
    }

    pub(super) fn count_rate(&mut self, now: Instant) {
        match self.window {
            None => self.window = Some((now, self.frames)),
            Some((since, frames)) => {
                let elapsed = now.duration_since(since);
                if elapsed >= Duration::from_secs(1) {
                    self.rate_hz = (self.frames - frames) as f32 / elapsed.as_secs_f32();
                    self.window = Some((now, self.frames));
                }
            }
        }
    }
}

/// Every tape's status, by [`BodyPart::index`].
#[derive(Resource, Clone, Debug, Default)]
pub struct TapeStatuses(pub [TapeStatus; BodyPart::ALL.len()]);

impl TapeStatuses {
    pub fn get(&self, part: BodyPart) -> &TapeStatus {
        &self.0[part.index()]
    }

    pub fn connected(&self) -> usize {
        self.0.iter().filter(|s| s.connected).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What the status line and the Suit panel show, word for word.
    #[test]
    fn every_problem_reads_as_before() {
        let cases = [
            (
                TapeProblem::Port(PortProblem::CannotOpen {
                    path: "/dev/ttyUSB3".into(),
                    error: "Permission denied".into(),
                }),
                "cannot open /dev/ttyUSB3: Permission denied",
            ),
            (
                TapeProblem::Port(PortProblem::Lost {
                    path: "/dev/ttyUSB3".into(),
                    error: "broken pipe".into(),
                }),
                "/dev/ttyUSB3 lost: broken pipe",
            ),
            (
                TapeProblem::NoCalibrationDir { serial: 5001 },
                "no calibration directory for tape 5001",
            ),
            (
                TapeProblem::from(CalibrationError::Layout {
                    path: "/cal/tape-5001.toml".into(),
                    part: BodyPart::LeftArm,
                    serial: 5001,
                    regions: 8,
                    needed: 16,
                }),
                "calibration file /cal/tape-5001.toml does not fit the left-arm tape (serial \
                 5001): it has 8 regions, the left-arm tape's layout reads 16",
            ),
            (
                TapeProblem::from(CalibrationError::SensorCount {
                    serial: 5001,
                    sensors: 16,
                    calibrated: 32,
                }),
                "tape 5001 sends 16 sensors but its calibration covers 32",
            ),
        ];
        for (problem, text) in cases {
            assert_eq!(problem.to_string(), text, "{problem:?}");
        }
    }
}
