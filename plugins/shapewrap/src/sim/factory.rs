//! The simulated tapes' factory files in the vendor's format: per tape a `.mst` and the
//! calibration file it names, with the tape's own coefficients, zero-crossing edges
//! (`y bend …`) and high-bend gains (`hibend_up/down`), made deterministically from a
//! seed; and the counts a tape reads for a wanted bend and twist, through the
//! **inverse of the vendor's maths** (`docs/VENDOR.md` §2.3), worked out numerically
//! (`sim/inverse.rs`). Three kinds of tape, as [`TapeKind`] names them: paired (bend
//! and twist), bend-only paired and one sensor per region.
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
//! maths itself ([`RegionMaths::paired`]), and the 2×2 linear set then gives the counts.
//! Counts are rounded to whole numbers as a tape sends them.
//!
//! [`RegionMaths::paired`]: crate::vendor::maths::RegionMaths::paired
//!
//! The bend-only kinds send no twist: their counts ignore the wanted twist.
//!
//! * **Bend-only paired** tapes get the same coefficients (the twist rows are in the
//!   file, unread). By condition 1 the pn bend row is the nn one times a positive gain,
//!   so along `(top, bottom) = t·(1, −1)` (a pure bend: one fibre pressed, the other
//!   stretched) the nn estimate has the sign of the set it picks, nn below 0 and pn from
//!   0; conditions 2 and 3 make the bend increasing in `t`, hence one `t` per bend. (Off
//!   that line many pairs give the same bend: the line is the simulator's choice.)
//! * **One sensor per region** tapes use `bend top nn` (`BT0`) and `bend top pn`
//!   (`BT2`) only, with no edge correction: `s·BT0 ≥ 0` picks `BT0`, else `BT2`. Both
//!   are made positive (a whole multiple of 1e-6, about twice a paired fibre's, so that
//!   ±3 rad stays within 16 bits), so `BT0` serves the bends of 0 or more and `BT2` the
//!   bends below 0 (the SDK's nn/pn naming notwithstanding), and with condition 3 the
//!   bend is increasing in `s`. The other coefficient lines are written as 0, the
//!   `flat` line has one count per sensor and the others one value per region.

use crate::calibration::RegionAngles;
use crate::skeleton::BodyPart;
use crate::vendor::calibration_file::{CalibrationFile, CATEGORY as CALIBRATION_CATEGORY};
use crate::vendor::coefficients::{Quadrant, TapeKind, VendorCalibration};
use crate::vendor::container::{Document, VendorFileError};
use crate::vendor::maths::{BendTwist, VendorTape};
use crate::vendor::suit::{
    calibration_file_name as calibration_name, settings_file_name as settings_name,
};
use crate::vendor::tape_settings::{tapetype_of, SettingsFile, TapeSettings, OWN_CATEGORY};
use rand::{Rng, SeedableRng};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub use super::inverse::{bend_only_region_counts, region_counts, single_region_count};

/// The length given to a region the body's layout does not read (the `.mst` needs every
/// region longer than 0 mm).
const UNUSED_REGION_MM: f64 = 30.0;

/// What a simulated tape is: what its `.mst` says.
#[derive(Clone, Debug, PartialEq)]
pub struct SimTapeSpec {
    pub part: BodyPart,
    pub serial: u16,
    pub kind: TapeKind,
    /// One per region, mm; a region of 0 mm or less (one the body's layout does not
    /// read) is made 30 mm. Written with six decimals.
    pub region_lengths_mm: Vec<f64>,
    /// `interp interval`: sub-steps per region (1 to 100; body parts use at most 5).
    pub interp_interval: usize,
    /// `linfile`: the link file's name, beside the `.mst` (it need not be there yet).
    pub linfile: Option<String>,
    /// `roll`, `pitch`, `yaw` of the tape's base, degrees; written (with `base x/y/z`
    /// 0) only when not all 0, with six decimals.
    pub base_rpy_deg: [f64; 3],
}

