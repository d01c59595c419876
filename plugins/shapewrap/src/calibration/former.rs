//! The project's former calibration format, kept only to be converted into the
//! vendor's ([`crate::vendor::convert`], `shapestudio convert-calibration`); the live
//! pipeline reads the vendor's files alone.
//!
//!
//! Region `r` reads channels `2r` (top fibre) and `2r + 1` (bottom fibre). After the flat
//! offsets are subtracted, `bend = a·top + b·bottom` and `twist = c·top + d·bottom`
//! (radians over the whole region), with one `(a, b, c, d)` set per sign quadrant of
//! (bend, twist). The quadrant is chosen by a first estimate with the
//! bend-up/twist-positive set, then the sums are taken again with the chosen set: a tape
//! whose sets differ by gain only (the fibres answer bending up and down with different
//! strength) is thereby decoded exactly.
//!
//! One TOML file per tape, named `tape-<serial>.toml`:
//!
//! ```toml
//! serial = 5001
//! bend_only = false
//! flat_offsets = [32768.0, 32712.5, ...]   # two per region
//! [[regions]]
//! bend_up_twist_pos = [a, b, c, d]
//! bend_up_twist_neg = [a, b, c, d]
//! bend_down_twist_pos = [a, b, c, d]
//! bend_down_twist_neg = [a, b, c, d]
//! ```

use super::RegionAngles;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The largest coefficient a calibration file may hold, either sign: 1 radian per count.
/// A tape's coefficients are about 1e-4 radian per count (the simulated suit's factory
/// calibrations are 0.8e-4 to 1.4e-4: a region bends a radian or so
/// over some 10,000 counts), so this is 10,000 times theirs, and still far below what
/// makes the sums overflow (`1e38` would: every angle infinite, every limb lost).
pub const MAX_COEFFICIENT: f32 = 1.0;

/// `bend = a·top + b·bottom`, `twist = c·top + d·bottom`.
pub type Coefficients = [f32; 4];

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegionCalibration {
    pub bend_up_twist_pos: Coefficients,
    pub bend_up_twist_neg: Coefficients,
    pub bend_down_twist_pos: Coefficients,
    pub bend_down_twist_neg: Coefficients,
}

impl RegionCalibration {
    /// The same coefficients in every quadrant.
    pub fn uniform(coefficients: Coefficients) -> Self {
        RegionCalibration {
            bend_up_twist_pos: coefficients,
            bend_up_twist_neg: coefficients,
            bend_down_twist_pos: coefficients,
            bend_down_twist_neg: coefficients,
        }
    }

    fn quadrant(&self, bend_up: bool, twist_pos: bool) -> &Coefficients {
        match (bend_up, twist_pos) {
            (true, true) => &self.bend_up_twist_pos,
            (true, false) => &self.bend_up_twist_neg,
            (false, true) => &self.bend_down_twist_pos,
            (false, false) => &self.bend_down_twist_neg,
        }
    }

    /// Bend and twist from offset-corrected counts.
    #[inline]
    pub fn angles(&self, top: f32, bottom: f32) -> RegionAngles {
        let first = apply(&self.bend_up_twist_pos, top, bottom);
        // chosen by selects, not branches: the quadrant changes from region to region,
        // and a mispredicted branch costs more than the whole sum
        let twist_neg = first.twist < 0.0;
        let up = select(twist_neg, &self.bend_up_twist_neg, &self.bend_up_twist_pos);
        let down = select(
            twist_neg,
            &self.bend_down_twist_neg,
            &self.bend_down_twist_pos,
        );
        apply(select(first.bend < 0.0, down, up), top, bottom)
    }

    /// The offset-corrected counts that give these angles (what a tape would read).
    pub fn counts_for(&self, angles: RegionAngles) -> Option<(f32, f32)> {
        let [a, b, c, d] = *self.quadrant(angles.bend >= 0.0, angles.twist >= 0.0);
        let det = a * d - b * c;
        if det.abs() < f32::EPSILON * (a.abs() + b.abs()) * (c.abs() + d.abs()) {
            return None;
        }
        let top = (d * angles.bend - b * angles.twist) / det;
        let bottom = (a * angles.twist - c * angles.bend) / det;
        Some((top, bottom))
    }
}

#[inline(always)]
fn select<'a>(condition: bool, yes: &'a Coefficients, no: &'a Coefficients) -> &'a Coefficients {
    if condition {
        yes
    } else {
        no
    }
}

#[inline]
fn apply(c: &Coefficients, top: f32, bottom: f32) -> RegionAngles {
    RegionAngles {
        bend: c[0] * top + c[1] * bottom,
        twist: c[2] * top + c[3] * bottom,
    }
}

