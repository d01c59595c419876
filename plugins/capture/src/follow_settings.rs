//! [`FollowSettingsPlugin`]: the Output Settings applied as they change (the studio's
//! dialog). When the [`OutputSettings`] resource changes, what it asks of each output is
//! worked out again through [`crate::outputs`] and set where it differs (`set_if_neq`);
//! each output is started, restarted or stopped only when its own part changed, so a
//! format box checked for take exports never restarts the output server:
//!
//! - the output server (and VMC): [`ServedStream`], restarted before the frames are
//!   read (one that cannot start is a [`StreamNotice::CannotStart`]);
//! - serial-port triggered recording: [`ArmedTrigger`], set up anew (a triggered take
//!   still recording is stopped first, so that it closes complete) or removed;
//! - what each triggered take gets written: [`AfterTakeExport`];
//! - the remote trigger's sources: [`FollowedRemoteSources`], where the command line
//!   did not choose them.

use crate::outputs::{after_trigger_export, stream_options, trigger_options};
use crate::outputs::{StreamOptions, TriggerOptions};
use crate::triggered_export::AfterTakeExport;
use bevy::prelude::*;
use settings::OutputSettings;
use shapewrap::{BodyModel, BodyPart};
use stream::{OutputStream, StreamNotice, VmcOutput};
use takes::remote::{AllowedSources, SourceFilter};
use takes::{RemoteTakes, SerialTrigger, TakeCommand, TakeNotice, Takes};

/// Follows the [`OutputSettings`] resource. The output server needs a
/// [`StreamedSuit`]; the remote trigger follows only with [`FollowedRemoteSources`].
pub struct FollowSettingsPlugin;

impl Plugin for FollowSettingsPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<OutputSettings>()
            .init_resource::<ServedStream>()
            .init_resource::<ArmedTrigger>()
            .init_resource::<AfterTakeExport>()
            .add_message::<TakeCommand>()
            .add_message::<TakeNotice>()
            .add_message::<StreamNotice>()
            .add_systems(
                PreUpdate,
                (
                    wanted_outputs.run_if(resource_changed::<OutputSettings>),
                    restart_output_server.run_if(resource_changed::<ServedStream>),
                )
                    .chain()
                    .before(shapewrap::SuitSystems::Receive),
            )
            .add_systems(
                Update,
                (
                    rearm_trigger.run_if(resource_changed::<ArmedTrigger>),
                    follow_remote_sources
                        .run_if(resource_exists_and_changed::<FollowedRemoteSources>),
                ),
            );
    }
}

/// The suit the stream's lines are for.
#[derive(Resource, Clone)]
pub struct StreamedSuit {
    pub parts: Vec<BodyPart>,
    pub rate_hz: f64,
}

/// The output server the settings ask for (none: off).
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct ServedStream(pub Option<StreamOptions>);

/// The serial-port trigger the settings ask for (none: off).
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct ArmedTrigger(pub Option<TriggerOptions>);

/// The remote trigger's sources as the settings name them (none: the default for its
/// bind address). Present only where they are followed: the command line's
/// `--remote-trigger-from` stands instead.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct FollowedRemoteSources(pub Option<AllowedSources>);

/// The outputs `settings` ask for, followed as they change, for a suit of `parts` at
/// `rate_hz`: the settings and the suit inserted, for the [`FollowSettingsPlugin`] to
/// start each output from in the first update.
pub fn follow_outputs(app: &mut App, settings: OutputSettings, parts: &[BodyPart], rate_hz: f64) {
    app.insert_resource(settings).insert_resource(StreamedSuit {
        parts: parts.to_vec(),
        rate_hz,
    });
}

/// Each output's part of the changed settings, set where it differs.
fn wanted_outputs(
    settings: Res<OutputSettings>,
    mut served: ResMut<ServedStream>,
    mut trigger: ResMut<ArmedTrigger>,
    mut export: ResMut<AfterTakeExport>,
    remote: Option<ResMut<FollowedRemoteSources>>,
) {
    served.set_if_neq(ServedStream(stream_options(&settings)));
    trigger.set_if_neq(ArmedTrigger(trigger_options(&settings)));
    export.set_if_neq(AfterTakeExport(after_trigger_export(&settings)));
    if let Some(mut remote) = remote {
        remote.set_if_neq(FollowedRemoteSources(settings.remote_trigger_from));
    }
}

/// The output server (and VMC) the settings ask for, started anew; one that cannot
/// start is told ([`StreamNotice::CannotStart`]) and the capture goes on without it.
fn restart_output_server(world: &mut World) {
    let Some(suit) = world.get_resource::<StreamedSuit>().cloned() else {
        return;
    };
    // the old server goes first (its threads joined), so the new one can bind its address
    drop(world.remove_resource::<OutputStream>());
    drop(world.remove_resource::<VmcOutput>());
    let Some(options) = world.resource::<ServedStream>().0.clone() else {
        return;
    };
    let started = world.resource_scope(|world, model: Mut<BodyModel>| {
        options.start_in(world, &model, &suit.parts, suit.rate_hz)
    });
    if let Err(e) = started {
        world.write_message(StreamNotice::CannotStart {
            why: format!("{e:#}"),
        });
    }
}

