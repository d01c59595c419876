//! A tape's files copied into a take's folder under the names shapestudio gives them,
//! the `.mst` naming the copies, so that the take folder is a suit folder of its own.

use super::{CalibrationError, TapeCalibration};
use crate::vendor::container::VendorFileError;
use crate::vendor::suit::{calibration_file_name, link_file_name, settings_file_name};
use std::path::{Path, PathBuf};

impl TapeCalibration {
    /// Writes its files into `dir` (a take's folder) as `tape-<serial>.mst`,
    /// `tape-<serial>.cal` and, with a link file, `tape-<serial>.lin`, the `.mst` naming
    /// them; returns the paths of the first two.
    pub fn write_into(&self, dir: &Path) -> Result<(PathBuf, PathBuf), CalibrationError> {
        let settings = dir.join(settings_file_name(self.serial));
        let calibration = dir.join(calibration_file_name(self.serial));
        let mut text = naming(
            self.settings.document.as_bytes(),
            CALIBRATION_FIELD,
            &calibration_file_name(self.serial),
        );
        let write = |path: &Path, bytes: &[u8]| {
            crate::durable::replace_file(path, bytes).map_err(|source| VendorFileError::Write {
                path: path.to_path_buf(),
                source,
            })
        };
        write(&calibration, self.file.document.as_bytes())?;
        if let Some(link) = &self.link {
            let name = link_file_name(self.serial);
            write(&dir.join(&name), link.document.as_bytes())?;
            text = naming(&text, LINK_FIELD, &name);
        }
        write(&settings, &text)?;
        Ok((settings, calibration))
    }
}

pub(super) const CALIBRATION_FIELD: &[u8] = b"calibration file";
const LINK_FIELD: &[u8] = b"linfile";

/// A `.mst`'s text with its `field` line (`calibration file`, `linfile`) naming `name`,
/// every other line and the line endings kept.
pub(super) fn naming(settings: &[u8], field: &[u8], name: &str) -> Vec<u8> {
    let mut out = Vec::with_capacity(settings.len() + name.len());
    let mut done = false;
    for line in settings.split_inclusive(|b| *b == b'\n') {
        if !done && line.starts_with(field) {
            done = true;
            out.extend_from_slice(field);
            out.push(b' ');
            out.extend_from_slice(name.as_bytes());
            let ending: &[u8] = if line.ends_with(b"\r\n") {
                b"\r\n"
            } else if line.ends_with(b"\n") {
                b"\n"
            } else {
                b""
            };
            out.extend_from_slice(ending);
        } else {
            out.extend_from_slice(line);
        }
    }
    out
}
