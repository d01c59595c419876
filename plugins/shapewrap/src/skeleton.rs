//! The shared vocabulary: body parts (one tape or glove each) and the joints of the
//! ShapeWrap skeleton.
//!
//! **The internal frame** (Measurand's own, used by every pose inside the studio): X
//! forward (the way the performer faced at homing), Y up, Z to the performer's right;
//! right-handed; millimetres. Each joint carries a position and the orientation of the
//! bone that starts at it, with the bone's local +X along the bone toward its child
//! joint (the manual's "default limb along +X"); local Z is the bone's main hinge axis.

use glam::Quat;
use serde::{Deserialize, Serialize};
use std::f32::consts::FRAC_PI_2;
use std::fmt;

/// One tape (or one ShapeHand glove) of the suit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BodyPart {
    LeftArm,
    RightArm,
    LeftLeg,
    RightLeg,
    Back,
    Head,
    LeftHand,
    RightHand,
}

impl BodyPart {
    pub const ALL: [BodyPart; 8] = [
        BodyPart::LeftArm,
        BodyPart::RightArm,
        BodyPart::LeftLeg,
        BodyPart::RightLeg,
        BodyPart::Back,
        BodyPart::Head,
        BodyPart::LeftHand,
        BodyPart::RightHand,
    ];

    pub fn index(self) -> usize {
        self as usize
    }

    /// The kebab-case name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            BodyPart::LeftArm => "left-arm",
            BodyPart::RightArm => "right-arm",
            BodyPart::LeftLeg => "left-leg",
            BodyPart::RightLeg => "right-leg",
            BodyPart::Back => "back",
            BodyPart::Head => "head",
            BodyPart::LeftHand => "left-hand",
            BodyPart::RightHand => "right-hand",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    pub fn is_hand(self) -> bool {
        matches!(self, BodyPart::LeftHand | BodyPart::RightHand)
    }
}

impl fmt::Display for BodyPart {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which side of the body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

macro_rules! joints {
    ($($joint:ident => $name:literal, $parent:expr;)*) => {
        /// Every joint of the ShapeWrap skeleton, parents before children.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Joint { $($joint),* }

        impl Joint {
            pub const ALL: &'static [Joint] = &[$(Joint::$joint),*];

            /// The joint's name: letters only, so BVH readers and DCC tools take it as is.
            pub fn name(self) -> &'static str {
                match self { $(Joint::$joint => $name),* }
            }

            /// The joint this one hangs from; `None` for the root.
            pub const fn parent(self) -> Option<Joint> {
                match self { $(Joint::$joint => $parent),* }
            }
        }
    };
}

use Joint as J;

