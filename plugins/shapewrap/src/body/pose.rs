//! The solved pose: every joint's position and bone orientation, and each tape's shape.
//! [`BodyModel`](super::model::BodyModel) writes it; the formats, the stream and the
//! avatar read it.

use crate::calibration::RegionAngles;
use crate::skeleton::{BodyPart, Joint, JOINT_COUNT};
use bevy_ecs::resource::Resource;
use glam::{Quat, Vec3};

/// The solved shape of one tape: one polyline per chain, in the body's orientation and
/// relative to `origin`, the position of the joint the tape is clamped to (mm).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TapeShape {
    pub origin: Vec3,
    pub chains: Vec<Vec<Vec3>>,
    /// The bend and twist every region of the tape read (spare regions included).
    pub angles: Vec<RegionAngles>,
}

impl TapeShape {
    /// Every chain's points in the body frame.
    pub fn world_chains(&self) -> impl Iterator<Item = impl Iterator<Item = Vec3> + '_> + '_ {
        self.chains
            .iter()
            .map(|chain| chain.iter().map(|p| *p + self.origin))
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
