//! The link between the capture and the studio window. The capture (the headless live
//! app: readers, solve, recording, output server) runs on a thread of its own at the
//! suit's rate, so that a slow frame on screen never delays or drops a sample; the window
//! shows the latest [`CaptureView`] it publishes and sends it [`StudioCommand`]s.

use bevy::prelude::*;
use bevy::time::common_conditions::on_real_timer;
use capture::inspect::{InspectPlugin, JointInspector, JointSample};
use capture::session::Session;
use capture::status::stream_status;
use capture::triggered_export::TakeExportNotice;
use console::panels::{CalibrationPhase, PlaybackView, TransportView};
use crossbeam_channel::{Receiver, Sender};
use export::{ExportNotice, ExportSystems};
use settings::OutputSettings;
use shapewrap::{
    BodyModel, BodyPart, BodyPose, Joint, SuitCommand, SuitInput, SuitNotice, TapeStatuses,
};
use std::collections::VecDeque;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use stream::{OutputStream, StreamNotice};
use takes::{RecordProblem, TakeCommand, TakeNotice, Takes};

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
#[derive(Clone, Debug)]
pub struct CaptureView {
    /// The latest pose, for the characters.
    pub pose: BodyPose,
    /// What the panels show.
    pub status: CaptureStatus,
    /// The inspected joint's samples not yet taken by the studio, oldest first.
    pub inspected: Vec<(Joint, JointSample)>,
}

impl CaptureView {
    /// A view of `pose` (the capture's model's homing pose) until the capture publishes.
    pub fn new(pose: BodyPose) -> Self {
        CaptureView {
            pose,
            status: CaptureStatus::default(),
            inspected: Vec::new(),
        }
    }
}

/// The capture's state as the panels show it.
#[derive(Clone, Debug, Default)]
pub struct CaptureStatus {
    pub parts: Vec<BodyPart>,
    pub statuses: TapeStatuses,
    pub phase: CalibrationPhase,
    pub transport: TransportView,
    /// The latest notices, oldest first.
    pub notices: VecDeque<StudioNotice>,
    /// The output server's clients and counters, while it runs.
    pub stream: Option<String>,
}

/// A notice from the capture, kept as the data it came as: the panel shows its
/// `Display` (the line the command line prints), and a closed take's notices are found
/// by the take they name.
#[derive(Clone, Debug, PartialEq)]
pub enum StudioNotice {
    Suit(SuitNotice),
    Take(TakeNotice),
    Stream(StreamNotice),
    /// Joint-data files completed (or failed).
    Export(ExportNotice),
    /// A closed take's joint data written (or not).
    TakeExport(TakeExportNotice),
}

impl StudioNotice {
    /// The take folder this notice is about, if it is about one: it goes from the list
    /// when that take is closed.
    pub fn take_dir(&self) -> Option<&Path> {
        match self {
            StudioNotice::Take(
                TakeNotice::Recording { dir }
                | TakeNotice::Appending { dir }
                | TakeNotice::CannotRecord { dir, .. }
                | TakeNotice::Opened { dir, .. }
                | TakeNotice::CannotOpen { dir, .. }
                | TakeNotice::Finished { dir, .. }
                | TakeNotice::Recorder(RecordProblem::OutOfTicks { dir, .. }),
            ) => Some(dir),
            StudioNotice::TakeExport(
                TakeExportNotice::Exported { take, .. } | TakeExportNotice::Failed { take, .. },
            ) => Some(take),
            _ => None,
        }
    }
}

impl fmt::Display for StudioNotice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StudioNotice::Suit(notice) => notice.fmt(f),
            StudioNotice::Take(notice) => notice.fmt(f),
            StudioNotice::Stream(notice) => notice.fmt(f),
            StudioNotice::Export(notice) => notice.fmt(f),
            StudioNotice::TakeExport(notice) => notice.fmt(f),
        }
    }
}

/// The take open for playback, as the takes' notices tell it.
#[derive(Default)]
struct OpenTake(Option<PathBuf>);