joints! {
    Hips => "Hips", None;
    Spine => "Spine", Some(J::Hips);
    Thoracic => "Thoracic", Some(J::Spine);
    Neck => "Neck", Some(J::Thoracic);
    Head => "Head", Some(J::Neck);
    HeadTop => "HeadTop", Some(J::Head);
    LeftCollar => "LeftCollar", Some(J::Thoracic);
    LeftShoulder => "LeftShoulder", Some(J::LeftCollar);
    LeftElbow => "LeftElbow", Some(J::LeftShoulder);
    LeftWrist => "LeftWrist", Some(J::LeftElbow);
    LeftKnuckle => "LeftKnuckle", Some(J::LeftWrist);
    LeftFingerTip => "LeftFingerTip", Some(J::LeftKnuckle);
    RightCollar => "RightCollar", Some(J::Thoracic);
    RightShoulder => "RightShoulder", Some(J::RightCollar);
    RightElbow => "RightElbow", Some(J::RightShoulder);
    RightWrist => "RightWrist", Some(J::RightElbow);
    RightKnuckle => "RightKnuckle", Some(J::RightWrist);
    RightFingerTip => "RightFingerTip", Some(J::RightKnuckle);
    LeftHip => "LeftHip", Some(J::Hips);
    LeftKnee => "LeftKnee", Some(J::LeftHip);
    LeftAnkle => "LeftAnkle", Some(J::LeftKnee);
    LeftFootKnuckle => "LeftFootKnuckle", Some(J::LeftAnkle);
    LeftToeTip => "LeftToeTip", Some(J::LeftFootKnuckle);
    RightHip => "RightHip", Some(J::Hips);
    RightKnee => "RightKnee", Some(J::RightHip);
    RightAnkle => "RightAnkle", Some(J::RightKnee);
    RightFootKnuckle => "RightFootKnuckle", Some(J::RightAnkle);
    RightToeTip => "RightToeTip", Some(J::RightFootKnuckle);
    LeftThumbCmc => "LeftThumbCmc", Some(J::LeftWrist);
    LeftThumbMcp => "LeftThumbMcp", Some(J::LeftThumbCmc);
    LeftThumbIp => "LeftThumbIp", Some(J::LeftThumbMcp);
    LeftThumbTip => "LeftThumbTip", Some(J::LeftThumbIp);
    LeftIndexMcp => "LeftIndexMcp", Some(J::LeftWrist);
    LeftIndexPip => "LeftIndexPip", Some(J::LeftIndexMcp);
    LeftIndexDip => "LeftIndexDip", Some(J::LeftIndexPip);
    LeftIndexTip => "LeftIndexTip", Some(J::LeftIndexDip);
    LeftMiddleMcp => "LeftMiddleMcp", Some(J::LeftWrist);
    LeftMiddlePip => "LeftMiddlePip", Some(J::LeftMiddleMcp);
    LeftMiddleDip => "LeftMiddleDip", Some(J::LeftMiddlePip);
    LeftMiddleTip => "LeftMiddleTip", Some(J::LeftMiddleDip);
    LeftRingMcp => "LeftRingMcp", Some(J::LeftWrist);
    LeftRingPip => "LeftRingPip", Some(J::LeftRingMcp);
    LeftRingDip => "LeftRingDip", Some(J::LeftRingPip);
    LeftRingTip => "LeftRingTip", Some(J::LeftRingDip);
    LeftSmallMcp => "LeftSmallMcp", Some(J::LeftWrist);
    LeftSmallPip => "LeftSmallPip", Some(J::LeftSmallMcp);
    LeftSmallDip => "LeftSmallDip", Some(J::LeftSmallPip);
    LeftSmallTip => "LeftSmallTip", Some(J::LeftSmallDip);
    RightThumbCmc => "RightThumbCmc", Some(J::RightWrist);
    RightThumbMcp => "RightThumbMcp", Some(J::RightThumbCmc);
    RightThumbIp => "RightThumbIp", Some(J::RightThumbMcp);
    RightThumbTip => "RightThumbTip", Some(J::RightThumbIp);
    RightIndexMcp => "RightIndexMcp", Some(J::RightWrist);
    RightIndexPip => "RightIndexPip", Some(J::RightIndexMcp);
    RightIndexDip => "RightIndexDip", Some(J::RightIndexPip);
    RightIndexTip => "RightIndexTip", Some(J::RightIndexDip);
    RightMiddleMcp => "RightMiddleMcp", Some(J::RightWrist);
    RightMiddlePip => "RightMiddlePip", Some(J::RightMiddleMcp);
    RightMiddleDip => "RightMiddleDip", Some(J::RightMiddlePip);
    RightMiddleTip => "RightMiddleTip", Some(J::RightMiddleDip);
    RightRingMcp => "RightRingMcp", Some(J::RightWrist);
    RightRingPip => "RightRingPip", Some(J::RightRingMcp);
    RightRingDip => "RightRingDip", Some(J::RightRingPip);
    RightRingTip => "RightRingTip", Some(J::RightRingDip);
    RightSmallMcp => "RightSmallMcp", Some(J::RightWrist);
    RightSmallPip => "RightSmallPip", Some(J::RightSmallMcp);
    RightSmallDip => "RightSmallDip", Some(J::RightSmallPip);
    RightSmallTip => "RightSmallTip", Some(J::RightSmallDip);
}

/// How many joints the skeleton has.
pub const JOINT_COUNT: usize = Joint::ALL.len();

/// Our joints (each the start of its bone) and the Unity `HumanBodyBones` they drive
/// (the names VRM and Unity humanoids use). The arm tape's single finger and the end
/// joints have none.
/// The Unity humanoid bone a joint drives, if any.
pub fn humanoid_name(joint: Joint) -> Option<&'static str> {
    HUMANOID_BONES
        .iter()
        .find(|(j, _)| *j == joint)
        .map(|(_, name)| *name)
}

