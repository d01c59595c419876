//! Joint data out of the solved pose: each format's file layout, and the coordinate
//! conventions it converts to at its boundary.
//!
//! ## Stages
//!
//! 1. **Choosing.** [`Format`] is the one list of formats: its command-line name, the
//!    file a take's folder gets, its label, whether the output server can send it, and
//!    [`Format::open`], which starts its writer for a suit ([`WriterOptions`]).
//! 2. **Converting.** Each writer turns a `BodyPose` into its format's numbers:
//!    ShapeRecorder's Global Position and Orientation text ([`gpo`]), the MotionBuilder
//!    quaternion text ([`mobu`]), Position/Bend/Twist text ([`pbt`]), BVH ([`bvh`]) and
//!    C3D ([`c3d`]), over the shared Euler angles ([`angles`]), digits ([`text`]) and
//!    which tape measures each joint ([`tapes`]). Each is a [`PoseWriter`]; the two the
//!    output server sends are also [`LineWriter`]s, a line per sample.
//! 3. **Recording.** [`ExportPlugin`] appends the latest pose to every open file of the
//!    [`JointRecording`] once per sample period ([`SampleClock`]), after the suit's
//!    solve, and completes the files when the app exits, telling what they came to
//!    ([`ExportNotice`]; [`record`]). A file that fails is an [`ExportFailure`]: the
//!    file, the [`ExportStage`] it failed at, and the error.

pub mod angles;
pub mod bvh;
pub mod c3d;
pub mod failure;
pub mod format;
pub mod gpo;
pub mod mobu;
pub mod pbt;
pub mod record;
pub mod tapes;
pub mod text;
pub mod writer;

pub use bvh::{BvhSkeleton, BvhWriter};
pub use c3d::{C3dError, C3dWriter};
pub use failure::{ExportFailure, ExportStage};
pub use format::{BoxedWriter, Format, OpenError, WriterOptions};
pub use gpo::{GpoLayout, GpoWriter};
pub use mobu::{MobuLayout, MobuWriter};
pub use pbt::{PbtLayout, PbtWriter};
pub use record::{ExportNotice, ExportPlugin, ExportSystems, JointRecording, SampleClock};
pub use tapes::tape_of;
pub use text::Delimiter;
pub use writer::{LineWriter, PoseWriter};
