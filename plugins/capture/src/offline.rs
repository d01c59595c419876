//! Joint-data files: which to write, opening them, and offline export ("record joint
//! data"): of a raw take, replayed through the same pipeline as live capture one frame
//! per update, or of a simulated motion, sampled at the suit's rate through the same
//! counts, calibration and solve.

use anyhow::{bail, Context, Result};
use bevy::prelude::*;
use export::{
    BvhSkeleton, BvhWriter, C3dWriter, Delimiter, GpoLayout, GpoWriter, MobuWriter, PbtLayout,
    PbtWriter, PoseWriter,
};
use indicatif::{ProgressBar, ProgressStyle};
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyModel, BodyPart, BodyPose, Joint, Subject};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;
use takes::{Take, TakeCommand, TakeNotice, Takes, TakesPlugin};

/// The joint-data files a user asked for (the Output Settings' format boxes).
#[derive(Clone, Debug, Default)]
pub struct JointFiles {
    pub bvh: Option<PathBuf>,
    pub c3d: Option<PathBuf>,
    pub gpo: Option<PathBuf>,
    pub mobu: Option<PathBuf>,
    pub pbt: Option<PathBuf>,
    /// BVH with toe joints.
    pub toes: bool,
    pub delimiter: Delimiter,
}

/// A joint-data format (the Output Settings' boxes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointFormat {
    Gpo,
    Bvh,
    C3d,
    Mobu,
    Pbt,
}

impl JointFormat {
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "gpo" => JointFormat::Gpo,
            "bvh" => JointFormat::Bvh,
            "c3d" => JointFormat::C3d,
            "mobu" => JointFormat::Mobu,
            "pbt" => JointFormat::Pbt,
            _ => return None,
        })
    }
}

/// Formats to write next to each raw take when it closes (triggered recording).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AutoExport {
    pub formats: Vec<JointFormat>,
    pub toes: bool,
    pub delimiter: Delimiter,
}

impl AutoExport {
    /// The files in the take's folder, named after it: `shot1/shot1.bvh`, `shot1.c3d`,
    /// `shot1.txt` (GPO), `shot1.mobu.txt`, `shot1.pbt.txt`.
    pub fn files_for(&self, take: &std::path::Path) -> JointFiles {
        let name = take.file_name().unwrap_or_default().to_string_lossy();
        let path = |suffix: &str| Some(take.join(format!("{name}{suffix}")));
        let mut files = JointFiles {
            toes: self.toes,
            delimiter: self.delimiter,
            ..JointFiles::default()
        };
        for format in &self.formats {
            match format {
                JointFormat::Gpo => files.gpo = path(".txt"),
                JointFormat::Bvh => files.bvh = path(".bvh"),
                JointFormat::C3d => files.c3d = path(".c3d"),
                JointFormat::Mobu => files.mobu = path(".mobu.txt"),
                JointFormat::Pbt => files.pbt = path(".pbt.txt"),
            }
        }
        files
    }
}

/// An open joint-data file.
pub type OpenWriter = (Box<dyn PoseWriter + Send + Sync>, PathBuf);

impl JointFiles {
    pub fn paths(&self) -> Vec<&PathBuf> {
        [&self.bvh, &self.c3d, &self.gpo, &self.mobu, &self.pbt]
            .into_iter()
            .flatten()
            .collect()
    }

    pub fn is_empty(&self) -> bool {
        self.paths().is_empty()
    }

    /// Creates every file, for a suit of `parts` solved by `model`, at `rate_hz`; if any
    /// cannot be created, fails naming every one that could not.
    pub fn open(
        &self,
        model: &BodyModel,
        parts: &[BodyPart],
        rate_hz: f64,
    ) -> Result<Vec<OpenWriter>> {
        let (writers, failures) = self.open_each(model, parts, rate_hz);
        if !failures.is_empty() {
            let why: Vec<String> = failures.into_iter().map(|(_, why)| why).collect();
            bail!("{}", why.join("\n"));
        }
        Ok(writers)
    }

