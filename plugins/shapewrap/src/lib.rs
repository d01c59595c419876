//! The ShapeWrap II suit: its serial protocol, port readers, a simulated suit,
//! calibration, tape kinematics and the body model, as plain types and functions, and
//! [`ShapeWrapPlugin`] moving their data through the ECS.

pub mod body;
pub mod calibration;
pub mod durable;
pub mod kinematics;
pub mod plugin;
pub mod protocol;
pub mod reader;
pub mod sim;
pub mod skeleton;
pub mod subject;

pub use body::{BodyModel, BodyPose};
pub use calibration::{RegionAngles, TapeCalibration};
pub use plugin::{
    CalibrationDir, Calibrations, FedEvents, FlatCaptureLimit, HomingCounts, ReadersMuted,
    ShapeWrapPlugin, SuitCommand, SuitInput, SuitNotice, SuitSystems, TapeReadings, TapeStatus,
    TapeStatuses,
};
pub use skeleton::{BodyPart, Joint};
pub use subject::Subject;
