//! ShapeRecorder's Output Settings, below both the capture and the studio's console: the
//! model (every option of the manual's dialog, and the few the command line adds), its
//! TOML file and its validation. No window, no ECS systems: the capture applies the
//! settings (`capture::outputs` turns them into the output server's and the trigger's
//! configurations), the console's dialog edits them, and `shapestudio settings` shows
//! and changes the file.
//!
//! # Stages
//!
//! 1. **The model.** [`OutputSettings`] and its [`TriggeredOutput`], with defaults that
//!    are the output server's own ([`stream::ServerConfig::default`]) and the command
//!    line's: `serve` and `trigger` start from [`OutputSettings::default`] and each flag
//!    given sets its field.
//! 2. **Validation.** Every number is checked as the file is read, in the ranges the
//!    command line takes too ([`STOP_AFTER_SECONDS`], [`MIN_STOP_AFTER_SAMPLES`],
//!    [`CLIENT_TIMEOUT_SECONDS`], [`REQUEST_RATE`], [`VMC_RATE`], [`MIN_CLIENTS`],
//!    [`MIN_BYTES_PER_HOST`]); formats go by their command-line names, and only a
//!    streamed one may be the server's.
//! 3. **The file's keys.** Each field by its name, each format box by its
//!    [`Format::settings_key`] (`bvh = true`), laid out as they always were
//!    (`file_keys`).
//! 4. **The file.** [`OutputSettings::default_path`], [`OutputSettings::load`] (the
//!    defaults when there is no file, and for each field a file lacks),
//!    [`OutputSettings::save`] (whole or not at all) and [`OutputSettings::with`] (one
//!    option changed by name).

mod file;
mod file_keys;
mod model;
mod validate;

pub use export::{Delimiter, Format};
pub use model::{OutputSettings, TriggeredOutput};
pub use validate::{
    CLIENT_TIMEOUT_SECONDS, MIN_BYTES_PER_HOST, MIN_CLIENTS, MIN_STOP_AFTER_SAMPLES, REQUEST_RATE,
    STOP_AFTER_SECONDS, VMC_RATE,
};
