//! Which stretch of each tape measures which bone: a tape's regions and sub-steps, and
//! its chains of segments, each segment ending at a vertex (sub-step) of the tape. The
//! standard layout here is the one used before a tape's files are known (16 regions);
//! [`super::fit`] makes a tape's layout from its vendor files.

use crate::kinematics::Piece;
use crate::skeleton::{BodyPart, Digit, Joint, Side};
use crate::subject::Subject;
use glam::{Quat, Vec3};
use std::f32::consts::FRAC_PI_2;

/// A stretch of tape along one bone, or over bones another tape measures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// The joint whose bone the segment measures; `None` where the tape only runs over
    /// bones that another tape measures (the head tape up the spine, the back tape's
    /// neck).
    pub joint: Option<Joint>,
    /// The vertex where the segment ends: sub-steps from the tape's base (0 to interval ·
    /// regions).
    pub end: usize,
}

/// One chain of segments and where it is clamped.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainLayout {
    /// The bone the chain's clamp is fixed to.
    pub parent: Joint,
    /// The tape frame at the clamp, in the parent bone's frame.
    pub base_rotation: Quat,
    /// The clamp's position in the parent bone's frame, from the parent joint (mm).
    pub base_offset: Vec3,
    /// The vertex at the clamp, where the first segment starts (the tape before it, the
    /// lead, measures nothing).
    pub start: usize,
    pub segments: Vec<Segment>,
}

/// A chain cut into the pieces the kinematics solves: at every region's end and every
/// segment's end.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChainPieces {
    pub pieces: Vec<Piece>,
    /// Per segment, how many pieces run up to its end (its frame is the end of the last
    /// of them; 0: the clamp's frame).
    pub segment_ends: Vec<usize>,
}

impl ChainLayout {
    /// The vertex where the last segment ends.
    pub fn end(&self) -> usize {
        self.segments.last().map_or(self.start, |s| s.end)
    }

    /// The chain's pieces on a tape of `interval` sub-steps per region.
    pub fn pieces(&self, interval: u32) -> ChainPieces {
        let n = interval.max(1) as usize;
        let mut out = ChainPieces::default();
        let mut at = self.start;
        for segment in &self.segments {
            while at < segment.end {
                let region_end = (at / n + 1) * n;
                let to = region_end.min(segment.end);
                out.pieces.push(Piece {
                    region: (at / n) as u16,
                    steps: (to - at) as u16,
                });
                at = to;
            }
            out.segment_ends.push(out.pieces.len());
        }
        out
    }
}

/// Which stretches of a tape measure what.
#[derive(Clone, Debug, PartialEq)]
pub struct TapeLayout {
    pub part: BodyPart,
    /// Sub-steps per region.
    pub interval: u32,
    /// Every region's length (mm), spare ones included.
    pub region_lengths: Vec<f32>,
    pub chains: Vec<ChainLayout>,
}

/// Regions of the standard layout's tapes and gloves: 32 sensors, 4 LED groups.
pub const REGIONS_PER_TAPE: usize = 16;

/// Where a body part's tape is clamped: the parent bone, the tape frame there and the
/// clamp's offset on the bone. The head tape is clamped at the base of the neck, or at
/// the small of the back when `head_from_hips` (a head tape that runs up the spine).
pub fn clamp(part: BodyPart, subject: &Subject, head_from_hips: bool) -> (Joint, Quat, Vec3) {
    let up = Quat::from_rotation_z(FRAC_PI_2);
    let lateral = |left: bool| if left { -1.0 } else { 1.0 };
    match part {
        BodyPart::Back => (Joint::Hips, up, Vec3::new(-100.0, 0.0, 0.0)),
        BodyPart::Head if head_from_hips => (Joint::Hips, up, Vec3::new(-110.0, 0.0, 0.0)),
        BodyPart::Head => (
            Joint::Thoracic,
            Quat::IDENTITY,
            Vec3::new(subject.thoracic, 60.0, 0.0),
        ),
        BodyPart::LeftArm | BodyPart::RightArm => (
            Joint::Hips,
            up,
            Vec3::new(-110.0, 60.0, 60.0 * lateral(part == BodyPart::LeftArm)),
        ),
        BodyPart::LeftLeg | BodyPart::RightLeg => (
            Joint::Hips,
            Quat::from_rotation_z(-FRAC_PI_2),
            Vec3::new(
                0.0,
                0.0,
                (subject.hip_width / 2.0 + 80.0) * lateral(part == BodyPart::LeftLeg),
            ),
        ),
        BodyPart::LeftHand | BodyPart::RightHand => {
            let side = if part == BodyPart::LeftHand {
                Side::Left
            } else {
                Side::Right
            };
            (Joint::arm(side)[3], Quat::IDENTITY, Vec3::ZERO)
        }
    }
}

