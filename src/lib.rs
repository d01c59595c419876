//! The shapestudio app: the studio window over the capture. The capture itself (the
//! headless app, offline export, playback, the Output Settings applied) is the
//! `shapestudio-capture` crate, re-exported here under its module names; the Output
//! Settings model is the `shapestudio-settings` crate, re-exported as [`settings`].

pub use capture::{app, offline, outputs, playback};
pub use settings;
pub mod studio;
