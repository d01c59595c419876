//! Counts into angles: each tape's vendor files (its `.mst` and the calibration and link
//! files it names) found in the suit folder by the serial number in its frames, checked
//! against its frames, fitted into the body model as that tape's layout, and run through
//! the vendor's maths on its latest frame.

use super::receive::TapeReadings;
use super::status::{TapeProblem, TapeStatuses};
use crate::body::BodyModel;
use crate::calibration::TapeCalibration;
use crate::skeleton::BodyPart;
use bevy_ecs::prelude::*;
use std::path::PathBuf;

/// The suit folder: the tapes' `.mst` files (any name) and the calibration files they
/// name, read from and saved to (`--calibration-dir DIR`).
#[derive(Resource, Clone, Debug, Default)]
pub struct CalibrationDir(pub Option<PathBuf>);

/// The loaded calibration of each tape.
#[derive(Resource, Clone, Debug, Default)]
pub struct Calibrations(pub [Option<TapeCalibration>; BodyPart::ALL.len()]);

pub(super) fn apply_calibration(
    dir: Res<CalibrationDir>,
    mut model: ResMut<BodyModel>,
    mut calibrations: ResMut<Calibrations>,
    mut readings: ResMut<TapeReadings>,
    mut statuses: ResMut<TapeStatuses>,
) {
    for part in BodyPart::ALL {
        let i = part.index();
        if !readings.fresh[i] {
            continue;
        }
        let Some(received) = readings.latest[i] else {
            continue;
        };
        let serial = received.frame.serial;
        if calibrations.0[i].as_ref().map(|c| c.serial) != Some(serial) {
            calibrations.0[i] = None;
            let status = &mut statuses.0[i];
            match &dir.0 {
                None => status.problem = Some(TapeProblem::NoCalibrationDir { serial }),
                Some(dir) => match TapeCalibration::load_for(dir, serial) {
                    Ok(cal) => {
                        calibrations.0[i] = Some(cal);
                        status.problem = None;
                    }
                    Err(e) => status.problem = Some(e.into()),
                },
            }
        }
        let Some(cal) = &calibrations.0[i] else {
            readings.angles[i] = None;
            continue;
        };
        // a calibration loaded here or put in place (a take's) gives the tape's layout
        // once; one whose layout failed stays failed until another is loaded
        if model.fitted(part) != Some(cal.serial) {
            let status = &mut statuses.0[i];
            if matches!(status.problem, Some(TapeProblem::Layout(_))) {
                readings.angles[i] = None;
                continue;
            }
            match model.fit_files(part, cal) {
                Ok(()) => {}
                Err(e) => {
                    status.problem = Some(TapeProblem::Layout(e));
                    readings.angles[i] = None;
                    continue;
                }
            }
        }
        // one put in place without loading (a take's) is checked here: the solve must
        // never read past a calibration's regions; the other tapes go on
        let needed = model.regions_needed(part);
        if cal.region_count() < needed {
            readings.angles[i] = None;
            let status = &mut statuses.0[i];
            if status.problem.is_none() {
                status.problem = cal.check_fits(part, needed).err().map(TapeProblem::from);
            }
            continue;
        }
        let mut angles = readings.angles[i].take().unwrap_or_default();
        match cal.angles_into(received.frame.counts(), &mut angles) {
            Ok(()) => readings.angles[i] = Some(angles),
            Err(e) => {
                readings.angles[i] = None;
                statuses.0[i].problem = Some(e.into());
            }
        }
    }
}
