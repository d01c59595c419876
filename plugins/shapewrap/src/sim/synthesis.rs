//! From a bone's relative rotation to the bend and twist each of its regions must read.
//!
//! The solve ([`crate::kinematics`]) turns a region of bend `b` and twist `t` into
//! `P(t, b) = (Rx(t/n) · Rz(b/n))ⁿ`, `n` the interpolation interval, and a segment of
//! `k` regions into the product of its regions' `P`. A segment must make its bone's
//! relative rotation `R` (any 3-DOF rotation) exactly:
//!
//! - `k ≥ 3`: twist–bend–twist, `R = Rx(α) · Rz(β) · Rx(γ)`: the first region twists by
//!   `α`, the middle ones share the bend `β`, the last twists by `γ`. Pure twist and pure
//!   bend regions are exact under any interval.
//! - `k = 2`: four angles for three degrees of freedom, but no region is pure any more,
//!   so the angles are solved for numerically ([`two_regions`]): Gauss–Newton with
//!   minimum-norm, Levenberg–Marquardt damped steps onto `P(t₀, b₀) · P(t₁, b₁) = R`, then
//!   down the curve of exact solutions to the one of least `t₀² + t₁² + (b₀² + b₁²)/2`.
//! - `k = 1`, or a bend-only tape: a hinge, exact only for rotations about Z.

use crate::calibration::RegionAngles;
use glam::{DMat3, DQuat, DVec3, DVec4};
use std::f64::consts::{FRAC_PI_2, PI};

/// Fills a segment's regions so that they make `relative` under the interpolation
/// `interval`: exactly for three regions or more and for two (see the module doc); for
/// one region, or where `bend_only` (a tape that reads no twist), as a hinge: the bend
/// about Z that best matches `relative`, spread evenly over the regions, twist 0, which
/// is exact only for rotations about Z.
pub fn segment_angles(
    relative: &DMat3,
    interval: u32,
    bend_only: bool,
    regions: &mut [RegionAngles],
) {
    let k = regions.len();
    if k == 0 {
        return;
    }
    if bend_only || k == 1 {
        let bend = relative.x_axis.y.atan2(relative.x_axis.x);
        let share = (bend / k as f64) as f32;
        regions.fill(RegionAngles {
            bend: share,
            twist: 0.0,
        });
        return;
    }
    if k == 2 {
        let solution = two_regions(&DQuat::from_mat3(relative), interval);
        if solution.residual > ACCEPT {
            tracing::debug!(
                "two regions make a rotation only to {:e} rad",
                solution.residual
            );
        }
        for (region, (bend, twist)) in regions
            .iter_mut()
            .zip(solution.bend.iter().zip(&solution.twist))
        {
            *region = RegionAngles {
                bend: *bend as f32,
                twist: *twist as f32,
            };
        }
        return;
    }
    let (alpha, beta, gamma) = twist_bend_twist(relative);
    regions[0] = RegionAngles {
        bend: 0.0,
        twist: alpha as f32,
    };
    for region in &mut regions[1..k - 1] {
        *region = RegionAngles {
            bend: (beta / (k - 2) as f64) as f32,
            twist: 0.0,
        };
    }
    regions[k - 1] = RegionAngles {
        bend: 0.0,
        twist: gamma as f32,
    };
}

/// `R = Rx(α) · Rz(β) · Rx(γ)`, choosing of the two solutions the one that twists less.
pub fn twist_bend_twist(r: &DMat3) -> (f64, f64, f64) {
    let x = r.x_axis; // R · e_x = (cos β, cos α sin β, sin α sin β)
    let sin_beta = x.y.hypot(x.z);
    let beta = sin_beta.atan2(x.x);
    let alpha = if sin_beta > 1e-9 { x.z.atan2(x.y) } else { 0.0 };
    let residual = DMat3::from_rotation_z(-beta) * DMat3::from_rotation_x(-alpha) * *r;
    let gamma = residual.y_axis.z.atan2(residual.y_axis.y);
    let other = (wrap(alpha + PI), -beta, wrap(gamma + PI));
    if other.0.abs() + other.2.abs() < alpha.abs() + gamma.abs() {
        other
    } else {
        (alpha, beta, gamma)
    }
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

/// Two regions' angles that make a rotation, in f64.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoRegions {
    /// Each region's bend (radians over the region).
    pub bend: [f64; 2],
    /// Each region's twist (radians over the region).
    pub twist: [f64; 2],
    /// The angle (radians) of the rotation left between what the regions make and the
    /// target; below 1e-12 wherever the solve succeeds.
    pub residual: f64,
    /// Gauss–Newton iterations spent, every start and descent step together.
    pub iterations: u32,
}

