//! From bend and twist to a tape's shape: the SDK's chain of frames.
//!
//! A tape frame is a rotation whose columns are `U` (along the tape), `N = B × U` and `B`
//! (across the tape's width): local X, Y and Z. Each region's bend and twist are split
//! evenly into `interval` sub-steps; each sub-step first turns `B` about `U` by the twist
//! step, then `U` about the new `B` by the bend step (`M ← M · Rx(twist) · Rz(bend)`), and
//! then advances the position along the new `U` by the region length over `interval`.

use crate::calibration::RegionAngles;
use glam::{Quat, Vec3, Vec3A};

/// Where a chain starts: its base frame and position in the body's frame (mm).
#[derive(Clone, Copy, Debug)]
pub struct ChainBase {
    /// The tape frame at the base (columns U, N, B).
    pub rotation: Quat,
    pub position: Vec3A,
}

/// The solved shape of one chain of regions.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChainShape {
    /// The tape frame at the end of each region (columns U, N, B).
    pub region_ends: Vec<Quat>,
    /// The base position and the position at the end of every region (mm); see
    /// [`sub_step_points`] for every interpolation point.
    pub points: Vec<Vec3>,
}

/// One chain to solve: where it starts, its regions' angles and lengths (mm).
#[derive(Clone, Copy, Debug)]
pub struct ChainInput<'a> {
    pub base: ChainBase,
    pub angles: &'a [RegionAngles],
    pub lengths: &'a [f32],
}

/// Solves one chain. `lengths` holds one length per region (mm); `interval` ≥ 1.
pub fn solve_chain(
    base: ChainBase,
    angles: &[RegionAngles],
    lengths: &[f32],
    interval: u32,
    shape: &mut ChainShape,
) {
    solve_chains(
        &[ChainInput {
            base,
            angles,
            lengths,
        }],
        interval,
        std::slice::from_mut(shape),
        &mut RegionScratch::default(),
    );
}

/// Solves several independent chains, one shape each. `scratch` keeps its buffers
/// between calls so that a live solve allocates nothing.
///
/// Within a region every sub-step turns the frame by the same `S = Rx(t/n) · Rz(b/n)`,
/// so the frame after `k` sub-steps is `M₀ · Sᵏ`. As a quaternion `S = (c, v)`, and since
/// every power of it turns about the same axis, `Sᵏ = (Cₖ, Wₖ · v)` with
/// `Cₖ₊₁ = Cₖ·c − Wₖ·|v|²` and `Wₖ₊₁ = Cₖ + Wₖ·c`. The tangent after sub-step `k` is
/// `M₀ · (X + Wₖ² · a + CₖWₖ · b)` for two vectors `a`, `b` fixed per region, so a
/// region's advance needs only the sums of `Wₖ²` and `CₖWₖ`, and its end frame is one
/// quaternion product: the SDK's iteration, exactly, without its chain of matrix
/// products. That per-region work does not depend on the frame, so it runs first for
/// every region of every chain at once (a loop the compiler turns into SIMD); only the
/// products along each chain are left in order.
#[inline(always)]
pub fn solve_chains(
    inputs: &[ChainInput],
    interval: u32,
    shapes: &mut [ChainShape],
    scratch: &mut RegionScratch,
) {
    assert_eq!(inputs.len(), shapes.len());
    let n = interval.max(1);
    scratch.prepare(inputs, n);
    // Each chain is a run of products, each waiting for the one before; two chains of
    // the same length go side by side so that the processor always has work.
    let mut region = 0;
    let mut k = 0;
    while k < inputs.len() {
        let count = inputs[k].lengths.len();
        if k + 1 < inputs.len() && inputs[k + 1].lengths.len() == count {
            let (left, right) = shapes[k..k + 2].split_at_mut(1);
            let mut a = ChainWalk::start(&inputs[k].base, region);
            let mut b = ChainWalk::start(&inputs[k + 1].base, region + count);
            let (a_out, b_out) = (
                a.outputs(&mut left[0], count),
                b.outputs(&mut right[0], count),
            );
            for ((a_end, a_point), (b_end, b_point)) in a_out.zip(b_out) {
                (*a_end, *a_point) = a.step(scratch);
                (*b_end, *b_point) = b.step(scratch);
            }
            region += 2 * count;
            k += 2;
        } else {
            let mut a = ChainWalk::start(&inputs[k].base, region);
            for (end, point) in a.outputs(&mut shapes[k], count) {
                (*end, *point) = a.step(scratch);
            }
            region += count;
            k += 1;
        }
    }
}

