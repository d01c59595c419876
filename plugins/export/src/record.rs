//! Recording joint data from the running pipeline: [`ExportPlugin`] appends the latest
//! `BodyPose` to every open writer once per sample period, after the suit's solve. The
//! period is kept on the data clock (frame arrival times), so replaying a raw take
//! through the same pipeline gives the same samples as the live session.
//!
//! Time stamps are on the same clock: a sample's time is when its newest frame arrived,
//! less when the recording's first sample's did ([`SampleClock::time_ms`], which the
//! output server's lines use too). A gap in the data (a dropped stretch, the pause
//! between the segments of an appended take) is a gap in the time stamps.
//!
//! One file failing (a full disk, a C3D past its frame limit) does not stop the others:
//! it is finished at once (so what it did write stays readable) and set aside with its
//! error, the rest are written and completed, and [`JointRecording::finish`] reports
//! every failure ([`ExportFailure`]: the file, the stage, the error).
//!
//! What completing the files came to is told as [`ExportNotice`]s, for the app to show
//! (the capture prints them).

use crate::failure::{ExportFailure, ExportStage};
use crate::writer::PoseWriter;
use bevy_app::{App, AppExit, Last, Plugin, PreUpdate};
use bevy_ecs::prelude::*;
use shapewrap::{BodyPose, SuitSystems, TapeReadings};
use std::fmt;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// What recording joint data came to, when the app stopped.
#[derive(Message, Clone, Debug, PartialEq)]
pub enum ExportNotice {
    /// A file completed with this many samples.
    Recorded { samples: u64, path: PathBuf },
    /// A file failed (or could not be finished): which, where, and why.
    Failed(ExportFailure),
}

impl fmt::Display for ExportNotice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ExportNotice::Recorded { samples, path } => {
                write!(f, "recorded {samples} samples to {}", path.display())
            }
            ExportNotice::Failed(failure) => failure.fmt(f),
        }
    }
}

/// The recording's systems: appending samples after the solve, and completing the
/// files at exit (whose [`ExportNotice`]s come after it).
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ExportSystems {
    Record,
    Finish,
}

/// One joint-data file: its writer until it fails, and why it failed.
struct RecordedFile {
    writer: Option<Box<dyn PoseWriter + Send + Sync>>,
    path: PathBuf,
    failure: Option<ExportFailure>,
}

/// The joint-data files being written, and whether recording is on.
#[derive(Resource, Default)]
pub struct JointRecording {
    files: Vec<RecordedFile>,
    period: Duration,
    /// While recording: when samples are due.
    recording: Option<SampleClock>,
    samples: u64,
}

/// What completing the files came to.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Finished {
    /// The files written whole.
    pub complete: Vec<PathBuf>,
    /// Each file that failed, and why.
    pub failures: Vec<ExportFailure>,
}

/// One sample per period on the data clock (frame arrival times), whatever the update
/// rate: the grid starts at the first pose; a sample late on the grid (frames jitter
/// around it) is made up at the next update; after a gap of more than a period (no
/// data) the grid starts again.
#[derive(Clone, Debug)]
pub struct SampleClock {
    period: Duration,
    next: Option<Instant>,
    /// The first sample's data-clock time: time stamps count from it.
    origin: Option<Instant>,
}

impl SampleClock {
    pub fn new(rate_hz: f64) -> Self {
        Self::with_period(Duration::from_secs_f64(1.0 / rate_hz.max(1.0)))
    }

    pub fn with_period(period: Duration) -> Self {
        SampleClock {
            period,
            next: None,
            origin: None,
        }
    }

