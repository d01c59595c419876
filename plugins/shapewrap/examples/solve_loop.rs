//! Runs the full-suit solve many times: for counting instructions with
//! `valgrind --tool=callgrind` (repeatable, unlike wall-clock time on a busy machine).

use shapewrap::body::TapeAngles;
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyPose, Subject};

fn main() {
    let iterations: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(10_000);
    let performer = SimPerformer::new(Subject::default(), 1);
    let mut model = performer.homed_model();
    let angles = performer.all_region_angles(Motion::Walk, 0.37);
    let mut pose = BodyPose::homing(&model);
    let input: TapeAngles = std::array::from_fn(|i| Some(&angles[i][..]));
    let started = std::time::Instant::now();
    for _ in 0..iterations {
        model.solve(std::hint::black_box(&input), &mut pose);
    }
    let per = started.elapsed() / iterations as u32;
    println!(
        "{iterations} solves, {per:?} each, hips {}",
        pose.positions[0]
    );
}
