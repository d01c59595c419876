//! The counts minus flat at which one region's vendor maths (`docs/VENDOR.md` §2.3)
//! gives a wanted bend (and twist, on a paired tape): the numeric inverse the
//! simulator's tapes send their counts through. Exact for coefficients that meet the
//! conditions of [`super::factory`]'s module doc, as the simulated tapes' do.
//!
//! Every kind comes down to the same problem: along a line of counts chosen so that the
//! maths picks the coefficient set of the wanted bend's sign, the vendor's bend is an
//! increasing, continuous, unbounded function of the bend before correction, `m ≥ 0`
//! (times that sign). [`increasing_root`] finds that `m` by regula falsi through the
//! vendor maths itself; each kind says only what its line of counts is:
//!
//! * **paired** ([`region_counts`]): the counts at which quadrant `q`'s linear sums are
//!   (bend before correction, wanted twist), `q` from the wanted signs;
//! * **bend-only paired** ([`bend_only_region_counts`]): `(top, bottom) = t·(1, −1)`,
//!   the differential of a pure bend, `t` such that the nn set's (bend < 0) or the pn
//!   set's (bend ≥ 0) sum is the bend before correction;
//! * **one sensor per region** ([`single_region_count`]): the sensor at the bend before
//!   correction over `BT0` (bends ≥ 0, where `s·BT0 ≥ 0` picks it) or `BT2` (bends < 0).

use crate::vendor::coefficients::{Quadrant, RegionCoefficients};
use crate::vendor::maths::{BendTwist, RegionMaths};

/// The bracket on the bend before correction at which the inverse stops, radians: a
/// millionth of a count's worth (a count is about 1e-4 rad), far below the rounding of
/// counts to whole numbers.
const X_TOLERANCE: f64 = 1e-13;
/// Steps of the root finder at most (it needs about ten; bisection alone about 45).
const MAX_STEPS: usize = 200;
/// The bend before correction past which no bend is looked for, radians.
const LARGEST_BEND: f64 = 1e3;

/// The counts minus flat, (top, bottom), at which a paired region's vendor maths gives
/// `wanted`; `None` when the quadrant's set cannot be inverted or no bend that large is
/// reached. Exact for coefficients that meet the three conditions of [`super::factory`]'s
/// module doc.
pub fn region_counts(
    maths: &RegionMaths,
    coefficients: &RegionCoefficients,
    wanted: BendTwist,
) -> Option<(f64, f64)> {
    let q = (usize::from(wanted.bend >= 0.0) << 1) | usize::from(wanted.twist >= 0.0);
    let c = coefficients;
    let (a, b) = (c.bend_top[q], c.bend_bottom[q]);
    let (t_top, t_bottom) = (c.twist_top[q], c.twist_bottom[q]);
    let det = a * t_bottom - b * t_top;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let twist = wanted.twist + c.twist_offset;
    // the counts at which quadrant q's linear sums are (x, twist)
    let counts_of = |x: f64| {
        (
            (t_bottom * x - b * twist) / det,
            (a * twist - t_top * x) / det,
        )
    };
    let sign = sign_of(wanted.bend);
    // increasing in m ≥ 0 (the module's conditions): the vendor's bend at x = sign·m
    let corrected = |m: f64| {
        let (top, bottom) = counts_of(sign * m);
        sign * maths.paired(top, bottom).bend
    };
    let m = increasing_root(corrected, wanted.bend.abs(), maths.filter())?;
    Some(counts_of(sign * m))
}

