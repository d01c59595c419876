//! The fidelity table: per motion of the library, how far the solve's joints are from the
//! simulator's truth (position, mm) and its bones from the true bones (orientation,
//! degrees), mean and max over every joint of every sample, with the counts exact and
//! with count noise. Printed, not timed: `cargo bench -p shapewrap --bench fidelity`.
//!
//! Each tape's counts are made from the true pose through the inverse of its vendor
//! maths, decoded through its files as the studio decodes them, homed on the homing
//! pose's counts and solved by the model fitted from the files. The noise is Gaussian,
//! σ = 2 counts on every sensor (a still tape's counts wander by a few counts).

use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use shapewrap::body::{angle_between, TapeAngles};
use shapewrap::calibration::RegionAngles;
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyPart, BodyPose, Joint, Subject};

/// Samples per motion: 4 s at 100 Hz.
const SAMPLES: usize = 400;
/// The count noise's standard deviation.
const NOISE_COUNTS: f64 = 2.0;

fn main() {
    let performer = SimPerformer::new(Subject::default(), 1);
    let mut rng = rand::rngs::SmallRng::seed_from_u64(5);
    let noise = Normal::new(0.0, NOISE_COUNTS).expect("a finite σ");
    println!(
        "{:>14}  {:>21}  {:>21}",
        "", "noise off", "noise σ = 2 counts"
    );
    println!(
        "{:>14}  {:>10} {:>10}  {:>10} {:>10}",
        "motion", "mm mean/max", "° mean/max", "mm mean/max", "° mean/max"
    );
    for motion in Motion::LIBRARY {
        let mut cells = Vec::new();
        for noisy in [false, true] {
            let mut decode = |motion: Motion, t: f32| -> Vec<Vec<RegionAngles>> {
                BodyPart::ALL
                    .iter()
                    .map(|part| {
                        let mut counts = performer.counts(*part, motion, t);
                        if noisy {
                            for c in &mut counts {
                                let v = f64::from(*c) + noise.sample(&mut rng);
                                *c = v.round().clamp(0.0, 65535.0) as u16;
                            }
                        }
                        performer
                            .calibration(*part)
                            .angles(&counts)
                            .expect("the simulator's counts fit its files")
                    })
                    .collect()
            };
            let mut model = performer.model().clone();
            let homing = decode(Motion::Homing, 0.0);
            model.capture_homing(&std::array::from_fn(|i| Some(&homing[i][..])));
            let mut pose = BodyPose::homing(&model);
            let (mut mm, mut degrees) = (Stats::default(), Stats::default());
            for k in 0..SAMPLES {
                let t = k as f32 / 100.0;
                let sample = decode(motion, t);
                let angles: TapeAngles = std::array::from_fn(|i| Some(&sample[i][..]));
                model.solve(&angles, &mut pose);
                let truth = performer.truth(motion, t);
                for joint in Joint::ALL {
                    mm.add((pose.position(*joint) - truth.position(*joint)).length());
                    let off = angle_between(pose.rotation(*joint), truth.rotation(*joint));
                    degrees.add(off.to_degrees());
                }
            }
            cells.push(format!(
                "{:>5.2}/{:<5.2} {:>5.2}/{:<5.2}",
                mm.mean(),
                mm.max,
                degrees.mean(),
                degrees.max
            ));
        }
        println!("{:>14}  {}  {}", motion.name(), cells[0], cells[1]);
    }
}

#[derive(Default)]
struct Stats {
    sum: f64,
    count: usize,
    max: f32,
}

impl Stats {
    fn add(&mut self, value: f32) {
        self.sum += f64::from(value);
        self.count += 1;
        self.max = self.max.max(value);
    }

    fn mean(&self) -> f64 {
        self.sum / self.count.max(1) as f64
    }
}
