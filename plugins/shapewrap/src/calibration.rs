//! From raw counts to bend and twist per region, with each tape's vendor files: its
//! tape settings (`.mst`) and the calibration file they name, read from the suit folder
//! ([`crate::vendor::suit`]) and run through the vendor's maths
//! ([`crate::vendor::maths`], in `f64`), into the [`RegionAngles`] (`f32`) the body
//! model takes.
//!
//! A flat capture saves the new flat counts into the tape's calibration file (its
//! `flat` line alone, every other line kept), the file as it was kept beside it as
//! `<file>.previous`, from which it can be put back. A take keeps a copy of both files.
//!
//! The project's former format, `tape-<serial>.toml`, is read only to convert it
//! ([`former`]).

pub mod former;
mod take_copy;

use crate::skeleton::BodyPart;
use crate::vendor::calibration_file::CalibrationFile;
use crate::vendor::container::{Document, VendorFileError};
use crate::vendor::link_file::LinkFile;
use crate::vendor::maths::{CalibrationMismatch, VendorTape};
use crate::vendor::suit::{Suit, SuitError, SuitTape, CONVERT_COMMAND};
use crate::vendor::tape_settings::SettingsFile;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The largest coefficient a calibration file may hold, either sign: 1 radian per count.
/// A tape's coefficients are about 1e-4 radian per count, so this is 10,000 times
/// theirs, and still far below what makes the sums overflow.
pub const MAX_COEFFICIENT: f64 = 1.0;

/// Bend and twist of one region, radians over the region.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RegionAngles {
    pub bend: f32,
    pub twist: f32,
}

#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// A vendor file cannot be read or written.
    #[error(transparent)]
    File(Arc<VendorFileError>),
    /// The suit folder as a whole cannot be used.
    #[error(transparent)]
    Suit(#[from] SuitError),
    #[error("{}: {mismatch}", path.display())]
    Mismatch {
        path: PathBuf,
        mismatch: CalibrationMismatch,
    },
    /// A coefficient far beyond any tape's (a hand edit, a damaged file): its sums would
    /// overflow and every limb of the tape be lost.
    #[error(
        "{}: region {region} (counting from 0): {field} is {value:e} (a coefficient is at \
         most {MAX_COEFFICIENT:?} radian per count either way; a tape's are about 1e-4)",
        path.display()
    )]
    Coefficient {
        path: PathBuf,
        region: usize,
        field: String,
        value: f64,
    },
    #[error("the suit folder {} has no tape settings (.mst) for tape {serial}", folder.display())]
    NoSettings { folder: PathBuf, serial: u16 },
    #[error("no previous calibration {}", path.display())]
    NoPrevious { path: PathBuf },
    #[error(
        "{} is a calibration file of an earlier shapestudio; convert it once with `{CONVERT_COMMAND} {}`",
        path.display(),
        path.parent().unwrap_or(Path::new(".")).display()
    )]
    Former { path: PathBuf },
    #[error("tape {serial} sends {sensors} sensors but its calibration covers {calibrated}")]
    SensorCount {
        serial: u16,
        sensors: usize,
        calibrated: usize,
    },
    #[error(
        "calibration file {path} does not fit the {part} tape (serial {serial}): it has \
         {regions} regions, the {part} tape's layout reads {needed}"
    )]
    Layout {
        path: PathBuf,
        part: BodyPart,
        serial: u16,
        regions: usize,
        needed: usize,
    },
}

impl From<VendorFileError> for CalibrationError {
    fn from(error: VendorFileError) -> Self {
        CalibrationError::File(Arc::new(error))
    }
}

/// One tape's vendor files, read and checked, and the maths they give.
#[derive(Clone, Debug)]
pub struct TapeCalibration {
    pub serial: u16,
    /// The tape settings (`.mst`), with their text.
    pub settings: SettingsFile,
    /// The calibration file they name, with its text.
    pub file: CalibrationFile,
    /// The link file they name (`linfile`), read; `None` when they name none.
    pub link: Option<LinkFile>,
    maths: VendorTape,
}

