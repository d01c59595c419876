//! The serial trigger's systems: the trigger port's breaks and the tapes' trigger bit,
//! through the state machine, turned into [`TakeCommand`]s.

use super::line::{TriggerEvent, TriggerLine};
use super::machine::{TriggerAction, TriggeredTakes};
use crate::messages::TakeCommand;
use crate::notice::TakeNotice;
use crate::state::Takes;
use bevy_ecs::prelude::*;
use shapewrap::TapeReadings;
use std::time::Instant;

/// Triggered recording: the trigger port's breaks and the state machine. Triggers count
/// only while `armed` (a session arms it once homing is captured).
#[derive(Resource)]
pub struct SerialTrigger {
    pub line: Option<TriggerLine>,
    pub machine: TriggeredTakes,
    pub armed: bool,
}

fn trigger_command(
    action: TriggerAction,
    commands: &mut MessageWriter<TakeCommand>,
    notices: &mut MessageWriter<TakeNotice>,
) {
    commands.write(match action {
        TriggerAction::Start(dir) if dir.join(crate::take::META_FILE).exists() => {
            TakeCommand::AppendTo(dir)
        }
        TriggerAction::Start(dir) => TakeCommand::StartRecording(dir),
        TriggerAction::Stop => TakeCommand::Stop,
        TriggerAction::Refused(why) => {
            notices.write(TakeNotice::TriggerRefused(why));
            return;
        }
    });
}

pub(crate) fn serial_trigger(
    trigger: Option<ResMut<SerialTrigger>>,
    mut commands: MessageWriter<TakeCommand>,
    mut notices: MessageWriter<TakeNotice>,
) {
    let Some(mut trigger) = trigger else {
        return;
    };
    let trigger = &mut *trigger;
    let Some(line) = &trigger.line else {
        return;
    };
    let now = Instant::now();
    for event in line.events().try_iter() {
        match event {
            TriggerEvent::Pulse if !trigger.armed => {
                notices.write(TakeNotice::TriggerIgnoredNotArmed);
            }
            TriggerEvent::Pulse => {
                if let Some(action) = trigger.machine.pulse(now) {
                    trigger_command(action, &mut commands, &mut notices);
                }
            }
            TriggerEvent::Connected(path) => {
                notices.write(TakeNotice::TriggerPortOpen { path });
            }
            TriggerEvent::Problem(problem) => {
                notices.write(TakeNotice::TriggerPort(problem));
            }
        }
    }
}

/// The tapes' trigger bits and the stop rules, over the frames just taken in.
pub(crate) fn trigger_frames(
    trigger: Option<ResMut<SerialTrigger>>,
    takes: Res<Takes>,
    readings: Res<TapeReadings>,
    mut commands: MessageWriter<TakeCommand>,
    mut notices: MessageWriter<TakeNotice>,
) {
    let Some(mut trigger) = trigger.filter(|t| t.armed) else {
        return;
    };
    if trigger.machine.is_recording() && !takes.is_recording() {
        // stopped by the user, or it could not start
        trigger.machine.stopped();
    }
    for action in trigger.machine.frames(&readings.received, Instant::now()) {
        trigger_command(action, &mut commands, &mut notices);
    }
}
