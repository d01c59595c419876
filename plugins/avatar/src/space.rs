//! Our frame and glTF's. Ours (the solver's, the joint-data files'): mm, X forward at
//! homing, Y up, Z right. glTF's: right-handed, X to the character's left, Y up, Z
//! forward, metres. The mannequin, retargeting and driving all convert through here.

use glam::{Quat, Vec3};
use std::f32::consts::FRAC_PI_2;

/// A point from our frame (mm: X forward, Y up, Z right) to glTF's (m).
pub fn gltf_point(p: Vec3) -> Vec3 {
    Vec3::new(-p.z, p.y, p.x) / 1000.0
}

/// From our frame to glTF's: a quarter turn about Y (forward to +Z, right to −X), the
/// turn [`gltf_point`] makes.
pub fn gltf_frame() -> Quat {
    Quat::from_rotation_y(-FRAC_PI_2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frame_turns_as_points_are_converted() {
        for p in [Vec3::X, Vec3::Y, Vec3::Z, Vec3::new(120.0, -40.0, 75.0)] {
            let turned = gltf_frame() * p / 1000.0;
            assert!((turned - gltf_point(p)).length() < 1e-6, "{p}");
        }
    }
}
