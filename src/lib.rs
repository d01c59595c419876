//! The shapestudio app: the studio window over the capture. The capture itself (the
//! headless app, offline export, playback, the Output Settings applied) is the
//! `shapestudio-capture` crate, re-exported here under its module names.

pub use capture::{app, offline, playback, settings};
pub mod studio;
