//! Joint-data files: which to write, opening them, and offline export ("record joint
//! data"): of a raw take, replayed through the same pipeline as live capture one frame
//! per update, or of a simulated motion, sampled at the suit's rate through the same
//! counts, calibration and solve.

use anyhow::{bail, Context, Result};
use bevy::prelude::*;
use export::{
    BvhSkeleton, BvhWriter, C3dWriter, Delimiter, GpoLayout, GpoWriter, MobuLayout, MobuWriter,
    PbtLayout, PbtWriter, PoseWriter,
};
use indicatif::{ProgressBar, ProgressStyle};
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyModel, BodyPart, BodyPose, Joint, Subject};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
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

    /// Creates every file, for a suit of `parts` solved by `model`, at `rate_hz`.
    pub fn open(
        &self,
        model: &BodyModel,
        parts: &[BodyPart],
        rate_hz: f64,
    ) -> Result<Vec<OpenWriter>> {
        let create = |path: &PathBuf| -> Result<BufWriter<File>> {
            let file =
                File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
            Ok(BufWriter::new(file))
        };
        let mut writers: Vec<OpenWriter> = Vec::new();
        if let Some(path) = &self.bvh {
            let skeleton = BvhSkeleton::new(model, self.toes);
            let writer = BvhWriter::new(create(path)?, skeleton, 1.0 / rate_hz)
                .with_context(|| format!("writing {}", path.display()))?;
            writers.push((Box::new(writer), path.clone()));
        }
        if let Some(path) = &self.c3d {
            let writer = C3dWriter::new(create(path)?, Joint::ALL.to_vec(), rate_hz as f32)
                .with_context(|| format!("writing {}", path.display()))?;
            writers.push((Box::new(writer), path.clone()));
        }
        if let Some(path) = &self.gpo {
            let writer = GpoWriter::new(create(path)?, GpoLayout::new(parts), self.delimiter);
            writers.push((Box::new(writer), path.clone()));
        }
        if let Some(path) = &self.mobu {
            let writer =
                MobuWriter::new(create(path)?, MobuLayout::new(parts), model, self.delimiter);
            writers.push((Box::new(writer), path.clone()));
        }
        if let Some(path) = &self.pbt {
            let writer =
                PbtWriter::new(create(path)?, PbtLayout::new(model, parts), self.delimiter);
            writers.push((Box::new(writer), path.clone()));
        }
        Ok(writers)
    }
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
    let mut writers = job.files.open(&model, &job.parts, job.rate_hz)?;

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
        for (writer, path) in &mut writers {
            writer
                .write_pose(&pose, t * 1000.0)
                .with_context(|| format!("writing {}", path.display()))?;
        }
        if k % 256 == 0 {
            progress.set_position(k);
        }
    }
    progress.finish_and_clear();
    for (writer, path) in &mut writers {
        writer
            .finish()
            .with_context(|| format!("writing {}", path.display()))?;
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
    let job = TakeExport {
        take: take.to_path_buf(),
        files,
        until: None,
        quiet: true,
    };
    std::thread::spawn(move || export_take(&job, &AtomicBool::new(false)))
}

/// Replays the take through the pipeline, one raw frame per update, into every
/// requested file; returns the number of joint samples. Setting `stop` (Ctrl-C) ends
/// it early with the files complete up to there.
pub fn export_take(job: &TakeExport, stop: &AtomicBool) -> Result<u64> {
    let take = Take::open(&job.take)?;
    let model = BodyModel::new(take.meta.subject.clone(), take.meta.interval);
    let rate_hz = take.meta.rate_hz;
    let parts = take.parts();
    drop(take);
    let mut recording = export::JointRecording::new(rate_hz);
    for (writer, path) in job.files.open(&model, &parts, rate_hz)? {
        recording.add(writer, path);
    }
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

    let progress = if job.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(frames as u64)
    };
    progress.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} raw frames, {eta} left")
            .expect("a valid template"),
    );
    loop {
        let takes = app.world().resource::<Takes>();
        let player = takes.player.as_ref().expect("opened above");
        let next = player.position().map_or(0, |p| p + 1);
        let past_until = job
            .until
            .is_some_and(|until| next < player.len() && player.frame_time(next) > until);
        if !player.has_next() || past_until || stop.load(Ordering::Relaxed) {
            break;
        }
        app.update();
        if next.is_multiple_of(256) {
            progress.set_position(next as u64);
        }
    }
    progress.finish_and_clear();
    let mut recording = app.world_mut().resource_mut::<export::JointRecording>();
    if let Some(problem) = recording.problem() {
        bail!("{problem}");
    }
    let samples = recording.samples();
    recording.finish().map_err(anyhow::Error::msg)?;
    Ok(samples)
}

/// A flag for Ctrl-C to set.
pub fn stop_flag() -> Arc<AtomicBool> {
    crate::app::interrupted_flag()
}
