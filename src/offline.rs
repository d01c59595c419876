//! Offline export ("record joint data"): a simulated motion, sampled at the suit's rate,
//! through the same counts, calibration and solve as live capture, into joint-data files.

use anyhow::{Context, Result};
use export::{Delimiter, GpoLayout, GpoWriter};
use indicatif::{ProgressBar, ProgressStyle};
use shapewrap::sim::{Motion, SimPerformer};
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

    let mut gpo = match &job.gpo {
        Some(path) => {
            let file =
                File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
            let layout = GpoLayout::new(&job.parts);
            Some((
                GpoWriter::new(BufWriter::new(file), layout, job.delimiter),
                path,
            ))
        }
        None => None,
    };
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
        if let Some((writer, path)) = &mut gpo {
            writer
                .write_pose(&pose, t * 1000.0)
                .with_context(|| format!("writing {}", path.display()))?;
        }
        if k % 256 == 0 {
            progress.set_position(k);
        }
    }
    progress.finish_and_clear();
    if let Some((mut writer, path)) = gpo {
        writer
            .flush()
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(samples)
}
