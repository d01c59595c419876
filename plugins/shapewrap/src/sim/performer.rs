//! The simulated performer and suit: the true skeleton of a motion, turned into the
//! bend and twist each region must read, and then into the raw counts of the true
//! (factory) calibration: each tape's vendor files ([`super::factory`]), whose maths is
//! inverted.
//!
//! A region has two degrees of freedom, so each segment (at least three regions) makes
//! its bone's relative rotation as twist–bend–twist (`Rx(α) · Rz(β) · Rx(γ)`): its first
//! region twists, its middle regions share the bend, its last twists. Pure twist and pure
//! bend regions are exact under any interpolation interval, so the only error left in the
//! closed loop is what the counts' quantisation and noise put there. Glove segments have
//! one region each and hinge only.

use super::factory::SimTape;
use super::motion::{world_rotations, Motion};
use crate::body::{forward_kinematics, BodyModel, BodyPose, REGIONS_PER_TAPE};
use crate::calibration::{RegionAngles, TapeCalibration};
use crate::skeleton::{BodyPart, Joint, JOINT_COUNT};
use crate::subject::Subject;
use glam::{DMat3, Quat};
use rand::{Rng, SeedableRng};
use std::f64::consts::PI;
use std::path::Path;

/// Serial numbers of the simulated tapes, by [`BodyPart::index`]. The gloves have
/// serials below 4096, so both frame variants of the protocol are exercised.
pub const SIM_SERIALS: [u16; 8] = [5101, 5102, 5103, 5104, 5105, 5106, 2107, 2108];

/// A performer of a given subject wearing a simulated suit.
#[derive(Clone, Debug)]
pub struct SimPerformer {
    model: BodyModel,
    /// How each tape really sits on each bone (`C`): a few degrees off, per performer.
    mounts: [Quat; JOINT_COUNT],
    calibrations: Vec<TapeCalibration>,
    /// Each tape's factory files in the vendor's format, by [`BodyPart::index`].
    tapes: Vec<SimTape>,
}

