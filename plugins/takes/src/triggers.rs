//! The triggers' systems: the trigger port's breaks, the tapes' trigger bit and an
//! optical system's capture packets, turned into [`TakeCommand`]s.

use crate::plugin::{TakeCommand, TakeNotice, Takes};
use crate::remote::{take_folder_name, RemoteCapture, RemoteTrigger};
use crate::trigger::{TriggerAction, TriggerEvent, TriggerLine, TriggeredTakes};
use bevy_ecs::prelude::*;
use shapewrap::TapeReadings;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// Refused packets are told of at most this often (a flood must not flood the notices).
const TELL_REFUSED_EVERY: Duration = Duration::from_secs(1);

/// Takes started and stopped by an optical system's `CaptureStart` / `CaptureStop`
/// packets, recorded into `dir/<Name>`.
#[derive(Resource)]
pub struct RemoteTakes {
    pub trigger: RemoteTrigger,
    pub dir: PathBuf,
    /// A start waiting out its packet's delay.
    pending: Option<(Instant, PathBuf)>,
    /// Refused packets last told of, and when.
    refused_told: (u64, Option<Instant>),
}

impl RemoteTakes {
    pub fn new(trigger: RemoteTrigger, dir: PathBuf) -> Self {
        RemoteTakes {
            trigger,
            dir,
            pending: None,
            refused_told: (0, None),
        }
    }

    /// Packets refused for their source so far.
    pub fn refused(&self) -> u64 {
        self.trigger.counters().refused.load(Ordering::Relaxed)
    }
}

pub(crate) fn remote_trigger(
    remote: Option<ResMut<RemoteTakes>>,
    takes: Res<Takes>,
    mut commands: MessageWriter<TakeCommand>,
    mut notices: MessageWriter<TakeNotice>,
) {
    let Some(mut remote) = remote else {
        return;
    };
    let now = Instant::now();
    let refused = remote.refused();
    let (told, told_at) = remote.refused_told;
    if refused > told && told_at.is_none_or(|at| now.duration_since(at) >= TELL_REFUSED_EVERY) {
        let last = remote
            .trigger
            .last_refused()
            .map_or(String::new(), |ip| format!(", the last from {ip}"));
        notices.write(TakeNotice(format!(
            "remote trigger: {refused} packets refused from sources outside {}{last}; \
             name the optical system's address or network in Output Settings › \
             \"Remote trigger accepted from\" (or --remote-trigger-from ADDR[/PREFIX])",
            remote.trigger.allowed()
        )));
        remote.refused_told = (refused, Some(now));
    }
    let events: Vec<RemoteCapture> = remote.trigger.events().try_iter().collect();
    for event in events {
        match event {
            RemoteCapture::Start { name, delay, .. } => match take_folder_name(&name) {
                Some(folder) => remote.pending = Some((now + delay, remote.dir.join(folder))),
                None => {
                    notices.write(TakeNotice(format!(
                        "remote CaptureStart refused: `{name}` is not a take name"
                    )));
                }
            },
            RemoteCapture::Stop { .. } => {
                remote.pending = None;
                if takes.is_recording() {
                    commands.write(TakeCommand::Stop);
                }
            }
        }
    }
    if remote.pending.as_ref().is_some_and(|(at, _)| now >= *at) {
        let (_, dir) = remote.pending.take().expect("checked above");
        if takes.is_recording() {
            commands.write(TakeCommand::Stop);
        }
        commands.write(TakeCommand::StartRecording(dir));
    }
}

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
            notices.write(TakeNotice(format!("trigger refused: {why}")));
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
                notices.write(TakeNotice("trigger ignored: not armed yet (homing)".into()));
            }
            TriggerEvent::Pulse => {
                if let Some(action) = trigger.machine.pulse(now) {
                    trigger_command(action, &mut commands, &mut notices);
                }
            }
            TriggerEvent::Connected(path) => {
                notices.write(TakeNotice(format!("trigger port {} open", path.display())));
            }
            TriggerEvent::Disconnected(problem) | TriggerEvent::Noise(problem) => {
                notices.write(TakeNotice(problem));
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