/// What a solved segment may miss its rotation by (radians).
const ACCEPT: f64 = 1e-12;
/// Where a start has reached the solutions, below [`ACCEPT`]: a start stuck where the
/// Jacobian loses rank (near the identity) stops short of it.
const CONVERGED: f64 = 1e-13;
/// Where Gauss–Newton stops: near the rounding of the products it differentiates.
const TOLERANCE: f64 = 1e-14;
/// Gauss–Newton steps onto the solutions, per start.
const MAX_ITERATIONS: u32 = 60;
/// Steps down the curve of solutions.
const MAX_DESCENT: u32 = 60;
/// The longest step (radians, all four angles together): a longer one may jump to
/// another branch of solutions.
const MAX_STEP: f64 = 0.5;

/// The twists and bends `(t₀, b₀, t₁, b₁)` of two regions that make `relative` under the
/// interpolation `interval`: `P(t₀, b₀) · P(t₁, b₁) = relative` with
/// `P(t, b) = (Rx(t/n) · Rz(b/n))ⁿ`.
///
/// Gauss–Newton on the three residuals, the rotation vector of `relative⁻¹ · P₀ · P₁`,
/// over the four angles: with `J` the body Jacobian of `P₀ · P₁`, the step `J · δ = −r`
/// is exact to first order (`exp(r) · exp(−r) = I`), and of its solutions the one of
/// least norm is taken, damped Levenberg–Marquardt style where it would not reduce the
/// residual. Once on the curve of exact solutions (four angles, three equations), it walks
/// down the curve to a least of [`cost`], `t₀² + t₁² + (b₀² + b₁²)/2`: Newton steps along
/// the curve's tangent, each taken back onto the curve. The walk starts from three points
/// made of twist–bend–twist: `(α, β/2, γ, β/2)` of each of its two branches and
/// `(α/2, 0, α/2, β)`, and the best end is kept (sixty random starts found a better one
/// for 3 of 5000 random rotations, intervals 1 to 8); only if none reaches the curve,
/// from a few more: a quarter-turn twist in and back out, which reaches rotations about Y
/// near the identity, and fixed offsets of the first start.
///
/// The twists weigh twice the bends, so that the regions twist little; the twists alone
/// would not do: near the identity a rotation about Y of `ε` is made exactly by
/// `(0, π/2, ε, −π/2)`, bends of a quarter turn each way, where this cost bends and
/// twists each region by about `√ε`.
pub fn two_regions(relative: &DQuat, interval: u32) -> TwoRegions {
    let weights = DVec4::new(1.0, BEND_WEIGHT, 1.0, BEND_WEIGHT);
    let n = interval.max(1);
    let target_inv = relative.normalize().conjugate();
    let (alpha, beta, gamma) = twist_bend_twist(&DMat3::from_quat(relative.normalize()));
    let first = DVec4::new(alpha, beta / 2.0, gamma, beta / 2.0);
    let second = DVec4::new(wrap(alpha + PI), -beta / 2.0, wrap(gamma + PI), -beta / 2.0);
    let mut iterations = 0;
    let mut best: Option<(DVec4, f64)> = None;
    let mut nearest: Option<(DVec4, f64)> = None;
    let mut try_start = |start: DVec4, best: &mut Option<(DVec4, f64)>| {
        let (x, residual) = project(start, n, target_inv, &mut iterations);
        if residual <= CONVERGED {
            let x = descend(x, n, target_inv, weights, &mut iterations);
            if best.is_none_or(|(b, _)| cost(x, weights) < cost(b, weights)) {
                *best = Some((x, residual_of(x, n, target_inv)));
            }
        } else if nearest.is_none_or(|(_, r)| residual < r) {
            nearest = Some((x, residual));
        }
    };
    try_start(first, &mut best);
    try_start(second, &mut best);
    try_start(DVec4::new(alpha / 2.0, 0.0, alpha / 2.0, beta), &mut best);
    if best.is_none() {
        let half = beta / 2.0;
        let mut fallbacks = vec![
            DVec4::new(FRAC_PI_2, half, -FRAC_PI_2, half),
            DVec4::new(-FRAC_PI_2, half, FRAC_PI_2, half),
        ];
        fallbacks.extend(OFFSETS.iter().map(|o| first + DVec4::from_array(*o)));
        for start in fallbacks {
            try_start(start, &mut best);
            if best.is_some() {
                break;
            }
        }
    }
    let (x, residual) = best.or(nearest).expect("every start leaves a point");
    TwoRegions {
        bend: [x.y, x.w],
        twist: [x.x, x.z],
        residual,
        iterations,
    }
}