impl SimPerformer {
    /// A performer whose suit fits and whose tapes are calibrated as `seed` says.
    pub fn new(subject: Subject, seed: u64) -> Self {
        let model = BodyModel::new(subject, 5);
        let mut rng = rand::rngs::SmallRng::seed_from_u64(seed);
        let mut mounts = [Quat::IDENTITY; JOINT_COUNT];
        for part in BodyPart::ALL.iter().filter(|p| !p.is_hand()) {
            for chain in &model.layout(*part).chains {
                for segment in &chain.segments {
                    let axis = glam::Vec3::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                    )
                    .normalize_or(glam::Vec3::X);
                    let angle = rng.random_range(-5f32..5.0).to_radians();
                    mounts[segment.joint.index()] = Quat::from_axis_angle(axis, angle);
                }
            }
        }
        let tapes: Vec<SimTape> = BodyPart::ALL
            .iter()
            .map(|p| {
                let lengths: Vec<f64> = model
                    .layout(*p)
                    .region_lengths()
                    .iter()
                    .map(|l| f64::from(*l))
                    .collect();
                SimTape::new(*p, SIM_SERIALS[p.index()], &lengths, seed)
            })
            .collect();
        let calibrations = tapes
            .iter()
            .map(|tape| {
                TapeCalibration::from_texts(
                    Path::new(&tape.settings_name()),
                    tape.settings_text.as_bytes(),
                    tape.calibration_text.as_bytes(),
                )
                .expect("a simulated tape's files read back")
            })
            .collect();
        SimPerformer {
            model,
            mounts,
            calibrations,
            tapes,
        }
    }

    pub fn subject(&self) -> &Subject {
        self.model.subject()
    }

    /// The true calibration of a tape (what its factory files hold), read as the live
    /// pipeline reads it.
    pub fn calibration(&self, part: BodyPart) -> &TapeCalibration {
        &self.calibrations[part.index()]
    }

    /// A tape's factory files in the vendor's format, and the maths they give.
    pub fn tape(&self, part: BodyPart) -> &SimTape {
        &self.tapes[part.index()]
    }

    /// The true mounting rotations, for checking homing.
    pub fn mounts(&self) -> &[Quat; JOINT_COUNT] {
        &self.mounts
    }

    /// The true pose of a motion at time `t`.
    pub fn truth(&self, motion: Motion, t: f32) -> BodyPose {
        // built field by field: `BodyPose::homing` would solve a pose only to replace it
        let mut pose = BodyPose {
            positions: [glam::Vec3::ZERO; JOINT_COUNT],
            rotations: world_rotations(self.model.homing_rotations(), &motion.local_rotations(t)),
            present: [false; BodyPart::ALL.len()],
            tapes: Default::default(),
            sequence: 0,
        };
        forward_kinematics(
            self.subject(),
            self.model.offsets(),
            &pose.rotations,
            &mut pose.positions,
        );
        pose
    }

    /// The bend and twist every region of a tape reads in this pose.
    pub fn region_angles(&self, part: BodyPart, motion: Motion, t: f32) -> Vec<RegionAngles> {
        match motion {
            Motion::Flat => vec![RegionAngles::default(); REGIONS_PER_TAPE],
            _ => self.region_angles_in(part, &self.truth(motion, t)),
        }
    }

    /// The bend and twist every region of a tape reads in a true pose.
    fn region_angles_in(&self, part: BodyPart, truth: &BodyPose) -> Vec<RegionAngles> {
        let mut angles = vec![RegionAngles::default(); REGIONS_PER_TAPE];
        let rotation = |j: Joint| truth.rotations[j.index()].as_dquat();
        for chain in &self.model.layout(part).chains {
            let mut frame = rotation(chain.parent) * chain.base_rotation.as_dquat();
            let mut r = chain.first_region;
            for segment in &chain.segments {
                let next = rotation(segment.joint) * self.mounts[segment.joint.index()].as_dquat();
                let relative = DMat3::from_quat((frame.inverse() * next).normalize());
                segment_angles(&relative, &mut angles[r..r + segment.regions]);
                r += segment.regions;
                frame = next;
            }
        }
        angles
    }

    /// Every tape's region angles in this pose, by [`BodyPart::index`]: the true pose is
    /// worked out once for all of them.
    pub fn all_region_angles(&self, motion: Motion, t: f32) -> Vec<Vec<RegionAngles>> {
        if motion == Motion::Flat {
            return vec![vec![RegionAngles::default(); REGIONS_PER_TAPE]; BodyPart::ALL.len()];
        }
        let truth = self.truth(motion, t);
        BodyPart::ALL
            .iter()
            .map(|p| self.region_angles_in(*p, &truth))
            .collect()
    }

    /// A body model of this performer, homed on the exact angles of the homing pose.
    pub fn homed_model(&self, interval: u32) -> BodyModel {
        let mut model = BodyModel::new(self.subject().clone(), interval);
        let homing = self.all_region_angles(Motion::Homing, 0.0);
        model.capture_homing(&std::array::from_fn(|i| Some(&homing[i][..])));
        model
    }

    /// The raw counts a tape sends in this pose (before noise).
    pub fn counts(&self, part: BodyPart, motion: Motion, t: f32) -> Vec<u16> {
        let angles = self.region_angles(part, motion, t);
        self.tape(part).counts_for(&angles)
    }

    /// Every tape's raw counts in this pose, by [`BodyPart::index`].
    pub fn all_counts(&self, motion: Motion, t: f32) -> Vec<Vec<u16>> {
        let angles = self.all_region_angles(motion, t);
        BodyPart::ALL
            .iter()
            .zip(&angles)
            .map(|(p, a)| self.tape(*p).counts_for(a))
            .collect()
    }
}

/// Fills a segment's regions so that they make `relative` exactly.
fn segment_angles(relative: &DMat3, regions: &mut [RegionAngles]) {
    let k = regions.len();
    if k < 3 {
        // a hinge: pure bend (glove segments)
        let bend = relative.x_axis.y.atan2(relative.x_axis.x);
        regions[0] = RegionAngles {
            bend: bend as f32,
            twist: 0.0,
        };
        return;
    }
    let (alpha, beta, gamma) = twist_bend_twist(relative);
    regions[0] = RegionAngles {
        bend: 0.0,
        twist: alpha as f32,
    };
    for region in &mut regions[1..k - 1] {
        *region = RegionAngles {
            bend: (beta / (k - 2) as f64) as f32,
            twist: 0.0,
        };
    }
    regions[k - 1] = RegionAngles {
        bend: 0.0,
        twist: gamma as f32,
    };
}