/// Walks one chain region by region with the first pass's turns and advances.
struct ChainWalk {
    q: Quat,
    p: Vec3A,
    region: usize,
}

impl ChainWalk {
    #[inline(always)]
    fn start(base: &ChainBase, first_region: usize) -> Self {
        ChainWalk {
            q: base.rotation,
            p: base.position,
            region: first_region,
        }
    }

    /// Sizes the shape for `regions` and hands out its slots, one pair per region.
    #[inline(always)]
    fn outputs<'s>(
        &self,
        shape: &'s mut ChainShape,
        regions: usize,
    ) -> impl Iterator<Item = (&'s mut Quat, &'s mut Vec3)> {
        shape.region_ends.resize(regions, Quat::IDENTITY);
        shape.points.resize(regions + 1, Vec3::ZERO);
        shape.points[0] = self.p.into();
        shape.region_ends.iter_mut().zip(&mut shape.points[1..])
    }

    /// The frame at the end of the next region, and where it ends.
    #[inline(always)]
    fn step(&mut self, scratch: &RegionScratch) -> (Quat, Vec3) {
        let (batch, lane) = (&scratch.batches[self.region / BATCH], self.region % BATCH);
        self.p += rotate(self.q, batch.tangent(lane));
        // a product of unit quaternions stays unit to within a few f32 steps over a
        // tape's length: renormalising here would only lengthen the chain of work
        self.q *= batch.turn(lane);
        self.region += 1;
        (self.q, self.p.into())
    }
}

/// `q · v · q⁻¹` for a unit quaternion, as `v + w·t + u × t` with `t = 2 u × v`: two
/// cross products, about half the work of the general formula.
#[inline(always)]
pub fn rotate(q: Quat, v: Vec3A) -> Vec3A {
    let u = Vec3A::new(q.x, q.y, q.z);
    let t = 2.0 * u.cross(v);
    v + q.w * t + u.cross(t)
}

/// Per-region results of [`solve_chains`]' first pass, for every region of every chain
/// in batches of [`BATCH`], kept between calls so that a live solve allocates nothing.
#[derive(Clone, Debug, Default)]
pub struct RegionScratch {
    /// Every region's half sub-step twist and bend, and sub-step length, padded to
    /// whole batches.
    half_twist: Vec<f32>,
    half_bend: Vec<f32>,
    advance: Vec<f32>,
    batches: Vec<TurnBatch>,
}

/// A batch of regions' turns `Sⁿ` (a quaternion) and advances (the sum of the sub-step
/// tangents times the sub-step length, in each region's starting frame), one lane per
/// region: kept lane by lane, as the SIMD loops make them.
#[derive(Clone, Copy, Debug, Default)]
struct TurnBatch {
    tx: [f32; BATCH],
    ty: [f32; BATCH],
    tz: [f32; BATCH],
    tw: [f32; BATCH],
    lx: [f32; BATCH],
    ly: [f32; BATCH],
    lz: [f32; BATCH],
}

impl TurnBatch {
    #[inline(always)]
    fn turn(&self, lane: usize) -> Quat {
        Quat::from_xyzw(self.tx[lane], self.ty[lane], self.tz[lane], self.tw[lane])
    }

    #[inline(always)]
    fn tangent(&self, lane: usize) -> Vec3A {
        Vec3A::new(self.lx[lane], self.ly[lane], self.lz[lane])
    }
}

/// Regions worked on together: fixed-size arrays that the compiler turns into SIMD.
const BATCH: usize = 8;

