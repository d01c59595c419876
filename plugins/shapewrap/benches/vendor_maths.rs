//! The vendor's run-time maths (`shapewrap::vendor::maths`), from raw counts to every
//! region's bend and twist: one 32-sensor tape of each kind, and a whole suit (the eight
//! 32-sensor tapes and gloves of the standard layout, with its region lengths).
//!
//! Each iteration takes the next of 1024 frames, too many for the branch predictor to
//! learn: "smooth" frames follow a motion in time order (every sensor a slow sine of up
//! to ±8000 counts about its flat, through all quadrants, edge zones and high bends,
//! with a few counts of noise), as a suit sends them; "shuffled" are the same frames in
//! random order, the worst case for the branches.

use criterion::{criterion_group, criterion_main, Criterion};
use shapewrap::body::TapeLayout;
use shapewrap::vendor::coefficients::{
    RegionCoefficients, TapeGeometry, TapeKind, VendorCalibration,
};
use shapewrap::vendor::maths::{BendTwist, VendorTape};
use shapewrap::{BodyPart, Subject};
use std::hint::black_box;

const FRAMES: usize = 1024;
const SENSORS: usize = 32;

/// A small deterministic generator (no seeds to share with the tests).
struct Lcg(u64);

impl Lcg {
    /// Uniform in [-1, 1).
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// Coefficients of the size a real tape has (about 1e-4 rad a count, intercepts of a
/// few hundred counts, gains near 1), different in every region and quadrant.
fn region(rng: &mut Lcg) -> RegionCoefficients {
    let mut set = |scale: f64| [0; 4].map(|_| scale * (1.0 + 0.3 * rng.next()));
    let bend_top = set(1.2e-4);
    let bend_bottom = set(-1.2e-4);
    let twist_top = set(1.0e-4);
    let twist_bottom = set(1.0e-4);
    let mut intercept = || (250.0 * rng.next()) as i32;
    RegionCoefficients {
        bend_top,
        bend_bottom,
        twist_top,
        twist_bottom,
        y_bend_up_top: intercept(),
        y_bend_down_top: intercept(),
        y_bend_up_bottom: intercept(),
        y_bend_down_bottom: intercept(),
        hibend_up: 1.1,
        hibend_down: 0.9,
        twist_offset: 0.0,
    }
}

fn tape(kind: TapeKind, region_lengths: Vec<f64>, rng: &mut Lcg) -> VendorTape {
    let calibration = VendorCalibration {
        flat: (0..SENSORS)
            .map(|_| (30_000.0 + 2000.0 * rng.next()) as i32)
            .collect(),
        regions: region_lengths.iter().map(|_| region(rng)).collect(),
    };
    let geometry = TapeGeometry {
        kind,
        sensors: SENSORS,
        region_lengths,
    };
    VendorTape::new(&calibration, &geometry).unwrap()
}

/// Frames in time order (see the top): per sensor a sine of its own amplitude, period
/// (1 to 5 s at 1000 frames a second) and phase, plus up to ±3 counts of noise.
fn smooth_frames(tape: &VendorTape, rng: &mut Lcg) -> Vec<Vec<u16>> {
    let waves: Vec<(f64, f64, f64)> = tape
        .flat()
        .iter()
        .map(|_| {
            let amplitude = 8000.0 * rng.next().abs();
            let period = 3000.0 + 2000.0 * rng.next();
            (amplitude, std::f64::consts::TAU / period, 3.2 * rng.next())
        })
        .collect();
    (0..FRAMES)
        .map(|frame| {
            tape.flat()
                .iter()
                .zip(&waves)
                .map(|(&flat, &(amplitude, rate, phase))| {
                    let wave = amplitude * (rate * frame as f64 + phase).sin();
                    (f64::from(flat) + wave + 3.0 * rng.next()) as u16
                })
                .collect()
        })
        .collect()
}

/// The same frames in random order.
fn shuffled(mut frames: Vec<Vec<u16>>, rng: &mut Lcg) -> Vec<Vec<u16>> {
    for i in (1..frames.len()).rev() {
        let j = ((rng.next() + 1.0) / 2.0 * (i + 1) as f64) as usize;
        frames.swap(i, j.min(i));
    }
    frames
}

fn one_tape(c: &mut Criterion) {
    let mut rng = Lcg(7);
    for (kind, regions, name) in [
        (TapeKind::Paired, 16, "paired"),
        (TapeKind::BendOnlyPaired, 16, "bend-only"),
        (TapeKind::OneSensorPerRegion, 32, "one-per-region"),
    ] {
        let tape = tape(kind, vec![40.0; regions], &mut rng);
        let smooth = smooth_frames(&tape, &mut rng);
        let shuffled = shuffled(smooth.clone(), &mut rng);
        for (order, frames) in [("smooth", smooth), ("shuffled", shuffled)] {
            let mut out: Vec<BendTwist> = Vec::with_capacity(regions);
            let mut next = 0;
            let label = format!("vendor maths, one 32-sensor {name} tape, {order}");
            c.bench_function(&label, |b| {
                b.iter(|| {
                    next = (next + 1) % FRAMES;
                    tape.bend_twist_into(black_box(&frames[next]), &mut out)
                        .unwrap();
                    black_box(&out);
                })
            });
        }
    }
}

fn full_suit(c: &mut Criterion) {
    let mut rng = Lcg(11);
    let subject = Subject::default();
    let tapes: Vec<VendorTape> = BodyPart::ALL
        .iter()
        .map(|&part| {
            let lengths = TapeLayout::standard(part, &subject, 5).region_lengths;
            let lengths = lengths.into_iter().map(f64::from).collect();
            tape(TapeKind::Paired, lengths, &mut rng)
        })
        .collect();
    let smooth: Vec<Vec<Vec<u16>>> = tapes.iter().map(|t| smooth_frames(t, &mut rng)).collect();
    let shuffled: Vec<Vec<Vec<u16>>> = smooth
        .iter()
        .map(|frames| shuffled(frames.clone(), &mut rng))
        .collect();
    for (order, frames) in [("smooth", smooth), ("shuffled", shuffled)] {
        let mut out: Vec<Vec<BendTwist>> = tapes
            .iter()
            .map(|t| Vec::with_capacity(t.region_count()))
            .collect();
        let mut next = 0;
        let label = format!("vendor maths, full suit (8 tapes of 32 sensors), {order}");
        c.bench_function(&label, |b| {
            b.iter(|| {
                next = (next + 1) % FRAMES;
                for ((tape, frames), out) in tapes.iter().zip(&frames).zip(&mut out) {
                    tape.bend_twist_into(black_box(&frames[next]), out).unwrap();
                }
                black_box(&out);
            })
        });
    }
}

criterion_group!(benches, one_tape, full_suit);
criterion_main!(benches);