impl PartialEq for TapeCalibration {
    fn eq(&self, other: &Self) -> bool {
        let bones = |c: &Self| c.link.as_ref().map(|l| (l.lead_mm, l.tape_bone_lengths_mm));
        self.serial == other.serial && self.maths == other.maths && bones(self) == bones(other)
    }
}

impl TapeCalibration {
    /// A tape's settings and calibration file, checked against each other.
    pub fn new(settings: SettingsFile, file: CalibrationFile) -> Result<Self, CalibrationError> {
        check_coefficients(&file)?;
        let maths = VendorTape::new(&file.calibration, &settings.settings.geometry()).map_err(
            |mismatch| CalibrationError::Mismatch {
                path: file.path.clone(),
                mismatch,
            },
        )?;
        Ok(TapeCalibration {
            serial: settings.settings.serial,
            settings,
            file,
            link: None,
            maths,
        })
    }

    /// With the link file its settings name.
    pub fn with_link(mut self, link: Option<LinkFile>) -> Self {
        self.link = link;
        self
    }

    /// The link file `settings` name, read: one they name that is not there is an
    /// error, as every file a `.mst` names.
    fn read_link(settings: &SettingsFile) -> Result<Option<LinkFile>, CalibrationError> {
        Ok(LinkFile::load_for(&settings.settings).transpose()?)
    }

    /// From a `.mst`'s text and its calibration file's (in memory: the simulator's).
    pub fn from_texts(
        settings_path: &Path,
        settings_text: &[u8],
        calibration_text: &[u8],
    ) -> Result<Self, CalibrationError> {
        let settings = SettingsFile::from_document(settings_path, Document::parse(settings_text))?;
        let file = CalibrationFile::from_document(
            &settings.settings.calibration_file.clone(),
            Document::parse(calibration_text),
            crate::vendor::calibration_file::CATEGORY,
            &settings.settings,
        )?;
        TapeCalibration::new(settings, file)
    }

    /// A tape of a suit folder already read.
    pub fn from_suit_tape(tape: &SuitTape) -> Result<Self, CalibrationError> {
        let file = tape.calibration.clone().map_err(CalibrationError::File)?;
        let link = Self::read_link(&tape.settings)?;
        Ok(TapeCalibration::new(tape.settings.clone(), file)?.with_link(link))
    }

    /// Reads a `.mst` and the calibration file it names.
    pub fn load(mst: &Path) -> Result<Self, CalibrationError> {
        let settings = SettingsFile::read(mst)?;
        let file = CalibrationFile::load_for(&settings.settings)?;
        let link = Self::read_link(&settings)?;
        Ok(TapeCalibration::new(settings, file)?.with_link(link))
    }

    /// Tape `serial`'s files in the suit folder `dir`.
    pub fn load_for(dir: &Path, serial: u16) -> Result<Self, CalibrationError> {
        let suit = Suit::read(dir)?;
        match suit.tape(serial) {
            Some(tape) => TapeCalibration::from_suit_tape(tape),
            None => Err(CalibrationError::NoSettings {
                folder: dir.to_path_buf(),
                serial,
            }),
        }
    }

    pub fn region_count(&self) -> usize {
        self.maths.region_count()
    }

    pub fn sensors(&self) -> usize {
        self.maths.sensors()
    }

    /// The flat counts the frames are taken from.
    pub fn flat(&self) -> &[i32] {
        self.maths.flat()
    }

    pub fn maths(&self) -> &VendorTape {
        &self.maths
    }

    /// The calibration file's path.
    pub fn path(&self) -> &Path {
        &self.file.path
    }

    /// An error unless this calibration covers every region the `part` tape's layout
    /// reads (`needed`, see [`crate::body::layout::regions_needed`]): the solve indexes
    /// those regions, so a shorter calibration must be refused where it meets the layout.
    pub fn check_fits(&self, part: BodyPart, needed: usize) -> Result<(), CalibrationError> {
        if self.region_count() >= needed {
            return Ok(());
        }
        Err(CalibrationError::Layout {
            path: self.file.path.clone(),
            part,
            serial: self.serial,
            regions: self.region_count(),
            needed,
        })
    }