pub const HUMANOID_BONES: &[(Joint, &str)] = {
    use Joint::*;
    &[
        (Hips, "Hips"),
        (Spine, "Spine"),
        (Thoracic, "Chest"),
        (Neck, "Neck"),
        (Head, "Head"),
        (LeftCollar, "LeftShoulder"),
        (LeftShoulder, "LeftUpperArm"),
        (LeftElbow, "LeftLowerArm"),
        (LeftWrist, "LeftHand"),
        (RightCollar, "RightShoulder"),
        (RightShoulder, "RightUpperArm"),
        (RightElbow, "RightLowerArm"),
        (RightWrist, "RightHand"),
        (LeftHip, "LeftUpperLeg"),
        (LeftKnee, "LeftLowerLeg"),
        (LeftAnkle, "LeftFoot"),
        (LeftFootKnuckle, "LeftToes"),
        (RightHip, "RightUpperLeg"),
        (RightKnee, "RightLowerLeg"),
        (RightAnkle, "RightFoot"),
        (RightFootKnuckle, "RightToes"),
        (LeftThumbCmc, "LeftThumbProximal"),
        (LeftThumbMcp, "LeftThumbIntermediate"),
        (LeftThumbIp, "LeftThumbDistal"),
        (LeftIndexMcp, "LeftIndexProximal"),
        (LeftIndexPip, "LeftIndexIntermediate"),
        (LeftIndexDip, "LeftIndexDistal"),
        (LeftMiddleMcp, "LeftMiddleProximal"),
        (LeftMiddlePip, "LeftMiddleIntermediate"),
        (LeftMiddleDip, "LeftMiddleDistal"),
        (LeftRingMcp, "LeftRingProximal"),
        (LeftRingPip, "LeftRingIntermediate"),
        (LeftRingDip, "LeftRingDistal"),
        (LeftSmallMcp, "LeftLittleProximal"),
        (LeftSmallPip, "LeftLittleIntermediate"),
        (LeftSmallDip, "LeftLittleDistal"),
        (RightThumbCmc, "RightThumbProximal"),
        (RightThumbMcp, "RightThumbIntermediate"),
        (RightThumbIp, "RightThumbDistal"),
        (RightIndexMcp, "RightIndexProximal"),
        (RightIndexPip, "RightIndexIntermediate"),
        (RightIndexDip, "RightIndexDistal"),
        (RightMiddleMcp, "RightMiddleProximal"),
        (RightMiddlePip, "RightMiddleIntermediate"),
        (RightMiddleDip, "RightMiddleDistal"),
        (RightRingMcp, "RightRingProximal"),
        (RightRingPip, "RightRingIntermediate"),
        (RightRingDip, "RightRingDistal"),
        (RightSmallMcp, "RightLittleProximal"),
        (RightSmallPip, "RightLittleIntermediate"),
        (RightSmallDip, "RightLittleDistal"),
    ]
};

/// The five digits of a hand, thumb first.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Digit {
    Thumb,
    Index,
    Middle,
    Ring,
    Small,
}

impl Digit {
    pub const ALL: [Digit; 5] = [
        Digit::Thumb,
        Digit::Index,
        Digit::Middle,
        Digit::Ring,
        Digit::Small,
    ];
}

impl Joint {
    pub fn index(self) -> usize {
        self as usize
    }

    pub fn from_name(name: &str) -> Option<Joint> {
        Joint::ALL.iter().copied().find(|j| j.name() == name)
    }

    /// End joints carry no bone of their own: their orientation is their parent's.
    pub fn is_end(self) -> bool {
        self.name().ends_with("Tip") || self == Joint::HeadTop
    }

    /// The four joints of a digit, base first (for the thumb: CMC, MCP, IP, tip).
    pub fn digit(side: Side, digit: Digit) -> [Joint; 4] {
        use Joint::*;
        match (side, digit) {
            (Side::Left, Digit::Thumb) => [LeftThumbCmc, LeftThumbMcp, LeftThumbIp, LeftThumbTip],
            (Side::Left, Digit::Index) => [LeftIndexMcp, LeftIndexPip, LeftIndexDip, LeftIndexTip],
            (Side::Left, Digit::Middle) => {
                [LeftMiddleMcp, LeftMiddlePip, LeftMiddleDip, LeftMiddleTip]
            }
            (Side::Left, Digit::Ring) => [LeftRingMcp, LeftRingPip, LeftRingDip, LeftRingTip],
            (Side::Left, Digit::Small) => [LeftSmallMcp, LeftSmallPip, LeftSmallDip, LeftSmallTip],
            (Side::Right, Digit::Thumb) => {
                [RightThumbCmc, RightThumbMcp, RightThumbIp, RightThumbTip]
            }
            (Side::Right, Digit::Index) => {
                [RightIndexMcp, RightIndexPip, RightIndexDip, RightIndexTip]
            }
            (Side::Right, Digit::Middle) => [
                RightMiddleMcp,
                RightMiddlePip,
                RightMiddleDip,
                RightMiddleTip,
            ],
            (Side::Right, Digit::Ring) => [RightRingMcp, RightRingPip, RightRingDip, RightRingTip],
            (Side::Right, Digit::Small) => {
                [RightSmallMcp, RightSmallPip, RightSmallDip, RightSmallTip]
            }
        }
    }

