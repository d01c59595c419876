//! [`ShapeWrapPlugin`]: moves the suit's data through the ECS. The reader threads' frames
//! are drained into [`TapeReadings`] and [`TapeStatuses`] ([`receive`]), turned into
//! angles with each tape's calibration ([`calibrate`]), and solved into the [`BodyPose`]
//! resource, in that order, every update. Calibration steps are asked for with
//! [`SuitCommand`] messages ([`flat_capture`], [`homing`]) and answered with
//! [`SuitNotice`] messages ([`notice`]).

pub mod calibrate;
pub mod command;
pub mod flat_capture;
pub mod homing;
pub mod notice;
pub mod receive;
pub mod status;

pub use calibrate::{CalibrationDir, Calibrations};
pub use command::SuitCommand;
pub use flat_capture::FlatCaptureLimit;
pub use homing::HomingCounts;
pub use notice::{CalibrationChange, FlatCancel, FlatRefusal, FlatSaved, SuitNotice, TapeRefusal};
pub use receive::{FedEvents, ReadersMuted, SuitInput, TapeReadings};
pub use status::{TapeProblem, TapeStatus, TapeStatuses};

use crate::body::{BodyModel, BodyPose, TapeAngles};
use bevy_app::{App, Plugin, PreUpdate};
use bevy_ecs::prelude::*;

/// The stages of the suit pipeline, in order.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SuitSystems {
    /// Frames from the reader threads into resources.
    Receive,
    /// Counts into angles; flat-offset and homing capture.
    Calibrate,
    /// Angles into the body pose.
    Solve,
}

/// The suit pipeline. Insert [`SuitInput`] to feed it, [`CalibrationDir`] to find
/// calibration files; a default [`BodyModel`] (the default subject) is used unless one
/// is inserted first, and the [`BodyPose`] starts as that model's homing pose.
pub struct ShapeWrapPlugin;

impl Plugin for ShapeWrapPlugin {
    fn build(&self, app: &mut App) {
        if !app.world().contains_resource::<BodyModel>() {
            app.init_resource::<BodyModel>();
        }
        if !app.world().contains_resource::<BodyPose>() {
            let pose = BodyPose::homing(app.world().resource::<BodyModel>());
            app.insert_resource(pose);
        }
        app.init_resource::<CalibrationDir>()
            .init_resource::<TapeStatuses>()
            .init_resource::<TapeReadings>()
            .init_resource::<Calibrations>()
            .init_resource::<flat_capture::FlatCaptureState>()
            .init_resource::<FlatCaptureLimit>()
            .init_resource::<FedEvents>()
            .init_resource::<ReadersMuted>()
            .init_resource::<HomingCounts>()
            .add_message::<SuitCommand>()
            .add_message::<SuitNotice>()
            .configure_sets(
                PreUpdate,
                (
                    SuitSystems::Receive,
                    SuitSystems::Calibrate,
                    SuitSystems::Solve,
                )
                    .chain(),
            )
            .add_systems(
                PreUpdate,
                receive::receive_frames.in_set(SuitSystems::Receive),
            )
            .add_systems(
                PreUpdate,
                (
                    calibrate::apply_calibration,
                    flat_capture::capture_flat,
                    homing::capture_homing,
                )
                    .chain()
                    .in_set(SuitSystems::Calibrate),
            )
            .add_systems(PreUpdate, solve_pose.in_set(SuitSystems::Solve));
    }
}

fn solve_pose(
    readings: Res<TapeReadings>,
    mut model: ResMut<BodyModel>,
    mut pose: ResMut<BodyPose>,
) {
    if !readings.fresh.iter().any(|f| *f) {
        return;
    }
    let angles: TapeAngles = std::array::from_fn(|i| readings.angles[i].as_deref());
    model.solve(&angles, &mut pose);
}
