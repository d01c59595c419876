//! Euler angles of four rotations at once, one rotation per SIMD lane: what the body's
//! angle conventions ([`crate::conventions`]) and the file writers' Euler angles are made
//! from.
//!
//! Written by hand for speed, not left to `f32::atan2` and glam's matrices: an hour-long
//! export takes about 60 million angles. The benchmark that justifies it is
//! `cargo bench -p shapestudio-export --bench hand_tuned` (this `atan2_4` against four
//! calls of `f32::atan2`), and `--bench hour` for what it does to a whole export.

use glam::{Quat, Vec4};
use std::f32::consts::{FRAC_PI_2, PI};

/// Four rotations' matrices times |q|², entry by entry, one rotation per lane: what the
/// writers' Euler angles are read from (ratios of entries, so no normalising is needed).
pub struct ScaledMatrices {
    w: Vec4,
    x: Vec4,
    y: Vec4,
    z: Vec4,
}

impl ScaledMatrices {
    pub fn new(q: [Quat; 4]) -> Self {
        let lane = |f: fn(&Quat) -> f32| Vec4::new(f(&q[0]), f(&q[1]), f(&q[2]), f(&q[3]));
        ScaledMatrices {
            w: lane(|q| q.w),
            x: lane(|q| q.x),
            y: lane(|q| q.y),
            z: lane(|q| q.z),
        }
    }

    /// |q|².
    pub fn norm(&self) -> Vec4 {
        self.w * self.w + self.x * self.x + self.y * self.y + self.z * self.z
    }

    /// The entry at `row`, `column` (0 to 2).
    pub fn entry(&self, row: usize, column: usize) -> Vec4 {
        let (w, x, y, z) = (self.w, self.x, self.y, self.z);
        let two = Vec4::splat(2.0);
        match (row, column) {
            (0, 0) => w * w + x * x - y * y - z * z,
            (1, 1) => w * w - x * x + y * y - z * z,
            (2, 2) => w * w - x * x - y * y + z * z,
            (0, 1) => two * (x * y - w * z),
            (1, 0) => two * (x * y + w * z),
            (0, 2) => two * (x * z + w * y),
            (2, 0) => two * (x * z - w * y),
            (1, 2) => two * (y * z - w * x),
            (2, 1) => two * (y * z + w * x),
            _ => unreachable!("a 3 × 3 matrix"),
        }
    }
}

/// Three angles of four rotations (radians, one rotation per lane) as each rotation's
/// three angles in degrees.
pub fn degrees_by_rotation(a: Vec4, b: Vec4, c: Vec4) -> [[f32; 3]; 4] {
    let degrees = Vec4::splat(180.0 / PI);
    let (a, b, c) = (
        (a * degrees).to_array(),
        (b * degrees).to_array(),
        (c * degrees).to_array(),
    );
    std::array::from_fn(|i| [a[i], b[i], c[i]])
}

/// atan(a)/a as a polynomial in a², for a in [0, 1]: a least-squares fit on Chebyshev
/// nodes reweighted towards minimax. Evaluated in f32 its error is at most 1.4e-7 rad
/// (8e-6°), about one f32 step at 1 rad.
const ATAN: [f32; 8] = [
    0.999_999_34,
    -0.333_298_6,
    0.199_465_66,
    -0.139_086_3,
    0.096_421_99,
    -0.055_912_334,
    0.021_862_956,
    -0.004_054_565,
];

/// `f32::atan2` four times at once, lane by lane: the angle of each point (x, y) from
/// the +x axis, in (−π, π]. The writers' Euler angles take four joints a call.
/// A zero x with a minus sign counts as +0 (no rotation matrix tells the two apart).
#[inline]
pub fn atan2_4(y: Vec4, x: Vec4) -> Vec4 {
    let (ax, ay) = (x.abs(), y.abs());
    let (small, large) = (ax.min(ay), ax.max(ay));
    let a = Vec4::select(large.cmpgt(Vec4::ZERO), small / large, Vec4::ZERO);
    // Estrin's scheme: pairs, then pairs of pairs, so that the chain of dependent
    // multiplies is three long rather than Horner's eight
    let t = a * a;
    let t2 = t * t;
    let t4 = t2 * t2;
    let c = ATAN.map(Vec4::splat);
    let low = (c[0] + c[1] * t) + (c[2] + c[3] * t) * t2;
    let high = (c[4] + c[5] * t) + (c[6] + c[7] * t) * t2;
    let mut angle = (low + high * t4) * a;
    angle = Vec4::select(ay.cmpgt(ax), Vec4::splat(FRAC_PI_2) - angle, angle);
    angle = Vec4::select(x.cmplt(Vec4::ZERO), Vec4::splat(PI) - angle, angle);
    angle.copysign(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn atan2(y: f32, x: f32) -> f32 {
        atan2_4(Vec4::splat(y), Vec4::splat(x)).x
    }

    #[test]
    fn matches_libm_everywhere() {
        let mut worst = 0f64;
        for i in 0..200_000 {
            let turn = i as f64 / 200_000.0 * std::f64::consts::TAU;
            for radius in [1e-3, 1.0, 250.0] {
                let (y, x) = ((turn.sin() * radius) as f32, (turn.cos() * radius) as f32);
                let exact = (y as f64).atan2(x as f64);
                let error = (atan2(y, x) as f64 - exact).abs();
                // ±π are the same direction
                worst = worst.max(error.min((error - std::f64::consts::TAU).abs()));
            }
        }
        // f32 steps are 2.4e-7 near π, where the result is π minus the polynomial
        assert!(worst < 4e-7, "worst error {worst:e} rad");
        for (y, x) in [
            (0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, 0.0),
        ] {
            assert_eq!(atan2(y, x), f32::atan2(y, x), "atan2({y}, {x})");
        }
    }
}
