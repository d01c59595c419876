//! From bend and twist to a tape's shape: the SDK's chain of frames.
//!
//! A tape frame is a rotation whose columns are `U` (along the tape), `N = B × U` and `B`
//! (across the tape's width): local X, Y and Z. Each region's bend and twist are split
//! evenly into `interval` sub-steps; each sub-step first turns `B` about `U` by the twist
//! step, then `U` about the new `B` by the bend step (`M ← M · Rx(twist) · Rz(bend)`), and
//! then advances the position along the new `U` by the region length over `interval`.

use crate::calibration::RegionAngles;
use glam::{Mat3A, Vec3, Vec3A};

/// Where a chain starts: its base frame and position in the body's frame (mm).
#[derive(Clone, Copy, Debug)]
pub struct ChainBase {
    pub rotation: Mat3A,
    pub position: Vec3A,
}

/// The solved shape of one chain of regions.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChainShape {
    /// The tape frame at the end of each region.
    pub region_ends: Vec<Mat3A>,
    /// The base position and the position after every sub-step (mm).
    pub points: Vec<Vec3>,
}

/// Solves one chain. `lengths` holds one length per region (mm); `interval` ≥ 1.
pub fn solve_chain(
    base: ChainBase,
    angles: &[RegionAngles],
    lengths: &[f32],
    interval: u32,
    shape: &mut ChainShape,
) {
    debug_assert_eq!(angles.len(), lengths.len());
    let n = interval.max(1);
    let inv_n = 1.0 / n as f32;
    shape.region_ends.clear();
    shape.points.clear();
    shape.points.push(base.position.into());
    let mut m = base.rotation;
    let mut p = base.position;
    for (a, length) in angles.iter().zip(lengths) {
        let step = sub_step(a.twist * inv_n, a.bend * inv_n);
        let advance = length * inv_n;
        for _ in 0..n {
            m = m * step;
            p += m.x_axis * advance;
            shape.points.push(p.into());
        }
        shape.region_ends.push(m);
    }
}

/// `Rx(twist) · Rz(bend)` for one sub-step.
#[inline]
fn sub_step(twist: f32, bend: f32) -> Mat3A {
    let (st, ct) = sin_cos(twist);
    let (sb, cb) = sin_cos(bend);
    Mat3A::from_cols(
        Vec3A::new(cb, ct * sb, st * sb),
        Vec3A::new(-sb, ct * cb, st * cb),
        Vec3A::new(0.0, -st, ct),
    )
}

/// Sine and cosine; sub-step angles are small, where a short series is exact to f32
/// precision and several times faster than the library call.
#[inline]
fn sin_cos(x: f32) -> (f32, f32) {
    if x.abs() > 0.8 {
        return x.sin_cos();
    }
    let x2 = x * x;
    let sin = x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0))));
    let cos = 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0 * (1.0 - x2 / 56.0)));
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::{FRAC_PI_2, PI};

    fn base() -> ChainBase {
        ChainBase {
            rotation: Mat3A::IDENTITY,
            position: Vec3A::ZERO,
        }
    }

    fn solve(angles: &[RegionAngles], lengths: &[f32], interval: u32) -> ChainShape {
        let mut shape = ChainShape::default();
        solve_chain(base(), angles, lengths, interval, &mut shape);
        shape
    }

    #[test]
    fn series_matches_the_library() {
        for i in -800..=800 {
            let x = i as f32 / 1000.0;
            let (s, c) = sin_cos(x);
            assert!((s - x.sin()).abs() < 3e-7 && (c - x.cos()).abs() < 3e-7, "{x}");
        }
    }

    #[test]
    fn a_straight_tape_lies_along_x() {
        let shape = solve(&[RegionAngles::default(); 4], &[10.0, 20.0, 30.0, 40.0], 5);
        assert_eq!(shape.points.len(), 1 + 4 * 5);
        assert!((shape.points.last().unwrap().x - 100.0).abs() < 1e-4);
        assert!(shape.region_ends[3].abs_diff_eq(Mat3A::IDENTITY, 1e-6));
    }

    #[test]
    fn positive_bend_turns_toward_n_and_traces_an_arc() {
        // a quarter circle of radius r: arc length r·π/2
        let r = 100.0;
        let interval = 200;
        let shape = solve(
            &[RegionAngles { bend: FRAC_PI_2, twist: 0.0 }],
            &[r * FRAC_PI_2],
            interval,
        );
        let end = shape.region_ends[0];
        assert!(end.x_axis.abs_diff_eq(Vec3A::Y, 1e-5), "U now points along +N (+Y)");
        let tip = *shape.points.last().unwrap();
        // the SDK steps along the tangent after each rotation: error shrinks with interval
        assert!((tip - Vec3::new(r, r, 0.0)).length() < 1.0, "{tip}");
    }

    #[test]
    fn positive_twist_turns_b_right_handed_about_u() {
        let shape = solve(&[RegionAngles { bend: 0.0, twist: FRAC_PI_2 }], &[10.0], 5);
        let end = shape.region_ends[0];
        assert!(end.x_axis.abs_diff_eq(Vec3A::X, 1e-6));
        assert!(end.z_axis.abs_diff_eq(-Vec3A::Y, 1e-6), "B went from +Z to -Y");
    }

    #[test]
    fn twist_comes_before_bend_within_a_sub_step() {
        // with one sub-step, twist 90° then bend 90° turns U toward the *new* N (= +Z)
        let shape = solve(&[RegionAngles { bend: FRAC_PI_2, twist: FRAC_PI_2 }], &[1.0], 1);
        assert!(shape.region_ends[0].x_axis.abs_diff_eq(Vec3A::Z, 1e-6));
    }

    #[test]
    fn variable_region_lengths_and_large_angles() {
        let angles = [
            RegionAngles { bend: PI, twist: 0.0 },
            RegionAngles { bend: 0.0, twist: 0.0 },
        ];
        let shape = solve(&angles, &[50.0, 25.0], 1);
        // one sub-step of 180°: U reversed, then a straight 25 mm back along -X
        assert!(shape.region_ends[0].x_axis.abs_diff_eq(-Vec3A::X, 1e-6));
        let tip = *shape.points.last().unwrap();
        assert!((tip.x + 75.0).abs() < 1e-3, "{tip}");
    }

    #[test]
    fn frames_stay_orthonormal_over_a_long_tape() {
        let angles: Vec<RegionAngles> = (0..24)
            .map(|i| RegionAngles {
                bend: (i as f32 * 0.7).sin(),
                twist: (i as f32 * 1.3).cos(),
            })
            .collect();
        let shape = solve(&angles, &[40.0; 24], 5);
        let m = *shape.region_ends.last().unwrap();
        assert!((m.determinant() - 1.0).abs() < 1e-5);
        assert!((m.transpose() * m).abs_diff_eq(Mat3A::IDENTITY, 1e-5));
    }
}
