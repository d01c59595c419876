//! The simulated tapes' factory files in the vendor's format: per tape a `.mst` and the
//! calibration file it names, with the tape's own coefficients, zero-crossing edges
//! (`y bend …`) and high-bend gains (`hibend_up/down`), made deterministically from a
//! seed; and the counts a tape reads for a wanted bend and twist, through the
//! **inverse of the vendor's maths** (`docs/VENDOR.md` §2.3), worked out numerically.
//!
//! # When the inverse exists and is unique
//!
//! Per region the vendor's maths is `bend = g_q(BT_q·top + BB_q·bottom)`, `twist =
//! TT_q·top + TB_q·bottom`, where the quadrant `q` is picked by the signs of the **nn**
//! estimate and `g_q` is the edge correction, the tail-off and the high-bend gain. The
//! coefficients made here satisfy three conditions, under which every (bend, twist) has
//! exactly one (top, bottom):
//!
//! 1. **Every quadrant's set is the nn set scaled by positive gains**: the bend row by
//!    the gain of the bend's sign, the twist row by the gain of the twist's sign
//!    (`M_q = D_q·M_nn`, `D_q` diagonal and positive). Then the nn estimate has the
//!    signs of the set it picks, so a wanted (bend, twist) fixes its quadrant, and the
//!    four linear maps meet along the same two lines (the map is continuous). Each row
//!    is a small integer vector times an integer gain, in units of 1e-6, so that the six
//!    decimals the vendor's files hold keep the rows exactly proportional. The nn map is
//!    invertible (`det = a·d + b·c > 0` with the bend row `(a, −b)` and the twist row
//!    `(c, d)`, all positive).
//! 2. **Each edge points away from zero**: the bend-down edges (nn, np) are negative,
//!    the bend-up ones (pn, pp) positive, so the edge correction is `2x` inside the
//!    edge and `x + e` beyond it: increasing. (An edge of the other sign makes the
//!    correction 0 over the whole inner zone: no inverse there.) The intercepts are
//!    `y bend up (top, bottom) = (k, −k')`, `y bend down = (−k, k')` with `k, k' > 0`.
//! 3. **The high-bend gains are over 3/4** (here 0.9 to 1.1): between `S = L/75` and
//!    `U = L/50` the corrected bend `b·(1 + (h − 1)(b − S)/(U − S))` has slope at least
//!    `4h − 3`, positive only for `h > 3/4`.
//!
//! The tail-off `b·|b|/F` is increasing too, so for a given quadrant `g_q` is strictly
//! increasing on its half-line from 0 and unbounded: the bend before correction is found
//! by a bracketing root finder (regula falsi, Illinois, to 1e-13 rad) through the vendor
//! maths itself
//! ([`RegionMaths::paired`]), and the 2×2 linear set then gives the counts. Counts are
//! rounded to whole numbers as a tape sends them.

use crate::calibration::RegionAngles;
use crate::skeleton::BodyPart;
use crate::vendor::calibration_file::{CalibrationFile, CATEGORY as CALIBRATION_CATEGORY};
use crate::vendor::coefficients::{Quadrant, RegionCoefficients, VendorCalibration};
use crate::vendor::container::{Document, VendorFileError};
use crate::vendor::maths::{BendTwist, RegionMaths, VendorTape};
use crate::vendor::suit::{
    calibration_file_name as calibration_name, settings_file_name as settings_name,
};
use crate::vendor::tape_settings::{tapetype_of, SettingsFile, TapeSettings};
use rand::{Rng, SeedableRng};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The length given to a region the body's layout does not read (the `.mst` needs every
/// region longer than 0 mm).
const UNUSED_REGION_MM: f64 = 30.0;

/// One simulated tape's factory files and the maths they give.
#[derive(Clone, Debug)]
pub struct SimTape {
    pub part: BodyPart,
    pub serial: u16,
    /// The `.mst` text and the calibration file's text, as written.
    pub settings_text: String,
    pub calibration_text: String,
    /// Both read back through the vendor readers: what a studio's files give.
    pub settings: TapeSettings,
    pub calibration: VendorCalibration,
    maths: VendorTape,
}

