//! The link between the capture and the studio window. The capture (the headless live
//! app: readers, solve, recording, output server) runs on a thread of its own at the
//! suit's rate, so that a slow frame on screen never delays or drops a sample; the window
//! shows the latest [`CaptureView`] it publishes and sends it [`StudioCommand`]s.

use bevy::prelude::*;
use capture::inspect::{InspectPlugin, JointInspector, JointSample};
use capture::session::Session;
use capture::status::stream_status;
use console::panels::{CalibrationPhase, PlaybackView, TransportView};
use crossbeam_channel::{Receiver, Sender};
use settings::OutputSettings;
use shapewrap::{
    BodyModel, BodyPart, BodyPose, Joint, SuitCommand, SuitInput, SuitNotice, TapeStatuses,
};
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use stream::{OutputStream, StreamNotice};
use takes::{TakeCommand, TakeNotice, Takes};

/// What the studio asks of the capture.
#[derive(Clone, Debug)]
pub enum StudioCommand {
    /// The Output Settings changed: the output server follows them.
    Settings(Box<OutputSettings>),
    Take(TakeCommand),
    Suit(SuitCommand),
    /// Count down, then capture homing.
    HomeIn(Duration),
    /// Inspect this joint (or none): the capture records it at the suit's rate.
    Inspect(Option<Joint>),
    Quit,
}

/// What the capture publishes for the studio.
#[derive(Clone, Debug, Default)]
pub struct CaptureView {
    /// The latest pose, for the characters.
    pub pose: BodyPose,
    /// What the panels show.
    pub status: CaptureStatus,
    /// The inspected joint's samples not yet taken by the studio, oldest first.
    pub inspected: Vec<(Joint, JointSample)>,
}

/// The capture's state as the panels show it.
#[derive(Clone, Debug, Default)]
pub struct CaptureStatus {
    pub parts: Vec<BodyPart>,
    pub statuses: TapeStatuses,
    pub phase: CalibrationPhase,
    pub transport: TransportView,
    /// The latest notices, oldest first.
    pub notices: VecDeque<String>,
    /// The output server's clients and counters, while it runs.
    pub stream: Option<String>,
}

/// Notices kept for the studio.
const NOTICES: usize = 8;
/// How often the panels' state is published: often enough for any screen, while the
/// capture updates at every tape's frame (some 800 times a second).
const STATUS_EVERY: Duration = Duration::from_millis(10);
/// Inspected samples kept for the studio between its frames (10 s at 100 Hz).
const INSPECTED: usize = 1000;

/// The capture's end of the link.
#[derive(Resource, Clone)]
pub struct CaptureLink {
    pub view: Arc<Mutex<CaptureView>>,
    pub commands: Receiver<StudioCommand>,
}

/// Added to the capture app: takes the studio's commands in before the update, and
/// publishes the view after it.
pub struct CaptureLinkPlugin(pub CaptureLink);

impl Plugin for CaptureLinkPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(self.0.clone())
            .add_plugins(InspectPlugin)
            .add_systems(First, carry_out_studio_commands)
            .add_systems(Last, publish_view);
    }
}

