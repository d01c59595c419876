//! The ShapeWrap body model: which stretch of each tape measures which bone, homing, and
//! the solve from region angles to a [`BodyPose`].
//!
//! Each tape is one or more chains (a glove is five, one per digit). A chain's base is
//! clamped to a parent bone at a fixed rotation; it runs in segments, one per bone it
//! runs along (or over bones another tape measures), each ending at a vertex of the tape
//! (a sub-step, so a bone may end inside a region). The tape frame at the end of a
//! segment, `F`, is the bone's orientation times a mounting rotation `C` (how the tape
//! happens to sit on that bone): `R_bone = F · C⁻¹`. Homing finds every `C` from the
//! known homing pose. Joint positions come from the bone orientations and the subject's
//! link lengths, hips first; the body then stands on its lowest foot joint (the suit has
//! no global position sensor: the hips stay above the spot where homing was done).
//!
//! - [`layout`]: the tape layouts (chains, segments, region lengths, sub-steps);
//! - [`fit`]: a tape's layout from its vendor files (settings, link file, subject);
//! - [`joints`]: joint offsets and forward kinematics;
//! - [`pose`]: the solved [`BodyPose`];
//! - [`model`]: the [`BodyModel`], its homing and its solve.

pub mod fit;
pub mod joints;
pub mod layout;
pub mod model;
pub mod pose;

pub use fit::{fit_calibration, fit_tape, FitError};
pub use joints::{angle_between, forward_kinematics, joint_offset, joint_offsets};
pub use layout::{regions_needed, ChainLayout, Segment, TapeLayout, REGIONS_PER_TAPE};
pub use model::{BodyModel, DEFAULT_INTERVAL};
pub use pose::{BodyPose, TapeAngles, TapeShape};
