//! The Output Settings applied: the output server is started, restarted or stopped as
//! its options change, and take exports write the formats they check. The settings
//! themselves (and their file) are the console's.

use crate::app::{ExportsAfterTakes, StreamOptions};
use crate::joint_files::AutoExport;
use bevy::prelude::*;
pub use console::settings::{OutputSettings, TriggeredOutput};
use export::Format;
use shapewrap::{BodyModel, BodyPart};
use stream::{OutputStream, ServerConfig};
use takes::remote::{AllowedSources, SourceFilter};
use takes::trigger::{StopRules, TriggerLine, TriggerSettings, TriggeredTakes};
use takes::{RemoteTakes, SerialTrigger, TakeCommand, TakeNotice, Takes};

/// The output server's options, when it is on.
pub fn stream_options(settings: &OutputSettings) -> Option<StreamOptions> {
    settings.output_server.then(|| StreamOptions {
        server: ServerConfig {
            bind: settings.server_address,
            per_sample: settings.request_per_sample,
            max_clients_per_host: settings.max_clients_per_host,
            max_bytes_per_host: settings.max_bytes_per_host,
            client_timeout: client_timeout(settings.client_timeout),
            trusted_network: settings.trusted_network,
            ..ServerConfig::default()
        },
        // MotionBuilder lines if its box is checked, else GPO's
        format: if format_checked(settings, Format::Mobu) {
            Format::Mobu
        } else {
            Format::Gpo
        },
        delimiter: settings.delimiter(),
        vmc: None,
    })
}

/// The client timeout: in range when read from the file or the dialog, and kept there
/// all the same (a settings resource can be made in code), since a Duration cannot hold
/// every f64.
fn client_timeout(seconds: f64) -> std::time::Duration {
    let range = console::settings::CLIENT_TIMEOUT_SECONDS;
    let seconds = if seconds.is_nan() {
        OutputSettings::default().client_timeout
    } else {
        seconds.clamp(*range.start(), *range.end())
    };
    std::time::Duration::from_secs_f64(seconds)
}

/// Whether `format`'s box is checked: the one table from the Output Settings' format
/// boxes to [`Format`].
pub fn format_checked(settings: &OutputSettings, format: Format) -> bool {
    match format {
        Format::Gpo => settings.global_position_and_orientation,
        Format::C3d => settings.c3d,
        Format::Bvh => settings.bvh,
        Format::Mobu => settings.motionbuilder,
        Format::Pbt => settings.position_bend_twist,
    }
}

/// What exporting a take writes: the formats checked, with their toes and delimiter.
pub fn take_export(settings: &OutputSettings) -> AutoExport {
    formats_where(settings, |format| format_checked(settings, format))
}

/// What is written after each triggered take closes: Cartesian data (GPO) if "Save
/// Cartesian data" is checked, and the checked BVH / C3D formats if "Save joint data" is.
pub fn after_trigger_export(settings: &OutputSettings) -> AutoExport {
    let t = &settings.trigger;
    formats_where(settings, |format| match format {
        Format::Gpo => t.save_cartesian,
        Format::Bvh | Format::C3d => t.save_joint_data && format_checked(settings, format),
        Format::Mobu | Format::Pbt => false,
    })
}

/// The formats `wanted` picks, with the settings' toes and delimiter.
fn formats_where(settings: &OutputSettings, wanted: impl Fn(Format) -> bool) -> AutoExport {
    AutoExport {
        formats: Format::ALL.into_iter().filter(|f| wanted(*f)).collect(),
        toes: settings.bvh_toes,
        delimiter: settings.delimiter(),
    }
}

/// The Triggered Output Properties as the trigger's state machine takes them. Every
/// stop rule checked applies, and the first to come closes the take (N samples, the
/// time limit, the 2nd transition); none checked: the second trigger closes it. With no
/// trigger port, the tapes' external-trigger input triggers.
pub fn trigger_settings(settings: &OutputSettings) -> TriggerSettings {
    let t = &settings.trigger;
    let stop = StopRules {
        samples: t.stop_after_samples.filter(|n| *n > 0),
        // in the file's range only: the resource can be made in code, and
        // Duration::from_secs_f64(1e300) panics
        time: t
            .stop_after_seconds
            .filter(|s| *s > 0.0 && *s <= *console::settings::STOP_AFTER_SECONDS.end())
            .map(std::time::Duration::from_secs_f64),
        second_pulse: t.stop_on_second_transition,
    }
    .effective();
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
    let machine = match TriggeredTakes::new(trigger.clone()) {
        Ok(machine) => machine,
        Err(e) => {
            notices.write(TakeNotice::CannotTrigger(e));
            return;
        }
    };
    let port = settings.trigger.port.clone();
    notices.write(TakeNotice::Triggered {
        base: trigger.base.clone(),
        port: port.clone(),
    });
    commands.insert_resource(SerialTrigger {
        line: port.map(TriggerLine::start),
        machine,
        // armed by the session once homing is captured
        armed: false,
    });
}