    /// Creates every file it can; the others come back with why, so that an export
    /// can still write the rest.
    pub fn open_each(
        &self,
        model: &BodyModel,
        parts: &[BodyPart],
        rate_hz: f64,
    ) -> (Vec<OpenWriter>, Vec<(PathBuf, String)>) {
        let create = |path: &PathBuf| -> Result<BufWriter<File>> {
            let file =
                File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
            Ok(BufWriter::new(file))
        };
        let open =
            |format: JointFormat, path: &PathBuf| -> Result<Box<dyn PoseWriter + Send + Sync>> {
                let writing = || format!("writing {}", path.display());
                Ok(match format {
                    JointFormat::Bvh => {
                        let skeleton = BvhSkeleton::new(model, self.toes);
                        Box::new(
                            BvhWriter::new(create(path)?, skeleton, 1.0 / rate_hz)
                                .with_context(writing)?,
                        )
                    }
                    JointFormat::C3d => Box::new(
                        C3dWriter::new(create(path)?, Joint::ALL.to_vec(), rate_hz as f32)
                            .with_context(writing)?,
                    ),
                    JointFormat::Gpo => Box::new(GpoWriter::new(
                        create(path)?,
                        GpoLayout::new(parts),
                        self.delimiter,
                    )),
                    // always the manual's 256 columns, space-delimited
                    JointFormat::Mobu => Box::new(MobuWriter::new(create(path)?, model)),
                    JointFormat::Pbt => Box::new(PbtWriter::new(
                        create(path)?,
                        PbtLayout::new(model, parts),
                        self.delimiter,
                    )),
                })
            };
        let mut writers: Vec<OpenWriter> = Vec::new();
        let mut failures = Vec::new();
        let formats = [
            (JointFormat::Bvh, &self.bvh),
            (JointFormat::C3d, &self.c3d),
            (JointFormat::Gpo, &self.gpo),
            (JointFormat::Mobu, &self.mobu),
            (JointFormat::Pbt, &self.pbt),
        ];
        for (format, path) in formats {
            let Some(path) = path else { continue };
            match open(format, path) {
                Ok(writer) => writers.push((writer, path.clone())),
                Err(e) => failures.push((path.clone(), format!("{e:#}"))),
            }
        }
        (writers, failures)
    }

    /// Every file it can create, in a [`export::JointRecording`] at `rate_hz`; those
    /// that could not be created are in it as failures, reported when it finishes. Fails
    /// only when none could be.
    fn recording(
        &self,
        model: &BodyModel,
        parts: &[BodyPart],
        rate_hz: f64,
    ) -> Result<export::JointRecording> {
        let (writers, failures) = self.open_each(model, parts, rate_hz);
        if writers.is_empty() && !failures.is_empty() {
            let why: Vec<String> = failures.into_iter().map(|(_, why)| why).collect();
            bail!("{}", why.join("\n"));
        }
        let mut recording = export::JointRecording::new(rate_hz);
        for (writer, path) in writers {
            recording.add(writer, path);
        }
        for (path, why) in failures {
            recording.add_failed(path, why);
        }
        Ok(recording)
    }
}

/// Completes the files; fails if any file failed, naming each with why, and the files
/// that were completed all the same.
fn finish(recording: &mut export::JointRecording) -> Result<()> {
    let finished = recording.finish();
    if finished.failures.is_empty() {
        return Ok(());
    }
    let complete: Vec<String> = finished
        .complete
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    bail!(
        "{}\n{}",
        finished.failures.join("\n"),
        if complete.is_empty() {
            "no file was completed".to_string()
        } else {
            format!("completed all the same: {}", complete.join(", "))
        }
    );
}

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
    // homing from the tapes' counts, as a session starts
    let mut model = BodyModel::new(job.subject.clone(), 5);
    let homing = decode(Motion::Homing, 0.0);
    model.capture_homing(&std::array::from_fn(|i| homing[i].as_deref()));
    let mut recording = job.files.recording(&model, &job.parts, job.rate_hz)?;

    let samples = (job.seconds * job.rate_hz).round().max(0.0) as u64;
    let progress = ProgressBar::new(samples);
    progress.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} samples, {eta} left")
            .expect("a valid template"),
    );
    let mut pose = BodyPose::default();
    for k in 0..samples {
        let t = k as f64 / job.rate_hz;
        let sample = decode(job.motion, t as f32);
        model.solve(&std::array::from_fn(|i| sample[i].as_deref()), &mut pose);
        // a file that fails is set aside; the others are written to the end
        recording.write(&pose, t * 1000.0);
        if k % 256 == 0 {
            progress.set_position(k);
        }
    }
    progress.finish_and_clear();
    finish(&mut recording)?;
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
    let job = TakeExport {
        take: take.to_path_buf(),
        files,
        until: None,
        quiet: true,
    };
    std::thread::spawn(move || export_take(&job, &AtomicBool::new(false)))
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

