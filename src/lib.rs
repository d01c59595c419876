//! The shapestudio app: the studio window over the capture. The capture itself (the
//! headless app, offline export, playback, the Output Settings applied) is the
//! `shapestudio-capture` crate, re-exported here under its module names; the Output
//! Settings model is the `shapestudio-settings` crate, re-exported as [`settings`]. The
//! command line (`src/cli`, one file per subcommand) belongs to the binary.
//!
//! # Stages
//!
//! 1. **The capture's thread.** [`studio::link`] builds the headless capture app from
//!    the live options (following the Output Settings) and runs it on a thread of its
//!    own, publishing a `CaptureView` after every update and taking `StudioCommand`s.
//! 2. **The window.** [`studio::run_studio`] opens a Bevy app with rendering: the scene
//!    ([`studio::scene`]: floor, camera, the mannequin and the user's character driven
//!    by `avatar::AvatarPlugin`, pick spheres), copying the latest view each frame.
//! 3. **The console.** [`studio::ui`] docks the console's egui panels round the 3-D
//!    view and turns what they return into commands to the capture; an opened suit
//!    folder ([`studio::suit_folder`]) restarts the capture on that suit's tapes.
//! 4. **Screenshots.** [`studio::screenshots`] runs scripted captures for the README and
//!    the rendering test.

pub use capture::{app, offline, outputs, playback};
pub use settings;
pub mod studio;
