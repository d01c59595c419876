//! The messages the takes are driven by and answer with (their [`TakeNotice`]s are in
//! [`crate::notice`]): shared by the plugin's systems and the triggers' systems.
//!
//! [`TakeNotice`]: crate::notice::TakeNotice

use bevy_ecs::message::Message;
use std::path::PathBuf;

/// What the user asks of the takes (ShapeRecorder's record button and VCR transport).
#[derive(Message, Clone, Debug, PartialEq)]
pub enum TakeCommand {
    /// Record raw data into a new take folder.
    StartRecording(PathBuf),
    /// Record raw data on at the end of an existing take.
    AppendTo(PathBuf),
    /// Open a take for playback; it shows its first frame.
    Open(PathBuf),
    Close,
    /// Stops the recording, or the playback.
    Stop,
    Play,
    FastForward,
    Rewind,
    StepBack,
    StepForward,
    Seek(usize),
}

/// A raw recording was closed: its take folder (for joint data made after it).
#[derive(Message, Clone, Debug, PartialEq)]
pub struct TakeClosed(pub PathBuf);