    /// Writes the angles of every region for these raw counts into `out` (no
    /// allocation once it has the capacity).
    pub fn angles_into(
        &self,
        counts: &[u16],
        out: &mut Vec<RegionAngles>,
    ) -> Result<(), CalibrationError> {
        let angles = |a: crate::vendor::maths::BendTwist| RegionAngles {
            bend: a.bend as f32,
            twist: a.twist as f32,
        };
        self.maths
            .bend_twist_mapped(counts, out, angles)
            .map_err(|mismatch| CalibrationError::SensorCount {
                serial: self.serial,
                sensors: mismatch.got,
                calibrated: mismatch.expected,
            })
    }

    pub fn angles(&self, counts: &[u16]) -> Result<Vec<RegionAngles>, CalibrationError> {
        let mut out = Vec::with_capacity(self.region_count());
        self.angles_into(counts, &mut out)?;
        Ok(out)
    }

    /// New flat counts, in use at once (not saved: [`Self::save_flat`]). False, and
    /// nothing changed, unless there is one per sensor.
    pub fn set_flat(&mut self, flat: Vec<i32>) -> bool {
        if flat.len() != self.sensors() {
            return false;
        }
        let mut calibration = self.file.calibration.clone();
        calibration.flat = flat;
        match VendorTape::new(&calibration, &self.settings.settings.geometry()) {
            Ok(maths) => {
                self.maths = maths;
                self.file.calibration = calibration;
                true
            }
            Err(_) => false,
        }
    }

    /// Saves the flat counts in use into the calibration file's `flat` line (of its own
    /// category, `[calibration]` or the tape's `[NNNN]` block), every other line kept;
    /// returns the file's path.
    pub fn save_flat(&mut self) -> Result<PathBuf, CalibrationError> {
        let flat = self.file.calibration.flat.clone();
        self.file.save_flat(&flat)?;
        Ok(self.file.path.clone())
    }

    /// Where the calibration file a flat capture (or a restore) replaced is kept:
    /// `<calibration file>.previous`.
    pub fn previous_path(&self) -> PathBuf {
        let mut name = self.file.path.as_os_str().to_owned();
        name.push(".previous");
        PathBuf::from(name)
    }

    /// Keeps the calibration file as it is now (this calibration's text) as
    /// [`Self::previous_path`], so that the user can go back to it.
    pub fn save_previous(&self) -> Result<PathBuf, CalibrationError> {
        let path = self.previous_path();
        self.file.document.write_to(&path)?;
        Ok(path)
    }

    /// The calibration [`Self::save_previous`] kept, for these settings.
    pub fn load_previous(&self) -> Result<Self, CalibrationError> {
        let path = self.previous_path();
        let document = match Document::read(&path) {
            Err(VendorFileError::NotFound { .. }) => {
                return Err(CalibrationError::NoPrevious { path })
            }
            read => read?,
        };
        let mut file = CalibrationFile::from_document(
            &path,
            document,
            &self.file.category,
            &self.settings.settings,
        )?;
        file.path = self.file.path.clone();
        Ok(TapeCalibration::new(self.settings.clone(), file)?.with_link(self.link.clone()))
    }

    /// Puts `previous` (from [`Self::load_previous`]) back into the calibration file,
    /// keeping this one as the previous in turn; returns the file's path.
    pub fn restore(&self, previous: &TapeCalibration) -> Result<PathBuf, CalibrationError> {
        let kept = std::fs::read(self.previous_path()).map_err(|source| VendorFileError::Read {
            path: self.previous_path(),
            source,
        })?;
        self.save_previous()?;
        crate::durable::replace_file(&self.file.path, &kept).map_err(|source| {
            VendorFileError::Write {
                path: self.file.path.clone(),
                source,
            }
        })?;
        debug_assert_eq!(previous.file.path, self.file.path);
        Ok(self.file.path.clone())
    }
}

fn check_coefficients(file: &CalibrationFile) -> Result<(), CalibrationError> {
    use crate::vendor::coefficients::Quadrant;
    for (region, c) in file.calibration.regions.iter().enumerate() {
        let sets = [
            ("bend top", &c.bend_top),
            ("bend bottom", &c.bend_bottom),
            ("twist top", &c.twist_top),
            ("twist bottom", &c.twist_bottom),
        ];
        for (name, set) in sets {
            for q in Quadrant::ALL {
                let value = set[q.index()];
                if value.abs() > MAX_COEFFICIENT {
                    return Err(CalibrationError::Coefficient {
                        path: file.path.clone(),
                        region,
                        field: format!("{name} {}", q.suffix()),
                        value,
                    });
                }
            }
        }
    }
    Ok(())
}

