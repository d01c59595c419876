//! Mirror mode: the pose as the performer sees themselves in a mirror, left and right
//! swapped and reflected through their own plane of symmetry. In our frame (X forward,
//! Y up, Z right), so that the mannequin's tape lines, the driven bones and the pick
//! spheres all mirror alike.

use glam::{Quat, Vec3};
use shapewrap::{BodyPose, Joint};

/// The pose as seen in a mirror: reflected through the performer's own plane of
/// symmetry (our Z, to the right, turned round) with left and right swapped.
pub fn mirror(pose: &BodyPose) -> BodyPose {
    let mut out = pose.clone();
    for joint in Joint::ALL {
        let other = counterpart(*joint).index();
        let q: Quat = pose.rotations[other];
        out.positions[joint.index()] = mirror_point(pose.positions[other]);
        // a reflection through the XY plane turns a rotation's axis by −M and keeps its angle
        out.rotations[joint.index()] = Quat::from_xyzw(-q.x, -q.y, q.z, q.w);
    }
    out
}

/// A point (our frame) reflected through the performer's plane of symmetry, as mirror
/// mode shows it.
pub fn mirror_point(p: Vec3) -> Vec3 {
    Vec3::new(p.x, p.y, -p.z)
}

/// The same joint on the other side (itself on the midline).
pub fn counterpart(joint: Joint) -> Joint {
    let name = joint.name();
    let other = if let Some(rest) = name.strip_prefix("Left") {
        format!("Right{rest}")
    } else if let Some(rest) = name.strip_prefix("Right") {
        format!("Left{rest}")
    } else {
        return joint;
    };
    *Joint::ALL
        .iter()
        .find(|j| j.name() == other)
        .expect("every side joint has its counterpart")
}
