//! Recording raw data: every frame the pipeline takes in goes to its tape's `.rsd` file,
//! tagged with the tick (pipeline update) that took it in.
//!
//! A frame goes in only if it is the tape's whose calibration is copied into the take
//! ([`Expected`]): its serial, and its sensor count (that of the homing counts when homing
//! was captured, else at least the sensors the calibration covers, the first such frame
//! fixing it). The file's header is written from that tape, not from whatever frame came
//! first, so a foreign first frame (after a reconnect, or junk the decoder took for a
//! frame) is skipped and counted like any other, and the take opens. A tape with no
//! calibration is not recorded (a take is solved with the copies in it).

use crate::notice::RecordProblem;
use crate::rsd::{RsdError, RsdHeader, RsdWriter};
use crate::take::{create_take, rsd_path, HomingCounts, TakeError, TakeMeta};
use shapewrap::reader::ReceivedFrame;
use shapewrap::{BodyModel, BodyPart, Calibrations, TapeCalibration, TapeReadings};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

const PARTS: usize = BodyPart::ALL.len();
/// How often the files are forced onto the disk (against power loss).
const SYNC_EVERY: Duration = Duration::from_secs(1);

/// The frames a tape's file takes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Expected {
    /// The tape `serial`, with exactly `sensors` sensors (`exact`), or at least that many
    /// (the first frame recorded fixes the count; the file's header holds it after).
    Tape {
        serial: u16,
        sensors: usize,
        exact: bool,
    },
    /// No calibration for the part: nothing is recorded (the take could not be opened).
    Uncalibrated,
    /// An appended take's tape with no file yet: a tape whose calibration copy the take
    /// holds (`tape-<serial>.toml`, fitting the part).
    InTake,
}

/// A raw recording in progress.
pub struct RawRecorder {
    dir: PathBuf,
    /// Host time stamps count from here.
    reference: Instant,
    started_unix_ns: u64,
    rate_hz: f64,
    tick: u32,
    writers: [Option<RsdWriter>; PARTS],
    /// Tapes whose file failed: the reason; their frames are no longer recorded.
    failed: [Option<RecordProblem>; PARTS],
    /// What each tape's file takes.
    expected: [Expected; PARTS],
    /// Frames of another tape (serial or sensor count) skipped, per tape.
    foreign: [u64; PARTS],
    /// The first foreign frame (or an uncalibrated tape) was told of, per tape.
    told: [bool; PARTS],
    /// Problems met before the first [`RawRecorder::record`] (priming), told by it.
    pending: Vec<RecordProblem>,
    frames: u64,
    last_sync: Instant,
    /// Files were created since the folder was last forced to disk.
    new_files: bool,
    /// The last tick was used: nothing more is recorded.
    out_of_ticks: bool,
}

/// Where a recording's clocks start: what a new take and an appended one differ in.
struct Start {
    /// Host time stamps count from here.
    reference: Instant,
    started_unix_ns: u64,
    rate_hz: f64,
    /// The first record's tick.
    tick: u32,
}

impl RawRecorder {
    fn new(
        dir: &Path,
        start: Start,
        writers: [Option<RsdWriter>; PARTS],
        expected: [Expected; PARTS],
        now: Instant,
    ) -> Self {
        RawRecorder {
            dir: dir.to_path_buf(),
            reference: start.reference,
            started_unix_ns: start.started_unix_ns,
            rate_hz: start.rate_hz,
            tick: start.tick,
            writers,
            failed: Default::default(),
            expected,
            foreign: [0; PARTS],
            told: [false; PARTS],
            pending: Vec::new(),
            frames: 0,
            last_sync: now,
            new_files: false,
            out_of_ticks: false,
        }
    }

    /// Creates the take folder and records, as frame 0, each tape's latest frame.
    pub fn start(
        dir: &Path,
        rate_hz: f64,
        model: &BodyModel,
        homing: &shapewrap::HomingCounts,
        calibrations: &Calibrations,
        readings: &TapeReadings,
    ) -> Result<Self, TakeError> {
        let now = Instant::now();
        // from the earliest frame about to be recorded, so no time stamp is negative
        let reference = readings
            .latest
            .iter()
            .flatten()
            .map(|f| f.received)
            .fold(now, Instant::min);
        let since_epoch = SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .unwrap_or_default()
            .saturating_sub(now.duration_since(reference));
        let meta = TakeMeta {
            name: dir
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            started_unix_ns: since_epoch.as_nanos() as u64,
            rate_hz,
            interval: model.interval_override(),
            subject: model.subject().clone(),
            homing: homing
                .0
                .iter()
                .flat_map(|all| BodyPart::ALL.iter().zip(all))
                .filter_map(|(part, counts)| {
                    counts.as_ref().map(|counts| HomingCounts {
                        part: part.name().into(),
                        counts: counts.clone(),
                    })
                })
                .collect(),
        };
        let present: Vec<_> = calibrations.0.iter().flatten().collect();
        create_take(dir, &meta, &present)?;
        let expected = std::array::from_fn(|i| match &calibrations.0[i] {
            None => Expected::Uncalibrated,
            Some(calibration) => {
                let homed = homing.0.as_ref().and_then(|all| all[i].as_ref());
                Expected::Tape {
                    serial: calibration.serial,
                    sensors: homed.map_or(calibration.sensors(), Vec::len),
                    exact: homed.is_some(),
                }
            }
        });
        let start = Start {
            reference,
            started_unix_ns: meta.started_unix_ns,
            rate_hz,
            tick: 0,
        };
        RawRecorder::new(dir, start, Default::default(), expected, now).primed(readings)
    }

