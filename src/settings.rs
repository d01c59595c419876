//! The Output Settings applied: the output server is started, restarted or stopped as
//! its options change, and take exports write the formats they check. The settings
//! themselves (and their file) are the console's.

use crate::app::StreamOptions;
use crate::offline::{AutoExport, JointFormat};
use bevy::prelude::*;
pub use console::settings::{OutputSettings, TriggeredOutput};
use shapewrap::{BodyModel, BodyPart};
use stream::{OutputStream, ServerConfig, StreamFormat};

/// The output server's options, when it is on.
pub fn stream_options(settings: &OutputSettings) -> Option<StreamOptions> {
    settings.output_server.then(|| StreamOptions {
        server: ServerConfig {
            bind: settings.server_address,
            per_sample: settings.request_per_sample,
            ..ServerConfig::default()
        },
        format: if settings.motionbuilder {
            StreamFormat::Mobu
        } else {
            StreamFormat::Gpo
        },
        delimiter: settings.delimiter(),
        vmc: None,
    })
}

/// What exporting a take writes: the formats checked, with their toes and delimiter.
pub fn take_export(settings: &OutputSettings) -> AutoExport {
    let formats = [
        (settings.global_position_and_orientation, JointFormat::Gpo),
        (settings.c3d, JointFormat::C3d),
        (settings.bvh, JointFormat::Bvh),
        (settings.motionbuilder, JointFormat::Mobu),
    ];
    AutoExport {
        formats: formats
            .into_iter()
            .filter_map(|(checked, format)| checked.then_some(format))
            .collect(),
        toes: settings.bvh_toes,
        delimiter: settings.delimiter(),
    }
}

/// Applies the settings as they change: the output server is (re)started or stopped.
pub struct OutputSettingsPlugin;

/// The suit the stream's lines are for.
#[derive(Resource, Clone)]
pub struct StreamedSuit {
    pub parts: Vec<BodyPart>,
    pub rate_hz: f64,
}

impl Plugin for OutputSettingsPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<OutputSettings>()
            .init_resource::<Applied>()
            .add_systems(
                PreUpdate,
                apply_output_settings.before(shapewrap::SuitSystems::Receive),
            );
    }
}

/// The stream options last applied.
#[derive(Resource, Default)]
struct Applied(Option<Option<StreamOptions>>);

fn apply_output_settings(world: &mut World) {
    let wanted = stream_options(world.resource::<OutputSettings>());
    if world.resource::<Applied>().0.as_ref() == Some(&wanted) {
        return;
    }
    let Some(suit) = world.get_resource::<StreamedSuit>().cloned() else {
        return;
    };
    // the old server goes first (its threads joined), so the new one can bind its address
    drop(world.remove_resource::<OutputStream>());
    if let Some(options) = &wanted {
        match options.start(world.resource::<BodyModel>(), &suit.parts, suit.rate_hz) {
            Ok(stream) => world.insert_resource(stream),
            Err(e) => eprintln!("{e:#}"),
        }
    }
    world.resource_mut::<Applied>().0 = Some(wanted);
}