impl SimTapeSpec {
    /// A paired tape of these region lengths, interp interval 5, no link file and its
    /// base unturned: what [`SimTape::new`] makes.
    pub fn paired(part: BodyPart, serial: u16, region_lengths_mm: &[f64]) -> SimTapeSpec {
        SimTapeSpec {
            part,
            serial,
            kind: TapeKind::Paired,
            region_lengths_mm: region_lengths_mm.to_vec(),
            interp_interval: 5,
            linfile: None,
            base_rpy_deg: [0.0; 3],
        }
    }

    /// `number of sensors`: two per region on the paired kinds, one on the others.
    pub fn sensors(&self) -> usize {
        match self.kind {
            TapeKind::Paired | TapeKind::BendOnlyPaired => 2 * self.region_lengths_mm.len(),
            TapeKind::OneSensorPerRegion => self.region_lengths_mm.len(),
        }
    }
}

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
    /// The link file's text, written under the name the `.mst`'s `linfile` gives.
    pub link_text: Option<String>,
    maths: VendorTape,
}

impl SimTape {
    /// A tape of `2·region_lengths.len()` sensors in pairs, calibrated as `seed` says:
    /// [`SimTape::from_spec`] of [`SimTapeSpec::paired`].
    pub fn new(part: BodyPart, serial: u16, region_lengths_mm: &[f64], seed: u64) -> SimTape {
        SimTape::from_spec(&SimTapeSpec::paired(part, serial, region_lengths_mm), seed)
    }

    /// The tape `spec` describes, calibrated as `seed` says (the same files again from
    /// the same spec and seed).
    ///
    /// # Panics
    ///
    /// When the vendor's readers refuse the files the spec makes: a simulated tape is
    /// polled over the serial line, so its sensors must be whole LED groups of 8, at most
    /// 48 (a paired tape of a multiple of 4 regions, a one-sensor tape of a multiple of
    /// 8); the interval must be 1 to 100.
    pub fn from_spec(spec: &SimTapeSpec, seed: u64) -> SimTape {
        let serial = spec.serial;
        let mut rng = rand::rngs::SmallRng::seed_from_u64(seed ^ (u64::from(serial) << 32));
        let lengths: Vec<f64> = spec
            .region_lengths_mm
            .iter()
            .map(|l| if *l > 0.0 { *l } else { UNUSED_REGION_MM })
            .collect();
        let settings_text = settings_text(spec, &lengths);
        let calibration_text = match spec.kind {
            TapeKind::Paired | TapeKind::BendOnlyPaired => {
                paired_calibration_text(lengths.len(), &mut rng)
            }
            TapeKind::OneSensorPerRegion => single_calibration_text(lengths.len(), &mut rng),
        };
        let mst = Path::new(&settings_name(serial)).to_path_buf();
        let settings = SettingsFile::from_document(&mst, Document::parse(settings_text.as_bytes()))
            .unwrap_or_else(|error| panic!("the simulated settings read back: {error}"))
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
            part: spec.part,
            serial,
            settings_text,
            calibration_text,
            settings,
            calibration,
            link_text: None,
            maths,
        }
    }

    /// With the text of the link file its `.mst` names.
    pub fn with_link_text(mut self, text: Option<String>) -> SimTape {
        self.link_text = text;
        self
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

    /// Writes the `.mst`, the calibration file and the link file it names (if any) into
    /// `dir` (made if needed), replacing what is there under their names; returns the
    /// paths of the first two.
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
        let linfile = self.settings.linfile.as_ref().and_then(|p| p.file_name());
        if let (Some(text), Some(name)) = (&self.link_text, linfile) {
            write(name.to_string_lossy().into_owned(), text)?;
        }
        Ok((
            write(self.settings_name(), &self.settings_text)?,
            write(self.calibration_name(), &self.calibration_text)?,
        ))
    }

    /// The raw counts this tape reads at these angles (regions beyond `angles` straight),
    /// rounded to whole counts and clamped to 16 bits. The bend-only kinds ignore the
    /// wanted twist (they read none): a bend-only pair bends along `(1, −1)`, see the
    /// module doc.
    pub fn counts_for(&self, angles: &[RegionAngles]) -> Vec<u16> {
        let flat = &self.calibration.flat;
        let mut counts: Vec<u16> = flat.iter().map(|f| to_count(f64::from(*f))).collect();
        let regions = self.maths.regions().iter().zip(&self.calibration.regions);
        for (r, ((maths, coefficients), wanted)) in regions.zip(angles).enumerate() {
            let bend = f64::from(wanted.bend);
            let pair = match self.maths.kind() {
                TapeKind::Paired => {
                    let twist = f64::from(wanted.twist);
                    region_counts(maths, coefficients, BendTwist { bend, twist })
                }
                TapeKind::BendOnlyPaired => bend_only_region_counts(maths, coefficients, bend),
                TapeKind::OneSensorPerRegion => {
                    let sensor = single_region_count(maths, coefficients, bend).unwrap_or(0.0);
                    counts[r] = to_count(f64::from(flat[r]) + sensor);
                    continue;
                }
            };
            let (top, bottom) = pair.unwrap_or((0.0, 0.0));
            counts[2 * r] = to_count(f64::from(flat[2 * r]) + top);
            counts[2 * r + 1] = to_count(f64::from(flat[2 * r + 1]) + bottom);
        }
        counts
    }
}