    /// Whether a sample is due at `now` (moving the grid on if so).
    pub fn due(&mut self, now: Instant) -> bool {
        self.origin.get_or_insert(now);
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

    /// When the first sample was due, on the data clock.
    pub fn origin(&self) -> Option<Instant> {
        self.origin
    }

    /// The time stamp of a sample whose newest frame arrived at `at`: milliseconds on
    /// the data clock since the first sample (0 before any). The one definition of the
    /// files' and the output server's time stamps.
    pub fn time_ms(&self, at: Instant) -> f64 {
        self.origin
            .map_or(Duration::ZERO, |origin| {
                at.saturating_duration_since(origin)
            })
            .as_secs_f64()
            * 1000.0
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
        self.files.push(RecordedFile {
            writer: Some(writer),
            path,
            failure: None,
        });
    }

    /// A file that could not be opened: the others are written, and
    /// [`finish`](Self::finish) reports this one with them.
    pub fn add_failed(&mut self, failure: ExportFailure) {
        self.files.push(RecordedFile {
            writer: None,
            path: failure.path.clone(),
            failure: Some(failure),
        });
    }

    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    pub fn start(&mut self) {
        self.recording = Some(SampleClock::with_period(self.period));
    }

    pub fn is_recording(&self) -> bool {
        self.recording.is_some()
    }

    /// Samples written so far (to the files that have not failed).
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The files that failed so far, and why.
    pub fn failures(&self) -> impl Iterator<Item = &ExportFailure> {
        self.files.iter().filter_map(|f| f.failure.as_ref())
    }

    /// Appends one sample at `time_ms` to every file still being written; a file whose
    /// write fails is set aside with its error, the others go on.
    pub fn write(&mut self, pose: &BodyPose, time_ms: f64) {
        let mut written = false;
        for file in &mut self.files {
            let Some(writer) = &mut file.writer else {
                continue;
            };
            match writer.write_pose(pose, time_ms) {
                Ok(()) => written = true,
                Err(e) => {
                    // what it did write stays readable: a BVH or C3D gets its frame count
                    let finished = match file.writer.take() {
                        Some(mut writer) => writer.finish().map_err(|e| e.to_string()),
                        None => Ok(()),
                    };
                    file.failure = Some(ExportFailure {
                        path: file.path.clone(),
                        stage: ExportStage::Write {
                            after_samples: self.samples,
                            finished,
                        },
                        why: e.to_string(),
                    });
                }
            }
        }
        if written {
            self.samples += 1;
        }
    }

    /// Stops and completes every file that has not failed (frame counts, buffers);
    /// reports the complete ones and every failure.
    pub fn finish(&mut self) -> Finished {
        self.recording = None;
        let mut finished = Finished::default();
        for file in self.files.drain(..) {
            let RecordedFile {
                writer,
                path,
                failure,
            } = file;
            if let Some(failure) = failure {
                finished.failures.push(failure);
                continue;
            }
            let Some(mut writer) = writer else { continue };
            match writer.finish() {
                Ok(()) => finished.complete.push(path),
                Err(e) => finished.failures.push(ExportFailure {
                    path,
                    stage: ExportStage::Finish,
                    why: e.to_string(),
                }),
            }
        }
        finished
    }

    fn record(&mut self, pose: &BodyPose, now: Instant) {
        let Some(clock) = &mut self.recording else {
            return;
        };
        if !clock.due(now) {
            return;
        }
        let time_ms = clock.time_ms(now);
        self.write(pose, time_ms);
    }
}

/// Appends the solved pose to the [`JointRecording`]'s writers.
pub struct ExportPlugin;

impl Plugin for ExportPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<JointRecording>()
            .add_message::<ExportNotice>()
            .add_systems(
                PreUpdate,
                record_joint_data
                    .in_set(ExportSystems::Record)
                    .after(SuitSystems::Solve),
            )
            .add_systems(Last, finish_on_exit.in_set(ExportSystems::Finish));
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
/// count, every file its buffer written out. Every failure is told, not only the first.
fn finish_on_exit(
    mut exits: MessageReader<AppExit>,
    mut recording: ResMut<JointRecording>,
    mut notices: MessageWriter<ExportNotice>,
) {
    if exits.read().next().is_none() || recording.is_empty() {
        return;
    }
    let samples = recording.samples();
    let finished = recording.finish();
    notices.write_batch(
        finished
            .complete
            .into_iter()
            .map(|path| ExportNotice::Recorded { samples, path }),
    );
    notices.write_batch(finished.failures.into_iter().map(ExportNotice::Failed));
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
    fn the_files_completed_at_exit_are_told_as_notices() {
        let mut app = App::new();
        app.insert_resource(BodyPose::homing(&shapewrap::BodyModel::default()))
            .init_resource::<TapeReadings>()
            .add_plugins(ExportPlugin);
        let mut recording = JointRecording::new(100.0);
        recording.add(Box::new(Counter(Arc::default())), "a.txt".into());
        let denied = ExportFailure {
            path: "/readonly/b.bvh".into(),
            stage: ExportStage::Create,
            why: "Permission denied".into(),
        };
        recording.add_failed(denied.clone());
        app.insert_resource(recording);
        app.update();
        let told = |app: &mut App| -> Vec<ExportNotice> {
            app.world_mut()
                .resource_mut::<Messages<ExportNotice>>()
                .drain()
                .collect()
        };
        assert!(told(&mut app).is_empty(), "nothing before the exit");
        app.world_mut().write_message(AppExit::Success);
        app.update();
        let notices = told(&mut app);
        assert_eq!(
            notices,
            [
                ExportNotice::Recorded {
                    samples: 0,
                    path: "a.txt".into()
                },
                ExportNotice::Failed(denied),
            ]
        );
        // the words printed before notices were
        assert_eq!(notices[0].to_string(), "recorded 0 samples to a.txt");
        assert_eq!(
            notices[1].to_string(),
            "cannot create /readonly/b.bvh: Permission denied"
        );
    }

    #[test]
    fn samples_follow_the_data_clock() {
        let count = Arc::new(AtomicU64::new(0));
        let mut recording = JointRecording::new(100.0);
        recording.add(Box::new(Counter(count.clone())), "count".into());
        recording.start();
        let pose = BodyPose::homing(&shapewrap::BodyModel::default());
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

    /// Keeps each sample's time stamp; fails its `fail_at`th write, or its finish.
    #[derive(Default)]
    struct Log {
        times: Arc<std::sync::Mutex<Vec<f64>>>,
        fail_at: Option<usize>,
        fail_finish: bool,
        finished: Arc<std::sync::atomic::AtomicBool>,
    }

    impl PoseWriter for Log {
        fn write_pose(&mut self, _: &BodyPose, time_ms: f64) -> std::io::Result<()> {
            let mut times = self.times.lock().unwrap();
            if Some(times.len()) == self.fail_at {
                return Err(std::io::Error::other("no space left on the test's device"));
            }
            times.push(time_ms);
            Ok(())
        }
        fn finish(&mut self) -> std::io::Result<()> {
            self.finished.store(true, Ordering::Relaxed);
            if self.fail_finish {
                return Err(std::io::Error::other("the test's device went away"));
            }
            Ok(())
        }
    }

    #[test]
    fn time_stamps_are_the_data_clock_since_the_first_sample_gaps_included() {
        let log = Log::default();
        let times = log.times.clone();
        let mut recording = JointRecording::new(100.0);
        recording.add(Box::new(log), "log".into());
        recording.start();
        let pose = BodyPose::homing(&shapewrap::BodyModel::default());
        let base = Instant::now() + Duration::from_secs(5);
        let at = |ms: f64| base + Duration::from_secs_f64(ms / 1000.0);
        // 50 frames, then nothing for 2 s (a dropped stretch, or the pause between
        // two appended segments), then 50 more
        for k in 0..50 {
            recording.record(&pose, at(10.0 * k as f64));
        }
        for k in 0..50 {
            recording.record(&pose, at(2490.0 + 10.0 * k as f64));
        }
        let times = times.lock().unwrap().clone();
        assert_eq!(times.len(), 100);
        assert_eq!(times[0], 0.0, "from the first sample");
        let steps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        for (k, step) in steps.iter().enumerate() {
            let want = if k == 49 { 2000.0 } else { 10.0 };
            assert!((step - want).abs() < 1e-6, "step {k}: {step} ms");
        }
        assert!((times[99] - 2980.0).abs() < 1e-6);
    }

    #[test]
    fn a_failing_file_leaves_the_others_written_and_every_failure_is_reported() {
        let count = Arc::new(AtomicU64::new(0));
        let mut recording = JointRecording::new(100.0);
        let failing = Log {
            fail_at: Some(5),
            ..Log::default()
        };
        let failing_finished = failing.finished.clone();
        recording.add(Box::new(failing), "/full/a.bvh".into());
        recording.add(Box::new(Counter(count.clone())), "b.txt".into());
        recording.add(
            Box::new(Log {
                fail_finish: true,
                ..Log::default()
            }),
            "/gone/c.c3d".into(),
        );
        recording.add_failed(ExportFailure {
            path: "/readonly/d.txt".into(),
            stage: ExportStage::Create,
            why: "Permission denied".into(),
        });
        recording.start();
        let pose = BodyPose::homing(&shapewrap::BodyModel::default());
        let base = Instant::now();
        for k in 0..20 {
            recording.record(&pose, base + Duration::from_millis(10 * k));
        }
        assert_eq!(count.load(Ordering::Relaxed), 20, "the others go on");
        assert_eq!(recording.samples(), 20);
        let failures: Vec<&ExportFailure> = recording.failures().collect();
        assert_eq!(failures.len(), 2, "{failures:?}");
        // the file that failed is finished at once, so its five samples stay readable
        // (a BVH's or C3D's frame count written), not left with a header saying 0
        assert!(failing_finished.load(Ordering::Relaxed));
        let finished = recording.finish();
        assert_eq!(finished.complete, [PathBuf::from("b.txt")]);
        let failure = |path: &str, stage, why: &str| ExportFailure {
            path: path.into(),
            stage,
            why: why.into(),
        };
        assert_eq!(
            finished.failures,
            [
                failure(
                    "/full/a.bvh",
                    ExportStage::Write {
                        after_samples: 5,
                        finished: Ok(())
                    },
                    "no space left on the test's device"
                ),
                failure(
                    "/gone/c.c3d",
                    ExportStage::Finish,
                    "the test's device went away"
                ),
                failure("/readonly/d.txt", ExportStage::Create, "Permission denied"),
            ]
        );
        // the line people read, as before failures were data
        assert_eq!(
            finished.failures[0].to_string(),
            "cannot write /full/a.bvh (after 5 samples): no space left on the test's \
             device; the samples before it are complete in the file"
        );
    }
}
