//! Homing: the performer holds the homing pose and every present tape's mounting
//! rotations are found from it (or forgotten).

use super::command::SuitCommand;
use super::notice::SuitNotice;
use super::receive::TapeReadings;
use crate::body::{BodyModel, TapeAngles};
use crate::skeleton::BodyPart;
use bevy_ecs::prelude::*;

/// The raw counts of every tape at the last homing capture: what a take needs to
/// capture the same homing again.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct HomingCounts(pub Option<[Option<Vec<u16>>; BodyPart::ALL.len()]>);

pub(super) fn capture_homing(
    mut commands: MessageReader<SuitCommand>,
    readings: Res<TapeReadings>,
    mut model: ResMut<BodyModel>,
    mut homing_counts: ResMut<HomingCounts>,
    mut notices: MessageWriter<SuitNotice>,
) {
    for command in commands.read() {
        match command {
            SuitCommand::CaptureHoming => {
                let angles: TapeAngles = std::array::from_fn(|i| readings.angles[i].as_deref());
                if angles.iter().all(Option::is_none) {
                    // homed on nothing would say "homed" with every bone at rest
                    notices.write(SuitNotice::HomingWithoutTapes);
                    continue;
                }
                model.capture_homing(&angles);
                homing_counts.0 = Some(std::array::from_fn(|i| {
                    angles[i].and(readings.latest[i].map(|r| r.frame.counts().to_vec()))
                }));
                let parts = BodyPart::ALL
                    .into_iter()
                    .filter(|p| angles[p.index()].is_some())
                    .collect();
                notices.write(SuitNotice::HomingCaptured { parts });
            }
            SuitCommand::ClearHoming => {
                model.clear_homing();
                homing_counts.0 = None;
                notices.write(SuitNotice::HomingCleared);
            }
            SuitCommand::CaptureFlat { .. } | SuitCommand::RestorePreviousFlat => {}
        }
    }
}