impl RegionScratch {
    #[inline(always)]
    fn prepare(&mut self, inputs: &[ChainInput], n: u32) {
        let half_step = 0.5 / n as f32;
        let inv_n = 1.0 / n as f32;
        self.half_twist.clear();
        self.half_bend.clear();
        self.advance.clear();
        for input in inputs {
            self.half_twist
                .extend(input.angles.iter().map(|a| a.twist * half_step));
            self.half_bend
                .extend(input.angles.iter().map(|a| a.bend * half_step));
            self.advance.extend(input.lengths.iter().map(|l| l * inv_n));
        }
        let batches = self.half_twist.len().div_ceil(BATCH);
        for column in [&mut self.half_twist, &mut self.half_bend, &mut self.advance] {
            column.resize(batches * BATCH, 0.0);
        }
        self.batches.resize(batches, TurnBatch::default());
        let columns = self
            .half_twist
            .chunks_exact(BATCH)
            .zip(self.half_bend.chunks_exact(BATCH))
            .zip(self.advance.chunks_exact(BATCH));
        for (out, ((twist, bend), advance)) in self.batches.iter_mut().zip(columns) {
            let batch = |c: &[f32]| -> [f32; BATCH] { c.try_into().expect("a whole batch") };
            turn_batch(&batch(twist), &batch(bend), &batch(advance), n, out);
        }
    }
}

/// `S = qx(t/2n) · qz(b/2n)` for a batch of regions, raised to the `n`th power, and the
/// sums of their tangents.
#[inline(always)]
fn turn_batch(
    half_twist: &[f32; BATCH],
    half_bend: &[f32; BATCH],
    advance: &[f32; BATCH],
    n: u32,
    out: &mut TurnBatch,
) {
    let mut c = [0.0f32; BATCH];
    let mut vx = [0.0f32; BATCH];
    let mut vy = [0.0f32; BATCH];
    let mut vz = [0.0f32; BATCH];
    for l in 0..BATCH {
        let (st, ct) = sin_cos_series(half_twist[l]);
        let (sb, cb) = sin_cos_series(half_bend[l]);
        c[l] = ct * cb;
        vx[l] = st * cb;
        vy[l] = -st * sb;
        vz[l] = ct * sb;
    }
    // beyond the series' range (a region turning more than 5 rad at interval 5): rare,
    // so one test for the batch first
    let mut beyond = false;
    for l in 0..BATCH {
        beyond |= (half_twist[l].abs() > SERIES_LIMIT) | (half_bend[l].abs() > SERIES_LIMIT);
    }
    for l in (0..BATCH).filter(|_| beyond) {
        let (t, b) = (half_twist[l], half_bend[l]);
        if t.abs() > SERIES_LIMIT || b.abs() > SERIES_LIMIT {
            let (st, ct) = t.sin_cos();
            let (sb, cb) = b.sin_cos();
            c[l] = ct * cb;
            vx[l] = st * cb;
            vy[l] = -st * sb;
            vz[l] = ct * sb;
        }
    }
    let mut v2 = [0.0f32; BATCH];
    for l in 0..BATCH {
        v2[l] = vx[l] * vx[l] + vy[l] * vy[l] + vz[l] * vz[l];
    }
    let mut ck = [1.0f32; BATCH];
    let mut wk = [0.0f32; BATCH];
    let mut sum_w2 = [0.0f32; BATCH];
    let mut sum_cw = [0.0f32; BATCH];
    for _ in 0..n {
        for l in 0..BATCH {
            let (c0, w0) = (ck[l], wk[l]);
            ck[l] = c0 * c[l] - w0 * v2[l];
            wk[l] = c0 + w0 * c[l];
            sum_w2[l] += wk[l] * wk[l];
            sum_cw[l] += ck[l] * wk[l];
        }
    }
    for l in 0..BATCH {
        out.tx[l] = wk[l] * vx[l];
        out.ty[l] = wk[l] * vy[l];
        out.tz[l] = wk[l] * vz[l];
        out.tw[l] = ck[l];
        let (y, z) = (vy[l], vz[l]);
        out.lx[l] = (n as f32 - 2.0 * (y * y + z * z) * sum_w2[l]) * advance[l];
        out.ly[l] = 2.0 * (vx[l] * y * sum_w2[l] + z * sum_cw[l]) * advance[l];
        out.lz[l] = 2.0 * (vx[l] * z * sum_w2[l] - y * sum_cw[l]) * advance[l];
    }
}

