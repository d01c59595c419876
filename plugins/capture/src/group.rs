//! [`CapturePlugins`]: the capture, assembled. One plugin per job, in the order the
//! data goes through them; each app takes what it needs (`disable::<…>()`).

use crate::follow_settings::FollowSettingsPlugin;
use crate::session::SessionPlugin;
use crate::signals::SignalsPlugin;
use crate::status::StatusPlugin;
use crate::triggered_export::TriggeredExportPlugin;
use bevy::app::PluginGroupBuilder;
use bevy::prelude::*;
use export::ExportPlugin;
use shapewrap::ShapeWrapPlugin;
use stream::StreamPlugin;
use takes::TakesPlugin;

/// The capture's plugins, as a headless live capture runs them:
///
/// - the suit pipeline: [`ShapeWrapPlugin`] (frames read, calibrated, solved),
///   [`TakesPlugin`] (raw takes recorded and played, the triggers), [`ExportPlugin`]
///   (joint-data files), [`StreamPlugin`] (the output server's lines, VMC);
/// - [`SessionPlugin`]: the calibration session, and recording from homing on;
/// - [`StatusPlugin`]: the notices and the status line printed;
/// - [`TriggeredExportPlugin`]: joint data written of each take that closes;
/// - [`SignalsPlugin`]: Ctrl-C and `--seconds` stop it, its files completed;
/// - [`FollowSettingsPlugin`]: the Output Settings followed as they change (only when
///   the capture follows them: disable it otherwise).
///
/// The resources each needs are inserted before the group is added (the pipeline's
/// plugins keep a `BodyModel` or `Takes` already there), as the live app does
/// (`app::headless_app`).
/// A take replayed (offline export, playback) runs [`CapturePlugins::pipeline`].
pub struct CapturePlugins;

impl PluginGroup for CapturePlugins {
    fn build(self) -> PluginGroupBuilder {
        PluginGroupBuilder::start::<Self>()
            .add(ShapeWrapPlugin)
            .add(TakesPlugin)
            .add(ExportPlugin)
            .add(StreamPlugin)
            .add(SessionPlugin)
            .add(StatusPlugin)
            .add(TriggeredExportPlugin)
            .add(SignalsPlugin)
            .add(FollowSettingsPlugin)
    }
}

impl CapturePlugins {
    /// The suit pipeline alone, for a take replayed: no session, terminal output,
    /// triggered exports, signals or settings followed.
    pub fn pipeline() -> PluginGroupBuilder {
        CapturePlugins
            .build()
            .disable::<SessionPlugin>()
            .disable::<StatusPlugin>()
            .disable::<TriggeredExportPlugin>()
            .disable::<SignalsPlugin>()
            .disable::<FollowSettingsPlugin>()
    }
}
