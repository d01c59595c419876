//! The capture without a window: the suit pipeline and the jobs around it, assembled by
//! one plugin group, [`CapturePlugins`], that the headless live app, offline export,
//! take playback and the studio's capture thread are all built from. No rendering: the
//! studio window runs the live app on a thread of its own.
//!
//! # Stages
//!
//! 1. **Options in.** [`app::LiveOptions`] (the command line's, or the studio's):
//!    where the tapes' data comes from, the files to write, the remote trigger, and the
//!    [`outputs::Outputs`], none, fixed or following the Output Settings.
//! 2. **The Output Settings made configurations.** [`outputs`]: the one path from a
//!    `settings::OutputSettings` to the output server's [`outputs::StreamOptions`], the
//!    serial-port trigger's [`outputs::TriggerOptions`] and the formats a take gets
//!    ([`joint_files::AutoExport`]).
//! 3. **Assembly.** [`app::headless_app`] inserts the resources and adds the
//!    [`CapturePlugins`]: the pipeline's plugins (the suit, takes, joint data, the
//!    output server), then one plugin per job: [`session::SessionPlugin`] (the
//!    calibration session, recording from homing on), [`status::StatusPlugin`] (notices
//!    and the status line printed), [`triggered_export::TriggeredExportPlugin`] (joint
//!    data of each closed take, through the [`export_queue`]), [`signals::SignalsPlugin`]
//!    (Ctrl-C, `--seconds`) and [`follow_settings::FollowSettingsPlugin`] (the settings
//!    applied as they change).
//! 4. **Running.** [`runner`]: an update as soon as a tape's frame arrives, every
//!    schedule on the capture's own thread, at a raised priority.
//! 5. **Replays.** [`offline`] (a take or a simulated motion into joint-data files) and
//!    [`playback`] (a take played, with the VCR transport on standard input) run
//!    [`CapturePlugins::pipeline`]; [`inspect`] records a clicked joint for the studio.

pub mod app;
pub mod export_queue;
pub mod follow_settings;
pub mod group;
pub mod inspect;
pub mod joint_files;
pub mod offline;
pub mod outputs;
pub mod playback;
pub mod runner;
pub mod session;
pub mod signals;
pub mod status;
pub mod triggered_export;

pub use group::CapturePlugins;