impl SimTape {
    /// A tape of `2·region_lengths.len()` sensors in pairs, calibrated as `seed` says.
    pub fn new(part: BodyPart, serial: u16, region_lengths_mm: &[f64], seed: u64) -> SimTape {
        let mut rng = rand::rngs::SmallRng::seed_from_u64(seed ^ (u64::from(serial) << 32));
        let lengths: Vec<f64> = region_lengths_mm
            .iter()
            .map(|l| if *l > 0.0 { *l } else { UNUSED_REGION_MM })
            .collect();
        let settings_text = settings_text(part, serial, &lengths);
        let calibration_text = calibration_text(lengths.len(), &mut rng);
        let mst = Path::new(&settings_name(serial)).to_path_buf();
        let settings = SettingsFile::from_document(&mst, Document::parse(settings_text.as_bytes()))
            .expect("the simulated settings read back")
            .settings;
        let calibration = CalibrationFile::from_document(
            &settings.calibration_file,
            Document::parse(calibration_text.as_bytes()),
            CALIBRATION_CATEGORY,
            &settings,
        )
        .expect("the simulated calibration reads back")
        .calibration;
        let maths = VendorTape::new(&calibration, &settings.geometry())
            .expect("the simulated calibration fits its tape");
        SimTape {
            part,
            serial,
            settings_text,
            calibration_text,
            settings,
            calibration,
            maths,
        }
    }

    /// The maths a studio runs on this tape's files.
    pub fn maths(&self) -> &VendorTape {
        &self.maths
    }

    /// The `.mst`'s file name, `tape-<serial>.mst`.
    pub fn settings_name(&self) -> String {
        settings_name(self.serial)
    }

    /// The calibration file's name, `tape-<serial>.cal`.
    pub fn calibration_name(&self) -> String {
        calibration_name(self.serial)
    }

    /// Writes the `.mst` and the calibration file into `dir` (made if needed), replacing
    /// what is there under their names; returns their paths.
    pub fn write_into(&self, dir: &Path) -> Result<(PathBuf, PathBuf), VendorFileError> {
        let write = |name: String, text: &str| {
            let path = dir.join(name);
            std::fs::create_dir_all(dir)
                .and_then(|()| crate::durable::replace_file(&path, text.as_bytes()))
                .map_err(|source| VendorFileError::Write {
                    path: path.clone(),
                    source,
                })
                .map(|()| path)
        };
        Ok((
            write(self.settings_name(), &self.settings_text)?,
            write(self.calibration_name(), &self.calibration_text)?,
        ))
    }

    /// The raw counts this tape reads at these angles (regions beyond `angles` straight),
    /// rounded to whole counts and clamped to 16 bits.
    pub fn counts_for(&self, angles: &[RegionAngles]) -> Vec<u16> {
        let flat = &self.calibration.flat;
        let mut counts: Vec<u16> = flat.iter().map(|f| to_count(f64::from(*f))).collect();
        let regions = self.maths.regions().iter().zip(&self.calibration.regions);
        for (r, ((maths, coefficients), wanted)) in regions.zip(angles).enumerate() {
            let wanted = BendTwist {
                bend: f64::from(wanted.bend),
                twist: f64::from(wanted.twist),
            };
            let (top, bottom) = region_counts(maths, coefficients, wanted).unwrap_or((0.0, 0.0));
            counts[2 * r] = to_count(f64::from(flat[2 * r]) + top);
            counts[2 * r + 1] = to_count(f64::from(flat[2 * r + 1]) + bottom);
        }
        counts
    }
}

fn to_count(value: f64) -> u16 {
    value.round().clamp(0.0, 65535.0) as u16
}