/// What a bend costs against a twist in the walk down the solutions.
const BEND_WEIGHT: f64 = 0.5;

/// Fixed offsets from the first start, tried last (deterministic restarts).
const OFFSETS: [[f64; 4]; 6] = [
    [0.4, 0.3, -0.4, -0.3],
    [-0.4, 0.3, 0.4, -0.3],
    [0.8, -0.2, 0.3, 0.5],
    [-0.3, -0.6, -0.8, 0.2],
    [1.2, 0.5, -1.2, 0.5],
    [-1.2, -0.5, 1.2, -0.5],
];

/// What the walk down the solutions minimises.
fn cost(x: DVec4, weights: DVec4) -> f64 {
    (x * x).dot(weights)
}

/// `P(t, b) = (Rx(t/n) · Rz(b/n))ⁿ`, as the solve's sub-steps make it.
pub fn region_rotation(twist: f64, bend: f64, interval: u32) -> DQuat {
    region(twist, bend, interval.max(1)).rotation
}

/// One region's rotation and its body-frame derivatives by twist and by bend.
struct Region {
    rotation: DQuat,
    by_twist: DVec3,
    by_bend: DVec3,
}

/// `P = Sⁿ` with `S = Rx(t/n) · Rz(b/n)`: `P⁻¹ · ∂P = Σₘ S⁻ᵐ · (S⁻¹ · ∂S) · Sᵐ`, and
/// `S⁻¹ · ∂S/∂t = Rz(−b/n) · X / n`, `S⁻¹ · ∂S/∂b = Z / n`.
fn region(twist: f64, bend: f64, n: u32) -> Region {
    let nf = f64::from(n);
    let step = DQuat::from_rotation_x(twist / nf) * DQuat::from_rotation_z(bend / nf);
    let back = step.conjugate();
    let (sin, cos) = (bend / nf).sin_cos();
    let twist_rate = DVec3::new(cos, -sin, 0.0) / nf;
    let bend_rate = DVec3::Z / nf;
    let mut rotation = DQuat::IDENTITY;
    let mut undo = DQuat::IDENTITY; // S⁻ᵐ
    let (mut by_twist, mut by_bend) = (DVec3::ZERO, DVec3::ZERO);
    for _ in 0..n {
        by_twist += undo * twist_rate;
        by_bend += undo * bend_rate;
        undo *= back;
        rotation *= step;
    }
    Region {
        rotation,
        by_twist,
        by_bend,
    }
}

/// The rotation vector of a unit quaternion.
fn log(q: DQuat) -> DVec3 {
    let q = if q.w < 0.0 { -q } else { q };
    let v = DVec3::new(q.x, q.y, q.z);
    let s = v.length();
    if s == 0.0 {
        return DVec3::ZERO;
    }
    v * (2.0 * s.atan2(q.w) / s)
}

