//! The Output Settings applied: the output server is started, restarted or stopped as
//! its options change, and take exports write the formats they check. The settings
//! themselves (and their file) are the console's.

use crate::app::{ExportsAfterTakes, StreamOptions};
use crate::offline::{AutoExport, JointFormat};
use bevy::prelude::*;
pub use console::settings::{OutputSettings, TriggeredOutput};
use shapewrap::{BodyModel, BodyPart};
use stream::{OutputStream, ServerConfig, StreamFormat};
use takes::trigger::{StopRule, TriggerLine, TriggerSettings, TriggeredTakes};
use takes::{SerialTrigger, TakeCommand, TakeNotice, Takes};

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
    checked_formats(
        settings,
        [
            (settings.global_position_and_orientation, JointFormat::Gpo),
            (settings.c3d, JointFormat::C3d),
            (settings.bvh, JointFormat::Bvh),
            (settings.motionbuilder, JointFormat::Mobu),
        ],
    )
}

/// What is written after each triggered take closes: Cartesian data (GPO) if "Save
/// Cartesian data" is checked, and the checked BVH / C3D formats if "Save joint data" is.
pub fn after_trigger_export(settings: &OutputSettings) -> AutoExport {
    let t = &settings.trigger;
    checked_formats(
        settings,
        [
            (t.save_cartesian, JointFormat::Gpo),
            (t.save_joint_data && settings.bvh, JointFormat::Bvh),
            (t.save_joint_data && settings.c3d, JointFormat::C3d),
        ],
    )
}

/// The formats whose box is checked, with the settings' toes and delimiter.
fn checked_formats<const N: usize>(
    settings: &OutputSettings,
    boxes: [(bool, JointFormat); N],
) -> AutoExport {
    AutoExport {
        formats: boxes
            .into_iter()
            .filter_map(|(checked, format)| checked.then_some(format))
            .collect(),
        toes: settings.bvh_toes,
        delimiter: settings.delimiter(),
    }
}

/// The Triggered Output Properties as the trigger's state machine takes them. Of the
/// stop rules checked, the first in the dialog's order counts; none checked: the second
/// trigger stops the take. With no trigger port, the tapes' external-trigger input
/// triggers.
pub fn trigger_settings(settings: &OutputSettings) -> TriggerSettings {
    let t = &settings.trigger;
    let stop = match (t.stop_after_samples, t.stop_after_seconds) {
        (Some(n), _) if n > 0 => StopRule::Samples(n),
        (_, Some(s)) if s > 0.0 && s.is_finite() => {
            StopRule::Time(std::time::Duration::from_secs_f64(s))
        }
        _ => StopRule::SecondPulse,
    };
    TriggerSettings {
        stop,
        append: t.append,
        base: t.base.clone(),
        from_tapes: t.port.is_none(),
    }
}

/// "Serial Port Triggered" applied as it changes: the trigger (its port's reader thread
/// and state machine) is set up anew, or removed; a triggered take still recording is
/// stopped first, so that it closes complete.
#[allow(clippy::too_many_arguments)]
pub(crate) fn follow_trigger_settings(
    settings: Res<OutputSettings>,
    mut applied: Local<Option<(bool, TriggeredOutput, AutoExport)>>,
    trigger: Option<Res<SerialTrigger>>,
    takes: Res<Takes>,
    mut exports: ResMut<ExportsAfterTakes>,
    mut commands: Commands,
    mut take_commands: MessageWriter<TakeCommand>,
    mut notices: MessageWriter<TakeNotice>,
) {
    let wanted = (
        settings.serial_port_triggered,
        settings.trigger.clone(),
        after_trigger_export(&settings),
    );
    if applied.as_ref() == Some(&wanted) {
        return;
    }
    exports.export = wanted.2.clone();
    let trigger_changed = applied
        .as_ref()
        .is_none_or(|(on, t, _)| (*on, t) != (wanted.0, &wanted.1));
    *applied = Some(wanted);
    if !trigger_changed {
        return;
    }
    if trigger.is_some_and(|t| t.machine.is_recording()) && takes.is_recording() {
        take_commands.write(TakeCommand::Stop);
    }
    commands.remove_resource::<SerialTrigger>();
    if !settings.serial_port_triggered {
        return;
    }
    let trigger = trigger_settings(&settings);
    let port = settings.trigger.port.clone();
    notices.write(TakeNotice(format!(
        "serial-port triggered: takes go to {}, triggered by {}",
        trigger.base.display(),
        port.as_ref()
            .map_or("the tapes' trigger input".to_string(), |p| {
                p.display().to_string()
            })
    )));
    commands.insert_resource(SerialTrigger {
        line: port.map(TriggerLine::start),
        machine: TriggeredTakes::new(trigger),
        // armed by the session once homing is captured
        armed: false,
    });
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
