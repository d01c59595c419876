//! From bend and twist to a tape's shape: the SDK's chain of frames.
//!
//! A tape frame is a rotation whose columns are `U` (along the tape), `N = B × U` and `B`
//! (across the tape's width): local X, Y and Z. Each region's bend and twist are split
//! evenly into `interval` sub-steps; each sub-step first turns `B` about `U` by the twist
//! step, then `U` about the new `B` by the bend step (`M ← M · Rx(twist) · Rz(bend)`), and
//! then advances the position along the new `U` by the region length over `interval`.
//!
//! A chain is a run of [`Piece`]s: whole regions, or the sub-steps of a region up to or
//! from the vertex where a bone ends (a link file places bones at sub-step vertices, not
//! at region ends).

use crate::calibration::RegionAngles;
use glam::{Quat, Vec3, Vec3A};

/// Where a chain starts: its base frame and position in the body's frame (mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainBase {
    /// The tape frame at the base (columns U, N, B).
    pub rotation: Quat,
    pub position: Vec3A,
}

/// A run of sub-steps along a chain: a whole region, or the part of one up to or from a
/// bone's end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Piece {
    /// The region, an index into the tape's angles and lengths.
    pub region: u16,
    /// Sub-steps of it, 1 to the interval.
    pub steps: u16,
}

/// The solved frames of one chain of pieces; where the tape runs is worked out on
/// demand ([`piece_end_points`], [`sub_step_points`]), by those who draw or write it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChainShape {
    /// The tape frame at the end of each piece (columns U, N, B).
    pub piece_ends: Vec<Quat>,
}

/// One chain to solve: where it starts, the tape's region angles and lengths (mm), the
/// pieces of them the chain runs over and the sub-steps of a whole region.
#[derive(Clone, Copy, Debug)]
pub struct ChainInput<'a> {
    pub base: ChainBase,
    pub angles: &'a [RegionAngles],
    pub lengths: &'a [f32],
    pub pieces: &'a [Piece],
    pub interval: u32,
}

/// Every region of a tape, whole, in order: the pieces of a chain that is a whole tape.
pub fn whole_regions(regions: usize, interval: u32) -> Vec<Piece> {
    let steps = interval.max(1) as u16;
    (0..regions)
        .map(|r| Piece {
            region: r as u16,
            steps,
        })
        .collect()
}

/// Solves one chain of whole regions. `lengths` holds one length per region (mm);
/// `interval` ≥ 1.
pub fn solve_chain(
    base: ChainBase,
    angles: &[RegionAngles],
    lengths: &[f32],
    interval: u32,
    shape: &mut ChainShape,
) {
    let pieces = whole_regions(angles.len(), interval);
    solve_chains(
        &[ChainInput {
            base,
            angles,
            lengths,
            pieces: &pieces,
            interval,
        }],
        std::slice::from_mut(shape),
        &mut RegionScratch::default(),
    );
}