fn to_count(value: f64) -> u16 {
    value.round().clamp(0.0, 65535.0) as u16
}

/// The `.mst` of the simulated tape `spec` describes, with these region lengths.
fn settings_text(spec: &SimTapeSpec, lengths: &[f64]) -> String {
    let regions = lengths.len();
    // a hair over the sum, which six decimals might round up past
    let total = lengths.iter().sum::<f64>() + 0.001;
    let mut text = String::from("[settings]\n");
    let _ = writeln!(text, "calibration file {}", calibration_name(spec.serial));
    let _ = writeln!(text, "com port {}", spec.part.name());
    let _ = writeln!(text, "serial number {}", spec.serial);
    text.push_str("direct read 1\n");
    let _ = writeln!(text, "interp interval {}", spec.interp_interval);
    let _ = writeln!(text, "num regions {regions}");
    // a one-sensor tape is bend only by its counts; the reader takes its kind from them
    let _ = writeln!(
        text,
        "bend only {}",
        u8::from(spec.kind != TapeKind::Paired)
    );
    let _ = writeln!(text, "length (mm) {total:.6}");
    let _ = writeln!(text, "number of sensors {}", spec.sensors());
    text.push_str("baud rate 115200\n");
    let _ = writeln!(text, "region length{}", six_decimals(lengths));
    if spec.base_rpy_deg.iter().any(|&v| v != 0.0) {
        text.push_str("base x 0\nbase y 0\nbase z 0\n");
        for (field, value) in ["roll", "pitch", "yaw"].iter().zip(spec.base_rpy_deg) {
            let _ = writeln!(text, "{field}{}", six_decimals(&[value]));
        }
    }
    if let Some(tapetype) = tapetype_of(spec.part) {
        let _ = writeln!(text, "tapetype {tapetype}");
    }
    if let Some(linfile) = &spec.linfile {
        let _ = writeln!(text, "linfile {linfile}");
    }
    if tapetype_of(spec.part).is_none() {
        // the SDK has no tapetype for the gloves: our own line says which it is
        let _ = writeln!(text, "{OWN_CATEGORY}\npart {}", spec.part.name());
    }
    text
}

fn six_decimals(values: &[f64]) -> String {
    values.iter().map(|v| format!(" {v:.6}")).collect()
}

fn integers(values: &[i32]) -> String {
    values.iter().map(|v| format!(" {v}")).collect()
}

/// Per region: bend top, bend bottom, twist top, twist bottom, each per quadrant.
type Sets = [[f64; 4]; 4];

/// A calibration's numbers, as the file writes them: flat counts, each region's sets,
/// `y bend up (top, bottom)` (the down ones are their negatives) and the high-bend
/// gains (up, down).
struct Made {
    flat: Vec<i32>,
    sets: Vec<Sets>,
    y: Vec<(i32, i32)>,
    hibend: Vec<(f64, f64)>,
}