/// The residual `log(R⁻¹ · P₀ · P₁)` and its body Jacobian, one column per angle.
fn evaluate(x: DVec4, n: u32, target_inv: DQuat) -> (DVec3, [DVec3; 4]) {
    let first = region(x.x, x.y, n);
    let second = region(x.z, x.w, n);
    let residual = log(target_inv * first.rotation * second.rotation);
    let carry = second.rotation.conjugate();
    let jacobian = [
        carry * first.by_twist,
        carry * first.by_bend,
        second.by_twist,
        second.by_bend,
    ];
    (residual, jacobian)
}

fn residual_of(x: DVec4, n: u32, target_inv: DQuat) -> f64 {
    let first = region(x.x, x.y, n).rotation;
    let second = region(x.z, x.w, n).rotation;
    log(target_inv * first * second).length()
}

/// `J · Jᵀ`.
fn gram(j: &[DVec3; 4]) -> DMat3 {
    j.iter().fold(DMat3::ZERO, |m, c| {
        m + DMat3::from_cols(*c * c.x, *c * c.y, *c * c.z)
    })
}

/// `Jᵀ · y`.
fn transpose_times(j: &[DVec3; 4], y: DVec3) -> DVec4 {
    DVec4::new(j[0].dot(y), j[1].dot(y), j[2].dot(y), j[3].dot(y))
}

/// `(J·Jᵀ + λ·I)⁻¹ · y`, or `None` where that is singular.
fn solve_gram(j: &[DVec3; 4], damping: f64, y: DVec3) -> Option<DVec3> {
    let g = gram(j);
    let scale = (g.x_axis.x + g.y_axis.y + g.z_axis.z) / 3.0;
    let m = g + DMat3::from_diagonal(DVec3::splat(damping * scale));
    let det = m.determinant();
    if det.is_nan() || det.abs() <= 1e-30 * scale.powi(3) {
        return None;
    }
    let z = m.inverse() * y;
    z.is_finite().then_some(z)
}

fn cap(d: DVec4) -> DVec4 {
    let length = d.length();
    if length > MAX_STEP {
        d * (MAX_STEP / length)
    } else {
        d
    }
}

/// Gauss–Newton with minimum-norm, damped steps from `x` onto the solutions: the point
/// reached and its residual.
fn project(mut x: DVec4, n: u32, target_inv: DQuat, iterations: &mut u32) -> (DVec4, f64) {
    let (mut r, mut j) = evaluate(x, n, target_inv);
    let mut damping = 1e-12;
    for _ in 0..MAX_ITERATIONS {
        if r.length() <= TOLERANCE {
            break;
        }
        *iterations += 1;
        let mut improved = false;
        while damping < 1e3 {
            let Some(z) = solve_gram(&j, damping, -r) else {
                damping = (damping * 10.0).max(1e-9);
                continue;
            };
            let candidate = x + cap(transpose_times(&j, z));
            let (r2, j2) = evaluate(candidate, n, target_inv);
            if r2.length() < r.length() {
                (x, r, j) = (candidate, r2, j2);
                damping = (damping * 0.1).max(1e-12);
                improved = true;
                break;
            }
            damping = (damping * 10.0).max(1e-9);
        }
        if !improved {
            break;
        }
    }
    (x, r.length())
}

/// The unit tangent of the curve of solutions: the null vector of the 3 × 4 `J`, by its
/// cofactors; `None` where `J` loses rank.
fn tangent(j: &[DVec3; 4]) -> Option<DVec4> {
    let det = |a: DVec3, b: DVec3, c: DVec3| a.dot(b.cross(c));
    let v = DVec4::new(
        det(j[1], j[2], j[3]),
        -det(j[0], j[2], j[3]),
        det(j[0], j[1], j[3]),
        -det(j[0], j[1], j[2]),
    );
    let length = v.length();
    (length > 1e-12).then(|| v / length)
}