/// Averages frames taken with the tape lying flat and straight into flat offsets, and
/// keeps each sensor's lowest and highest count, to tell a tape lying still from one
/// on a performer who is moving.
#[derive(Clone, Debug, Default)]
pub struct FlatCapture {
    sums: Vec<f64>,
    lows: Vec<u16>,
    highs: Vec<u16>,
    frames: usize,
}

/// The most a sensor's count may wander over a flat capture (highest minus lowest) for
/// the tape to count as still: noise on a still tape is a few counts; a performer moving,
/// even slowly, changes a bending region's counts by hundreds within a fifth of a second
/// (a count is about 1e-4 rad).
pub const MAX_FLAT_SPREAD: u16 = 100;

impl FlatCapture {
    pub fn add(&mut self, counts: &[u16]) {
        if self.sums.len() != counts.len() {
            self.sums = vec![0.0; counts.len()];
            self.lows = counts.to_vec();
            self.highs = counts.to_vec();
            self.frames = 0;
        }
        for (sum, count) in self.sums.iter_mut().zip(counts) {
            *sum += *count as f64;
        }
        for ((low, high), count) in self.lows.iter_mut().zip(&mut self.highs).zip(counts) {
            *low = (*low).min(*count);
            *high = (*high).max(*count);
        }
        self.frames += 1;
    }

    /// The sensor, of the first `sensors`, whose count wandered most over the frames
    /// added, and by how much (highest minus lowest).
    pub fn spread(&self, sensors: usize) -> Option<(usize, u16)> {
        self.lows
            .iter()
            .zip(&self.highs)
            .take(sensors)
            .map(|(low, high)| high - low)
            .enumerate()
            .max_by_key(|(_, spread)| *spread)
    }

    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The mean count per sensor, once at least one frame was added.
    pub fn offsets(&self) -> Option<Vec<f32>> {
        (self.frames > 0).then(|| {
            self.sums
                .iter()
                .map(|s| (s / self.frames as f64) as f32)
                .collect()
        })
    }

    /// Stores the captured offsets, rounded to whole counts as the vendor's `flat` line
    /// holds them, into a calibration (the sensors it covers).
    pub fn apply_to(&self, calibration: &mut TapeCalibration) -> bool {
        let Some(offsets) = self.offsets() else {
            return false;
        };
        let n = calibration.sensors();
        if offsets.len() < n {
            return false;
        }
        let flat = offsets[..n]
            .iter()
            .map(|o| o.round().clamp(0.0, 65535.0) as i32)
            .collect();
        calibration.set_flat(flat)
    }
}

#[cfg(test)]
mod tests {
    use super::take_copy::{naming, CALIBRATION_FIELD};
    use super::*;
    use crate::sim::SimTape;

    fn tape_in(dir: &Path) -> TapeCalibration {
        let lengths = [40.0; 16];
        let (mst, _) = SimTape::new(BodyPart::Head, 5001, &lengths, 3)
            .write_into(dir)
            .unwrap();
        TapeCalibration::load(&mst).unwrap()
    }

    #[test]
    fn flat_counts_read_as_straight() {
        let dir = tempfile::tempdir().unwrap();
        let cal = tape_in(dir.path());
        let counts: Vec<u16> = cal.flat().iter().map(|f| *f as u16).collect();
        for a in cal.angles(&counts).unwrap() {
            assert_eq!(a, RegionAngles::default());
        }
        let short = cal.angles(&counts[..16]).unwrap_err();
        assert!(matches!(
            short,
            CalibrationError::SensorCount {
                serial: 5001,
                sensors: 16,
                calibrated: 32
            }
        ));
    }

