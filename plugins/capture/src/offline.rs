//! Offline export ("record joint data"): of a raw take, replayed through the same
//! pipeline as live capture one frame per update, or of a simulated motion, sampled at
//! the suit's rate through the same counts, calibration and solve; on this thread, or
//! on one of its own beside a running capture. The replay is the capture's own plugins
//! ([`CapturePlugins::pipeline`]); the files themselves are [`crate::joint_files`]'.

use crate::group::CapturePlugins;
use crate::joint_files::finish;
use anyhow::{bail, Result};
use bevy::prelude::*;
use indicatif::{ProgressBar, ProgressStyle};
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyModel, BodyPart, BodyPose, Subject};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;
use stream::StreamPlugin;
use takes::{Take, TakeCommand, TakeNotice, Takes};

pub use crate::joint_files::{AutoExport, FilesError, JointFiles, OpenWriter};

/// What to export and where.
#[derive(Clone, Debug)]
pub struct SimExport {
    pub motion: Motion,
    pub seconds: f64,
    pub rate_hz: f64,
    pub parts: Vec<BodyPart>,
    pub subject: Subject,
    pub seed: u64,
    pub files: JointFiles,
    /// Also the simulator's true joints, in the Global Position and Orientation layout
    /// (`--truth FILE`), for any tool to compare the solve with.
    pub truth: Option<PathBuf>,
}

/// Writes every requested file; returns the number of samples.
pub fn export_simulated(job: &SimExport) -> Result<u64> {
    let performer = SimPerformer::new(job.subject.clone(), job.seed);
    // through the tapes' counts and calibration, as live capture sees them
    let decode = |motion: Motion, t: f32| -> Vec<Option<Vec<_>>> {
        let counts = performer.all_counts(motion, t);
        BodyPart::ALL
            .iter()
            .zip(&counts)
            .map(|(part, counts)| {
                job.parts.contains(part).then(|| {
                    performer
                        .calibration(*part)
                        .angles(counts)
                        .expect("the simulator's own calibration fits")
                })
            })
            .collect()
    };
    // each tape's layout from its files, homing from the tapes' counts, as a session
    // starts
    let mut model = performer.model().clone();
    let homing = decode(Motion::Homing, 0.0);
    model.capture_homing(&std::array::from_fn(|i| homing[i].as_deref()));
    let mut recording = job.files.recording(&model, &job.parts, job.rate_hz)?;
    let mut truth = match &job.truth {
        Some(path) => {
            let files = JointFiles {
                files: [(export::Format::Gpo, path.clone())].into(),
                ..job.files.clone()
            };
            Some(files.open_recording(&model, &job.parts, job.rate_hz)?)
        }
        None => None,
    };

    let samples = (job.seconds * job.rate_hz).round().max(0.0) as u64;
    let progress = ProgressBar::new(samples);
    progress.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} samples, {eta} left")
            .expect("a valid template"),
    );
    let mut pose = BodyPose::homing(&model);
    for k in 0..samples {
        let t = k as f64 / job.rate_hz;
        let sample = decode(job.motion, t as f32);
        model.solve(&std::array::from_fn(|i| sample[i].as_deref()), &mut pose);
        // a file that fails is set aside; the others are written to the end
        recording.write(&pose, t * 1000.0);
        if let Some(truth) = &mut truth {
            let mut true_pose = performer.truth(job.motion, t as f32);
            // every joint is known: the tapes' presence is the solve's
            true_pose.present = pose.present;
            truth.write(&true_pose, t * 1000.0);
        }
        if k % 256 == 0 {
            progress.set_position(k);
        }
    }
    progress.finish_and_clear();
    finish(&mut recording)?;
    if let Some(truth) = &mut truth {
        finish(truth)?;
    }
    Ok(samples)
}

/// A raw take to make joint data from.
#[derive(Clone, Debug)]
pub struct TakeExport {
    pub take: PathBuf,
    pub files: JointFiles,
    /// Stop at this point of the take.
    pub until: Option<Duration>,
    /// No progress bar or notices (an export running beside a live session).
    pub quiet: bool,
}

/// Records joint data from `take` into `files` on a thread of its own, beside a running
/// capture (no progress bar, no notices); the thread returns the number of samples.
pub fn export_in_background(
    take: &Path,
    files: JointFiles,
) -> std::thread::JoinHandle<Result<u64>> {
    let take = take.to_path_buf();
    std::thread::spawn(move || export_quietly(&take, files))
}

/// Records joint data from `take` into `files` on this thread, whole (no progress bar,
/// no notices, no stopping it): what the export queue does with each closed take.
pub fn export_quietly(take: &Path, files: JointFiles) -> Result<u64> {
    let job = TakeExport {
        take: take.to_path_buf(),
        files,
        until: None,
        quiet: true,
    };
    export_take(&job, &AtomicBool::new(false))
}