/// The remote trigger takes packets from the sources the settings name (none: the
/// default for its bind address), changed as they change.
pub(crate) fn follow_remote_trigger_settings(
    settings: Res<OutputSettings>,
    remote: Option<Res<RemoteTakes>>,
    mut applied: Local<Option<Option<AllowedSources>>>,
    mut notices: MessageWriter<TakeNotice>,
) {
    let Some(remote) = remote else {
        return;
    };
    let trigger = &remote.trigger;
    // the default (the interfaces read) worked out only when the field changes
    let chosen = settings.remote_trigger_from;
    if *applied == Some(chosen) {
        return;
    }
    let wanted = chosen.map_or_else(
        || SourceFilter::default_for(trigger.address()),
        SourceFilter::from,
    );
    if applied.is_some() || trigger.allowed() != wanted {
        notices.write(TakeNotice::RemoteSources {
            allowed: wanted.clone(),
        });
        trigger.set_allowed(wanted);
    }
    *applied = Some(chosen);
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn the_remote_trigger_follows_the_settings_field() {
        let trigger =
            takes::remote::RemoteTrigger::start("127.0.0.1:0".parse().unwrap(), None).unwrap();
        let default = SourceFilter::default_for(trigger.address());
        let mut app = App::new();
        app.add_message::<TakeNotice>()
            .insert_resource(OutputSettings::default())
            .insert_resource(RemoteTakes::new(trigger, "takes".into()))
            .add_systems(Update, follow_remote_trigger_settings);
        app.update();
        let allowed = |app: &App| app.world().resource::<RemoteTakes>().trigger.allowed();
        assert_eq!(allowed(&app), default);
        let one: AllowedSources = "127.0.0.1".parse().unwrap();
        app.world_mut()
            .resource_mut::<OutputSettings>()
            .remote_trigger_from = Some(one);
        app.update();
        assert_eq!(allowed(&app), SourceFilter::from(one));
        // emptied: the default for the bind address again
        app.world_mut()
            .resource_mut::<OutputSettings>()
            .remote_trigger_from = None;
        app.update();
        assert_eq!(allowed(&app), default);
    }

    #[test]
    fn every_checked_stop_rule_applies() {
        let mut settings = OutputSettings::default();
        assert_eq!(trigger_settings(&settings).stop, StopRules::SECOND_PULSE);
        let t = &mut settings.trigger;
        t.stop_after_samples = Some(500);
        t.stop_after_seconds = Some(2.5);
        t.stop_on_second_transition = true;
        assert_eq!(
            trigger_settings(&settings).stop,
            StopRules {
                samples: Some(500),
                time: Some(Duration::from_millis(2500)),
                second_pulse: true,
            }
        );
        settings.trigger.stop_on_second_transition = false;
        settings.trigger.stop_after_seconds = None;
        assert_eq!(
            trigger_settings(&settings).stop,
            StopRules {
                samples: Some(500),
                time: None,
                second_pulse: false,
            }
        );
        // none checked: the second trigger, or a take would never close
        settings.trigger.stop_after_samples = None;
        assert_eq!(trigger_settings(&settings).stop, StopRules::SECOND_PULSE);
    }

    #[test]
    fn a_time_limit_no_duration_holds_does_not_crash_the_capture() {
        // the file refuses these; a resource made in code must not panic either
        for seconds in [1e300, f64::INFINITY, f64::NAN, -1.0] {
            let mut settings = OutputSettings::default();
            settings.trigger.stop_after_seconds = Some(seconds);
            assert_eq!(trigger_settings(&settings).stop.time, None, "{seconds}");
        }
    }
}