impl OpenTake {
    /// Follows `notice`; returns the take it closed, if any (closed, or replaced by
    /// another one opened).
    fn follow(&mut self, notice: &TakeNotice) -> Option<PathBuf> {
        match notice {
            TakeNotice::Opened { dir, .. } => self.0.replace(dir.clone()).filter(|was| was != dir),
            TakeNotice::Closed => self.0.take(),
            _ => None,
        }
    }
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
            .add_systems(
                Last,
                (
                    // the joint-data files' notices come as they are completed
                    publish_view.after(ExportSystems::Finish),
                    publish_status.run_if(on_real_timer(STATUS_EVERY)),
                ),
            );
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

#[allow(clippy::too_many_arguments)] // a system: each is a resource or message it reads
fn publish_view(
    link: Res<CaptureLink>,
    pose: Res<BodyPose>,
    inspector: Res<JointInspector>,
    mut published: Local<Option<(Joint, f32)>>,
    mut open_take: Local<OpenTake>,
    mut suit_notices: MessageReader<SuitNotice>,
    mut take_notices: MessageReader<TakeNotice>,
    mut stream_notices: MessageReader<StreamNotice>,
    mut export_notices: MessageReader<ExportNotice>,
    mut take_exports: MessageReader<TakeExportNotice>,
) {
    let Ok(mut view) = link.view.lock() else {
        return;
    };
    if view.pose.sequence != pose.sequence {
        view.pose.clone_from(&pose);
    }
    let mut closed = Vec::new();
    let take_notices = take_notices.read().inspect(|notice| {
        closed.extend(open_take.follow(notice));
    });
    let notices = suit_notices
        .read()
        .cloned()
        .map(StudioNotice::Suit)
        .chain(take_notices.cloned().map(StudioNotice::Take))
        .chain(stream_notices.read().cloned().map(StudioNotice::Stream))
        .chain(export_notices.read().cloned().map(StudioNotice::Export))
        .chain(take_exports.read().cloned().map(StudioNotice::TakeExport));
    let shown = &mut view.status.notices;
    for notice in notices {
        if shown.len() == NOTICES {
            shown.pop_front();
        }
        shown.push_back(notice);
    }
    // a closed take's notices (opened, damaged records, …) go with it
    if !closed.is_empty() {
        shown.retain(|notice| {
            notice
                .take_dir()
                .is_none_or(|dir| !closed.iter().any(|take| take == dir))
        });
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

/// The panels' state, from the capture's resources (every [`STATUS_EVERY`]).
fn publish_status(
    link: Res<CaptureLink>,
    input: Res<SuitInput>,
    statuses: Res<TapeStatuses>,
    session: Res<Session>,
    model: Res<BodyModel>,
    takes: Res<Takes>,
    stream: Option<Res<OutputStream>>,
) {
    let Ok(mut view) = link.view.lock() else {
        return;
    };
    let shown = &mut view.status;
    if shown.parts.is_empty() {
        shown.parts = input.0.ports().iter().map(|p| p.part).collect();
    }
    shown.statuses.clone_from(&statuses);
    shown.phase = match *session {
        Session::WaitingForTapes => CalibrationPhase::WaitingForTapes,
        Session::CapturingFlat { .. } => CalibrationPhase::CapturingFlat,
        Session::HoldingHoming { .. } => CalibrationPhase::HoldingHoming,
        Session::CountingDown { until, .. } => CalibrationPhase::CountingDown {
            seconds_left: until.saturating_duration_since(Instant::now()).as_secs() + 1,
        },
        // homed with flat offsets that have changed since
        Session::Live if model.homing_stale() => CalibrationPhase::HomingStale,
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

#[cfg(test)]
mod tests {
    use super::*;

    fn opened(dir: &str) -> TakeNotice {
        TakeNotice::Opened {
            name: dir.into(),
            dir: dir.into(),
            frames: 10,
            tapes: 8,
            cut_short: Vec::new(),
            damaged: None,
        }
    }

    /// The panel shows the line the command line prints.
    #[test]
    fn a_notice_reads_as_the_capture_prints_it() {
        let lines = [
            (
                StudioNotice::Take(TakeNotice::Closed),
                "take closed: the live tapes again",
            ),
            (
                StudioNotice::Suit(SuitNotice::HomingCleared),
                "homing cleared",
            ),
            (
                StudioNotice::Stream(StreamNotice::PortUnreachable {
                    target: "127.0.0.1:9000".parse().unwrap(),
                }),
                "output server: dropped 127.0.0.1:9000: port unreachable",
            ),
            (
                StudioNotice::Export(ExportNotice::Failed(export::ExportFailure {
                    path: "a.bvh".into(),
                    stage: export::ExportStage::Create,
                    why: "Permission denied".into(),
                })),
                "cannot create a.bvh: Permission denied",
            ),
            (
                StudioNotice::TakeExport(TakeExportNotice::Exported {
                    take: "takes/shot1".into(),
                    samples: 12,
                }),
                "joint data of takes/shot1: 12 samples",
            ),
        ];
        for (notice, line) in lines {
            assert_eq!(notice.to_string(), line);
        }
    }

    /// A notice is about the take it names, and not about one whose name only starts
    /// so (`take-1` is not `take-10`).
    #[test]
    fn a_notice_names_its_take() {
        let take = Path::new("takes/take-1");
        let recording = StudioNotice::Take(TakeNotice::Recording {
            dir: "takes/take-1".into(),
        });
        assert_eq!(recording.take_dir(), Some(take));
        let other = StudioNotice::Take(opened("takes/take-10"));
        assert_ne!(other.take_dir(), Some(take));
        let exported = StudioNotice::TakeExport(TakeExportNotice::Failed {
            take: take.into(),
            why: capture::triggered_export::TakeExportFailure::Other("disk full".into()),
        });
        assert_eq!(exported.take_dir(), Some(take));
        assert_eq!(StudioNotice::Take(TakeNotice::Closed).take_dir(), None);
        assert_eq!(
            StudioNotice::Suit(SuitNotice::HomingCleared).take_dir(),
            None
        );
    }

    /// A take is closed by the close, or by another take opened over it.
    #[test]
    fn the_open_take_follows_the_notices() {
        let mut open = OpenTake::default();
        assert_eq!(open.follow(&opened("a")), None);
        assert_eq!(open.follow(&opened("a")), None, "opened again: not closed");
        assert_eq!(open.follow(&opened("b")), Some("a".into()));
        assert_eq!(open.follow(&TakeNotice::CloseTheTakeFirst), None);
        assert_eq!(open.follow(&TakeNotice::Closed), Some("b".into()));
        assert_eq!(open.follow(&TakeNotice::Closed), None);
    }
}
