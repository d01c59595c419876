//! The simulated performer and suit: the true skeleton of a motion, turned into the
//! bend and twist each region must read, and then into the raw counts of the true
//! (factory) calibration: each tape's vendor files ([`super::factory`], built as
//! [`super::design`] says), whose maths is inverted.
//!
//! The body model the simulator works with is fitted from those files, as a studio's
//! is. Each bone's whole regions make its relative rotation ([`super::synthesis`]);
//! the lead, and tape running over bones another tape measures, lie straight.

use super::design::design;
use super::factory::SimTape;
use super::motion::{world_rotations, Motion};
use super::synthesis::segment_angles;
use crate::body::{forward_kinematics, BodyModel, BodyPose, DEFAULT_INTERVAL};
use crate::calibration::{RegionAngles, TapeCalibration};
use crate::skeleton::{BodyPart, JOINT_COUNT};
use crate::subject::Subject;
use crate::vendor::coefficients::TapeKind;
use crate::vendor::container::Document;
use crate::vendor::link_file::LinkFile;
use glam::{DMat3, Quat};
use rand::{Rng, SeedableRng};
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
        let tapes: Vec<SimTape> = BodyPart::ALL
            .iter()
            .map(|p| {
                let design = design(*p, SIM_SERIALS[p.index()], &subject);
                SimTape::from_spec(&design.spec, seed).with_link_text(design.link_text)
            })
            .collect();
        let calibrations: Vec<TapeCalibration> = tapes
            .iter()
            .map(|tape| {
                let link = tape.link_text.as_ref().map(|text| {
                    let path = tape.settings.linfile.clone().unwrap_or_default();
                    LinkFile::from_document(&path, Document::parse(text.as_bytes()))
                        .expect("a simulated link file reads back")
                });
                TapeCalibration::from_texts(
                    Path::new(&tape.settings_name()),
                    tape.settings_text.as_bytes(),
                    tape.calibration_text.as_bytes(),
                )
                .expect("a simulated tape's files read back")
                .with_link(link)
            })
            .collect();
        let mut model = BodyModel::new(subject, DEFAULT_INTERVAL);
        for (part, calibration) in BodyPart::ALL.iter().zip(&calibrations) {
            model
                .fit_files(*part, calibration)
                .expect("a simulated tape's files give its layout");
        }
        let mut rng = rand::rngs::SmallRng::seed_from_u64(seed);
        let mut mounts = [Quat::IDENTITY; JOINT_COUNT];
        for part in BodyPart::ALL.iter().filter(|p| !p.is_hand()) {
            for joint in model.layout(*part).measured_joints() {
                let axis = glam::Vec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                )
                .normalize_or(glam::Vec3::X);
                let angle = rng.random_range(-5f32..5.0).to_radians();
                mounts[joint.index()] = Quat::from_axis_angle(axis, angle);
            }
        }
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

    /// The body model fitted to this performer's tapes (not homed): what a studio makes
    /// of the suit's files.
    pub fn model(&self) -> &BodyModel {
        &self.model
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
            Motion::Flat => self.straight(part),
            _ => self.region_angles_in(part, &self.truth(motion, t)),
        }
    }

    /// Every region of a tape straight.
    fn straight(&self, part: BodyPart) -> Vec<RegionAngles> {
        vec![RegionAngles::default(); self.model.layout(part).regions()]
    }

    /// The bend and twist every region of a tape reads in a true pose.
    fn region_angles_in(&self, part: BodyPart, truth: &BodyPose) -> Vec<RegionAngles> {
        let layout = self.model.layout(part);
        let n = layout.interval as usize;
        let bend_only = self.tape(part).maths().kind() != TapeKind::Paired;
        let mut angles = self.straight(part);
        let rotation = |j: crate::skeleton::Joint| truth.rotations[j.index()].as_dquat();
        for chain in &layout.chains {
            let mut frame = rotation(chain.parent) * chain.base_rotation.as_dquat();
            let mut from = chain.start;
            for segment in &chain.segments {
                // the whole regions of the segment (the designs have no others)
                let regions = from.div_ceil(n)..segment.end / n;
                from = segment.end;
                let Some(joint) = segment.joint else {
                    continue; // straight: the frame goes on unturned
                };
                let next = rotation(joint) * self.mounts[joint.index()].as_dquat();
                let relative = DMat3::from_quat((frame.inverse() * next).normalize());
                if !regions.is_empty() {
                    segment_angles(&relative, layout.interval, bend_only, &mut angles[regions]);
                }
                frame = next;
            }
        }
        angles
    }

    /// Every tape's region angles in this pose, by [`BodyPart::index`]: the true pose is
    /// worked out once for all of them.
    pub fn all_region_angles(&self, motion: Motion, t: f32) -> Vec<Vec<RegionAngles>> {
        if motion == Motion::Flat {
            return BodyPart::ALL.iter().map(|p| self.straight(*p)).collect();
        }
        let truth = self.truth(motion, t);
        BodyPart::ALL
            .iter()
            .map(|p| self.region_angles_in(*p, &truth))
            .collect()
    }

    /// A body model of this performer, fitted to its tapes' files and homed on the
    /// exact angles of the homing pose.
    pub fn homed_model(&self) -> BodyModel {
        let mut model = self.model.clone();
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::{angle_between, TapeAngles};
    use crate::skeleton::Joint;

    /// Exact angles (no counts) give back the true pose to float precision.
    #[test]
    fn exact_angles_solve_to_the_truth() {
        let performer = SimPerformer::new(Subject::default(), 1);
        let mut model = performer.homed_model();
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
                    // precise near zero, where `Quat::angle_between`'s acos reads 1e-3
                    let a = angle_between(pose.rotation(*joint), truth.rotation(*joint));
                    assert!(a < 1e-4, "{motion} t={t} {joint}: {a} rad");
                }
            }
        }
    }

    /// Through the counts (made by the inverse of the vendor's maths, read back through
    /// it): quantisation alone, no serial line.
    #[test]
    fn quantised_counts_stay_within_a_millimetre() {
        let performer = SimPerformer::new(Subject::default(), 2);
        let mut model = performer.model().clone();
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