/// The counts minus flat, (top, bottom), at which a paired region's vendor maths gives
/// `wanted`; `None` when the quadrant's set cannot be inverted or no bend that large is
/// reached. Exact for coefficients that meet the module's three conditions.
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
    let sign = if wanted.bend >= 0.0 { 1.0 } else { -1.0 };
    let target = wanted.bend.abs();
    // increasing in m ≥ 0 (the module's conditions): the vendor's bend at x = sign·m
    let corrected = |m: f64| {
        let (top, bottom) = counts_of(sign * m);
        sign * maths.paired(top, bottom).bend
    };
    let mut high = 2.0 * target + maths.filter() + 1e-3;
    while corrected(high) < target {
        high *= 2.0;
        if high > 1e3 {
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
            return Some(counts_of(sign * x));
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
    Some(counts_of(sign * 0.5 * (low + high)))
}

/// The bracket on the bend before correction at which the inverse stops, radians: a
/// millionth of a count's worth (a count is about 1e-4 rad), far below the rounding of
/// counts to whole numbers.
const X_TOLERANCE: f64 = 1e-13;
/// Steps of the root finder at most (it needs about ten; bisection alone about 45).
const MAX_STEPS: usize = 200;

/// The `.mst` of a simulated paired tape of these region lengths.
fn settings_text(part: BodyPart, serial: u16, lengths: &[f64]) -> String {
    let regions = lengths.len();
    // a hair over the sum, which six decimals might round up past
    let total = lengths.iter().sum::<f64>() + 0.001;
    let mut text = String::from("[settings]\n");
    let _ = writeln!(text, "calibration file {}", calibration_name(serial));
    let _ = writeln!(text, "com port {}", part.name());
    let _ = writeln!(text, "serial number {serial}");
    text.push_str("direct read 1\ninterp interval 5\n");
    let _ = writeln!(text, "num regions {regions}");
    text.push_str("bend only 0\n");
    let _ = writeln!(text, "length (mm) {total:.6}");
    let _ = writeln!(text, "number of sensors {}", 2 * regions);
    text.push_str("baud rate 115200\n");
    let _ = writeln!(text, "region length{}", six_decimals(lengths));
    if let Some(tapetype) = tapetype_of(part) {
        let _ = writeln!(text, "tapetype {tapetype}");
    }
    text
}

fn six_decimals(values: &[f64]) -> String {
    values.iter().map(|v| format!(" {v:.6}")).collect()
}

fn integers(values: &[i32]) -> String {
    values.iter().map(|v| format!(" {v}")).collect()
}

/// A plausible factory calibration of `regions` paired regions, meeting the module's
/// conditions: flat near mid-scale; per region a bend row `(a, −b)` and a twist row
/// `(c, d)` (the fibres differential in bend, common in twist) times a gain per sign, in
/// millionths of a radian per count (about 1e-4); edges pointing away from zero; high-bend
/// gains 0.9 to 1.1.
fn calibration_text(regions: usize, rng: &mut rand::rngs::SmallRng) -> String {
    let flat: Vec<i32> = (0..2 * regions)
        .map(|_| rng.random_range(30_000..35_500))
        .collect();
    // per region: bend top, bend bottom, twist top, twist bottom, each per quadrant
    let mut sets: Vec<[[f64; 4]; 4]> = Vec::with_capacity(regions);
    let mut y = Vec::with_capacity(regions); // (up top, up bottom) = (k, −k')
    let mut hibend = Vec::with_capacity(regions);
    for _ in 0..regions {
        let (a, b): (i32, i32) = (rng.random_range(9..=11), rng.random_range(9..=11));
        let (c, d): (i32, i32) = (rng.random_range(9..=11), rng.random_range(9..=11));
        let bend_gain = [rng.random_range(10..=13), rng.random_range(10..=12)]; // down, up
        let twist_gain = [rng.random_range(10..=13), rng.random_range(10..=12)]; // neg, pos
        let mut set = [[0.0; 4]; 4];
        for q in Quadrant::ALL {
            let (up, positive) = (q.index() >> 1, q.index() & 1);
            let (m, p) = (bend_gain[up], twist_gain[positive]);
            set[0][q.index()] = f64::from(a * m) * 1e-6;
            set[1][q.index()] = -f64::from(b * m) * 1e-6;
            set[2][q.index()] = f64::from(c * p) * 1e-6;
            set[3][q.index()] = f64::from(d * p) * 1e-6;
        }
        sets.push(set);
        y.push((rng.random_range(100..=300), -rng.random_range(100..=300)));
        let gain = |rng: &mut rand::rngs::SmallRng| f64::from(rng.random_range(900..=1100)) / 1e3;
        hibend.push((gain(rng), gain(rng)));
    }
    let mut text = String::from("[calibration]\n");
    let _ = writeln!(text, "flat{}", integers(&flat));
    for (what, row) in [
        ("bend top", 0),
        ("bend bottom", 1),
        ("twist top", 2),
        ("twist bottom", 3),
    ] {
        for q in Quadrant::ALL {
            let values: Vec<f64> = sets.iter().map(|s| s[row][q.index()]).collect();
            let _ = writeln!(text, "{what} {}{}", q.suffix(), six_decimals(&values));
        }
    }
    let up_top: Vec<i32> = y.iter().map(|p| p.0).collect();
    let up_bottom: Vec<i32> = y.iter().map(|p| p.1).collect();
    let down_top: Vec<i32> = up_top.iter().map(|v| -v).collect();
    let down_bottom: Vec<i32> = up_bottom.iter().map(|v| -v).collect();
    let _ = writeln!(text, "y bend up top{}", integers(&up_top));
    let _ = writeln!(text, "y bend down top{}", integers(&down_top));
    let _ = writeln!(text, "y bend up bottom{}", integers(&up_bottom));
    let _ = writeln!(text, "y bend down bottom{}", integers(&down_bottom));
    let up: Vec<f64> = hibend.iter().map(|h| h.0).collect();
    let down: Vec<f64> = hibend.iter().map(|h| h.1).collect();
    let _ = writeln!(text, "hibend_up{}", six_decimals(&up));
    let _ = writeln!(text, "hibend_down{}", six_decimals(&down));
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    fn tape() -> SimTape {
        let lengths: Vec<f64> = (0..16).map(|r| 20.0 + 3.0 * r as f64).collect();
        SimTape::new(BodyPart::LeftArm, 5102, &lengths, 7)
    }

    #[test]
    fn the_files_are_the_vendors_and_read_back_with_no_warnings() {
        let dir = tempfile::tempdir().unwrap();
        let tape = tape();
        let (mst, cal) = tape.write_into(dir.path()).unwrap();
        let settings = SettingsFile::read(&mst).unwrap();
        assert_eq!(settings.warnings, []);
        let file = CalibrationFile::load_for(&settings.settings).unwrap();
        assert_eq!(file.path, cal);
        assert_eq!(file.warnings, []);
        assert_eq!(file.calibration, tape.calibration);
        let s = &settings.settings;
        assert_eq!((s.serial, s.sensors, s.num_regions), (5102, 32, 16));
        assert_eq!(s.body_part, Some(BodyPart::LeftArm));
        // its own coefficients, edges and gains, the same again from the same seed
        let r = &tape.calibration.regions[0];
        assert_ne!(r.bend_top[0], r.bend_top[2]);
        assert!(r.y_bend_up_top > 0 && r.y_bend_up_bottom < 0);
        assert!(r.hibend_up >= 0.9 && r.hibend_down <= 1.1);
        assert_eq!(
            SimTape::new(BodyPart::LeftArm, 5102, &s.region_lengths, 7).calibration_text,
            tape.calibration_text
        );
        assert_ne!(
            SimTape::new(BodyPart::LeftArm, 5103, &s.region_lengths, 7).calibration_text,
            tape.calibration_text
        );
    }

    /// The edges point away from zero (the module's condition 2).
    #[test]
    fn every_edge_points_away_from_zero() {
        for region in tape().maths().regions() {
            let [nn, np, pn, pp] = region.edges();
            assert!(
                nn < 0.0 && np < 0.0 && pn > 0.0 && pp > 0.0,
                "{:?}",
                region.edges()
            );
        }
    }

    /// The inverse is exact through the vendor maths in every quadrant, inside and
    /// beyond the edges, under the tail-off and among the high-bend gains.
    #[test]
    fn the_inverse_gives_back_the_wanted_angles_in_every_branch() {
        let tape = tape();
        let mut rng = rand::rngs::SmallRng::seed_from_u64(4);
        for (maths, c) in tape.maths().regions().iter().zip(&tape.calibration.regions) {
            let (_, full) = maths.high_bend_thresholds();
            let mut wanted = vec![0.0, 1e-5, -1e-5, 0.5 * maths.filter(), 2.0 * full, -3.0];
            wanted.extend((0..50).map(|_| rng.random_range(-3.0..3.0)));
            for bend in wanted {
                for twist in [0.0, 0.3, -0.3, 1e-4, -2.0] {
                    let want = BendTwist { bend, twist };
                    let (top, bottom) = region_counts(maths, c, want).unwrap();
                    let got = maths.paired(top, bottom);
                    assert!((got.bend - bend).abs() < 1e-9, "{want:?}: {got:?}");
                    assert!((got.twist - twist).abs() < 1e-9, "{want:?}: {got:?}");
                }
            }
        }
    }

    /// Whole counts: the angles come back within what one count moves them.
    #[test]
    fn whole_counts_give_the_angles_within_a_count() {
        let tape = tape();
        let angles: Vec<RegionAngles> = (0..16)
            .map(|r| RegionAngles {
                bend: -1.5 + 0.2 * r as f32,
                twist: 0.7 - 0.1 * r as f32,
            })
            .collect();
        let counts = tape.counts_for(&angles);
        let got = tape.maths().bend_twist(&counts).unwrap();
        for (g, w) in got.iter().zip(&angles) {
            assert!((g.bend - f64::from(w.bend)).abs() < 1e-3, "{g:?} {w:?}");
            assert!((g.twist - f64::from(w.twist)).abs() < 1e-3, "{g:?} {w:?}");
        }
    }
}