/// Solves several independent chains' frames, one shape each. `scratch` keeps its
/// buffers between calls so that a live solve allocates nothing.
///
/// Within a piece every sub-step turns the frame by the same `S = Rx(t/n) · Rz(b/n)`,
/// so the frame after `k` sub-steps is `M₀ · Sᵏ`. As a quaternion `S = (c, v)`, and since
/// every power of it turns about the same axis, `Sᵏ = (Cₖ, Wₖ · v)` with
/// `Cₖ₊₁ = Cₖ·c − Wₖ·|v|²` and `Wₖ₊₁ = Cₖ + Wₖ·c`, so a piece's end frame is one
/// quaternion product: the SDK's iteration, exactly, without its chain of matrix
/// products. That per-piece work does not depend on the frame, so it runs first for
/// every piece of every chain at once (a loop the compiler turns into SIMD); only the
/// products along each chain are left in order. Where the tape runs is left to
/// [`piece_end_points`]: the bones need only the frames, and working the positions out
/// here too cost a sixth of a full suit's solve.
#[inline(always)]
pub fn solve_chains(inputs: &[ChainInput], shapes: &mut [ChainShape], scratch: &mut RegionScratch) {
    assert_eq!(inputs.len(), shapes.len());
    scratch.prepare(inputs);
    // Each chain is a run of products, each waiting for the one before; two chains of
    // the same length go side by side so that the processor always has work.
    let mut piece = 0;
    let mut k = 0;
    while k < inputs.len() {
        let count = inputs[k].pieces.len();
        if k + 1 < inputs.len() && inputs[k + 1].pieces.len() == count {
            let (left, right) = shapes[k..k + 2].split_at_mut(1);
            let mut a = ChainWalk::start(&inputs[k].base, piece);
            let mut b = ChainWalk::start(&inputs[k + 1].base, piece + count);
            let (a_out, b_out) = (
                a.outputs(&mut left[0], count),
                b.outputs(&mut right[0], count),
            );
            for (a_end, b_end) in a_out.zip(b_out) {
                *a_end = a.step(scratch);
                *b_end = b.step(scratch);
            }
            piece += 2 * count;
            k += 2;
        } else {
            let mut a = ChainWalk::start(&inputs[k].base, piece);
            for end in a.outputs(&mut shapes[k], count) {
                *end = a.step(scratch);
            }
            piece += count;
            k += 1;
        }
    }
}

/// Walks one chain piece by piece with the first pass's turns.
struct ChainWalk {
    q: Quat,
    piece: usize,
}

impl ChainWalk {
    #[inline(always)]
    fn start(base: &ChainBase, first_piece: usize) -> Self {
        ChainWalk {
            q: base.rotation,
            piece: first_piece,
        }
    }

