//! Body vocabulary the file formats, the stream and the avatar share, so that each
//! speaks of the body the same way:
//!
//! - the **T-pose** ([`t_pose`]): arms straight out at the sides, palms down, legs
//!   straight, feet forward; the rest pose of BVH files, of VMC and of glTF characters;
//! - **roll, pitch and yaw** ([`roll_pitch_yaw`]): ShapeRecorder's angles of a bone, in
//!   degrees: yaw first about +Y, pitch about the rotated +Z, roll about the doubly
//!   rotated +X (`R = Ry(yaw) · Rz(pitch) · Rx(roll)`); all zero is a limb along +X, in
//!   the internal frame ([`crate::skeleton`]). Where pitch is ±90° (a bone straight up or
//!   down: the spine and head at homing) yaw and roll turn about the same axis; roll is
//!   then 0.

use crate::body::BodyModel;
use crate::euler::{atan2_4, degrees_by_rotation, ScaledMatrices};
use crate::skeleton::{Digit, Joint, Side, JOINT_COUNT};
use glam::{Quat, Vec4};
use std::f32::consts::FRAC_PI_2;

/// The T-pose: the homing pose with the arms (and hands and fingers) turned from
/// forward to straight out at the sides.
pub fn t_pose(model: &BodyModel) -> [Quat; JOINT_COUNT] {
    let mut rest = *model.homing_rotations();
    for (side, out) in [(Side::Left, FRAC_PI_2), (Side::Right, -FRAC_PI_2)] {
        let arm = Joint::arm(side);
        let digits = Digit::ALL.iter().flat_map(|d| Joint::digit(side, *d));
        for joint in arm[1..].iter().copied().chain(digits) {
            rest[joint.index()] = Quat::from_rotation_y(out) * rest[joint.index()];
        }
    }
    rest
}

/// Roll, pitch and yaw (degrees) of a bone orientation: `R = Ry(yaw) · Rz(pitch) · Rx(roll)`.
pub fn roll_pitch_yaw(rotation: Quat) -> [f32; 3] {
    roll_pitch_yaw_4([rotation, Quat::IDENTITY, Quat::IDENTITY, Quat::IDENTITY])[0]
}

/// [`roll_pitch_yaw`] of four rotations at once, one per lane.
pub fn roll_pitch_yaw_4(q: [Quat; 4]) -> [[f32; 3]; 4] {
    let m = ScaledMatrices::new(q);
    let (m00, m20) = (m.entry(0, 0), m.entry(2, 0));
    // R · X = (cos yaw cos pitch, sin pitch, −sin yaw cos pitch); atan2 rather than asin
    // keeps full precision for bones near vertical (the spine and head); the second row
    // of R is (sin pitch, cos pitch cos roll, −cos pitch sin roll)
    let cos_pitch = (m00 * m00 + m20 * m20).sqrt();
    let pitch = atan2_4(m.entry(1, 0), cos_pitch);
    let mut yaw = atan2_4(-m20, m00);
    let mut roll = atan2_4(-m.entry(1, 2), m.entry(1, 1));
    let vertical = cos_pitch.cmple(Vec4::splat(1e-6) * m.norm());
    if vertical.any() {
        // straight up or down: R · Z = (sin yaw, 0, cos yaw) with roll taken as 0
        yaw = Vec4::select(vertical, atan2_4(m.entry(0, 2), m.entry(2, 2)), yaw);
        roll = Vec4::select(vertical, Vec4::ZERO, roll);
    }
    degrees_by_rotation(roll, pitch, yaw)
}

/// The rotation of roll, pitch and yaw in degrees (the inverse of [`roll_pitch_yaw`]).
pub fn from_roll_pitch_yaw([roll, pitch, yaw]: [f32; 3]) -> Quat {
    Quat::from_rotation_y(yaw.to_radians())
        * Quat::from_rotation_z(pitch.to_radians())
        * Quat::from_rotation_x(roll.to_radians())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn the_t_pose_holds_the_arms_out_at_the_sides() {
        let model = BodyModel::default();
        let rest = t_pose(&model);
        let homing = model.homing_rotations();
        // left is -Z, right +Z; the legs and spine keep their homing orientation
        let left = rest[Joint::LeftElbow.index()] * Vec3::X;
        let right = rest[Joint::RightElbow.index()] * Vec3::X;
        assert!(left.abs_diff_eq(-Vec3::Z, 1e-5), "{left}");
        assert!(right.abs_diff_eq(Vec3::Z, 1e-5), "{right}");
        for joint in [Joint::Hips, Joint::Spine, Joint::LeftKnee, Joint::Head] {
            assert_eq!(rest[joint.index()], homing[joint.index()], "{joint}");
        }
    }

    #[test]
    fn angles_follow_the_manuals_order() {
        // a pure yaw of 30° turns +X toward -Z (to the performer's left when facing +X)
        let q = Quat::from_rotation_y(30f32.to_radians());
        let [roll, pitch, yaw] = roll_pitch_yaw(q);
        assert!(roll.abs() < 1e-4 && pitch.abs() < 1e-4 && (yaw - 30.0).abs() < 1e-4);
        // pitch about Z raises the limb
        let [_, pitch, _] = roll_pitch_yaw(Quat::from_rotation_z(0.5));
        assert!((pitch - 0.5f32.to_degrees()).abs() < 1e-3);
        // and they recompose, in yaw, pitch, roll order
        let mut seed = 1u32;
        let mut next = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 8) as f32 / (1 << 24) as f32 * 2.0 - 1.0
        };
        for _ in 0..500 {
            let angles = [170.0 * next(), 85.0 * next(), 175.0 * next()];
            let q = from_roll_pitch_yaw(angles);
            let back = roll_pitch_yaw(q);
            for (a, b) in angles.iter().zip(back) {
                assert!((a - b).abs() < 0.01, "{angles:?} → {back:?}");
            }
        }
    }

    #[test]
    fn four_lanes_are_four_rotations() {
        let quats = [
            from_roll_pitch_yaw([10.0, 90.0, 30.0]),
            from_roll_pitch_yaw([-40.0, 20.0, 135.0]),
            from_roll_pitch_yaw([170.0, -60.0, -10.0]),
            Quat::from_xyzw(-0.2, 0.5, 0.1, 0.8).normalize(),
        ];
        let four = roll_pitch_yaw_4(quats);
        for (lane, q) in four.iter().zip(quats) {
            assert_eq!(*lane, roll_pitch_yaw(q));
        }
        assert_eq!(four[0][0], 0.0, "straight up: roll taken as 0");
        let [roll, pitch, yaw] = four[1];
        assert!(
            (roll + 40.0).abs() < 0.01 && (pitch - 20.0).abs() < 0.01 && (yaw - 135.0).abs() < 0.01
        );
    }

    #[test]
    fn straight_up_is_pitch_90_with_the_yaw_kept() {
        let q = Quat::from_rotation_y(0.3) * Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
        let [roll, pitch, yaw] = roll_pitch_yaw(q);
        assert!((pitch - 90.0).abs() < 0.05 && roll == 0.0);
        let back = from_roll_pitch_yaw([roll, pitch, yaw]);
        assert!((back * Vec3::Z).abs_diff_eq(q * Vec3::Z, 1e-3));
    }
}