fn flat_counts(sensors: usize, rng: &mut rand::rngs::SmallRng) -> Vec<i32> {
    (0..sensors)
        .map(|_| rng.random_range(30_000..35_500))
        .collect()
}

fn hibend_gain(rng: &mut rand::rngs::SmallRng) -> f64 {
    f64::from(rng.random_range(900..=1100)) / 1e3
}

/// A plausible factory calibration of `regions` paired regions, meeting the module's
/// conditions: flat near mid-scale; per region a bend row `(a, −b)` and a twist row
/// `(c, d)` (the fibres differential in bend, common in twist) times a gain per sign, in
/// millionths of a radian per count (about 1e-4); edges pointing away from zero; high-bend
/// gains 0.9 to 1.1. The same for bend-only paired tapes, whose twist rows go unread.
fn paired_calibration_text(regions: usize, rng: &mut rand::rngs::SmallRng) -> String {
    let flat = flat_counts(2 * regions, rng);
    let mut made = Made {
        flat,
        sets: Vec::with_capacity(regions),
        y: Vec::with_capacity(regions), // (up top, up bottom) = (k, −k')
        hibend: Vec::with_capacity(regions),
    };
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
        made.sets.push(set);
        made.y
            .push((rng.random_range(100..=300), -rng.random_range(100..=300)));
        made.hibend.push((hibend_gain(rng), hibend_gain(rng)));
    }
    calibration_text(&made)
}

/// A plausible factory calibration of `regions` one-sensor regions, meeting the module's
/// conditions: flat near mid-scale, one count per sensor; per region `bend top nn` (for
/// bends of 0 or more) and `bend top pn` (below 0) a fibre's `a` times a gain each,
/// positive, in millionths (np and pp written as nn and pn, unread); the other lines 0;
/// high-bend gains 0.9 to 1.1.
fn single_calibration_text(regions: usize, rng: &mut rand::rngs::SmallRng) -> String {
    let flat = flat_counts(regions, rng);
    let mut made = Made {
        flat,
        sets: Vec::with_capacity(regions),
        y: vec![(0, 0); regions],
        hibend: Vec::with_capacity(regions),
    };
    for _ in 0..regions {
        let a: i32 = rng.random_range(18..=22);
        // [for bends ≥ 0 (nn, np), for bends < 0 (pn, pp)]
        let gain: [i32; 2] = [rng.random_range(10..=13), rng.random_range(10..=12)];
        let mut set = [[0.0; 4]; 4];
        for q in Quadrant::ALL {
            set[0][q.index()] = f64::from(a * gain[q.index() >> 1]) * 1e-6;
        }
        made.sets.push(set);
        made.hibend.push((hibend_gain(rng), hibend_gain(rng)));
    }
    calibration_text(&made)
}