/// "Serial Port Triggered" applied: the trigger (its port's reader thread and state
/// machine) is set up anew, or removed.
fn rearm_trigger(
    wanted: Res<ArmedTrigger>,
    trigger: Option<Res<SerialTrigger>>,
    takes: Res<Takes>,
    mut commands: Commands,
    mut take_commands: MessageWriter<TakeCommand>,
    mut notices: MessageWriter<TakeNotice>,
) {
    if trigger.is_some_and(|t| t.machine.is_recording()) && takes.is_recording() {
        take_commands.write(TakeCommand::Stop);
    }
    commands.remove_resource::<SerialTrigger>();
    let Some(options) = &wanted.0 else {
        return;
    };
    match options.start() {
        Ok(trigger) => {
            notices.write(TakeNotice::Triggered {
                base: options.settings.base.clone(),
                port: options.port.clone(),
            });
            commands.insert_resource(trigger);
        }
        Err(e) => {
            notices.write(TakeNotice::CannotTrigger(e));
        }
    }
}

/// The remote trigger takes packets from the sources the settings name, or the
/// default for its bind address (the interfaces read only when the field changes).
fn follow_remote_sources(
    followed: Res<FollowedRemoteSources>,
    remote: Option<Res<RemoteTakes>>,
    mut notices: MessageWriter<TakeNotice>,
) {
    let Some(remote) = remote else {
        return;
    };
    let trigger = &remote.trigger;
    let wanted = followed.0.map_or_else(
        || SourceFilter::default_for(trigger.address()),
        SourceFilter::from,
    );
    if trigger.allowed() != wanted {
        notices.write(TakeNotice::RemoteSources {
            allowed: wanted.clone(),
        });
        trigger.set_allowed(wanted);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shapewrap::ShapeWrapPlugin;
    use takes::TakesPlugin;

    fn following(settings: OutputSettings) -> App {
        let mut app = App::new();
        app.insert_resource(settings).add_plugins((
            ShapeWrapPlugin,
            TakesPlugin,
            FollowSettingsPlugin,
        ));
        app
    }

    #[test]
    fn the_remote_trigger_follows_the_settings_field() {
        let trigger =
            takes::remote::RemoteTrigger::start("127.0.0.1:0".parse().unwrap(), None).unwrap();
        let default = SourceFilter::default_for(trigger.address());
        let mut app = following(OutputSettings::default());
        app.insert_resource(RemoteTakes::new(trigger, "takes".into()))
            .init_resource::<FollowedRemoteSources>();
        app.update();
        let allowed = |app: &App| app.world().resource::<RemoteTakes>().trigger.allowed();
        assert_eq!(allowed(&app), default);
        let one: AllowedSources = "127.0.0.1".parse().unwrap();
        app.world_mut()
            .resource_mut::<OutputSettings>()
            .remote_trigger_from = Some(one);
        app.update();
        assert_eq!(allowed(&app), SourceFilter::from(one));
        let notices: Vec<TakeNotice> = app
            .world_mut()
            .resource_mut::<Messages<TakeNotice>>()
            .drain()
            .collect();
        assert!(
            notices.contains(&TakeNotice::RemoteSources {
                allowed: SourceFilter::from(one)
            }),
            "{notices:?}"
        );
        // emptied: the default for the bind address again
        app.world_mut()
            .resource_mut::<OutputSettings>()
            .remote_trigger_from = None;
        app.update();
        assert_eq!(allowed(&app), default);
    }

    #[test]
    fn only_a_change_to_its_own_part_restarts_an_output() {
        let dir = shapewrap::sim::device::private_temp_dir("follow-").unwrap();
        let mut settings = OutputSettings {
            serial_port_triggered: true,
            ..OutputSettings::default()
        };
        settings.trigger.base = dir.path().join("take");
        let mut app = following(settings);
        app.update();
        assert!(app.world().contains_resource::<SerialTrigger>());
        let armed_at = app.world().resource_ref::<SerialTrigger>().added();
        // a take-export box: the trigger is not set up anew, what takes get is
        app.world_mut()
            .resource_mut::<OutputSettings>()
            .trigger
            .save_cartesian = true;
        app.update();
        assert_eq!(
            app.world().resource_ref::<SerialTrigger>().added(),
            armed_at
        );
        assert_eq!(
            app.world().resource::<AfterTakeExport>().0.formats,
            [export::Format::Gpo]
        );
        // its own part: set up anew, then off
        app.world_mut()
            .resource_mut::<OutputSettings>()
            .trigger
            .append = true;
        app.update();
        assert_ne!(
            app.world().resource_ref::<SerialTrigger>().added(),
            armed_at
        );
        app.world_mut()
            .resource_mut::<OutputSettings>()
            .serial_port_triggered = false;
        app.update();
        assert!(!app.world().contains_resource::<SerialTrigger>());
    }
}
