//! The remote trigger's system: an optical system's capture packets turned into
//! [`TakeCommand`]s, the refused ones told of now and then.

use super::listener::RemoteTrigger;
use super::packet::{take_folder_name, RemoteCapture};
use crate::messages::TakeCommand;
use crate::notice::TakeNotice;
use crate::state::Takes;
use bevy_ecs::prelude::*;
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
        notices.write(TakeNotice::RemoteRefused {
            refused,
            allowed: remote.trigger.allowed(),
            last: remote.trigger.last_refused(),
        });
        remote.refused_told = (refused, Some(now));
    }
    let events: Vec<RemoteCapture> = remote.trigger.events().try_iter().collect();
    for event in events {
        match event {
            RemoteCapture::Start { name, delay, .. } => match take_folder_name(&name) {
                Some(folder) => remote.pending = Some((now + delay, remote.dir.join(folder))),
                None => {
                    notices.write(TakeNotice::RemoteNotATakeName { name });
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