/// From a point on the solutions, down the curve they make to a local least of
/// [`cost`]: Newton steps along the curve on `x · v` (half the cost's derivative by arc
/// length, `v` the tangent), its derivative by secant (1 to start: a straight curve),
/// each step taken along the tangent and then back onto the curve, halved until the cost
/// falls.
fn descend(mut x: DVec4, n: u32, target_inv: DQuat, weights: DVec4, iterations: &mut u32) -> DVec4 {
    let Some(mut v) = tangent(&evaluate(x, n, target_inv).1) else {
        return x;
    };
    let mut slope = (x * weights).dot(v);
    let mut curvature = Some((v * v).dot(weights));
    let mut last = 0.0;
    for _ in 0..MAX_DESCENT {
        if slope.abs() < 1e-10 || curvature.is_some_and(|c| (slope / c).abs() < 1e-9) {
            break;
        }
        *iterations += 1;
        let before = cost(x, weights);
        // a Newton step where the cost curves up, else twice the last step downhill
        let mut step = match curvature {
            Some(c) => -slope / c,
            None => -slope.signum() * 2.0 * last,
        }
        .clamp(-MAX_STEP, MAX_STEP);
        let mut next = None;
        for _ in 0..8 {
            let (candidate, residual) = project(x + v * step, n, target_inv, iterations);
            if residual <= CONVERGED && cost(candidate, weights) < before {
                next = Some(candidate);
                break;
            }
            step *= 0.5;
        }
        let Some(candidate) = next else {
            break;
        };
        let Some(mut w) = tangent(&evaluate(candidate, n, target_inv).1) else {
            x = candidate;
            break;
        };
        if w.dot(v) < 0.0 {
            w = -w;
        }
        let slope_then = (candidate * weights).dot(w);
        let along = (candidate - x).dot(0.5 * (v + w));
        let secant = (slope_then - slope) / along;
        curvature = (secant.is_finite() && secant > 0.05).then_some(secant);
        last = along.abs();
        (x, v, slope) = (candidate, w, slope_then);
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn twist_bend_twist_recomposes() {
        let mut rng = rand::rngs::SmallRng::seed_from_u64(3);
        for _ in 0..1000 {
            let q = DQuat::from_euler(
                glam::EulerRot::XYZ,
                rng.random_range(-PI..PI),
                rng.random_range(-PI..PI),
                rng.random_range(-PI..PI),
            );
            let r = DMat3::from_quat(q);
            let (a, b, g) = twist_bend_twist(&r);
            let back =
                DMat3::from_rotation_x(a) * DMat3::from_rotation_z(b) * DMat3::from_rotation_x(g);
            assert!(back.abs_diff_eq(r, 1e-9));
        }
        // near the identity there is nothing to twist
        let (a, b, g) = twist_bend_twist(&DMat3::from_rotation_z(-0.3));
        assert!(a.abs() < 1e-9 && (b + 0.3).abs() < 1e-9 && g.abs() < 1e-9);
    }

    /// The sub-step product, in matrices, independent of the solver's quaternions.
    fn recompose(angles: &[(f64, f64)], n: u32) -> DMat3 {
        let mut m = DMat3::IDENTITY;
        for (twist, bend) in angles {
            for _ in 0..n {
                m = m
                    * DMat3::from_rotation_x(twist / n as f64)
                    * DMat3::from_rotation_z(bend / n as f64);
            }
        }
        m
    }

    fn random_axis(rng: &mut impl Rng) -> DVec3 {
        loop {
            let v = DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            if (1e-3..=1.0).contains(&v.length_squared()) {
                return v.normalize();
            }
        }
    }

    /// The angle between two rotation matrices (by atan2: `acos` loses half the digits).
    fn angle_between(a: &DMat3, b: &DMat3) -> f64 {
        log(DQuat::from_mat3(&(a.transpose() * *b))).length()
    }

    /// The worst of a group of solves, for the test's report.
    #[derive(Default)]
    struct Worst {
        residual: f64,
        twist: f64,
        bend: f64,
        iterations: u32,
        total_iterations: u64,
        solves: u64,
    }

    /// Random rotations (up to 2.5 rad, and small ones up to 5° about random axes and
    /// about Y), and some on the edge, every interval: two regions make them to 1e-9.
    #[test]
    fn two_regions_make_any_rotation() {
        let mut rng = rand::rngs::SmallRng::seed_from_u64(11);
        let mut worst: [Worst; 3] = Default::default();
        for n in [1, 2, 3, 5, 8] {
            let mut targets = Vec::new();
            for _ in 0..2000 {
                let axis = random_axis(&mut rng);
                targets.push((0, DQuat::from_axis_angle(axis, rng.random_range(0.0..2.5))));
            }
            for _ in 0..1000 {
                let axis = random_axis(&mut rng);
                let small = rng.random_range(0.0..5f64.to_radians());
                targets.push((1, DQuat::from_axis_angle(axis, small)));
                let about_y = DQuat::from_rotation_y(rng.random_range(-1.0..1.0) * small);
                targets.push((1, about_y));
            }
            let edges = [
                DQuat::IDENTITY,
                DQuat::from_rotation_y(1e-10),
                DQuat::from_rotation_y(5e-10),
                DQuat::from_rotation_y(-1e-12),
                DQuat::from_rotation_y(3e-14),
                DQuat::from_rotation_z(1e-3) * DQuat::from_rotation_y(1e-11),
                DQuat::from_rotation_x(0.5) * DQuat::from_rotation_y(1e-11),
                DQuat::from_rotation_x(1e-6) * DQuat::from_rotation_y(-2e-9),
                DQuat::from_rotation_z(PI / 2.0) * DQuat::from_rotation_y(1e-9),
                DQuat::from_rotation_x(PI),
                DQuat::from_rotation_y(PI),
                DQuat::from_rotation_z(PI),
                DQuat::from_rotation_y(-1e-7),
                DQuat::from_rotation_y(PI / 2.0),
                DQuat::from_rotation_x(2.5),
                DQuat::from_rotation_z(-2.5),
            ];
            targets.extend(edges.map(|q| (2, q)));
            for (group, target) in targets {
                let r = DMat3::from_quat(target);
                let s = two_regions(&target, n);
                let back = recompose(&[(s.twist[0], s.bend[0]), (s.twist[1], s.bend[1])], n);
                let off = angle_between(&back, &r);
                assert!(
                    back.abs_diff_eq(r, 1e-9) && s.residual < 1e-12,
                    "n={n} {target:?}: {s:?}, {off:e} rad off"
                );
                let w = &mut worst[group];
                w.residual = w.residual.max(off).max(s.residual);
                w.twist = w.twist.max(s.twist[0].abs()).max(s.twist[1].abs());
                w.bend = w.bend.max(s.bend[0].abs()).max(s.bend[1].abs());
                w.iterations = w.iterations.max(s.iterations);
                w.total_iterations += u64::from(s.iterations);
                w.solves += 1;
            }
        }
        for (w, name) in worst.iter().zip(["up to 2.5 rad", "up to 5°", "edges"]) {
            println!(
                "{name}: worst {:e} rad, largest |twist| {}, largest |bend| {}, \
                 iterations at most {}, mean {}",
                w.residual,
                w.twist,
                w.bend,
                w.iterations,
                w.total_iterations as f64 / w.solves as f64
            );
        }
    }

    /// A pure bend of two regions stays a pure bend, split evenly; a pure twist too.
    #[test]
    fn two_regions_keep_pure_rotations_pure() {
        for n in [1, 5] {
            let s = two_regions(&DQuat::from_rotation_z(0.8), n);
            assert!(s.twist.iter().all(|t| t.abs() < 1e-9), "{s:?}");
            assert!(s.bend.iter().all(|b| (b - 0.4).abs() < 1e-9), "{s:?}");
            let s = two_regions(&DQuat::from_rotation_x(-0.6), n);
            assert!(s.bend.iter().all(|b| b.abs() < 1e-9), "{s:?}");
            assert!(s.twist.iter().all(|t| (t + 0.3).abs() < 1e-9), "{s:?}");
        }
    }

    /// `segment_angles` writes the two-region solution.
    #[test]
    fn two_region_segments_recompose() {
        let target = DQuat::from_axis_angle(DVec3::new(0.3, -0.8, 0.5).normalize(), 1.1);
        let mut regions = [RegionAngles::default(); 2];
        segment_angles(&DMat3::from_quat(target), 5, false, &mut regions);
        let angles: Vec<(f64, f64)> = regions
            .iter()
            .map(|a| (f64::from(a.twist), f64::from(a.bend)))
            .collect();
        assert!(angle_between(&recompose(&angles, 5), &DMat3::from_quat(target)) < 1e-6);
    }

    #[test]
    fn bend_only_segments_do_not_twist() {
        let mut rng = rand::rngs::SmallRng::seed_from_u64(5);
        for k in 1..=8 {
            for _ in 0..50 {
                let axis = random_axis(&mut rng);
                let r = DMat3::from_axis_angle(axis, rng.random_range(0.0..2.5));
                let mut regions = vec![RegionAngles::default(); k];
                segment_angles(&r, 5, true, &mut regions);
                assert!(regions.iter().all(|a| a.twist == 0.0));
                assert!(regions.iter().all(|a| a.bend == regions[0].bend));
            }
            // about Z the hinge is exact
            let mut regions = vec![RegionAngles::default(); k];
            segment_angles(&DMat3::from_rotation_z(1.2), 3, true, &mut regions);
            let angles: Vec<(f64, f64)> =
                regions.iter().map(|a| (0.0, f64::from(a.bend))).collect();
            assert!(recompose(&angles, 3).abs_diff_eq(DMat3::from_rotation_z(1.2), 1e-6));
        }
    }

    /// One region hinges as before: all of the bend, no twist.
    #[test]
    fn one_region_hinges() {
        let r = DMat3::from_rotation_z(0.7) * DMat3::from_rotation_x(0.2);
        let mut regions = [RegionAngles::default()];
        segment_angles(&r, 5, false, &mut regions);
        let bend = r.x_axis.y.atan2(r.x_axis.x) as f32;
        assert_eq!(regions[0], RegionAngles { bend, twist: 0.0 });
    }

    /// Three regions and more: today's twist–bend–twist, bit for bit.
    #[test]
    fn long_segments_twist_bend_twist_as_before() {
        // copies of the formulas as they were in the performer
        fn twist_bend_twist_before(r: &DMat3) -> (f64, f64, f64) {
            let x = r.x_axis;
            let sin_beta = x.y.hypot(x.z);
            let beta = sin_beta.atan2(x.x);
            let alpha = if sin_beta > 1e-9 { x.z.atan2(x.y) } else { 0.0 };
            let residual = DMat3::from_rotation_z(-beta) * DMat3::from_rotation_x(-alpha) * *r;
            let gamma = residual.y_axis.z.atan2(residual.y_axis.y);
            let wrap = |a: f64| (a + PI).rem_euclid(2.0 * PI) - PI;
            let other = (wrap(alpha + PI), -beta, wrap(gamma + PI));
            if other.0.abs() + other.2.abs() < alpha.abs() + gamma.abs() {
                other
            } else {
                (alpha, beta, gamma)
            }
        }
        fn before(relative: &DMat3, regions: &mut [RegionAngles]) {
            let k = regions.len();
            let (alpha, beta, gamma) = twist_bend_twist_before(relative);
            regions[0] = RegionAngles {
                bend: 0.0,
                twist: alpha as f32,
            };
            for region in &mut regions[1..k - 1] {
                *region = RegionAngles {
                    bend: (beta / (k - 2) as f64) as f32,
                    twist: 0.0,
                };
            }
            regions[k - 1] = RegionAngles {
                bend: 0.0,
                twist: gamma as f32,
            };
        }
        let mut rng = rand::rngs::SmallRng::seed_from_u64(7);
        for k in [3, 4, 5, 8] {
            for _ in 0..20 {
                let axis = random_axis(&mut rng);
                let r = DMat3::from_axis_angle(axis, rng.random_range(0.0..2.5));
                let (mut now, mut then) = (
                    vec![RegionAngles::default(); k],
                    vec![RegionAngles::default(); k],
                );
                segment_angles(&r, 5, false, &mut now);
                before(&r, &mut then);
                assert_eq!(now, then);
            }
        }
    }
}
