//! [`SuitCommand`]: the calibration steps a user asks of the suit.

use bevy_ecs::message::Message;

/// What the user asks of the suit.
#[derive(Message, Clone, Debug, PartialEq)]
pub enum SuitCommand {
    /// Average this many frames of every connected tape, lying flat, into its flat
    /// offsets, and save its calibration file (the one it replaces kept as
    /// `tape-<serial>.toml.previous`). Refused, every file left as it was, unless every
    /// tape lay still ([`crate::calibration::MAX_FLAT_SPREAD`]) and every tape gave its
    /// frames in time ([`FlatCaptureLimit`](crate::FlatCaptureLimit)); once captured, homing is stale. Cancelled
    /// if a take is opened (or the calibration folder changes) meanwhile.
    CaptureFlat { frames: usize },
    /// Put back the calibrations the last flat capture (or restore) replaced, keeping
    /// those as the previous ones in turn; homing is stale after.
    RestorePreviousFlat,
    /// The performer holds the homing pose: find every tape's mounting rotations.
    CaptureHoming,
    /// Forget homing.
    ClearHoming,
}

/// What the suit tells the user: a calibration step done, a file saved, a problem.
#[derive(Message, Clone, Debug, PartialEq)]
pub struct SuitNotice(pub String);
