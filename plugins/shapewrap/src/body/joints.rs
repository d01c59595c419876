//! Where each joint sits: its offset in its parent bone's frame from the subject's link
//! lengths, and joint positions from bone orientations (forward kinematics).

use crate::kinematics::rotate;
use crate::skeleton::{Digit, Joint, Side, JOINT_COUNT};
use crate::subject::Subject;
use glam::{Quat, Vec3, Vec3A};

/// Every joint's offset in its parent bone's frame (mm).
pub fn joint_offsets(subject: &Subject) -> [Vec3; JOINT_COUNT] {
    std::array::from_fn(|i| joint_offset(subject, Joint::ALL[i]))
}

/// The angle between two orientations (radians), precise near zero, where `acos` of
/// their dot product loses half its digits.
pub fn angle_between(a: Quat, b: Quat) -> f32 {
    let d = a.inverse() * b;
    2.0 * Vec3::new(d.x, d.y, d.z).length().atan2(d.w.abs())
}

/// Where a joint sits in its parent bone's frame (mm).
pub fn joint_offset(subject: &Subject, joint: Joint) -> Vec3 {
    use Joint::*;
    let along = |length: f32| Vec3::new(length, 0.0, 0.0);
    let name = joint.name();
    let left = name.starts_with("Left");
    let lateral = if left { -1.0 } else { 1.0 };
    match joint {
        Hips | Spine => Vec3::ZERO,
        Thoracic => along(subject.lumbar),
        Neck | LeftCollar | RightCollar => along(subject.thoracic),
        Head => along(subject.neck),
        HeadTop => along(subject.head),
        LeftShoulder | RightShoulder => along(subject.shoulder_width / 2.0),
        LeftElbow | RightElbow => along(subject.upper_arm),
        LeftWrist | RightWrist => along(subject.forearm),
        LeftKnuckle | RightKnuckle => along(subject.hand),
        LeftFingerTip | RightFingerTip => along(subject.finger),
        LeftHip | RightHip => Vec3::new(0.0, 0.0, lateral * subject.hip_width / 2.0),
        LeftKnee | RightKnee => along(subject.thigh),
        LeftAnkle | RightAnkle => along(subject.shin),
        LeftFootKnuckle | RightFootKnuckle => along(subject.foot),
        LeftToeTip | RightToeTip => along(subject.toe),
        _ => {
            // a digit joint
            let side = if left { Side::Left } else { Side::Right };
            let (d, b) = Digit::ALL
                .iter()
                .enumerate()
                .find_map(|(d, digit)| {
                    let joints = Joint::digit(side, *digit);
                    joints.iter().position(|j| *j == joint).map(|b| (d, b))
                })
                .expect("every other joint is a digit joint");
            let hand = &subject.hand_geometry;
            if b == 0 {
                let [along_hand, thumbward] = hand.bases[d];
                Vec3::new(along_hand, thumbward, 0.0)
            } else {
                along(hand.bones[d][b - 1])
            }
        }
    }
}

/// Each joint's parent index (the root's own index for the root).
const PARENTS: [usize; JOINT_COUNT] = {
    let mut parents = [0; JOINT_COUNT];
    let mut j = 0;
    while j < JOINT_COUNT {
        parents[j] = match Joint::ALL[j].parent() {
            Some(p) => p as usize,
            None => j,
        };
        j += 1;
    }
    parents
};

/// The foot joints the body stands on.
const FOOT_JOINTS: [Joint; 6] = [
    Joint::LeftAnkle,
    Joint::LeftFootKnuckle,
    Joint::LeftToeTip,
    Joint::RightAnkle,
    Joint::RightFootKnuckle,
    Joint::RightToeTip,
];

/// Joint positions from bone orientations: hips first, each joint at its offset in its
/// parent's bone frame; then the whole body is raised or lowered so that its lowest foot
/// joint is `ankle_height` above the floor (y = 0).
///
/// Inlined into the solve (and so built for AVX2 with it), and worked in `Vec3A`, whose
/// adds need no shuffling, before the positions are written out once.
#[inline(always)]
pub fn forward_kinematics(
    subject: &Subject,
    offsets: &[Vec3; JOINT_COUNT],
    rotations: &[Quat; JOINT_COUNT],
    positions: &mut [Vec3; JOINT_COUNT],
) {
    let mut world = [Vec3A::ZERO; JOINT_COUNT];
    world[Joint::Hips.index()] = Vec3A::new(0.0, subject.standing_hip_height(), 0.0);
    for (j, parent) in PARENTS.iter().enumerate().skip(1) {
        world[j] = world[*parent] + rotate(rotations[*parent], offsets[j].into());
    }
    let lowest = FOOT_JOINTS
        .iter()
        .map(|j| world[j.index()].y)
        .fold(f32::INFINITY, f32::min);
    let lift = Vec3A::new(0.0, subject.ankle_height - lowest, 0.0);
    for (p, w) in positions.iter_mut().zip(&world) {
        *p = Vec3::from(*w + lift);
    }
}
