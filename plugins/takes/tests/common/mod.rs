//! Takes made for the tests: a walk of the simulated performer, written as a recorder
//! writes it, and the poses its frames must show.
#![allow(dead_code)]

use shapewrap::protocol::TapeFrame;
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyPart, BodyPose, Joint, Subject};
use std::path::{Path, PathBuf};
use takes::take::{create_take, rsd_path, HomingCounts, TakeMeta};
use takes::{RsdHeader, RsdWriter};

/// Frames in [`walk_take`].
pub const FRAMES: usize = 50;

pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("takes-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The metadata of a take of `performer`, homed on the simulator's homing counts.
pub fn walk_meta(performer: &SimPerformer) -> TakeMeta {
    let homing = performer.all_counts(Motion::Homing, 0.0);
    TakeMeta {
        name: "walk".into(),
        started_unix_ns: 1_765_000_000_000_000_000,
        rate_hz: 100.0,
        interval: None,
        subject: Subject::default(),
        homing: BodyPart::ALL
            .iter()
            .map(|p| HomingCounts {
                part: p.name().into(),
                counts: homing[p.index()].clone(),
            })
            .collect(),
    }
}

/// One writer per tape of a new take in `dir` with `meta`.
pub fn take_writers(dir: &Path, performer: &SimPerformer, meta: &TakeMeta) -> Vec<RsdWriter> {
    let calibrations: Vec<_> = BodyPart::ALL
        .iter()
        .map(|p| performer.calibration(*p))
        .collect();
    create_take(dir, meta, &calibrations).unwrap();
    let homing = performer.all_counts(Motion::Homing, 0.0);
    BodyPart::ALL
        .iter()
        .map(|part| {
            let header = RsdHeader {
                part: *part,
                serial: performer.calibration(*part).serial,
                sensors: homing[part.index()].len() as u16,
                rate_hz: meta.rate_hz,
                started_unix_ns: meta.started_unix_ns,
            };
            RsdWriter::create(&rsd_path(dir, *part), header).unwrap()
        })
        .collect()
}

/// The walk's frame of a tape at sample `k` (10 ms apart).
pub fn walk_frame(performer: &SimPerformer, part: BodyPart, k: usize) -> TapeFrame {
    let counts = performer.all_counts(Motion::Walk, k as f32 / 100.0);
    TapeFrame::new(performer.calibration(part).serial, &counts[part.index()])
}

/// A take of a walk, one frame of every tape per tick, 10 ms apart.
pub fn walk_take(dir: &Path, performer: &SimPerformer) {
    let meta = walk_meta(performer);
    let mut writers = take_writers(dir, performer, &meta);
    for k in 0..FRAMES {
        for (part, writer) in BodyPart::ALL.iter().zip(&mut writers) {
            writer
                .append(
                    k as u32,
                    k as u64 * 10_000_000,
                    &walk_frame(performer, *part, k),
                )
                .unwrap();
        }
    }
}

/// The pose of the walk at sample `k`, solved directly from the simulator's counts.
pub fn expected_pose(performer: &SimPerformer, k: usize) -> BodyPose {
    let angles = |motion, t| -> Vec<Vec<_>> {
        let counts = performer.all_counts(motion, t);
        BodyPart::ALL
            .iter()
            .map(|p| {
                performer
                    .calibration(*p)
                    .angles(&counts[p.index()])
                    .unwrap()
            })
            .collect()
    };
    let mut model = performer.model().clone();
    let homing = angles(Motion::Homing, 0.0);
    model.capture_homing(&std::array::from_fn(|i| Some(homing[i].as_slice())));
    let sample = angles(Motion::Walk, k as f32 / 100.0);
    let mut pose = BodyPose::homing(&model);
    model.solve(
        &std::array::from_fn(|i| Some(sample[i].as_slice())),
        &mut pose,
    );
    pose
}

/// The largest distance between two poses' joints, mm.
pub fn pose_error(a: &BodyPose, b: &BodyPose) -> f32 {
    Joint::ALL
        .iter()
        .map(|&joint| a.position(joint).distance(b.position(joint)))
        .fold(0.0, f32::max)
}