    /// Sizes the shape for `pieces` and hands out its slots, one per piece.
    #[inline(always)]
    fn outputs<'s>(
        &self,
        shape: &'s mut ChainShape,
        pieces: usize,
    ) -> impl Iterator<Item = &'s mut Quat> {
        shape.piece_ends.resize(pieces, Quat::IDENTITY);
        shape.piece_ends.iter_mut()
    }

    /// The frame at the end of the next piece.
    #[inline(always)]
    fn step(&mut self, scratch: &RegionScratch) -> Quat {
        let (batch, lane) = (&scratch.batches[self.piece / BATCH], self.piece % BATCH);
        // a product of unit quaternions stays unit to within a few f32 steps over a
        // tape's length: renormalising here would only lengthen the chain of work
        self.q *= batch.turn(lane);
        self.piece += 1;
        self.q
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

/// Per-piece results of [`solve_chains`]' first pass, for every piece of every chain
/// in batches of [`BATCH`], kept between calls so that a live solve allocates nothing.
#[derive(Clone, Debug, Default)]
pub struct RegionScratch {
    /// Every piece's half sub-step twist and bend and its sub-steps, in batches, the
    /// last padded with pieces that turn nothing.
    pieces: Vec<PieceBatch>,
    batches: Vec<TurnBatch>,
}

/// What [`turn_batch`] takes for a batch of pieces, lane by lane.
#[derive(Clone, Copy, Debug, Default)]
struct PieceBatch {
    half_twist: [f32; BATCH],
    half_bend: [f32; BATCH],
    steps: [u32; BATCH],
}

/// A batch of pieces' turns `Sᵏ` (a quaternion), one lane per piece: kept lane by
/// lane, as the SIMD loops make them.
#[derive(Clone, Copy, Debug, Default)]
struct TurnBatch {
    tx: [f32; BATCH],
    ty: [f32; BATCH],
    tz: [f32; BATCH],
    tw: [f32; BATCH],
}

impl TurnBatch {
    #[inline(always)]
    fn turn(&self, lane: usize) -> Quat {
        Quat::from_xyzw(self.tx[lane], self.ty[lane], self.tz[lane], self.tw[lane])
    }
}

/// Pieces worked on together: fixed-size arrays that the compiler turns into SIMD.
const BATCH: usize = 8;

impl RegionScratch {
    #[inline(always)]
    fn prepare(&mut self, inputs: &[ChainInput]) {
        let total: usize = inputs.iter().map(|i| i.pieces.len()).sum();
        let batches = total.div_ceil(BATCH);
        // written lane by lane below: only the last batch's padding needs clearing
        self.pieces.resize(batches, PieceBatch::default());
        if let Some(last) = self.pieces.last_mut() {
            *last = PieceBatch::default();
        }
        let mut at = 0;
        for input in inputs {
            let half_step = 0.5 / input.interval.max(1) as f32;
            for piece in input.pieces {
                let a = input.angles[usize::from(piece.region)];
                let (batch, l) = (&mut self.pieces[at / BATCH], at % BATCH);
                batch.half_twist[l] = a.twist * half_step;
                batch.half_bend[l] = a.bend * half_step;
                batch.steps[l] = u32::from(piece.steps);
                at += 1;
            }
        }
        self.batches.resize(batches, TurnBatch::default());
        for (out, p) in self.batches.iter_mut().zip(&self.pieces) {
            turn_batch(&p.half_twist, &p.half_bend, &p.steps, out);
        }
    }
}

/// `S = qx(t/2n) · qz(b/2n)` for a batch of pieces, each raised to its own number of
/// sub-steps.
#[inline(always)]
fn turn_batch(
    half_twist: &[f32; BATCH],
    half_bend: &[f32; BATCH],
    steps: &[u32; BATCH],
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
    let most = steps.iter().copied().max().unwrap_or(0);
    if steps.iter().all(|s| *s == most || *s == 0) {
        // whole regions of one interval (a padded lane's angles are 0, so its extra
        // sub-steps turn nothing): no lane to hold back
        for _ in 0..most {
            for l in 0..BATCH {
                let (c0, w0) = (ck[l], wk[l]);
                ck[l] = c0 * c[l] - w0 * v2[l];
                wk[l] = c0 + w0 * c[l];
            }
        }
    } else {
        for k in 0..most {
            for l in 0..BATCH {
                let on = k < steps[l];
                let (c0, w0) = (ck[l], wk[l]);
                let (c1, w1) = (c0 * c[l] - w0 * v2[l], c0 + w0 * c[l]);
                ck[l] = if on { c1 } else { c0 };
                wk[l] = if on { w1 } else { w0 };
            }
        }
    }
    for l in 0..BATCH {
        out.tx[l] = wk[l] * vx[l];
        out.ty[l] = wk[l] * vy[l];
        out.tz[l] = wk[l] * vz[l];
        out.tw[l] = ck[l];
    }
}

/// Where a chain runs: the base, then the end of every piece (mm), stepping every
/// sub-step as the SDK does. Worked out on demand (drawing the tape, writing Position /
/// Bend / Twist), not by the solve, which needs only the frames.
pub fn piece_end_points(input: &ChainInput) -> Vec<Vec3> {
    let mut points = Vec::with_capacity(1 + input.pieces.len());
    walk_sub_steps(input, |end, p| {
        if end {
            points.push(p)
        }
    });
    points
}

/// Every sub-step's position along a chain (the SDK's interpolation points), for drawing
/// the tape: the base, then one point per sub-step of every piece.
pub fn sub_step_points(input: &ChainInput) -> Vec<Vec3> {
    let steps: usize = input.pieces.iter().map(|p| usize::from(p.steps)).sum();
    let mut points = Vec::with_capacity(1 + steps);
    walk_sub_steps(input, |_, p| points.push(p));
    points
}

/// The SDK's iteration along a chain, each point handed to `point` (the base first),
/// with whether it ends a piece (the base counts as one).
fn walk_sub_steps(input: &ChainInput, mut point: impl FnMut(bool, Vec3)) {
    let n = input.interval.max(1);
    let half_step = 0.5 / n as f32;
    let mut q = input.base.rotation;
    let mut p = input.base.position;
    point(true, p.into());
    for piece in input.pieces {
        let r = usize::from(piece.region);
        let (a, length) = (input.angles[r], input.lengths[r]);
        let (st, ct) = sin_cos(a.twist * half_step);
        let (sb, cb) = sin_cos(a.bend * half_step);
        // qx(t/2n) · qz(b/2n)
        let step = Quat::from_xyzw(st * cb, -st * sb, ct * sb, ct * cb);
        for k in 0..piece.steps {
            q *= step;
            p += q * Vec3A::X * (length / n as f32);
            point(k + 1 == piece.steps, p.into());
        }
    }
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

    /// A chain's frames, as the solve makes them, and its points, as the shapes are
    /// drawn.
    struct Solved {
        piece_ends: Vec<Quat>,
        points: Vec<Vec3>,
    }

    fn solve(angles: &[RegionAngles], lengths: &[f32], interval: u32) -> Solved {
        let mut shape = ChainShape::default();
        solve_chain(base(), angles, lengths, interval, &mut shape);
        let pieces = whole_regions(angles.len(), interval);
        let points = piece_end_points(&ChainInput {
            base: base(),
            angles,
            lengths,
            pieces: &pieces,
            interval,
        });
        Solved {
            piece_ends: shape.piece_ends,
            points,
        }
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
        assert!(Mat3A::from_quat(shape.piece_ends[3]).abs_diff_eq(Mat3A::IDENTITY, 1e-6));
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
        let end = Mat3A::from_quat(shape.piece_ends[0]);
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
        let end = Mat3A::from_quat(shape.piece_ends[0]);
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
        assert!(Mat3A::from_quat(shape.piece_ends[0])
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
        assert!(Mat3A::from_quat(shape.piece_ends[0])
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
        let m = Mat3A::from_quat(*shape.piece_ends.last().unwrap());
        assert!((m.determinant() - 1.0).abs() < 1e-5);
        assert!((m.transpose() * m).abs_diff_eq(Mat3A::IDENTITY, 1e-5));
    }

    #[test]
    fn a_region_cut_into_pieces_ends_where_the_whole_region_ends() {
        let angles = [
            RegionAngles {
                bend: 0.7,
                twist: -1.1,
            },
            RegionAngles {
                bend: -0.4,
                twist: 0.5,
            },
        ];
        let lengths = [40.0, 25.0];
        let whole = solve(&angles, &lengths, 5);
        // region 0 cut after 2 of its 5 sub-steps, region 1 after 4
        let cut = [(0, 2), (0, 3), (1, 4), (1, 1)].map(|(region, steps)| Piece { region, steps });
        let mut shape = ChainShape::default();
        let input = ChainInput {
            base: base(),
            angles: &angles,
            lengths: &lengths,
            pieces: &cut,
            interval: 5,
        };
        solve_chains(
            &[input],
            std::slice::from_mut(&mut shape),
            &mut RegionScratch::default(),
        );
        assert!(shape.piece_ends[1].abs_diff_eq(whole.piece_ends[0], 1e-6));
        assert!(shape.piece_ends[3].abs_diff_eq(whole.piece_ends[1], 1e-6));
        let points = piece_end_points(&input);
        assert!((points[4] - whole.points[2]).length() < 1e-4);
        // the cut's own vertex is the dense iteration's
        let dense = sub_step_points(&input);
        assert_eq!(dense.len(), 1 + 10);
        assert!((points[1] - dense[2]).length() < 1e-4);
        assert!((points[3] - dense[9]).length() < 1e-4);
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
            let pieces = whole_regions(angles.len(), n);
            let input = ChainInput {
                base: base(),
                angles: &angles,
                lengths: &lengths,
                pieces: &pieces,
                interval: n,
            };
            let points = sub_step_points(&input);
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
            let last = Mat3A::from_quat(*shape.piece_ends.last().unwrap());
            assert!(last.abs_diff_eq(end, 1e-4), "n={n}");
        }
    }
}
