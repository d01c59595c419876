//! Offline export ("record joint data"): a simulated motion, sampled at the suit's rate,
//! through the same counts, calibration and solve as live capture, into joint-data files.

use anyhow::{Context, Result};
use export::{
    BvhSkeleton, BvhWriter, C3dWriter, Delimiter, GpoLayout, GpoWriter, MobuLayout, MobuWriter,
    PbtLayout, PbtWriter, PoseWriter,
};
use indicatif::{ProgressBar, ProgressStyle};
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::Joint;
use shapewrap::{BodyPart, BodyPose, Subject};
use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;

/// What to export and where.
#[derive(Clone, Debug)]
pub struct SimExport {
    pub motion: Motion,
    pub seconds: f64,
    pub rate_hz: f64,
    pub parts: Vec<BodyPart>,
    pub subject: Subject,
    pub seed: u64,
    pub gpo: Option<PathBuf>,
    pub mobu: Option<PathBuf>,
    pub bvh: Option<PathBuf>,
    pub c3d: Option<PathBuf>,
    pub pbt: Option<PathBuf>,
    /// BVH with toe joints.
    pub toes: bool,
    pub delimiter: Delimiter,
}

/// Writes every requested file; returns the number of samples.
pub fn export_simulated(job: &SimExport) -> Result<u64> {
    let performer = SimPerformer::new(job.subject.clone(), job.seed);
    // homing from the tapes' counts, as a session starts
    let decode = |motion: Motion, t: f32| -> Vec<Option<Vec<_>>> {
        BodyPart::ALL
            .iter()
            .map(|part| {
                job.parts.contains(part).then(|| {
                    let counts = performer.counts(*part, motion, t);
                    let calibration = performer.calibration(*part);
                    calibration
                        .angles(&counts)
                        .expect("the simulator's own calibration fits")
                })
            })
            .collect()
    };
    let mut model = shapewrap::BodyModel::new(job.subject.clone(), 5);
    let homing = decode(Motion::Homing, 0.0);
    model.capture_homing(&std::array::from_fn(|i| homing[i].as_deref()));

    let create = |path: &PathBuf| -> Result<BufWriter<File>> {
        let file =
            File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        Ok(BufWriter::new(file))
    };
    let mut writers: Vec<(Box<dyn PoseWriter>, &PathBuf)> = Vec::new();
    if let Some(path) = &job.gpo {
        let layout = GpoLayout::new(&job.parts);
        writers.push((
            Box::new(GpoWriter::new(create(path)?, layout, job.delimiter)),
            path,
        ));
    }
    if let Some(path) = &job.bvh {
        let skeleton = BvhSkeleton::new(&model, job.toes);
        let writer = BvhWriter::new(create(path)?, skeleton, 1.0 / job.rate_hz)
            .with_context(|| format!("writing {}", path.display()))?;
        writers.push((Box::new(writer), path));
    }
    if let Some(path) = &job.c3d {
        let writer = C3dWriter::new(create(path)?, Joint::ALL.to_vec(), job.rate_hz as f32)
            .with_context(|| format!("writing {}", path.display()))?;
        writers.push((Box::new(writer), path));
    }
    if let Some(path) = &job.pbt {
        let layout = PbtLayout::new(&model, &job.parts);
        writers.push((
            Box::new(PbtWriter::new(create(path)?, layout, job.delimiter)),
            path,
        ));
    }
    if let Some(path) = &job.mobu {
        let layout = MobuLayout::new(&job.parts);
        let writer = MobuWriter::new(create(path)?, layout, &model, job.delimiter);
        writers.push((Box::new(writer), path));
    }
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