/// The `[calibration]` file of these numbers (§2.1's fields).
fn calibration_text(made: &Made) -> String {
    let mut text = String::from("[calibration]\n");
    let _ = writeln!(text, "flat{}", integers(&made.flat));
    for (what, row) in [
        ("bend top", 0),
        ("bend bottom", 1),
        ("twist top", 2),
        ("twist bottom", 3),
    ] {
        for q in Quadrant::ALL {
            let values: Vec<f64> = made.sets.iter().map(|s| s[row][q.index()]).collect();
            let _ = writeln!(text, "{what} {}{}", q.suffix(), six_decimals(&values));
        }
    }
    let up_top: Vec<i32> = made.y.iter().map(|p| p.0).collect();
    let up_bottom: Vec<i32> = made.y.iter().map(|p| p.1).collect();
    let down_top: Vec<i32> = up_top.iter().map(|v| -v).collect();
    let down_bottom: Vec<i32> = up_bottom.iter().map(|v| -v).collect();
    let _ = writeln!(text, "y bend up top{}", integers(&up_top));
    let _ = writeln!(text, "y bend down top{}", integers(&down_top));
    let _ = writeln!(text, "y bend up bottom{}", integers(&up_bottom));
    let _ = writeln!(text, "y bend down bottom{}", integers(&down_bottom));
    let up: Vec<f64> = made.hibend.iter().map(|h| h.0).collect();
    let down: Vec<f64> = made.hibend.iter().map(|h| h.1).collect();
    let _ = writeln!(text, "hibend_up{}", six_decimals(&up));
    let _ = writeln!(text, "hibend_down{}", six_decimals(&down));
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vendor::coefficients::RegionCoefficients;
    use crate::vendor::maths::RegionMaths;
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

    /// Region lengths of 40, 70 and 55 mm in turn.
    fn uneven(regions: usize) -> Vec<f64> {
        (0..regions).map(|r| [40.0, 70.0, 55.0][r % 3]).collect()
    }

    fn spec(kind: TapeKind, regions: usize) -> SimTapeSpec {
        SimTapeSpec {
            kind,
            ..SimTapeSpec::paired(BodyPart::Back, 5013, &uneven(regions))
        }
    }

    /// A tape of each kind, of uneven regions.
    fn tapes() -> Vec<SimTape> {
        [
            (TapeKind::Paired, 12),
            (TapeKind::BendOnlyPaired, 12),
            (TapeKind::OneSensorPerRegion, 16),
        ]
        .into_iter()
        .map(|(kind, regions)| SimTape::from_spec(&spec(kind, regions), 21))
        .collect()
    }

    /// The region's largest coefficient the maths reads, radians per count.
    fn largest_coefficient(kind: TapeKind, c: &RegionCoefficients) -> f64 {
        let sets: Vec<&[f64; 4]> = match kind {
            TapeKind::Paired => vec![&c.bend_top, &c.bend_bottom, &c.twist_top, &c.twist_bottom],
            TapeKind::BendOnlyPaired => vec![&c.bend_top, &c.bend_bottom],
            TapeKind::OneSensorPerRegion => vec![&c.bend_top],
        };
        sets.into_iter().flatten().fold(0.0, |m, v| m.max(v.abs()))
    }

    #[test]
    fn new_is_from_spec_of_a_paired_tape() {
        let lengths = uneven(8);
        let old = SimTape::new(BodyPart::RightLeg, 5005, &lengths, 9);
        let spec = SimTapeSpec::paired(BodyPart::RightLeg, 5005, &lengths);
        assert_eq!(spec.kind, TapeKind::Paired);
        assert_eq!((spec.interp_interval, spec.sensors()), (5, 16));
        let new = SimTape::from_spec(&spec, 9);
        assert_eq!(old.settings_text, new.settings_text);
        assert_eq!(old.calibration_text, new.calibration_text);
        assert!(old
            .settings_text
            .contains("\ninterp interval 5\nnum regions 8\nbend only 0\n"));
        for line in ["linfile", "roll", "pitch", "yaw", "base x"] {
            assert!(!old.settings_text.contains(line), "{line}");
        }
    }

    /// Every kind's files, with an interval other than 5, a link file not made yet and a
    /// turned base, read back with no warnings as that kind.
    #[test]
    fn every_kind_reads_back_as_that_kind_with_no_warnings() {
        let cases = [
            (TapeKind::Paired, 4, 8),
            (TapeKind::Paired, 24, 48),
            (TapeKind::Paired, 12, 24),
            (TapeKind::BendOnlyPaired, 12, 24),
            (TapeKind::BendOnlyPaired, 24, 48),
            (TapeKind::OneSensorPerRegion, 8, 8),
            (TapeKind::OneSensorPerRegion, 16, 16),
            (TapeKind::OneSensorPerRegion, 48, 48),
        ];
        for (kind, regions, sensors) in cases {
            let dir = tempfile::tempdir().unwrap();
            let spec = SimTapeSpec {
                interp_interval: 3,
                linfile: Some("back 5013.lin".to_owned()),
                base_rpy_deg: [10.0, -20.5, 30.25],
                ..spec(kind, regions)
            };
            let tape = SimTape::from_spec(&spec, 5);
            let (mst, cal) = tape.write_into(dir.path()).unwrap();
            let text = &tape.settings_text;
            assert!(text.contains("\ninterp interval 3\n"), "{text}");
            let bend_only = kind != TapeKind::Paired;
            assert!(text.contains(&format!("\nbend only {}\n", u8::from(bend_only))));
            assert!(text.contains(&format!("\nnumber of sensors {sensors}\n")));
            assert!(text.ends_with("\nlinfile back 5013.lin\n"), "{text}");

            let file = SettingsFile::read(&mst).unwrap();
            assert_eq!(file.warnings, [], "{kind:?} {regions}");
            let s = &file.settings;
            assert_eq!(s.kind(), kind);
            assert_eq!(
                (s.sensors, s.num_regions, s.bend_only),
                (sensors, regions, bend_only)
            );
            assert_eq!(s.interp_interval, 3);
            assert_eq!(s.region_lengths, uneven(regions));
            let rpy = s.base_orientation_deg;
            assert_eq!([rpy.roll, rpy.pitch, rpy.yaw], [10.0, -20.5, 30.25]);
            assert_eq!(s.base_position_mm, [0.0; 3]);
            // named beside the .mst, not there yet, and no warning for it
            let linfile = s.linfile.as_deref().unwrap();
            assert_eq!(linfile, dir.path().join("back 5013.lin"));
            assert!(!linfile.exists());
            assert_eq!(s.body_part, Some(BodyPart::Back));
            assert_eq!(tape.settings.kind(), kind);

            let calibration = CalibrationFile::load_for(s).unwrap();
            assert_eq!((calibration.path, calibration.warnings), (cal, vec![]));
            assert_eq!(calibration.calibration, tape.calibration);
            assert_eq!(calibration.calibration.flat.len(), sensors);
            assert_eq!(calibration.calibration.regions.len(), regions);
            let maths = VendorTape::new(&calibration.calibration, &s.geometry()).unwrap();
            assert_eq!((maths.kind(), tape.maths().kind()), (kind, kind));
            assert_eq!(maths, *tape.maths());
        }
    }

    /// One sensor per region: `bend top nn` and `pn` positive (the maths picks nn for
    /// `s ≥ 0`), the lines it does not read 0.
    #[test]
    fn a_one_sensor_calibration_has_positive_top_coefficients_and_zeros_elsewhere() {
        let tape = SimTape::from_spec(&spec(TapeKind::OneSensorPerRegion, 8), 3);
        for c in &tape.calibration.regions {
            assert!(c.bend_top.iter().all(|&v| v > 0.0), "{c:?}");
            assert_eq!(
                (c.bend_top[0], c.bend_top[2]),
                (c.bend_top[1], c.bend_top[3])
            );
            assert_eq!([c.bend_bottom, c.twist_top, c.twist_bottom], [[0.0; 4]; 3]);
            assert_eq!((c.y_bend_up_top, c.y_bend_down_bottom), (0, 0));
            assert!((0.9..=1.1).contains(&c.hibend_up), "{c:?}");
        }
        // a gain per sign
        let regions = &tape.calibration.regions;
        assert!(regions.iter().any(|c| c.bend_top[0] != c.bend_top[2]));
    }

    /// Sensors that are not whole LED groups of 8 cannot be polled: the spec is refused.
    #[test]
    #[should_panic]
    fn a_one_sensor_tape_of_six_regions_is_refused() {
        SimTape::from_spec(&spec(TapeKind::OneSensorPerRegion, 6), 1);
    }

    /// Bends from −2.5 to 2.5 rad, with the tiny ones under the filter, those about the
    /// edges and the high ones from S to past U.
    fn bend_grid(maths: &RegionMaths) -> Vec<f64> {
        let (start, full) = maths.high_bend_thresholds();
        let f = maths.filter();
        let mut magnitudes = vec![1e-7, 1e-5, 0.1 * f, 0.5 * f, f, 1.5 * f, 3.0 * f];
        magnitudes.extend(maths.edges().map(f64::abs));
        magnitudes.extend([start, 0.5 * (start + full), full, 1.5 * full]);
        let mut bends = vec![0.0];
        bends.extend(magnitudes.iter().flat_map(|&m| [m, -m]));
        bends.extend((0..=100).map(|i| -2.5 + 0.05 * f64::from(i)));
        bends
    }

    /// The inverse is exact through the vendor maths for every kind, inside and beyond
    /// the edges, under the tail-off and among the high-bend gains, on uneven regions.
    #[test]
    fn the_inverse_gives_back_the_wanted_bends_for_every_kind() {
        for tape in tapes() {
            let kind = tape.maths().kind();
            for (maths, c) in tape.maths().regions().iter().zip(&tape.calibration.regions) {
                assert!(maths.high_bend_thresholds().1 < 2.5);
                for bend in bend_grid(maths) {
                    match kind {
                        TapeKind::Paired => {
                            for twist in [0.0, 0.3, -0.3, 1e-4, -2.0] {
                                let want = BendTwist { bend, twist };
                                let (top, bottom) = region_counts(maths, c, want).unwrap();
                                let got = maths.paired(top, bottom);
                                assert!((got.bend - bend).abs() < 1e-9, "{want:?}: {got:?}");
                                assert!((got.twist - twist).abs() < 1e-9, "{want:?}: {got:?}");
                            }
                        }
                        TapeKind::BendOnlyPaired => {
                            let (top, bottom) = bend_only_region_counts(maths, c, bend).unwrap();
                            assert_eq!(top, -bottom);
                            let got = maths.bend_only(top, bottom);
                            assert!((got.bend - bend).abs() < 1e-9, "{bend}: {got:?}");
                            assert_eq!(got.twist, 0.0);
                        }
                        TapeKind::OneSensorPerRegion => {
                            let sensor = single_region_count(maths, c, bend).unwrap();
                            assert!(sensor * bend >= 0.0, "{bend}: {sensor}");
                            let got = maths.single(sensor);
                            assert!((got.bend - bend).abs() < 1e-9, "{bend}: {got:?}");
                            assert_eq!(got.twist, 0.0);
                        }
                    }
                }
            }
        }
    }

    /// Whole counts, on every kind and on tapes of 4 and 24 pairs: the bends (and the
    /// paired twists) come back within a count's worth: half a count on each sensor moves
    /// the linear sum by at most the region's largest coefficient, and no correction is
    /// steeper than 4 (the edge's 2 under the tail-off's up to 2). The bend-only kinds
    /// give twist 0 whatever was wanted.
    #[test]
    fn whole_counts_give_the_bends_within_a_count_for_every_kind() {
        let mut tapes = tapes();
        for regions in [4, 24] {
            tapes.push(SimTape::new(BodyPart::LeftLeg, 5004, &uneven(regions), 8));
        }
        for tape in tapes {
            let kind = tape.maths().kind();
            let regions = tape.maths().region_count();
            for step in 0..=50 {
                let angles: Vec<RegionAngles> = (0..regions)
                    .map(|r| RegionAngles {
                        bend: -2.5 + 0.1 * ((step + 7 * r) % 51) as f32,
                        twist: 1.0 - 0.04 * ((3 * step + r) % 51) as f32,
                    })
                    .collect();
                let counts = tape.counts_for(&angles);
                assert_eq!(counts.len(), tape.maths().sensors());
                let got = tape.maths().bend_twist(&counts).unwrap();
                let per_region = got.iter().zip(&angles).zip(&tape.calibration.regions);
                for ((g, w), c) in per_region {
                    let count = 4.0 * largest_coefficient(kind, c);
                    assert!(
                        (g.bend - f64::from(w.bend)).abs() <= count,
                        "{kind:?} {g:?} {w:?}"
                    );
                    let twist = if kind == TapeKind::Paired {
                        f64::from(w.twist)
                    } else {
                        0.0
                    };
                    assert!((g.twist - twist).abs() <= count, "{kind:?} {g:?} {w:?}");
                }
            }
            // regions beyond the angles stay straight
            let straight = tape.counts_for(&[]);
            let flat: Vec<u16> = tape.calibration.flat.iter().map(|&f| f as u16).collect();
            assert_eq!(straight, flat);
        }
    }
}