    /// Each tape's latest frame recorded first: the state the live solve is in.
    fn primed(mut self, readings: &TapeReadings) -> Result<Self, TakeError> {
        for frame in readings.latest.iter().flatten() {
            if let Some(problem) = self.take_in(frame)? {
                self.pending.push(problem);
            }
        }
        self.sync_new_files()?;
        Ok(self)
    }

    /// The take folder forced to disk once files were created in it (each file's
    /// header is on disk already), so that a crash leaves them in the take.
    fn sync_new_files(&mut self) -> Result<(), TakeError> {
        if self.new_files {
            shapewrap::durable::sync_dir(&self.dir).map_err(|source| TakeError::Io {
                path: self.dir.clone(),
                source,
            })?;
            self.new_files = false;
        }
        Ok(())
    }

    /// Reopens a take to add to it (triggered recording's "append"): its tapes' files
    /// continue after their last whole record, ticks and host time stamps go on from the
    /// take's, and each tape's latest frame is recorded first, as at a start.
    pub fn resume(dir: &Path, readings: &TapeReadings) -> Result<Self, TakeError> {
        let take = crate::take::Take::open(dir)?;
        let now = Instant::now();
        let unix_now = SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .unwrap_or_default();
        let since_start = unix_now.saturating_sub(Duration::from_nanos(take.meta.started_unix_ns));
        let reference = now.checked_sub(since_start).unwrap_or(now);
        let mut tick = 0;
        let mut writers: [Option<RsdWriter>; PARTS] = Default::default();
        let mut expected = [Expected::InTake; PARTS];
        for mut tape in take.tapes {
            if let Some(last) = tape.len().checked_sub(1) {
                let last = tape.read(last)?.tick;
                let Some(next) = last.checked_add(1) else {
                    return Err(TakeError::Meta {
                        path: tape.path().to_path_buf(),
                        reason: format!(
                            "its last record has tick {last}, the last a take can number: nothing can be appended"
                        ),
                    });
                };
                tick = tick.max(next);
            }
            let header = tape.header();
            let part = header.part;
            expected[part.index()] = Expected::Tape {
                serial: header.serial,
                sensors: header.sensors.into(),
                exact: true,
            };
            drop(tape);
            writers[part.index()] = Some(RsdWriter::append_to(&rsd_path(dir, part))?);
        }
        let start = Start {
            reference,
            started_unix_ns: take.meta.started_unix_ns,
            rate_hz: take.meta.rate_hz,
            tick,
        };
        RawRecorder::new(dir, start, writers, expected, now).primed(readings)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Frames recorded so far, over all tapes.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// A tape that had no calibration when the take started (its port's latest frame was
    /// another tape's, or none) is recorded once the pipeline has loaded one for it: that
    /// calibration is copied into the take, and its tape's frames go in from then on.
    pub fn calibrated(&mut self, calibrations: &Calibrations) -> Vec<RecordProblem> {
        let mut problems = Vec::new();
        for part in BodyPart::ALL {
            let i = part.index();
            let Some(calibration) = &calibrations.0[i] else {
                continue;
            };
            if self.expected[i] != Expected::Uncalibrated {
                continue;
            }
            match calibration.write_into(&self.dir) {
                Ok(_) => {
                    self.expected[i] = Expected::Tape {
                        serial: calibration.serial,
                        sensors: calibration.sensors(),
                        exact: false,
                    };
                    self.told[i] = false;
                }
                Err(e) => {
                    let reason = RecordProblem::TapeStopped {
                        part,
                        why: e.to_string(),
                    };
                    problems.push(reason.clone());
                    self.failed[i] = Some(reason);
                    // tried once
                    self.expected[i] = Expected::InTake;
                }
            }
        }
        problems
    }

    /// Records one update's frames; returns the problems met (a tape whose file
    /// failed stops being recorded, the others go on).
    pub fn record(&mut self, frames: &[ReceivedFrame]) -> Vec<RecordProblem> {
        let mut problems = std::mem::take(&mut self.pending);
        // ticks are u32 (at 1,000 updates a second, 50 days of them)
        let Some(tick) = self.tick.checked_add(1) else {
            if !self.out_of_ticks {
                self.out_of_ticks = true;
                problems.push(RecordProblem::OutOfTicks {
                    dir: self.dir.clone(),
                    tick: self.tick,
                });
            }
            return problems;
        };
        self.tick = tick;
        for frame in frames {
            let i = frame.part.index();
            if self.failed[i].is_some() {
                continue;
            }
            match self.take_in(frame) {
                Ok(problem) => problems.extend(problem),
                Err(e) => {
                    let reason = RecordProblem::TapeStopped {
                        part: frame.part,
                        why: e.to_string(),
                    };
                    problems.push(reason.clone());
                    self.failed[i] = Some(reason);
                }
            }
        }
        if let Err(e) = self.sync_new_files() {
            problems.push(RecordProblem::NotSynced { why: e.to_string() });
        }
        if self.last_sync.elapsed() >= SYNC_EVERY {
            self.last_sync = Instant::now();
            for writer in self.writers.iter_mut().flatten() {
                if let Err(e) = writer.sync() {
                    problems.push(RecordProblem::NotSynced { why: e.to_string() });
                }
            }
        }
        problems
    }

    /// One frame recorded, or skipped and counted if it is not its tape's (after a
    /// reconnect, or junk the decoder took for a frame; the tape's own go on): the
    /// problem to tell, the first time on a tape. An error stops the tape's recording.
    fn take_in(&mut self, frame: &ReceivedFrame) -> Result<Option<RecordProblem>, TakeError> {
        let i = frame.part.index();
        if self.expected[i] == Expected::Uncalibrated {
            return Ok((!std::mem::replace(&mut self.told[i], true)).then_some(
                RecordProblem::Uncalibrated {
                    part: frame.part,
                    serial: frame.frame.serial,
                },
            ));
        }
        match self.append(frame) {
            Err(e) if is_foreign(&e) => {
                self.foreign[i] += 1;
                Ok((!std::mem::replace(&mut self.told[i], true)).then(|| {
                    RecordProblem::ForeignFrame {
                        part: frame.part,
                        serial: frame.frame.serial,
                        why: e.to_string(),
                    }
                }))
            }
            other => other.map(|()| None),
        }
    }

    /// Whether `frame` is the tape `part`'s file is for: its (serial, sensors) if so,
    /// else a [`RsdError::WrongTape`].
    fn own_tape(&mut self, frame: &ReceivedFrame) -> Result<(u16, u16), TakeError> {
        let part = frame.part;
        let (serial, sensors) = (frame.frame.serial, frame.frame.sensor_count());
        if self.expected[part.index()] == Expected::InTake {
            if let Ok(calibration) = TapeCalibration::load_for(&self.dir, serial) {
                self.expected[part.index()] = Expected::Tape {
                    serial,
                    sensors: calibration.sensors(),
                    exact: false,
                };
            }
        }
        let (file_serial, file_sensors, fits) = match self.expected[part.index()] {
            Expected::Tape {
                serial: own,
                sensors: wanted,
                exact,
            } => (
                own,
                wanted,
                serial == own && (sensors == wanted || (!exact && sensors > wanted)),
            ),
            // no calibration in the take for this serial
            Expected::InTake => (serial, 0, false),
            Expected::Uncalibrated => unreachable!("not recorded, never appended"),
        };
        match u16::try_from(sensors) {
            Ok(sensors) if fits => Ok((serial, sensors)),
            _ => Err(TakeError::Rsd(RsdError::WrongTape {
                path: rsd_path(&self.dir, part),
                serial,
                sensors,
                file_serial,
                file_sensors: u16::try_from(file_sensors).unwrap_or(u16::MAX),
            })),
        }
    }

    fn append(&mut self, frame: &ReceivedFrame) -> Result<(), TakeError> {
        let i = frame.part.index();
        if self.writers[i].is_none() {
            // the header from the tape of the calibration, never from a foreign frame
            let (serial, sensors) = self.own_tape(frame)?;
            let header = RsdHeader {
                part: frame.part,
                serial,
                sensors,
                rate_hz: self.rate_hz,
                started_unix_ns: self.started_unix_ns,
            };
            self.writers[i] = Some(RsdWriter::create(&rsd_path(&self.dir, frame.part), header)?);
            self.new_files = true;
        }
        let host_ns = frame
            .received
            .saturating_duration_since(self.reference)
            .as_nanos() as u64;
        let writer = self.writers[i].as_mut().expect("opened above");
        writer.append(self.tick, host_ns, &frame.frame)?;
        self.frames += 1;
        Ok(())
    }

    /// Frames of another tape skipped on `part`'s line.
    pub fn foreign_frames(&self, part: BodyPart) -> u64 {
        self.foreign[part.index()]
    }

    /// Closes the files, forced onto the disk.
    pub fn finish(mut self) -> Vec<RecordProblem> {
        let foreign = self.foreign;
        let mut problems: Vec<RecordProblem> = BodyPart::ALL
            .into_iter()
            .filter(|part| foreign[part.index()] > 0)
            .map(|part| RecordProblem::ForeignSkipped {
                part,
                frames: foreign[part.index()],
            })
            .collect();
        problems.extend(self.writers.iter_mut().flatten().filter_map(|w| {
            w.sync()
                .err()
                .map(|e| RecordProblem::NotSynced { why: e.to_string() })
        }));
        problems
    }
}

/// A frame that is not the file's tape's.
fn is_foreign(error: &TakeError) -> bool {
    matches!(error, TakeError::Rsd(RsdError::WrongTape { .. }))
}
