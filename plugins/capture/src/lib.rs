//! The capture without a window: plugin assembly for the headless live app (the suit,
//! takes, export, the output server), the calibration session and its status line,
//! offline export, take playback, and the Output Settings applied. No rendering: the
//! studio window runs this app on a thread of its own.

pub mod app;
pub mod export_queue;
pub mod inspect;
pub mod joint_files;
pub mod offline;
pub mod playback;
pub mod settings;
