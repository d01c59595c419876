//! The ShapeWrap II suit, from the bytes on its serial lines to the performer's skeleton:
//! plain types and functions for each stage, and [`ShapeWrapPlugin`] moving their data
//! through the ECS.
//!
//! The stages, in the order a frame goes through them:
//!
//! 1. **Counts**: [`reader`] polls each tape's port on its own thread and decodes its
//!    frames ([`protocol`]): raw sensor counts, two per region.
//! 2. **Calibration**: [`calibration`] turns each tape's counts into every region's bend
//!    and twist ([`RegionAngles`]) through the vendor's maths, from its vendor files (the
//!    `.mst` and the calibration file it names, found in the suit folder by its serial,
//!    [`vendor::suit`]).
//! 3. **Bend and twist to tape shapes**: [`kinematics`] chains the regions' frames into
//!    each tape's shape.
//! 4. **Skeleton**: [`body`] fits the tape shapes to the bones of the [`skeleton`] with
//!    the [`Subject`]'s link lengths and the mounts found at homing, into a
//!    [`BodyPose`].
//!
//! [`ShapeWrapPlugin`] runs them every update in [`SuitSystems`], in `PreUpdate`:
//! [`SuitSystems::Receive`] (frames into [`TapeReadings`] and [`TapeStatuses`]),
//! [`SuitSystems::Calibrate`] (counts into angles; flat-offset and homing capture, asked
//! for with [`SuitCommand`] and answered with [`SuitNotice`]) and [`SuitSystems::Solve`]
//! (angles into the [`BodyPose`] resource). Systems that read the pose go after
//! `SuitSystems::Solve`.
//!
//! Beside them: [`conventions`], the body vocabulary the formats and the avatar share
//! (the T-pose, roll/pitch/yaw); [`euler`], the fast Euler-angle maths under them;
//! [`sim`], a simulated suit on pseudo-terminals; [`durable`], files replaced whole.

pub mod body;
pub mod calibration;
#[cfg(feature = "clap")]
mod cli_values;
pub mod conventions;
pub mod durable;
pub mod euler;
pub mod kinematics;
pub mod plugin;
pub mod protocol;
pub mod reader;
pub mod sim;
pub mod skeleton;
pub mod subject;
pub mod vendor;

pub use body::{BodyModel, BodyPose};
pub use calibration::{RegionAngles, TapeCalibration};
pub use plugin::{
    CalibrationDir, Calibrations, FedEvents, FlatCaptureLimit, HomingCounts, ReadersMuted,
    ShapeWrapPlugin, SuitCommand, SuitInput, SuitNotice, SuitSystems, TapeProblem, TapeReadings,
    TapeStatus, TapeStatuses,
};
pub use skeleton::{BodyPart, Joint};
pub use subject::Subject;