#[allow(clippy::too_many_arguments)]
fn carry_out_studio_commands(
    link: Res<CaptureLink>,
    mut settings: Option<ResMut<OutputSettings>>,
    mut session: ResMut<Session>,
    mut takes: MessageWriter<TakeCommand>,
    recording: Res<Takes>,
    mut suit: MessageWriter<SuitCommand>,
    mut inspector: ResMut<JointInspector>,
    mut exit: MessageWriter<AppExit>,
) {
    for command in link.commands.try_iter() {
        match command {
            StudioCommand::Settings(new) => {
                // changed only if it differs: what follows the settings runs on a change
                if let Some(settings) = settings.as_mut() {
                    settings.set_if_neq(*new);
                }
            }
            StudioCommand::Take(command) => {
                // stopped, the take just recorded is opened (the manual: "a raw data
                // file will be open if one has been recorded"), so that the other
                // transport buttons work at once
                let recorded = match (&command, &recording.recorder) {
                    (TakeCommand::Stop, Some(recorder)) => Some(recorder.dir().to_path_buf()),
                    _ => None,
                };
                // and record works with a take open, as after the manual's stop: the
                // take is closed first
                let recording_over_a_take = matches!(command, TakeCommand::StartRecording(_))
                    && recording.recorder.is_none()
                    && recording.player.is_some();
                if recording_over_a_take {
                    takes.write(TakeCommand::Close);
                }
                takes.write(command);
                if let Some(take) = recorded {
                    takes.write(TakeCommand::Open(take));
                }
            }
            StudioCommand::Suit(command) => {
                suit.write(command);
            }
            StudioCommand::HomeIn(wait) => {
                *session = Session::CountingDown {
                    until: Instant::now() + wait,
                    last_said: u64::MAX,
                };
            }
            StudioCommand::Inspect(joint) => inspector.select(joint),
            StudioCommand::Quit => {
                exit.write(AppExit::Success);
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn publish_view(
    link: Res<CaptureLink>,
    pose: Res<BodyPose>,
    input: Res<SuitInput>,
    statuses: Res<TapeStatuses>,
    session: Res<Session>,
    model: Res<BodyModel>,
    takes: Res<Takes>,
    stream: Option<Res<OutputStream>>,
    inspector: Res<JointInspector>,
    mut published: Local<Option<(Joint, f32)>>,
    mut open_take: Local<Option<PathBuf>>,
    mut status_at: Local<Option<Instant>>,
    mut suit_notices: MessageReader<SuitNotice>,
    mut take_notices: MessageReader<TakeNotice>,
    mut stream_notices: MessageReader<StreamNotice>,
) {
    let Ok(mut view) = link.view.lock() else {
        return;
    };
    if view.pose.sequence != pose.sequence {
        view.pose.clone_from(&pose);
    }
    let notices = suit_notices
        .read()
        .map(|n| n.to_string())
        .chain(take_notices.read().map(|n| n.to_string()))
        .chain(stream_notices.read().map(|n| n.to_string()));
    let shown = &mut view.status;
    for notice in notices {
        if shown.notices.len() == NOTICES {
            shown.notices.pop_front();
        }
        shown.notices.push_back(notice);
    }
    // a closed take's notices (opened, damaged records, …) go with it
    let now_open = takes.player.as_ref().map(|p| p.take().dir.clone());
    if *open_take != now_open {
        if let Some(closed) = open_take.take() {
            let name = closed.display().to_string();
            shown.notices.retain(|n| !mentions(n, &name));
        }
        *open_take = now_open;
    }
    let now = Instant::now();
    if status_at.is_none_or(|at| now - at >= STATUS_EVERY) {
        *status_at = Some(now);
        publish_status(
            shown,
            &input,
            &statuses,
            &session,
            &takes,
            stream.as_deref(),
            now,
        );
        if model.homing_stale() && shown.phase == CalibrationPhase::Live {
            // homed with flat offsets that have changed since
            shown.phase = CalibrationPhase::HomingStale;
        }
    }
    if let Some(joint) = inspector.joint() {
        let after = match *published {
            Some((j, t)) if j == joint => t,
            _ => f32::MIN,
        };
        let new: Vec<_> = inspector.since(after).map(|s| (joint, *s)).collect();
        if let Some((_, last)) = new.last() {
            *published = Some((joint, last.time_s));
        }
        view.inspected.extend(new);
        let over = view.inspected.len().saturating_sub(INSPECTED);
        view.inspected.drain(..over);
    }
}

/// Whether `notice` names the folder `name` (not just one whose name starts so:
/// `take-1` is not `take-10`).
fn mentions(notice: &str, name: &str) -> bool {
    notice.match_indices(name).any(|(at, _)| {
        notice[at + name.len()..]
            .chars()
            .next()
            .is_none_or(|c| !(c.is_alphanumeric() || c == '-' || c == '_' || c == '.'))
    })
}

/// The panels' state, from the capture's resources.
fn publish_status(
    shown: &mut CaptureStatus,
    input: &SuitInput,
    statuses: &TapeStatuses,
    session: &Session,
    takes: &Takes,
    stream: Option<&OutputStream>,
    now: Instant,
) {
    if shown.parts.is_empty() {
        shown.parts = input.0.ports().iter().map(|p| p.part).collect();
    }
    shown.statuses.clone_from(statuses);
    shown.phase = match session {
        Session::WaitingForTapes => CalibrationPhase::WaitingForTapes,
        Session::CapturingFlat { .. } => CalibrationPhase::CapturingFlat,
        Session::HoldingHoming { .. } => CalibrationPhase::HoldingHoming,
        Session::CountingDown { until, .. } => CalibrationPhase::CountingDown {
            seconds_left: until.saturating_duration_since(now).as_secs() + 1,
        },
        Session::Live => CalibrationPhase::Live,
    };
    shown.transport = TransportView {
        recording: takes.recorder.as_ref().map(|r| r.dir().to_path_buf()),
        playing: takes.player.as_ref().map(|p| PlaybackView {
            take: p.take().dir.clone(),
            position: p.position(),
            frames: p.len(),
            time: p.frame_time(p.position().unwrap_or(0)),
            duration: p.duration(),
            playing: matches!(p.transport(), takes::player::Transport::Playing { .. }),
        }),
    };
    shown.stream = stream.map(|s| stream_status(&s.server));
}

/// The studio's end of the link.
#[derive(Resource)]
pub struct StudioLink {
    pub view: Arc<Mutex<CaptureView>>,
    pub commands: Sender<StudioCommand>,
    /// Set when the capture has stopped.
    pub stopped: Arc<AtomicBool>,
}

impl StudioLink {
    pub fn send(&self, command: StudioCommand) {
        // a capture that has stopped is told by `stopped`
        let _ = self.commands.send(command);
    }
}