impl TapeLayout {
    /// The standard layout of a 16-region tape for this part, each bone on whole
    /// regions (lengths from the subject), at `interval` sub-steps per region.
    pub fn standard(part: BodyPart, subject: &Subject, interval: u32) -> TapeLayout {
        use Joint::*;
        if part.is_hand() {
            let lengths = glove_region_lengths(subject);
            return TapeLayout::glove(part, subject, interval, lengths);
        }
        // (joint, regions, length of the bone's tape)
        let bones: Vec<(Joint, usize, f32)> = match part {
            BodyPart::Back => vec![(Spine, 8, subject.lumbar), (Thoracic, 8, subject.thoracic)],
            BodyPart::Head => vec![(Neck, 8, subject.neck), (Head, 8, subject.head)],
            BodyPart::LeftArm | BodyPart::RightArm => {
                let side = if part == BodyPart::LeftArm {
                    Side::Left
                } else {
                    Side::Right
                };
                let [collar, shoulder, elbow, wrist, knuckle, _] = Joint::arm(side);
                vec![
                    (collar, 4, subject.lumbar + subject.thoracic),
                    (shoulder, 3, subject.upper_arm),
                    (elbow, 3, subject.forearm),
                    (wrist, 3, subject.hand),
                    (knuckle, 3, subject.finger),
                ]
            }
            _ => {
                let side = if part == BodyPart::LeftLeg {
                    Side::Left
                } else {
                    Side::Right
                };
                let [hip, knee, ankle, foot_knuckle, _] = Joint::leg(side);
                vec![
                    (hip, 5, subject.thigh),
                    (knee, 5, subject.shin),
                    (ankle, 3, subject.foot),
                    (foot_knuckle, 3, subject.toe),
                ]
            }
        };
        let n = interval.max(1) as usize;
        let mut region_lengths = Vec::with_capacity(REGIONS_PER_TAPE);
        let mut segments = Vec::with_capacity(bones.len());
        for (joint, regions, length) in bones {
            region_lengths.extend(std::iter::repeat_n(length / regions as f32, regions));
            segments.push(Segment {
                joint: Some(joint),
                end: region_lengths.len() * n,
            });
        }
        region_lengths.resize(REGIONS_PER_TAPE, 0.0);
        let (parent, base_rotation, base_offset) = clamp(part, subject, false);
        TapeLayout {
            part,
            interval: interval.max(1),
            region_lengths,
            chains: vec![ChainLayout {
                parent,
                base_rotation,
                base_offset,
                start: 0,
                segments,
            }],
        }
    }

