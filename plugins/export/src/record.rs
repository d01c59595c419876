//! Recording joint data from the running pipeline: [`ExportPlugin`] appends the latest
//! `BodyPose` to every open writer once per sample period, after the suit's solve. The
//! period is kept on the data clock (frame arrival times), so replaying a raw take
//! through the same pipeline gives the same samples as the live session.

use crate::PoseWriter;
use bevy_app::{App, AppExit, Last, Plugin, PreUpdate};
use bevy_ecs::prelude::*;
use shapewrap::{BodyPose, SuitSystems, TapeReadings};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The joint-data files being written, and whether recording is on.
#[derive(Resource, Default)]
pub struct JointRecording {
    writers: Vec<(Box<dyn PoseWriter + Send + Sync>, PathBuf)>,
    period: Duration,
    /// While recording: when samples are due.
    recording: Option<SampleClock>,
    samples: u64,
    problem: Option<String>,
}

/// One sample per period on the data clock (frame arrival times), whatever the update
/// rate: the grid starts at the first pose; a sample late on the grid (frames jitter
/// around it) is made up at the next update; after a gap of more than a period (no
/// data) the grid starts again.
#[derive(Clone, Debug)]
pub struct SampleClock {
    period: Duration,
    next: Option<Instant>,
}

impl SampleClock {
    pub fn new(rate_hz: f64) -> Self {
        Self::with_period(Duration::from_secs_f64(1.0 / rate_hz.max(1.0)))
    }

    pub fn with_period(period: Duration) -> Self {
        SampleClock { period, next: None }
    }

    /// Whether a sample is due at `now` (moving the grid on if so).
    pub fn due(&mut self, now: Instant) -> bool {
        let next = self.next.get_or_insert(now);
        if now < *next {
            return false;
        }
        *next += self.period;
        if *next + self.period < now {
            *next = now + self.period;
        }
        true
    }
}

impl JointRecording {
    /// Files written at `rate_hz` samples a second once recording starts.
    pub fn new(rate_hz: f64) -> Self {
        JointRecording {
            period: Duration::from_secs_f64(1.0 / rate_hz.max(1.0)),
            ..Self::default()
        }
    }

    pub fn add(&mut self, writer: Box<dyn PoseWriter + Send + Sync>, path: PathBuf) {
        self.writers.push((writer, path));
    }

    pub fn is_empty(&self) -> bool {
        self.writers.is_empty()
    }

    pub fn start(&mut self) {
        self.recording = Some(SampleClock::with_period(self.period));
    }

    pub fn is_recording(&self) -> bool {
        self.recording.is_some()
    }

    /// Samples written so far.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Why recording stopped, if a write failed.
    pub fn problem(&self) -> Option<&str> {
        self.problem.as_deref()
    }

    /// Stops and completes every file (frame counts, buffers).
    pub fn finish(&mut self) -> Result<Vec<PathBuf>, String> {
        self.recording = None;
        let mut done = Vec::new();
        for (mut writer, path) in self.writers.drain(..) {
            writer
                .finish()
                .map_err(|e| format!("cannot finish {}: {e}", path.display()))?;
            done.push(path);
        }
        Ok(done)
    }

    fn record(&mut self, pose: &BodyPose, now: Instant) {
        let Some(clock) = &mut self.recording else {
            return;
        };
        if !clock.due(now) {
            return;
        }
        let time_ms = self.samples as f64 * self.period.as_secs_f64() * 1000.0;
        for (writer, path) in &mut self.writers {
            if let Err(e) = writer.write_pose(pose, time_ms) {
                self.problem = Some(format!("stopped recording: {}: {e}", path.display()));
                self.recording = None;
                return;
            }
        }
        self.samples += 1;
    }
}

/// Appends the solved pose to the [`JointRecording`]'s writers.
pub struct ExportPlugin;

impl Plugin for ExportPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<JointRecording>()
            .add_systems(PreUpdate, record_joint_data.after(SuitSystems::Solve))
            .add_systems(Last, finish_on_exit);
    }
}

/// Samples on the data clock (when the newest frame arrived) rather than the wall clock,
/// so that a replayed take samples the same poses as the live session did.
fn record_joint_data(
    pose: Res<BodyPose>,
    readings: Res<TapeReadings>,
    mut recording: ResMut<JointRecording>,
) {
    if let Some(arrival) = readings.newest_arrival().filter(|_| pose.sequence > 0) {
        recording.record(&pose, arrival);
    }
}

/// Completes the files when the app is asked to stop: a BVH or C3D file needs its frame
/// count, every file its buffer written out.
fn finish_on_exit(mut exits: MessageReader<AppExit>, mut recording: ResMut<JointRecording>) {
    if exits.read().next().is_none() || recording.is_empty() {
        return;
    }
    if let Some(problem) = recording.problem() {
        eprintln!("{problem}");
    }
    let samples = recording.samples();
    match recording.finish() {
        Ok(paths) => {
            for path in paths {
                println!("recorded {samples} samples to {}", path.display());
            }
        }
        Err(e) => eprintln!("{e}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::Arc;

    struct Counter(Arc<AtomicU64>);

    impl PoseWriter for Counter {
        fn write_pose(&mut self, _: &BodyPose, _: f64) -> std::io::Result<()> {
            self.0.fetch_add(1, Ordering::Relaxed);
            Ok(())
        }
        fn finish(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn samples_follow_the_data_clock() {
        let count = Arc::new(AtomicU64::new(0));
        let mut recording = JointRecording::new(100.0);
        recording.add(Box::new(Counter(count.clone())), "count".into());
        recording.start();
        let pose = BodyPose::default();
        let base = Instant::now();
        let at = |ms: f64| base + Duration::from_secs_f64(ms / 1000.0);
        // frames every 10 ms, jittering by up to 3 ms around the grid: one sample each
        // (a frame early on the grid is made up by the next: one may be owed at the end)
        for k in 0..1000 {
            let jitter = [0.0, 3.0, -3.0, 2.5, -2.5][k % 5];
            recording.record(&pose, at(10.0 * k as f64 + jitter));
        }
        let after_jitter = count.load(Ordering::Relaxed);
        assert!((999..=1000).contains(&after_jitter), "{after_jitter}");
        // updates twice a period: one sample a period (and the one owed)
        for k in 0..200 {
            recording.record(&pose, at(10_000.0 + 5.0 * k as f64));
        }
        assert_eq!(count.load(Ordering::Relaxed), 1100);
        // after a second without data the grid starts again, with no burst of samples
        for k in 0..10 {
            recording.record(&pose, at(12_000.0 + 10.0 * k as f64));
        }
        assert_eq!(count.load(Ordering::Relaxed), 1110);
        assert_eq!(recording.samples(), 1110);
    }
}
