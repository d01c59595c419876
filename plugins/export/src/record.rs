//! Recording joint data from the running pipeline: [`ExportPlugin`] appends the latest
//! `BodyPose` to every open writer once per sample period, after the suit's solve. The
//! same writers serve offline export; live recording follows the wall clock, so for
//! takes that matter record raw data and make joint data from it afterwards.

use crate::PoseWriter;
use bevy_app::{App, AppExit, Last, Plugin, PreUpdate};
use bevy_ecs::prelude::*;
use shapewrap::{BodyPose, SuitSystems};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The joint-data files being written, and whether recording is on.
#[derive(Resource, Default)]
pub struct JointRecording {
    writers: Vec<(Box<dyn PoseWriter + Send + Sync>, PathBuf)>,
    period: Duration,
    recording: Option<Recording>,
    samples: u64,
    problem: Option<String>,
}

struct Recording {
    next: Instant,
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
        self.recording = Some(Recording {
            next: Instant::now(),
        });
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
        let Some(recording) = &mut self.recording else {
            return;
        };
        if now < recording.next {
            return;
        }
        // one sample per period, on the period's grid, whatever the update rate
        let time_ms = self.samples as f64 * self.period.as_secs_f64() * 1000.0;
        recording.next += self.period;
        if recording.next < now {
            recording.next = now + self.period;
        }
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

fn record_joint_data(pose: Res<BodyPose>, mut recording: ResMut<JointRecording>) {
    if pose.sequence > 0 {
        recording.record(&pose, Instant::now());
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