/// Every sub-step's position along a chain (the SDK's interpolation points), for drawing
/// the tape: the base, then `interval` points per region.
pub fn sub_step_points(input: &ChainInput, interval: u32) -> Vec<Vec3> {
    let n = interval.max(1);
    let half_step = 0.5 / n as f32;
    let mut q = input.base.rotation;
    let mut p = input.base.position;
    let mut points = Vec::with_capacity(1 + input.angles.len() * n as usize);
    points.push(p.into());
    for (a, length) in input.angles.iter().zip(input.lengths) {
        let (st, ct) = sin_cos(a.twist * half_step);
        let (sb, cb) = sin_cos(a.bend * half_step);
        // qx(t/2n) · qz(b/2n)
        let step = Quat::from_xyzw(st * cb, -st * sb, ct * sb, ct * cb);
        for _ in 0..n {
            q *= step;
            p += q * Vec3A::X * (length / n as f32);
            points.push(p.into());
        }
    }
    points
}

/// Where [`sin_cos_series`] is exact to f32 precision. Sub-step half angles are far
/// smaller: a region would have to turn 5 rad at interval 5 to leave it.
const SERIES_LIMIT: f32 = 0.5;

/// Sine and cosine by their Taylor series to the 7th and 8th power: exact to f32
/// precision within [`SERIES_LIMIT`] (the next terms are below 6e-9), and without a
/// branch, so that loops over it become SIMD.
#[inline(always)]
fn sin_cos_series(x: f32) -> (f32, f32) {
    let x2 = x * x;
    // Horner's rule, multiplying by reciprocals: a division costs several multiplications
    let sin = x * (1.0 - x2 * (1.0 / 6.0) * (1.0 - x2 * (1.0 / 20.0) * (1.0 - x2 * (1.0 / 42.0))));
    let cos = 1.0
        - x2 * 0.5
            * (1.0 - x2 * (1.0 / 12.0) * (1.0 - x2 * (1.0 / 30.0) * (1.0 - x2 * (1.0 / 56.0))));
    (sin, cos)
}