/// One tape's calibration in the former format (`tape-<serial>.toml`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FormerCalibration {
    pub serial: u16,
    /// A bend-only tape reports no twist, whatever its coefficients say.
    #[serde(default)]
    pub bend_only: bool,
    /// Counts with the tape lying flat and straight, one per sensor.
    pub flat_offsets: Vec<f32>,
    pub regions: Vec<RegionCalibration>,
}

#[derive(Debug, thiserror::Error)]
pub enum FormerError {
    #[error("cannot read calibration file {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot write calibration file {path}: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("calibration file {path} is not valid: {reason}")]
    Invalid { path: PathBuf, reason: String },
}

impl FormerCalibration {
    pub fn region_count(&self) -> usize {
        self.regions.len()
    }

    /// Writes the angles of every region for these raw counts into `out`.
    pub fn angles_into(
        &self,
        counts: &[u16],
        out: &mut Vec<RegionAngles>,
    ) -> Result<(), FormerError> {
        if counts.len() < 2 * self.regions.len() {
            return Err(FormerError::Invalid {
                path: FormerCalibration::file_name(self.serial).into(),
                reason: format!("{} counts for {} regions", counts.len(), self.regions.len()),
            });
        }
        let twist_gain = if self.bend_only { 0.0 } else { 1.0 };
        out.resize(self.regions.len(), RegionAngles::default());
        let pairs = counts
            .chunks_exact(2)
            .zip(self.flat_offsets.chunks_exact(2));
        for ((angles, region), (count, flat)) in out.iter_mut().zip(&self.regions).zip(pairs) {
            let top = count[0] as f32 - flat[0];
            let bottom = count[1] as f32 - flat[1];
            let found = region.angles(top, bottom);
            *angles = RegionAngles {
                bend: found.bend,
                twist: found.twist * twist_gain,
            };
        }
        Ok(())
    }

    pub fn angles(&self, counts: &[u16]) -> Result<Vec<RegionAngles>, FormerError> {
        let mut out = Vec::with_capacity(self.regions.len());
        self.angles_into(counts, &mut out)?;
        Ok(out)
    }

    /// The raw counts a tape with this calibration reads at these angles, rounded to
    /// whole counts and clamped to the u16 range. `sensors` pads to the tape's LED groups.
    pub fn counts_for(&self, angles: &[RegionAngles], sensors: usize) -> Vec<u16> {
        let mut counts: Vec<u16> = self
            .flat_offsets
            .iter()
            .map(|o| o.round().clamp(0.0, 65535.0) as u16)
            .collect();
        counts.resize(sensors.max(counts.len()), 0);
        for (r, (region, a)) in self.regions.iter().zip(angles).enumerate() {
            let (top, bottom) = region.counts_for(*a).unwrap_or((0.0, 0.0));
            counts[2 * r] = to_count(self.flat_offsets[2 * r] + top);
            counts[2 * r + 1] = to_count(self.flat_offsets[2 * r + 1] + bottom);
        }
        counts
    }

    pub fn from_toml(text: &str, path: &Path) -> Result<Self, FormerError> {
        let calibration: FormerCalibration =
            toml::from_str(text).map_err(|e| FormerError::Invalid {
                path: path.to_owned(),
                reason: e.message().to_owned(),
            })?;
        calibration.validate(path)?;
        Ok(calibration)
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a calibration always serialises")
    }

    fn validate(&self, path: &Path) -> Result<(), FormerError> {
        let invalid = |reason: String| FormerError::Invalid {
            path: path.to_owned(),
            reason,
        };
        if self.regions.is_empty() || self.regions.len() > crate::protocol::MAX_SENSORS / 2 {
            return Err(invalid(format!(
                "{} regions (a tape has 1 to 24)",
                self.regions.len()
            )));
        }
        if self.flat_offsets.len() != 2 * self.regions.len() {
            return Err(invalid(format!(
                "{} flat offsets for {} regions (two per region)",
                self.flat_offsets.len(),
                self.regions.len()
            )));
        }
        if let Some(i) = self
            .flat_offsets
            .iter()
            .position(|o| !(0.0..=65535.0).contains(o))
        {
            return Err(invalid(format!(
                "flat_offsets[{i}] is {:?} (counts are 0 to 65535)",
                self.flat_offsets[i]
            )));
        }
        for (r, region) in self.regions.iter().enumerate() {
            let sets = [
                ("bend_up_twist_pos", &region.bend_up_twist_pos),
                ("bend_up_twist_neg", &region.bend_up_twist_neg),
                ("bend_down_twist_pos", &region.bend_down_twist_pos),
                ("bend_down_twist_neg", &region.bend_down_twist_neg),
            ];
            for (field, set) in sets {
                if let Some((k, c)) = set
                    .iter()
                    .enumerate()
                    .find(|(_, c)| c.is_nan() || c.abs() > MAX_COEFFICIENT)
                {
                    return Err(invalid(format!(
                        "region {r} (counting from 0): {field}[{k}] is {c:?} (a coefficient \
                         is at most {MAX_COEFFICIENT:?} radian per count either way; a tape's \
                         are about 1e-4)"
                    )));
                }
            }
        }
        Ok(())
    }