/// The name of the one thread that exports closed takes.
pub const EXPORT_THREAD: &str = "take export";

/// An export's outcome: the take, and its joint samples or why it failed.
pub type ExportDone = (PathBuf, Result<u64>);

/// Closed takes' joint data, written one take after another by one worker thread
/// beside the capture (started with the first take), so that a burst of takes (or of
/// triggers) never makes a thread each.
#[derive(Default)]
pub struct ExportQueue {
    jobs: Option<crossbeam_channel::Sender<(PathBuf, JointFiles)>>,
    done: Option<crossbeam_channel::Receiver<ExportDone>>,
    worker: Option<std::thread::JoinHandle<()>>,
    /// Takes queued or being exported.
    waiting: usize,
}

impl ExportQueue {
    /// Queues `take`'s export into `files`.
    pub fn push(&mut self, take: &Path, files: JointFiles) -> Result<()> {
        if self.jobs.is_none() {
            let (jobs, queue) = crossbeam_channel::unbounded::<(PathBuf, JointFiles)>();
            let (report, done) = crossbeam_channel::unbounded();
            let worker = std::thread::Builder::new()
                .name(EXPORT_THREAD.into())
                .spawn(move || {
                    for (take, files) in queue {
                        let job = TakeExport {
                            take: take.clone(),
                            files,
                            until: None,
                            quiet: true,
                        };
                        // a panic in one export must not take the queue with it
                        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                            export_take(&job, &AtomicBool::new(false))
                        }))
                        .unwrap_or_else(|_| Err(anyhow::anyhow!("the export failed")));
                        if report.send((take, result)).is_err() {
                            return;
                        }
                    }
                })
                .context("cannot start the export thread")?;
            self.jobs = Some(jobs);
            self.done = Some(done);
            self.worker = Some(worker);
        }
        self.jobs
            .as_ref()
            .expect("started above")
            .send((take.to_path_buf(), files))
            .map_err(|_| anyhow::anyhow!("the export thread has stopped"))?;
        self.waiting += 1;
        Ok(())
    }

    /// Takes queued or being exported.
    pub fn waiting(&self) -> usize {
        self.waiting
    }

    /// The exports finished since the last call; never waits.
    pub fn finished(&mut self) -> Vec<ExportDone> {
        let done: Vec<ExportDone> = self.done.iter().flat_map(|d| d.try_iter()).collect();
        self.waiting = self.waiting.saturating_sub(done.len());
        done
    }

    /// Waits for every queued export, and stops the worker.
    pub fn finish(&mut self) -> Vec<ExportDone> {
        drop(self.jobs.take());
        if let Some(worker) = self.worker.take() {
            let _ = worker.join();
        }
        let done: Vec<ExportDone> = self.done.take().iter().flat_map(|d| d.try_iter()).collect();
        self.waiting = 0;
        done
    }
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
    let model = BodyModel::new(take.meta.subject.clone(), take.meta.interval);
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
        .add_plugins((
            shapewrap::ShapeWrapPlugin,
            TakesPlugin,
            export::ExportPlugin,
        ))
        .insert_resource(recording);
    // the export's systems on its own thread, not the task pool that renders the studio
    crate::app::run_schedules_on_this_thread(&mut app);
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
        println!("{}", notice.0);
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
    crate::app::interrupted_flag()
}