/// The counts minus flat, (top, bottom) = t·(1, −1), at which a bend-only paired
/// region's vendor maths gives `bend` (its twist is always 0); `None` when along that
/// line the nn estimate would not pick the set of the bend's sign (nn below zero, pn
/// from zero), or no bend that large is reached.
pub fn bend_only_region_counts(
    maths: &RegionMaths,
    coefficients: &RegionCoefficients,
    bend: f64,
) -> Option<(f64, f64)> {
    let c = coefficients;
    let q = if bend >= 0.0 {
        Quadrant::Pn
    } else {
        Quadrant::Nn
    }
    .index();
    // along (1, −1) a set's bend sum is t·(BT − BB)
    let along = |q: usize| c.bend_top[q] - c.bend_bottom[q];
    let (estimate, set) = (along(Quadrant::Nn.index()), along(q));
    // the nn estimate t·estimate has the sign of the sum t·set, so it picks set q
    if !(estimate * set > 0.0 && set.is_finite()) {
        return None;
    }
    let counts_of = |x: f64| (x / set, -(x / set));
    let sign = sign_of(bend);
    let corrected = |m: f64| {
        let (top, bottom) = counts_of(sign * m);
        sign * maths.bend_only(top, bottom).bend
    };
    let m = increasing_root(corrected, bend.abs(), maths.filter())?;
    Some(counts_of(sign * m))
}

/// The count minus flat at which a one-sensor region's vendor maths gives `bend` (its
/// twist is always 0): the nn top coefficient `BT0` serves the bends of 0 or more (the
/// maths picks it where `s·BT0 ≥ 0`), the pn one `BT2` the bends below 0; `None` when
/// the two differ in sign or either is 0 (then some bends are never reached), or no
/// bend that large is reached.
pub fn single_region_count(
    maths: &RegionMaths,
    coefficients: &RegionCoefficients,
    bend: f64,
) -> Option<f64> {
    let first = coefficients.bend_top[Quadrant::Nn.index()];
    let q = if bend >= 0.0 {
        Quadrant::Nn
    } else {
        Quadrant::Pn
    };
    let set = coefficients.bend_top[q.index()];
    // s = x/set: s·BT0 = x·BT0/set has the sign of x, so the maths picks set q
    if !(first * set > 0.0 && set.is_finite()) {
        return None;
    }
    let sign = sign_of(bend);
    let corrected = |m: f64| sign * maths.single(sign * m / set).bend;
    let m = increasing_root(corrected, bend.abs(), maths.filter())?;
    Some(sign * m / set)
}

/// +1 for bends of 0 or more (as the maths counts 0), −1 below.
fn sign_of(bend: f64) -> f64 {
    if bend >= 0.0 {
        1.0
    } else {
        -1.0
    }
}

/// The `m ≥ 0` at which `corrected`, increasing and continuous from `corrected(0) = 0`,
/// reaches `target ≥ 0`, to [`X_TOLERANCE`]; `None` when it does not by
/// [`LARGEST_BEND`]. `filter` (the region's F) sizes the first bracket.
fn increasing_root(corrected: impl Fn(f64) -> f64, target: f64, filter: f64) -> Option<f64> {
    let mut high = 2.0 * target + filter + 1e-3;
    while corrected(high) < target {
        high *= 2.0;
        if high > LARGEST_BEND {
            return None;
        }
    }
    // regula falsi with the Illinois step (halving the weight of an end kept twice),
    // falling back to bisection when a step would leave the bracket; the function is
    // increasing and continuous, so the bracket always holds the root
    let (mut low, mut high) = (0.0, high);
    let (mut f_low, mut f_high) = (corrected(low) - target, corrected(high) - target);
    let mut kept = 0i8; // which end was kept last: -1 low, +1 high
    for _ in 0..MAX_STEPS {
        if high - low <= X_TOLERANCE {
            break;
        }
        let mut x = (low * f_high - high * f_low) / (f_high - f_low);
        if !(x > low && x < high) {
            x = 0.5 * (low + high);
        }
        let f = corrected(x) - target;
        if f == 0.0 {
            return Some(x);
        }
        if f < 0.0 {
            (low, f_low) = (x, f);
            if kept == 1 {
                f_high *= 0.5;
            }
            kept = 1;
        } else {
            (high, f_high) = (x, f);
            if kept == -1 {
                f_low *= 0.5;
            }
            kept = -1;
        }
    }
    Some(0.5 * (low + high))
}