    /// The file name this tape's calibration lives under.
    pub fn file_name(serial: u16) -> String {
        format!("tape-{serial}.toml")
    }

    pub fn load(path: &Path) -> Result<Self, FormerError> {
        let text = std::fs::read_to_string(path).map_err(|source| FormerError::Read {
            path: path.to_owned(),
            source,
        })?;
        Self::from_toml(&text, path)
    }

    /// Saves to `dir/tape-<serial>.toml`, through a temporary file forced to disk before
    /// it is renamed (and the folder after), so that a crash or power cut never leaves
    /// half a calibration behind.
    pub fn save(&self, dir: &Path) -> Result<PathBuf, FormerError> {
        let path = dir.join(Self::file_name(self.serial));
        if let Err(source) = std::fs::create_dir_all(dir) {
            return Err(FormerError::Write { path, source });
        }
        self.save_as(path)
    }

    /// Writes this calibration to `path`, durably (see [`Self::save`]).
    fn save_as(&self, path: PathBuf) -> Result<PathBuf, FormerError> {
        match crate::durable::replace_file(&path, self.to_toml().as_bytes()) {
            Ok(()) => Ok(path),
            Err(source) => Err(FormerError::Write { path, source }),
        }
    }
}

fn to_count(value: f32) -> u16 {
    value.round().clamp(0.0, 65535.0) as u16
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tape() -> FormerCalibration {
        let region = RegionCalibration {
            bend_up_twist_pos: [1.0e-4, -1.0e-4, 1.1e-4, 1.1e-4],
            bend_up_twist_neg: [1.0e-4, -1.0e-4, 0.9e-4, 0.9e-4],
            bend_down_twist_pos: [1.2e-4, -1.2e-4, 1.1e-4, 1.1e-4],
            bend_down_twist_neg: [1.2e-4, -1.2e-4, 0.9e-4, 0.9e-4],
        };
        FormerCalibration {
            serial: 5001,
            bend_only: false,
            flat_offsets: vec![32000.0, 33000.0, 31000.0, 34000.0],
            regions: vec![region.clone(), region],
        }
    }

    #[test]
    fn coefficients_and_flat_offsets_out_of_range_are_refused_naming_the_field() {
        let path = Path::new("/cal/tape-5001.toml");
        let good = tape();
        assert!(FormerCalibration::from_toml(&good.to_toml(), path).is_ok());
        // the largest allowed, either sign, passes
        let mut edge = tape();
        edge.regions[1].bend_down_twist_neg = [MAX_COEFFICIENT, -MAX_COEFFICIENT, 0.0, 0.0];
        assert!(FormerCalibration::from_toml(&edge.to_toml(), path).is_ok());
        type Spoil = fn(&mut FormerCalibration);
        let cases: [(Spoil, &str); 6] = [
            (
                |c| c.regions[0].bend_up_twist_pos[0] = 1e38,
                "region 0 (counting from 0): bend_up_twist_pos[0] is 1e38",
            ),
            (
                |c| c.regions[1].bend_up_twist_neg[3] = -2.0,
                "region 1 (counting from 0): bend_up_twist_neg[3] is -2.0",
            ),
            (
                |c| c.regions[1].bend_down_twist_pos[2] = 1.5,
                "region 1 (counting from 0): bend_down_twist_pos[2] is 1.5",
            ),
            (
                |c| c.regions[0].bend_down_twist_neg[1] = f32::NAN,
                "region 0 (counting from 0): bend_down_twist_neg[1] is NaN",
            ),
            (
                |c| c.flat_offsets[3] = 1e30,
                "flat_offsets[3] is 1e30 (counts are 0 to 65535)",
            ),
            (
                |c| c.flat_offsets[0] = -1.0,
                "flat_offsets[0] is -1.0 (counts are 0 to 65535)",
            ),
        ];
        for (spoil, expected) in cases {
            let mut cal = tape();
            spoil(&mut cal);
            // the file as a hand edit leaves it (TOML writes NaN as `nan`)
            let err = FormerCalibration::from_toml(&cal.to_toml(), path).unwrap_err();
            // the reason is the text that names the field and its value
            assert!(
                matches!(&err, FormerError::Invalid { path: named, reason }
                    if named == path && reason.starts_with(expected)),
                "{err}"
            );
        }
    }

    #[test]
    fn quadrant_sets_round_trip_in_every_quadrant() {
        let cal = tape();
        for (bend, twist) in [
            (0.5, 0.7),
            (0.5, -0.7),
            (-0.5, 0.7),
            (-1.2, -2.0),
            (0.0, 0.0),
        ] {
            let angles = [
                RegionAngles { bend, twist },
                RegionAngles { bend: -bend, twist },
            ];
            let counts = cal.counts_for(&angles, 8);
            assert_eq!(counts.len(), 8);
            let back = cal.angles(&counts).unwrap();
            for (a, b) in angles.iter().zip(&back) {
                // one count is 1e-4 rad: rounding costs at most that
                assert!((a.bend - b.bend).abs() < 1.3e-4, "{a:?} {b:?}");
                assert!((a.twist - b.twist).abs() < 1.3e-4, "{a:?} {b:?}");
            }
        }
    }

    #[test]
    fn flat_counts_read_as_straight() {
        let cal = tape();
        let counts = [32000, 33000, 31000, 34000];
        for a in cal.angles(&counts).unwrap() {
            assert_eq!(a, RegionAngles::default());
        }
    }

    #[test]
    fn bend_only_tapes_report_no_twist() {
        let mut cal = tape();
        cal.bend_only = true;
        let counts = cal.counts_for(
            &[
                RegionAngles {
                    bend: 0.3,
                    twist: 0.0,
                },
                RegionAngles {
                    bend: -0.3,
                    twist: 0.0,
                },
            ],
            4,
        );
        let mut counts = counts;
        counts[0] += 500; // a twist the tape cannot sense
        counts[1] += 500;
        let angles = cal.angles(&counts).unwrap();
        assert!(angles.iter().all(|a| a.twist == 0.0));
        assert!((angles[1].bend + 0.3).abs() < 2e-4);
    }

    #[test]
    fn save_and_load_round_trip() {
        let dir = std::env::temp_dir().join(format!("shapewrap-cal-{}", std::process::id()));
        let cal = tape();
        let path = cal.save(&dir).unwrap();
        assert!(path.ends_with("tape-5001.toml"));
        assert_eq!(FormerCalibration::load(&path).unwrap(), cal);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_files_get_clear_errors() {
        let path = Path::new("tape-5001.toml");
        // what the reasons say is for people: each names what is wrong
        let invalid = |err: FormerError| match err {
            FormerError::Invalid {
                path: named,
                reason,
            } if named == path => reason,
            other => panic!("{other}"),
        };
        let err = FormerCalibration::from_toml("serial = 5001\nflat_offsets = [1.0]\n", path)
            .unwrap_err();
        let reason = invalid(err);
        assert!(reason.contains("regions"), "{reason}");

        let mut text = tape().to_toml();
        text = text.replacen("32000.0", "70000.0", 1);
        let err = FormerCalibration::from_toml(&text, path).unwrap_err();
        assert_eq!(
            err.to_string(),
            "calibration file tape-5001.toml is not valid: flat_offsets[0] is 70000.0 (counts \
             are 0 to 65535)"
        );

        let mut cal = tape();
        cal.flat_offsets.pop();
        let err = FormerCalibration::from_toml(&cal.to_toml(), path).unwrap_err();
        assert_eq!(
            invalid(err),
            "3 flat offsets for 2 regions (two per region)"
        );

        let missing = Path::new("/nonexistent/tape-1.toml");
        let err = FormerCalibration::load(missing).unwrap_err();
        let FormerError::Read {
            path: named,
            source,
        } = &err
        else {
            panic!("{err}");
        };
        assert_eq!(named, missing);
        assert_eq!(
            err.to_string(),
            format!("cannot read calibration file /nonexistent/tape-1.toml: {source}")
        );

        let err = FormerCalibration::from_toml("this is = not [toml", path).unwrap_err();
        invalid(err);

        let err = FormerError::Write {
            path: "/cal/tape-1.toml".into(),
            source: std::io::Error::new(std::io::ErrorKind::PermissionDenied, "denied"),
        };
        assert_eq!(
            err.to_string(),
            "cannot write calibration file /cal/tape-1.toml: denied"
        );
    }
}