    #[test]
    fn flat_capture_averages_frames_and_saves_into_the_calibration_file() {
        let dir = tempfile::tempdir().unwrap();
        let mut cal = tape_in(dir.path());
        let before = std::fs::read_to_string(cal.path()).unwrap();
        let mut capture = FlatCapture::default();
        let a: Vec<u16> = (0..32).map(|i| 30_000 + i).collect();
        let b: Vec<u16> = (0..32).map(|i| 30_002 + i).collect();
        capture.add(&a);
        capture.add(&b);
        assert!(capture.apply_to(&mut cal));
        assert_eq!(cal.flat()[..2], [30_001, 30_002]);
        let previous = cal.save_previous().unwrap();
        assert!(previous
            .to_string_lossy()
            .ends_with("tape-5001.cal.previous"));
        let path = cal.save_flat().unwrap();
        let after = std::fs::read_to_string(&path).unwrap();
        // the flat line alone changed
        let changed: Vec<(&str, &str)> = before
            .lines()
            .zip(after.lines())
            .filter(|(x, y)| x != y)
            .collect();
        assert_eq!(changed.len(), 1, "{changed:?}");
        assert!(changed[0].1.starts_with("flat 30001 30002"));
        assert_eq!(TapeCalibration::load_for(dir.path(), 5001).unwrap(), cal);
        // and back
        let old = cal.load_previous().unwrap();
        cal.restore(&old).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), before);
        assert_eq!(TapeCalibration::load_for(dir.path(), 5001).unwrap(), old);
    }

    #[test]
    fn flat_capture_measures_how_much_each_sensor_wandered() {
        let mut capture = FlatCapture::default();
        capture.add(&[100, 200, 300, 400]);
        capture.add(&[104, 150, 301, 400]);
        capture.add(&[101, 190, 299, 900]);
        assert_eq!(capture.spread(4), Some((3, 500)));
        // sensors past a calibration's are not its concern
        assert_eq!(capture.spread(2), Some((1, 50)));
    }

    #[test]
    fn a_calibration_shorter_than_the_layout_is_refused_naming_file_and_tape() {
        let dir = tempfile::tempdir().unwrap();
        let cal = tape_in(dir.path());
        let err = cal.check_fits(BodyPart::LeftArm, 20).unwrap_err();
        assert!(
            matches!(
                &err,
                CalibrationError::Layout {
                    part: BodyPart::LeftArm,
                    serial: 5001,
                    regions: 16,
                    needed: 20,
                    ..
                }
            ),
            "{err}"
        );
    }

    #[test]
    fn a_take_copy_names_its_own_calibration_file() {
        let dir = tempfile::tempdir().unwrap();
        let cal = tape_in(dir.path());
        let take = tempfile::tempdir().unwrap();
        cal.write_into(take.path()).unwrap();
        assert_eq!(TapeCalibration::load_for(take.path(), 5001).unwrap(), cal);
        let text = b"[settings]\r\ncalibration file cal\\5001.cal\r\nserial number 1\r\n";
        assert_eq!(
            naming(text, CALIBRATION_FIELD, "tape-1.cal"),
            b"[settings]\r\ncalibration file tape-1.cal\r\nserial number 1\r\n"
        );
    }

    #[test]
    fn a_huge_coefficient_is_refused_naming_the_file_and_the_field() {
        let dir = tempfile::tempdir().unwrap();
        let cal = tape_in(dir.path());
        let text = std::fs::read_to_string(cal.path()).unwrap();
        let line = text.lines().find(|l| l.starts_with("bend top pp")).unwrap();
        let mut values: Vec<&str> = line.split(' ').collect();
        values[5] = "1e38"; // region 2
        std::fs::write(cal.path(), text.replace(line, &values.join(" "))).unwrap();
        let err = TapeCalibration::load_for(dir.path(), 5001).unwrap_err();
        assert!(
            matches!(&err, CalibrationError::Coefficient { region: 2, field, .. } if field == "bend top pp"),
            "{err}"
        );
        assert!(
            err.to_string()
                .contains("region 2 (counting from 0): bend top pp is 1e38"),
            "{err}"
        );
    }

    #[test]
    fn a_folder_of_former_files_is_refused_naming_the_converter() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("tape-5001.toml"), "").unwrap();
        let err = TapeCalibration::load_for(dir.path(), 5001).unwrap_err();
        assert!(
            matches!(
                err,
                CalibrationError::Suit(SuitError::OnlyProjectCalibrations { .. })
            ),
            "{err}"
        );
    }
}