    /// A ShapeHand glove's layout: five chains, one per digit, thumb first, each of three
    /// regions (one per bone) from the digit's base on the hand, on a glove of at least
    /// [`GLOVE_REGIONS`] regions of these lengths.
    pub fn glove(
        part: BodyPart,
        subject: &Subject,
        interval: u32,
        region_lengths: Vec<f32>,
    ) -> TapeLayout {
        let side = if part == BodyPart::LeftHand {
            Side::Left
        } else {
            Side::Right
        };
        let hand = &subject.hand_geometry;
        let n = interval.max(1) as usize;
        let (parent, _, _) = clamp(part, subject, false);
        let chains = Digit::ALL
            .iter()
            .enumerate()
            .map(|(d, digit)| {
                let joints = Joint::digit(side, *digit);
                let [along, thumbward] = hand.bases[d];
                let first = 3 * d * n;
                ChainLayout {
                    parent,
                    base_rotation: digit_base_rotation(side, hand.splay_degrees[d]),
                    base_offset: Vec3::new(along, thumbward, 0.0),
                    start: first,
                    segments: (0..3)
                        .map(|b| Segment {
                            joint: Some(joints[b]),
                            end: first + (b + 1) * n,
                        })
                        .collect(),
                }
            })
            .collect();
        TapeLayout {
            part,
            interval: interval.max(1),
            region_lengths,
            chains,
        }
    }

    /// All regions of the tape, spare ones included.
    pub fn regions(&self) -> usize {
        self.region_lengths.len()
    }

    /// How many regions the chains read, from the first: angles of fewer regions cannot
    /// feed this layout.
    pub fn regions_used(&self) -> usize {
        let n = self.interval.max(1) as usize;
        self.chains
            .iter()
            .map(|c| c.end().div_ceil(n))
            .max()
            .unwrap_or(0)
    }

    /// The joints whose bones this tape measures.
    pub fn measured_joints(&self) -> impl Iterator<Item = Joint> + '_ {
        self.chains
            .iter()
            .flat_map(|c| c.segments.iter().filter_map(|s| s.joint))
    }
}

/// Regions a glove's layout reads: three per digit.
pub const GLOVE_REGIONS: usize = 15;

/// The standard glove's region lengths: each digit bone's, and a spare region.
fn glove_region_lengths(subject: &Subject) -> Vec<f32> {
    let mut lengths: Vec<f32> = subject
        .hand_geometry
        .bones
        .iter()
        .flatten()
        .copied()
        .collect();
    lengths.resize(REGIONS_PER_TAPE, 0.0);
    lengths
}

/// The regions the `part` tape's standard layout reads (the subject changes lengths, not
/// region counts).
pub fn regions_needed(part: BodyPart) -> usize {
    TapeLayout::standard(part, &Subject::default(), 1).regions_used()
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
    fn every_standard_layout_fits_its_tape() {
        let subject = Subject::default();
        for part in BodyPart::ALL {
            let layout = TapeLayout::standard(part, &subject, 5);
            assert!(layout
                .chains
                .iter()
                .all(|c| c.parent == layout.chains[0].parent));
            assert_eq!(layout.regions(), REGIONS_PER_TAPE);
            assert!(layout.regions_used() <= layout.regions(), "{part}");
            for chain in &layout.chains {
                let cut = chain.pieces(5);
                // whole regions only
                assert!(cut.pieces.iter().all(|p| p.steps == 5), "{part}");
                assert_eq!(cut.segment_ends.len(), chain.segments.len());
            }
        }
        assert_eq!(regions_needed(BodyPart::LeftArm), 16);
        assert_eq!(regions_needed(BodyPart::LeftHand), 15);
    }

    #[test]
    fn a_segment_ending_inside_a_region_cuts_it_in_two() {
        let chain = ChainLayout {
            parent: Joint::Hips,
            base_rotation: Quat::IDENTITY,
            base_offset: Vec3::ZERO,
            start: 3,
            segments: vec![
                Segment {
                    joint: None,
                    end: 7,
                },
                Segment {
                    joint: Some(Joint::Spine),
                    end: 15,
                },
            ],
        };
        let cut = chain.pieces(5);
        let pieces: Vec<(u16, u16)> = cut.pieces.iter().map(|p| (p.region, p.steps)).collect();
        assert_eq!(pieces, [(0, 2), (1, 2), (1, 3), (2, 5)]);
        assert_eq!(cut.segment_ends, [2, 4]);
    }
}
