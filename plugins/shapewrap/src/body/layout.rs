//! Which regions of each tape measure which bone: the standard ShapeWrap II layout of a
//! 16-region tape (or glove) for each body part, from the subject's link lengths.

use crate::skeleton::{BodyPart, Digit, Joint, Side};
use crate::subject::Subject;
use glam::{Quat, Vec3};
use std::f32::consts::FRAC_PI_2;

/// A run of regions along one bone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// The joint whose bone the segment measures.
    pub joint: Joint,
    pub regions: usize,
    /// The tape length over this segment (mm), split evenly among its regions.
    pub length: f32,
}

/// One chain of regions and where it is clamped.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainLayout {
    /// The bone the chain's base is clamped to.
    pub parent: Joint,
    /// The base's rotation in the parent bone's frame.
    pub base_rotation: Quat,
    /// The base's position in the parent bone's frame, from the parent joint (mm).
    pub base_offset: Vec3,
    pub first_region: usize,
    pub segments: Vec<Segment>,
}

impl ChainLayout {
    pub fn region_count(&self) -> usize {
        self.segments.iter().map(|s| s.regions).sum()
    }
}

/// Which regions of a tape measure what.
#[derive(Clone, Debug, PartialEq)]
pub struct TapeLayout {
    pub part: BodyPart,
    /// All regions of the tape, spare ones included.
    pub regions: usize,
    pub chains: Vec<ChainLayout>,
}

/// Regions on every tape and glove of the suit: 32 sensors, 4 LED groups.
pub const REGIONS_PER_TAPE: usize = 16;

impl TapeLayout {
    /// The standard ShapeWrap II layout of a 16-region tape for this part.
    pub fn standard(part: BodyPart, subject: &Subject) -> TapeLayout {
        use Joint::*;
        let seg = |joint, regions, length| Segment {
            joint,
            regions,
            length,
        };
        let side = |left| if left { Side::Left } else { Side::Right };
        let lateral = |s: Side| if s == Side::Left { -1.0 } else { 1.0 };
        let up = Quat::from_rotation_z(FRAC_PI_2);
        let chain = |parent, base_rotation, base_offset, segments| ChainLayout {
            parent,
            base_rotation,
            base_offset,
            first_region: 0,
            segments,
        };
        let chains = match part {
            BodyPart::Back => vec![chain(
                Hips,
                up,
                Vec3::new(-100.0, 0.0, 0.0),
                vec![
                    seg(Spine, 8, subject.lumbar),
                    seg(Thoracic, 8, subject.thoracic),
                ],
            )],
            BodyPart::Head => vec![chain(
                Thoracic,
                Quat::IDENTITY,
                Vec3::new(subject.thoracic, 60.0, 0.0),
                vec![seg(Neck, 8, subject.neck), seg(Head, 8, subject.head)],
            )],
            BodyPart::LeftArm | BodyPart::RightArm => {
                let s = side(part == BodyPart::LeftArm);
                let [collar, shoulder, elbow, wrist, knuckle, _] = Joint::arm(s);
                vec![chain(
                    Hips,
                    up,
                    Vec3::new(-110.0, 60.0, 60.0 * lateral(s)),
                    vec![
                        seg(collar, 4, subject.lumbar + subject.thoracic),
                        seg(shoulder, 3, subject.upper_arm),
                        seg(elbow, 3, subject.forearm),
                        seg(wrist, 3, subject.hand),
                        seg(knuckle, 3, subject.finger),
                    ],
                )]
            }
            BodyPart::LeftLeg | BodyPart::RightLeg => {
                let s = side(part == BodyPart::LeftLeg);
                let [hip, knee, ankle, foot_knuckle, _] = Joint::leg(s);
                vec![chain(
                    Hips,
                    Quat::from_rotation_z(-FRAC_PI_2),
                    Vec3::new(0.0, 0.0, (subject.hip_width / 2.0 + 80.0) * lateral(s)),
                    vec![
                        seg(hip, 5, subject.thigh),
                        seg(knee, 5, subject.shin),
                        seg(ankle, 3, subject.foot),
                        seg(foot_knuckle, 3, subject.toe),
                    ],
                )]
            }
            BodyPart::LeftHand | BodyPart::RightHand => {
                let s = side(part == BodyPart::LeftHand);
                let hand = &subject.hand_geometry;
                Digit::ALL
                    .iter()
                    .enumerate()
                    .map(|(d, digit)| {
                        let joints = Joint::digit(s, *digit);
                        let [along, thumbward] = hand.bases[d];
                        chain(
                            Joint::arm(s)[3],
                            digit_base_rotation(s, hand.splay_degrees[d]),
                            Vec3::new(along, thumbward, 0.0),
                            (0..3)
                                .map(|b| seg(joints[b], 1, hand.bones[d][b]))
                                .collect(),
                        )
                    })
                    .collect()
            }
        };
        let mut layout = TapeLayout {
            part,
            regions: REGIONS_PER_TAPE,
            chains,
        };
        let mut next = 0;
        for chain in &mut layout.chains {
            chain.first_region = next;
            next += chain.region_count();
        }
        debug_assert!(next <= layout.regions);
        layout
    }

    /// How many regions the chains read, from the first: a calibration with fewer
    /// cannot feed this layout.
    pub fn regions_used(&self) -> usize {
        self.chains
            .iter()
            .map(|c| c.first_region + c.region_count())
            .max()
            .unwrap_or(0)
    }

    /// Region lengths (mm) for every region of the tape.
    pub fn region_lengths(&self) -> Vec<f32> {
        let mut lengths = vec![0.0; self.regions];
        for chain in &self.chains {
            let mut r = chain.first_region;
            for segment in &chain.segments {
                for _ in 0..segment.regions {
                    lengths[r] = segment.length / segment.regions as f32;
                    r += 1;
                }
            }
        }
        lengths
    }
}

/// The regions the `part` tape's standard layout reads (the subject changes lengths, not
/// region counts): what its calibration must cover.
pub fn regions_needed(part: BodyPart) -> usize {
    TapeLayout::standard(part, &Subject::default()).regions_used()
}

/// A digit's base bone in the hand's frame: fanned out by its splay about the palm
/// normal, then turned so that its hinge lies across the palm.
fn digit_base_rotation(side: Side, splay_degrees: f32) -> Quat {
    let roll = if side == Side::Left {
        FRAC_PI_2
    } else {
        -FRAC_PI_2
    };
    Quat::from_rotation_z(splay_degrees.to_radians()) * Quat::from_rotation_x(roll)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_layout_fits_its_tape() {
        let subject = Subject::default();
        for part in BodyPart::ALL {
            let layout = TapeLayout::standard(part, &subject);
            assert!(layout
                .chains
                .iter()
                .all(|c| c.parent == layout.chains[0].parent));
            let used: usize = layout.chains.iter().map(ChainLayout::region_count).sum();
            assert!(used <= layout.regions, "{part}");
            let lengths = layout.region_lengths();
            assert_eq!(lengths.len(), REGIONS_PER_TAPE);
        }
    }
}
