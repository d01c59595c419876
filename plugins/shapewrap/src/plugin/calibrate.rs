//! Counts into angles: each tape's calibration file found (by its serial) and loaded,
//! checked against its layout, and applied to its latest frame.

use super::receive::TapeReadings;
use super::status::{TapeProblem, TapeStatuses};
use crate::body::BodyModel;
use crate::calibration::TapeCalibration;
use crate::skeleton::BodyPart;
use bevy_ecs::prelude::*;
use std::path::PathBuf;

/// Where calibration files are read from and saved to.
#[derive(Resource, Clone, Debug, Default)]
pub struct CalibrationDir(pub Option<PathBuf>);

/// The loaded calibration of each tape.
#[derive(Resource, Clone, Debug, Default)]
pub struct Calibrations(pub [Option<TapeCalibration>; BodyPart::ALL.len()]);

pub(super) fn apply_calibration(
    dir: Res<CalibrationDir>,
    model: Res<BodyModel>,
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
                Some(dir) => match TapeCalibration::load_for_part(dir, part, serial) {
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
        // one put in place without loading (a take's) is checked here: the solve must
        // never read past a calibration's regions; the other tapes go on
        let needed = model.regions_needed(part);
        if cal.region_count() < needed {
            readings.angles[i] = None;
            let status = &mut statuses.0[i];
            if status.problem.is_none() {
                let name = PathBuf::from(TapeCalibration::file_name(serial));
                let path = dir.0.as_ref().map_or(name.clone(), |d| d.join(&name));
                status.problem = cal
                    .check_fits(part, needed, &path)
                    .err()
                    .map(TapeProblem::from);
            }
            continue;
        }
        let mut angles = readings.angles[i].take().unwrap_or_default();
        match cal.angles_into(received.frame.counts(), &mut angles) {
            Ok(()) => readings.angles[i] = Some(angles),
            Err(e) => statuses.0[i].problem = Some(e.into()),
        }
    }
}