/// How far an export beside the studio has got, and the flag that stops it part-way
/// (the manual's "Stop Recording"), its files completed with the joint data so far.
#[derive(Debug, Default)]
pub struct ExportProgress {
    pub stop: AtomicBool,
    /// Frames of the take replayed so far (see `takes::player`), of `frames`: `frames`
    /// when it has replayed them all.
    pub done: AtomicUsize,
    pub frames: AtomicUsize,
}

/// A take's joint data being recorded on a thread of its own.
pub struct RunningExport {
    pub progress: Arc<ExportProgress>,
    thread: std::thread::JoinHandle<Result<u64>>,
}

impl RunningExport {
    /// Stops at the next raw frame; the files are completed.
    pub fn stop(&self) {
        self.progress.stop.store(true, Ordering::Relaxed);
    }

    pub fn is_finished(&self) -> bool {
        self.thread.is_finished()
    }

    /// Waits for it: the number of joint samples written.
    pub fn join(self) -> std::thread::Result<Result<u64>> {
        self.thread.join()
    }
}

/// Records joint data from `take` into `files` on a thread of its own, as
/// [`export_in_background`] does, with its progress shown and a way to stop it.
pub fn export_stoppable(take: &Path, files: JointFiles) -> RunningExport {
    let job = TakeExport {
        take: take.to_path_buf(),
        files,
        until: None,
        quiet: true,
    };
    let progress = Arc::new(ExportProgress::default());
    let shared = progress.clone();
    let thread = std::thread::spawn(move || export_take_watched(&job, &shared.stop, Some(&shared)));
    RunningExport { progress, thread }
}

/// Replays the take through the pipeline, one raw frame per update, into every
/// requested file; returns the number of joint samples. Setting `stop` (Ctrl-C) ends
/// it early with the files complete up to there.
pub fn export_take(job: &TakeExport, stop: &AtomicBool) -> Result<u64> {
    export_take_watched(job, stop, None)
}

/// [`export_take`], counting the frames replayed into `progress`.
fn export_take_watched(
    job: &TakeExport,
    stop: &AtomicBool,
    progress_out: Option<&ExportProgress>,
) -> Result<u64> {
    let take = Take::open(&job.take)?;
    let model = BodyModel::for_subject(take.meta.subject.clone(), take.meta.interval);
    let rate_hz = take.meta.rate_hz;
    let parts = take.parts();
    drop(take);
    let recording = job.files.recording(&model, &parts, rate_hz)?;
    let mut app = App::new();
    app.insert_resource(model)
        .insert_resource(Takes {
            offline: true,
            ..Takes::new(rate_hz)
        })
        // no output server: the take goes to files alone
        .add_plugins(CapturePlugins::pipeline().disable::<StreamPlugin>())
        .insert_resource(recording);
    // the export's systems on its own thread, not the task pool that renders the studio
    crate::runner::run_schedules_on_this_thread(&mut app);
    app.world_mut()
        .write_message(TakeCommand::Open(job.take.clone()));
    // the first update opens the take and shows frame 0, the state the live solve was
    // in when recording started; joint data starts with the frame after it, as live
    app.update();
    for notice in app
        .world_mut()
        .resource_mut::<Messages<TakeNotice>>()
        .drain()
    {
        println!("{notice}");
    }
    let world = app.world_mut();
    let Some(frames) = world.resource::<Takes>().player.as_ref().map(|p| p.len()) else {
        bail!("{}: could not be opened", job.take.display());
    };
    world.resource_mut::<export::JointRecording>().start();
    if let Some(out) = progress_out {
        out.frames.store(frames, Ordering::Relaxed);
    }

    let progress = if job.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(frames as u64)
    };
    progress.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} frames, {eta} left")
            .expect("a valid template"),
    );
    // one update of the recording per pipeline update, as live (a frame, one sample of
    // the take, is one or more of them)
    loop {
        let takes = app.world().resource::<Takes>();
        let player = takes.player.as_ref().expect("opened above");
        let next = player.next_update_index();
        let past_until = job
            .until
            .is_some_and(|until| player.has_next_update() && player.update_time(next) > until);
        let shown = player.position().unwrap_or(0);
        if let Some(out) = progress_out {
            // frames replayed, frame 0 included: `frames` once the last is shown
            out.done
                .store(player.position().map_or(0, |p| p + 1), Ordering::Relaxed);
        }
        if !player.has_next_update() || past_until || stop.load(Ordering::Relaxed) {
            break;
        }
        app.update();
        if next.is_multiple_of(256) {
            progress.set_position(shown as u64);
        }
    }
    progress.finish_and_clear();
    let mut recording = app.world_mut().resource_mut::<export::JointRecording>();
    let samples = recording.samples();
    finish(&mut recording)?;
    Ok(samples)
}

/// A flag for Ctrl-C to set.
pub fn stop_flag() -> Arc<AtomicBool> {
    crate::signals::interrupted_flag()
}