    /// The arm chain of one side: collar, shoulder, elbow, wrist, knuckle, finger tip.
    pub fn arm(side: Side) -> [Joint; 6] {
        use Joint::*;
        match side {
            Side::Left => [
                LeftCollar,
                LeftShoulder,
                LeftElbow,
                LeftWrist,
                LeftKnuckle,
                LeftFingerTip,
            ],
            Side::Right => [
                RightCollar,
                RightShoulder,
                RightElbow,
                RightWrist,
                RightKnuckle,
                RightFingerTip,
            ],
        }
    }

    /// The leg chain of one side: hip, knee, ankle, foot knuckle, toe tip.
    pub fn leg(side: Side) -> [Joint; 5] {
        use Joint::*;
        match side {
            Side::Left => [LeftHip, LeftKnee, LeftAnkle, LeftFootKnuckle, LeftToeTip],
            Side::Right => [
                RightHip,
                RightKnee,
                RightAnkle,
                RightFootKnuckle,
                RightToeTip,
            ],
        }
    }

    /// The bone orientation of this joint in the homing pose: standing straight, arms
    /// horizontal forward with palms down, legs straight down, feet forward, head and
    /// back straight up.
    pub fn homing_rotation(self) -> Quat {
        let name = self.name();
        let left = name.starts_with("Left");
        let up = Quat::from_rotation_z(FRAC_PI_2); // +X along +Y, hinge along +Z
        if matches!(self, Joint::Hips) {
            return Quat::IDENTITY;
        }
        if matches!(
            self,
            Joint::Spine | Joint::Thoracic | Joint::Neck | Joint::Head | Joint::HeadTop
        ) {
            return up;
        }
        if name.contains("Collar") {
            // along the shoulder line, outward
            return Quat::from_rotation_y(if left { FRAC_PI_2 } else { -FRAC_PI_2 });
        }
        if name.contains("Hip") || name.contains("Knee") {
            return Quat::from_rotation_z(-FRAC_PI_2); // straight down, hinge along +Z
        }
        if name.contains("Ankle") || name.contains("Foot") || name.contains("Toe") {
            return Quat::IDENTITY; // forward along the floor
        }
        // arms forward, palms down: the elbow hinge is vertical
        let arm = Quat::from_rotation_x(if left { FRAC_PI_2 } else { -FRAC_PI_2 });
        let hand_parts = ["Thumb", "Index", "Middle", "Ring", "Small"];
        if hand_parts.iter().any(|d| name.contains(d)) {
            // fingers hinge across the palm: curling bends them toward the palm
            return arm * Quat::from_rotation_x(if left { FRAC_PI_2 } else { -FRAC_PI_2 });
        }
        arm
    }
}

impl fmt::Display for Joint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn parents_come_before_children() {
        for (i, joint) in Joint::ALL.iter().enumerate() {
            assert_eq!(joint.index(), i);
            if let Some(parent) = joint.parent() {
                assert!(parent.index() < i, "{joint}");
            }
        }
        assert_eq!(JOINT_COUNT, 68);
    }

    #[test]
    fn names_are_plain_identifiers() {
        for joint in Joint::ALL {
            assert!(joint.name().chars().all(|c| c.is_ascii_alphabetic()));
            assert_eq!(Joint::from_name(joint.name()), Some(*joint));
        }
    }

    #[test]
    fn homing_bones_point_where_the_pose_says() {
        let along = |j: Joint| j.homing_rotation() * Vec3::X;
        assert!(along(Joint::LeftShoulder).abs_diff_eq(Vec3::X, 1e-6));
        assert!(
            along(Joint::LeftCollar).abs_diff_eq(-Vec3::Z, 1e-6),
            "left is -Z"
        );
        assert!(along(Joint::RightCollar).abs_diff_eq(Vec3::Z, 1e-6));
        assert!(along(Joint::LeftKnee).abs_diff_eq(-Vec3::Y, 1e-6));
        assert!(along(Joint::Thoracic).abs_diff_eq(Vec3::Y, 1e-6));
        assert!(along(Joint::LeftAnkle).abs_diff_eq(Vec3::X, 1e-6));
        assert!(along(Joint::RightIndexPip).abs_diff_eq(Vec3::X, 1e-6));
        // palms down: curling a finger (positive turn about its hinge) points it down
        let curl = Joint::LeftIndexMcp.homing_rotation() * Quat::from_rotation_z(0.5) * Vec3::X;
        assert!(curl.y < -0.4, "{curl}");
        let curl = Joint::RightIndexMcp.homing_rotation() * Quat::from_rotation_z(0.5) * Vec3::X;
        assert!(curl.y < -0.4, "{curl}");
    }
}
