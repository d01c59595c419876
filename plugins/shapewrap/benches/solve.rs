//! The full-suit solve on the simulated suit's tapes as fitted from their files (arms,
//! legs, back, head and two ShapeHand gloves of 8 to 48 sensors, uneven regions, several
//! intervals), from angles to a BodyPose, and from raw counts (calibration included);
//! and the same solve in its AVX2 build against its portable one, the pair that
//! justifies the AVX2 build (`shapewrap::body::model`'s doc quotes it).

use criterion::{criterion_group, criterion_main, Criterion};
use shapewrap::body::TapeAngles;
use shapewrap::calibration::RegionAngles;
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyPart, BodyPose, Subject};
use std::hint::black_box;

fn full_suit(c: &mut Criterion) {
    let performer = SimPerformer::new(Subject::default(), 1);
    let mut model = performer.homed_model();
    let counts: Vec<Vec<u16>> = BodyPart::ALL
        .iter()
        .map(|p| performer.counts(*p, Motion::Walk, 0.37))
        .collect();
    let calibrations: Vec<_> = BodyPart::ALL
        .iter()
        .map(|p| performer.calibration(*p).clone())
        .collect();
    let angles: Vec<Vec<RegionAngles>> = (0..8)
        .map(|i| calibrations[i].angles(&counts[i]).unwrap())
        .collect();
    let mut pose = BodyPose::homing(&model);

    c.bench_function("full suit solve (angles to BodyPose)", |b| {
        b.iter(|| {
            let input: TapeAngles = std::array::from_fn(|i| Some(&angles[i][..]));
            model.solve(black_box(&input), &mut pose);
            black_box(&pose);
        })
    });

    // `solve` picks the AVX2 build where the processor has it; `solve_portable` is the
    // same code built for the baseline alone
    let mut builds = c.benchmark_group("full suit solve, by build");
    let input: TapeAngles = std::array::from_fn(|i| Some(&angles[i][..]));
    if has_avx2() {
        builds.bench_function("AVX2 (solve)", |b| {
            b.iter(|| {
                model.solve(black_box(&input), &mut pose);
                black_box(&pose);
            })
        });
    } else {
        eprintln!("no AVX2 on this processor: only the portable build is measured");
    }
    builds.bench_function("portable (solve_portable)", |b| {
        b.iter(|| {
            model.solve_portable(black_box(&input), &mut pose);
            black_box(&pose);
        })
    });
    builds.finish();

    // a second of the walk, frame after frame, so that no branch learns one frame
    let frames: Vec<Vec<Vec<u16>>> = (0..FRAMES)
        .map(|k| {
            BodyPart::ALL
                .iter()
                .map(|p| performer.counts(*p, Motion::Walk, k as f32 / 100.0))
                .collect()
        })
        .collect();
    let mut scratch: Vec<Vec<RegionAngles>> = (0..8).map(|_| Vec::with_capacity(24)).collect();
    let mut next = 0;
    c.bench_function("full suit solve (counts to BodyPose)", |b| {
        b.iter(|| {
            next = (next + 1) % FRAMES;
            let counts = &frames[next];
            for i in 0..8 {
                calibrations[i]
                    .angles_into(black_box(&counts[i]), &mut scratch[i])
                    .unwrap();
            }
            let input: TapeAngles = std::array::from_fn(|i| Some(&scratch[i][..]));
            model.solve(&input, &mut pose);
            black_box(&pose);
        })
    });
}

/// Frames of the walk the counts bench goes through: one second at 100 Hz.
const FRAMES: usize = 100;

/// Whether `solve` runs its AVX2 build here (it checks the same way).
fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

criterion_group!(benches, full_suit);
criterion_main!(benches, chain);

fn one_chain(c: &mut Criterion) {
    use glam::{Quat, Vec3A};
    use shapewrap::kinematics::{solve_chain, ChainBase, ChainShape};
    let angles: Vec<RegionAngles> = (0..16)
        .map(|i| RegionAngles {
            bend: (i as f32 * 0.7).sin(),
            twist: (i as f32 * 1.3).cos(),
        })
        .collect();
    let lengths = [40.0f32; 16];
    let mut shape = ChainShape::default();
    let base = ChainBase {
        rotation: Quat::IDENTITY,
        position: Vec3A::ZERO,
    };
    c.bench_function("one 16-region chain, interval 5", |b| {
        b.iter(|| {
            solve_chain(base, black_box(&angles), &lengths, 5, &mut shape);
            black_box(&shape);
        })
    });
}

criterion_group!(chain, one_chain);