/// `R = Rx(α) · Rz(β) · Rx(γ)`, choosing of the two solutions the one that twists less.
pub fn twist_bend_twist(r: &DMat3) -> (f64, f64, f64) {
    let x = r.x_axis; // R · e_x = (cos β, cos α sin β, sin α sin β)
    let sin_beta = x.y.hypot(x.z);
    let beta = sin_beta.atan2(x.x);
    let alpha = if sin_beta > 1e-9 { x.z.atan2(x.y) } else { 0.0 };
    let residual = DMat3::from_rotation_z(-beta) * DMat3::from_rotation_x(-alpha) * *r;
    let gamma = residual.y_axis.z.atan2(residual.y_axis.y);
    let wrap = |a: f64| (a + PI).rem_euclid(2.0 * PI) - PI;
    let other = (wrap(alpha + PI), -beta, wrap(gamma + PI));
    if other.0.abs() + other.2.abs() < alpha.abs() + gamma.abs() {
        other
    } else {
        (alpha, beta, gamma)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::TapeAngles;
    use glam::DQuat;

    #[test]
    fn twist_bend_twist_recomposes() {
        let mut rng = rand::rngs::SmallRng::seed_from_u64(3);
        for _ in 0..1000 {
            let q = DQuat::from_euler(
                glam::EulerRot::XYZ,
                rng.random_range(-PI..PI),
                rng.random_range(-PI..PI),
                rng.random_range(-PI..PI),
            );
            let r = DMat3::from_quat(q);
            let (a, b, g) = twist_bend_twist(&r);
            let back =
                DMat3::from_rotation_x(a) * DMat3::from_rotation_z(b) * DMat3::from_rotation_x(g);
            assert!(back.abs_diff_eq(r, 1e-9));
        }
        // near the identity there is nothing to twist
        let (a, b, g) = twist_bend_twist(&DMat3::from_rotation_z(-0.3));
        assert!(a.abs() < 1e-9 && (b + 0.3).abs() < 1e-9 && g.abs() < 1e-9);
    }

    /// Exact angles (no counts) give back the true pose to float precision.
    #[test]
    fn exact_angles_solve_to_the_truth() {
        let performer = SimPerformer::new(Subject::default(), 1);
        let mut model = performer.homed_model(5);
        for (j, (found, truth)) in model.mounts().iter().zip(performer.mounts()).enumerate() {
            assert!(found.angle_between(*truth) < 1e-4, "{}", Joint::ALL[j]);
        }
        let mut pose = BodyPose::homing(&model);
        for motion in Motion::LIBRARY {
            for step in 0..20 {
                let t = step as f32 * 0.173;
                let sample = performer.all_region_angles(motion, t);
                let angles: TapeAngles = std::array::from_fn(|i| Some(&sample[i][..]));
                model.solve(&angles, &mut pose);
                let truth = performer.truth(motion, t);
                for joint in Joint::ALL {
                    let d = (pose.position(*joint) - truth.position(*joint)).length();
                    assert!(d < 0.05, "{motion} t={t} {joint}: {d} mm");
                    let a = pose.rotation(*joint).angle_between(truth.rotation(*joint));
                    assert!(a < 1e-3, "{motion} t={t} {joint}: {a} rad");
                }
            }
        }
    }

    /// Through the counts (made by the inverse of the vendor's maths, read back through
    /// it): quantisation alone, no serial line.
    #[test]
    fn quantised_counts_stay_within_a_millimetre() {
        let performer = SimPerformer::new(Subject::default(), 2);
        let mut model = BodyModel::new(Subject::default(), 5);
        let decode = |motion, t| -> Vec<Vec<RegionAngles>> {
            BodyPart::ALL
                .iter()
                .map(|p| {
                    let counts = performer.counts(*p, motion, t);
                    performer.calibration(*p).angles(&counts).unwrap()
                })
                .collect()
        };
        let homing = decode(Motion::Homing, 0.0);
        model.capture_homing(&std::array::from_fn(|i| Some(&homing[i][..])));
        let mut pose = BodyPose::homing(&model);
        let (mut max, mut sum, mut n) = (0f32, 0f64, 0);
        for motion in Motion::LIBRARY {
            for step in 0..50 {
                let t = step as f32 * 0.09;
                let sample = decode(motion, t);
                model.solve(&std::array::from_fn(|i| Some(&sample[i][..])), &mut pose);
                let truth = performer.truth(motion, t);
                for joint in Joint::ALL {
                    let d = (pose.position(*joint) - truth.position(*joint)).length();
                    max = max.max(d);
                    sum += d as f64;
                    n += 1;
                }
            }
        }
        let mean = sum / n as f64;
        eprintln!("quantised: max {max:.3} mm, mean {mean:.4} mm over {n} joint samples");
        assert!(max < 5.0 && mean < 1.0);
    }
}