/// Sine and cosine, by the series where it is exact.
#[inline]
fn sin_cos(x: f32) -> (f32, f32) {
    if x.abs() > SERIES_LIMIT {
        x.sin_cos()
    } else {
        sin_cos_series(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Mat3A;
    use std::f32::consts::{FRAC_PI_2, PI};

    fn base() -> ChainBase {
        ChainBase {
            rotation: Quat::IDENTITY,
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
        for i in -500..=500 {
            let x = i as f32 / 1000.0;
            let (s, c) = sin_cos(x);
            assert!(
                (s - x.sin()).abs() < 3e-7 && (c - x.cos()).abs() < 3e-7,
                "{x}"
            );
        }
    }

    #[test]
    fn a_straight_tape_lies_along_x() {
        let shape = solve(&[RegionAngles::default(); 4], &[10.0, 20.0, 30.0, 40.0], 5);
        assert_eq!(shape.points.len(), 1 + 4);
        assert!((shape.points.last().unwrap().x - 100.0).abs() < 1e-4);
        assert!(Mat3A::from_quat(shape.region_ends[3]).abs_diff_eq(Mat3A::IDENTITY, 1e-6));
    }

    #[test]
    fn positive_bend_turns_toward_n_and_traces_an_arc() {
        // a quarter circle of radius r: arc length r·π/2
        let r = 100.0;
        let interval = 200;
        let shape = solve(
            &[RegionAngles {
                bend: FRAC_PI_2,
                twist: 0.0,
            }],
            &[r * FRAC_PI_2],
            interval,
        );
        let end = Mat3A::from_quat(shape.region_ends[0]);
        assert!(
            end.x_axis.abs_diff_eq(Vec3A::Y, 1e-5),
            "U now points along +N (+Y)"
        );
        let tip = *shape.points.last().unwrap();
        // the SDK steps along the tangent after each rotation: error shrinks with interval
        assert!((tip - Vec3::new(r, r, 0.0)).length() < 1.0, "{tip}");
    }

    #[test]
    fn positive_twist_turns_b_right_handed_about_u() {
        let shape = solve(
            &[RegionAngles {
                bend: 0.0,
                twist: FRAC_PI_2,
            }],
            &[10.0],
            5,
        );
        let end = Mat3A::from_quat(shape.region_ends[0]);
        assert!(end.x_axis.abs_diff_eq(Vec3A::X, 1e-6));
        assert!(
            end.z_axis.abs_diff_eq(-Vec3A::Y, 1e-6),
            "B went from +Z to -Y"
        );
    }

    #[test]
    fn twist_comes_before_bend_within_a_sub_step() {
        // with one sub-step, twist 90° then bend 90° turns U toward the *new* N (= +Z)
        let shape = solve(
            &[RegionAngles {
                bend: FRAC_PI_2,
                twist: FRAC_PI_2,
            }],
            &[1.0],
            1,
        );
        assert!(Mat3A::from_quat(shape.region_ends[0])
            .x_axis
            .abs_diff_eq(Vec3A::Z, 1e-6));
    }

    #[test]
    fn variable_region_lengths_and_large_angles() {
        let angles = [
            RegionAngles {
                bend: PI,
                twist: 0.0,
            },
            RegionAngles {
                bend: 0.0,
                twist: 0.0,
            },
        ];
        let shape = solve(&angles, &[50.0, 25.0], 1);
        // one sub-step of 180°: U reversed, then a straight 25 mm back along -X
        assert!(Mat3A::from_quat(shape.region_ends[0])
            .x_axis
            .abs_diff_eq(-Vec3A::X, 1e-6));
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
        let m = Mat3A::from_quat(*shape.region_ends.last().unwrap());
        assert!((m.determinant() - 1.0).abs() < 1e-5);
        assert!((m.transpose() * m).abs_diff_eq(Mat3A::IDENTITY, 1e-5));
    }

    /// The SDK's iteration, written out literally: rotate B about U by the twist step,
    /// U about the new B by the bend step, then step along the new U.
    fn literal_sdk(angles: &[RegionAngles], lengths: &[f32], n: u32) -> (Vec<Vec3>, Mat3A) {
        use glam::{DQuat, DVec3};
        // in f64, so that it is the reference and not another f32 approximation
        let (mut u, mut b) = (DVec3::X, DVec3::Z);
        let mut p = DVec3::ZERO;
        let mut points = vec![Vec3::ZERO];
        for (a, length) in angles.iter().zip(lengths) {
            for _ in 0..n {
                b = DQuat::from_axis_angle(u, a.twist as f64 / n as f64) * b;
                u = DQuat::from_axis_angle(b, a.bend as f64 / n as f64) * u;
                p += u * (*length as f64 / n as f64);
                points.push(p.as_vec3());
            }
        }
        let end = Mat3A::from_cols(
            u.as_vec3().into(),
            b.cross(u).as_vec3().into(),
            b.as_vec3().into(),
        );
        (points, end)
    }

    #[test]
    fn matches_the_sdk_iteration_point_for_point() {
        let angles: Vec<RegionAngles> = (0..16)
            .map(|i| RegionAngles {
                bend: 1.4 * (i as f32 * 0.9).sin(),
                twist: 2.5 * (i as f32 * 1.7).cos(),
            })
            .collect();
        let lengths: Vec<f32> = (0..16).map(|i| 20.0 + i as f32 * 3.0).collect();
        for n in [1, 2, 5, 9] {
            let (dense, end) = literal_sdk(&angles, &lengths, n);
            let input = ChainInput {
                base: base(),
                angles: &angles,
                lengths: &lengths,
            };
            let points = sub_step_points(&input, n);
            assert_eq!(points.len(), dense.len());
            for (a, b) in points.iter().zip(&dense) {
                assert!((*a - *b).length() < 1e-2, "n={n}: {a} vs {b}");
            }
            let shape = solve(&angles, &lengths, n);
            for (r, p) in shape.points.iter().enumerate() {
                assert!(
                    (*p - dense[r * n as usize]).length() < 1e-2,
                    "n={n} region {r}"
                );
            }
            let last = Mat3A::from_quat(*shape.region_ends.last().unwrap());
            assert!(last.abs_diff_eq(end, 1e-4), "n={n}");
        }
    }
}
