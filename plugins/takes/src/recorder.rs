//! Recording raw data: every frame the pipeline takes in goes to its tape's `.rsd` file,
//! tagged with the tick (pipeline update) that took it in.

use crate::rsd::{RsdHeader, RsdWriter};
use crate::take::{create_take, rsd_path, HomingCounts, TakeError, TakeMeta};
use shapewrap::reader::ReceivedFrame;
use shapewrap::{BodyModel, BodyPart, Calibrations, TapeReadings};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

const PARTS: usize = BodyPart::ALL.len();
/// How often the files are forced onto the disk (against power loss).
const SYNC_EVERY: Duration = Duration::from_secs(1);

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
    failed: [Option<String>; PARTS],
    frames: u64,
    last_sync: Instant,
}

impl RawRecorder {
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
            interval: model.interval(),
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
        let recorder = RawRecorder {
            dir: dir.to_path_buf(),
            reference,
            started_unix_ns: meta.started_unix_ns,
            rate_hz,
            tick: 0,
            writers: Default::default(),
            failed: Default::default(),
            frames: 0,
            last_sync: now,
        };
        recorder.primed(readings)
    }

    /// Each tape's latest frame recorded first: the state the live solve is in.
    fn primed(mut self, readings: &TapeReadings) -> Result<Self, TakeError> {
        for frame in readings.latest.iter().flatten() {
            self.append(frame)?;
        }
        Ok(self)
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
        for mut tape in take.tapes {
            if let Some(last) = tape.len().checked_sub(1) {
                tick = tick.max(tape.read(last)?.tick + 1);
            }
            let part = tape.header().part;
            drop(tape);
            writers[part.index()] = Some(RsdWriter::append_to(&rsd_path(dir, part))?);
        }
        RawRecorder {
            dir: dir.to_path_buf(),
            reference,
            started_unix_ns: take.meta.started_unix_ns,
            rate_hz: take.meta.rate_hz,
            tick,
            writers,
            failed: Default::default(),
            frames: 0,
            last_sync: now,
        }
        .primed(readings)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Frames recorded so far, over all tapes.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Records one update's frames; returns the problems met (a tape whose file
    /// failed stops being recorded, the others go on).
    pub fn record(&mut self, frames: &[ReceivedFrame]) -> Vec<String> {
        self.tick += 1;
        let mut problems = Vec::new();
        for frame in frames {
            let i = frame.part.index();
            if self.failed[i].is_some() {
                continue;
            }
            if let Err(e) = self.append(frame) {
                let reason = format!("{}: raw recording stopped: {e}", frame.part);
                problems.push(reason.clone());
                self.failed[i] = Some(reason);
            }
        }
        if self.last_sync.elapsed() >= SYNC_EVERY {
            self.last_sync = Instant::now();
            for writer in self.writers.iter_mut().flatten() {
                if let Err(e) = writer.sync() {
                    problems.push(e.to_string());
                }
            }
        }
        problems
    }

    fn append(&mut self, frame: &ReceivedFrame) -> Result<(), TakeError> {
        let i = frame.part.index();
        if self.writers[i].is_none() {
            let header = RsdHeader {
                part: frame.part,
                serial: frame.frame.serial,
                sensors: frame.frame.sensor_count() as u16,
                rate_hz: self.rate_hz,
                started_unix_ns: self.started_unix_ns,
            };
            self.writers[i] = Some(RsdWriter::create(&rsd_path(&self.dir, frame.part), header)?);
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

    /// Closes the files, forced onto the disk.
    pub fn finish(mut self) -> Vec<String> {
        self.writers
            .iter_mut()
            .flatten()
            .filter_map(|w| w.sync().err().map(|e| e.to_string()))
            .collect()
    }
}
