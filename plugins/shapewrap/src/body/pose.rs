//! The solved pose: every joint's position and bone orientation, and each tape's shape.
//! [`BodyModel`](super::model::BodyModel) writes it; the formats, the stream and the
//! avatar read it.

use crate::calibration::RegionAngles;
use crate::kinematics::{piece_end_points, ChainBase, ChainInput, Piece};
use crate::skeleton::{BodyPart, Joint, JOINT_COUNT};
use bevy_ecs::resource::Resource;
use glam::{Quat, Vec3};
use std::sync::Arc;

/// How a tape's chains run over its regions: what its shape is made from, besides the
/// angles. Shared by the model and every pose it solves.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TapeRuns {
    pub interval: u32,
    pub region_lengths: Vec<f32>,
    /// Each chain's pieces, from its clamp.
    pub chains: Vec<Vec<Piece>>,
}

/// One tape as solved: where each chain is clamped, in the body's orientation and
/// relative to `origin`, the position of the joint the tape is clamped to (mm), and the
/// angles it read. Its polylines are made from them on demand ([`TapeShape::chains`]):
/// the bones need only the frames.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TapeShape {
    pub origin: Vec3,
    /// Each chain's clamp frame and position (from `origin`).
    pub bases: Vec<ChainBase>,
    /// The bend and twist every region of the tape read (spare regions included).
    pub angles: Vec<RegionAngles>,
    pub runs: Arc<TapeRuns>,
}

impl TapeShape {
    /// How many chains were solved (none for a tape not present).
    pub fn chain_count(&self) -> usize {
        self.bases.len()
    }

    /// Every chain's points from `origin`: its clamp, then the end of each piece (every
    /// region's end, and the ends of bones inside regions).
    pub fn chains(&self) -> Vec<Vec<Vec3>> {
        self.bases
            .iter()
            .zip(&self.runs.chains)
            .map(|(base, pieces)| {
                piece_end_points(&ChainInput {
                    base: *base,
                    angles: &self.angles,
                    lengths: &self.runs.region_lengths,
                    pieces,
                    interval: self.runs.interval,
                })
            })
            .collect()
    }

    /// Every chain's points in the body frame.
    pub fn world_chains(&self) -> Vec<Vec<Vec3>> {
        let mut chains = self.chains();
        for point in chains.iter_mut().flatten() {
            *point += self.origin;
        }
        chains
    }
}

/// The performer's pose: every joint's position (mm) and bone orientation in the
/// internal frame, plus each present tape's shape.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct BodyPose {
    pub positions: [Vec3; JOINT_COUNT],
    pub rotations: [Quat; JOINT_COUNT],
    /// Which tapes fed this pose; the others' bones hold the homing pose.
    pub present: [bool; BodyPart::ALL.len()],
    pub tapes: [TapeShape; BodyPart::ALL.len()],
    /// Counts solved poses, so that systems can tell a new one.
    pub sequence: u64,
}

impl BodyPose {
    pub fn position(&self, joint: Joint) -> Vec3 {
        self.positions[joint.index()]
    }

    pub fn rotation(&self, joint: Joint) -> Quat {
        self.rotations[joint.index()]
    }

    pub fn is_present(&self, part: BodyPart) -> bool {
        self.present[part.index()]
    }
}

/// Region angles of each tape this sample, indexed by [`BodyPart::index`].
pub type TapeAngles<'a> = [Option<&'a [RegionAngles]>; BodyPart::ALL.len()];
