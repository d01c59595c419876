//! [`ShapeWrapPlugin`]: moves the suit's data through the ECS. The reader threads' frames
//! are drained into [`TapeReadings`] and [`TapeStatuses`], turned into angles with each
//! tape's calibration, and solved into the [`BodyPose`] resource, in that order, every
//! update. Calibration steps are asked for with [`SuitCommand`] messages and answered
//! with [`SuitNotice`] messages.

use crate::body::{BodyModel, BodyPose, TapeAngles};
use crate::calibration::{FlatCapture, RegionAngles, TapeCalibration};
use crate::protocol::{DecodeStats, Inputs};
use crate::reader::{ReaderEvent, ReceivedFrame, SuitReader};
use crate::skeleton::BodyPart;
use crate::subject::Subject;
use bevy_app::{App, Plugin, PreUpdate};
use bevy_ecs::prelude::*;
use std::path::PathBuf;
use std::time::{Duration, Instant};

const PARTS: usize = BodyPart::ALL.len();

/// The stages of the suit pipeline, in order.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SuitSystems {
    /// Frames from the reader threads into resources.
    Receive,
    /// Counts into angles; flat-offset and homing capture.
    Calibrate,
    /// Angles into the body pose.
    Solve,
}

/// The reader threads feeding the pipeline (absent: nothing arrives).
#[derive(Resource)]
pub struct SuitInput(pub SuitReader);

/// Events from a source other than the reader threads (a take being replayed), put here
/// before [`SuitSystems::Receive`], which takes them in exactly as the readers' own.
#[derive(Resource, Default)]
pub struct FedEvents(pub Vec<ReaderEvent>);

/// The raw counts of every tape at the last homing capture: what a take needs to
/// capture the same homing again.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct HomingCounts(pub Option<[Option<Vec<u16>>; PARTS]>);

/// Where calibration files are read from and saved to.
#[derive(Resource, Clone, Debug, Default)]
pub struct CalibrationDir(pub Option<PathBuf>);

/// What the user asks of the suit.
#[derive(Message, Clone, Debug, PartialEq)]
pub enum SuitCommand {
    /// Average this many frames of every connected tape, lying flat, into its flat
    /// offsets, and save its calibration file.
    CaptureFlat { frames: usize },
    /// The performer holds the homing pose: find every tape's mounting rotations.
    CaptureHoming,
    /// Forget homing.
    ClearHoming,
}

/// What the suit tells the user: a calibration step done, a file saved, a problem.
#[derive(Message, Clone, Debug, PartialEq)]
pub struct SuitNotice(pub String);

/// One tape's connection and counters.
#[derive(Clone, Debug, Default)]
pub struct TapeStatus {
    pub connected: bool,
    pub path: Option<PathBuf>,
    pub serial: Option<u16>,
    pub frames: u64,
    /// Frames lost to bad checksums or cut short, over every connection.
    pub dropped: u64,
    pub skipped_bytes: u64,
    /// Frames per second over the last second.
    pub rate_hz: f32,
    pub inputs: Inputs,
    /// Why the tape is not delivering (port gone, no calibration, …).
    pub problem: Option<String>,
    earlier_connections: DecodeStats,
    this_connection: DecodeStats,
    window: Option<(Instant, u64)>,
}

impl TapeStatus {
    fn decoded(&mut self, stats: DecodeStats) {
        self.this_connection = stats;
        self.dropped = self.earlier_connections.dropped_frames + stats.dropped_frames;
        self.skipped_bytes = self.earlier_connections.skipped_bytes + stats.skipped_bytes;
    }

    fn new_connection(&mut self) {
        let done = self.this_connection;
        self.earlier_connections.dropped_frames += done.dropped_frames;
        self.earlier_connections.skipped_bytes += done.skipped_bytes;
        self.this_connection = DecodeStats::default();
    }

    fn count_rate(&mut self, now: Instant) {
        match self.window {
            None => self.window = Some((now, self.frames)),
            Some((since, frames)) => {
                let elapsed = now.duration_since(since);
                if elapsed >= Duration::from_secs(1) {
                    self.rate_hz = (self.frames - frames) as f32 / elapsed.as_secs_f32();
                    self.window = Some((now, self.frames));
                }
            }
        }
    }
}

/// Every tape's status, by [`BodyPart::index`].
#[derive(Resource, Clone, Debug, Default)]
pub struct TapeStatuses(pub [TapeStatus; PARTS]);

impl TapeStatuses {
    pub fn get(&self, part: BodyPart) -> &TapeStatus {
        &self.0[part.index()]
    }

    pub fn connected(&self) -> usize {
        self.0.iter().filter(|s| s.connected).count()
    }
}

/// The latest frame and angles of every tape.
#[derive(Resource, Clone, Debug, Default)]
pub struct TapeReadings {
    pub latest: [Option<ReceivedFrame>; PARTS],
    /// Angles of the latest frame, when the tape is calibrated.
    pub angles: [Option<Vec<RegionAngles>>; PARTS],
    /// Which tapes delivered a frame this update.
    pub fresh: [bool; PARTS],
    /// Every frame taken in this update, in arrival order (`latest` keeps only the last
    /// of each tape; a raw recording needs them all).
    pub received: Vec<ReceivedFrame>,
}

impl TapeReadings {
    /// When the newest frame of this update arrived: the pipeline's data clock.
    pub fn newest_arrival(&self) -> Option<Instant> {
        self.received.iter().map(|f| f.received).max()
    }
}

/// The loaded calibration of each tape.
#[derive(Resource, Clone, Debug, Default)]
pub struct Calibrations(pub [Option<TapeCalibration>; PARTS]);

#[derive(Resource, Default)]
struct FlatCaptureState {
    remaining: [usize; PARTS],
    captures: [FlatCapture; PARTS],
}

/// The suit pipeline. Insert [`SuitInput`] to feed it, [`CalibrationDir`] to find
/// calibration files; a [`BodyModel`] of the default subject is used unless one is
/// inserted first.
pub struct ShapeWrapPlugin;

impl Plugin for ShapeWrapPlugin {
    fn build(&self, app: &mut App) {
        if !app.world().contains_resource::<BodyModel>() {
            app.insert_resource(BodyModel::new(Subject::default(), 5));
        }
        app.init_resource::<CalibrationDir>()
            .init_resource::<TapeStatuses>()
            .init_resource::<TapeReadings>()
            .init_resource::<Calibrations>()
            .init_resource::<FlatCaptureState>()
            .init_resource::<BodyPose>()
            .init_resource::<FedEvents>()
            .init_resource::<HomingCounts>()
            .add_message::<SuitCommand>()
            .add_message::<SuitNotice>()
            .configure_sets(
                PreUpdate,
                (
                    SuitSystems::Receive,
                    SuitSystems::Calibrate,
                    SuitSystems::Solve,
                )
                    .chain(),
            )
            .add_systems(PreUpdate, receive_frames.in_set(SuitSystems::Receive))
            .add_systems(
                PreUpdate,
                (apply_calibration, capture_flat, capture_homing)
                    .chain()
                    .in_set(SuitSystems::Calibrate),
            )
            .add_systems(PreUpdate, solve_pose.in_set(SuitSystems::Solve));
    }
}

/// Events held over to the next update: a tape's second frame in one update waits, so
/// that every frame is solved (and recorded in an update of its own), however late the
/// updates run.
#[derive(Default)]
struct HeldOver(std::collections::VecDeque<ReaderEvent>);

/// Held-over events beyond this are dropped, oldest first: the pipeline cannot keep up.
const MAX_HELD_OVER: usize = 4096;

fn receive_frames(
    input: Option<Res<SuitInput>>,
    mut fed: ResMut<FedEvents>,
    mut held: Local<HeldOver>,
    mut statuses: ResMut<TapeStatuses>,
    mut readings: ResMut<TapeReadings>,
    mut notices: MessageWriter<SuitNotice>,
) {
    readings.fresh = [false; PARTS];
    readings.received.clear();
    let now = Instant::now();
    let from_readers = input.iter().flat_map(|input| input.0.events().try_iter());
    // last update's held-over events first; this update's may be held over again
    let mut earlier = std::mem::take(&mut held.0);
    // once a tape has a frame this update, its later events wait, in order
    let mut waiting = [false; PARTS];
    for event in earlier.drain(..).chain(fed.0.drain(..)).chain(from_readers) {
        let part = match &event {
            ReaderEvent::Connected { part, .. } | ReaderEvent::Disconnected { part, .. } => *part,
            ReaderEvent::Frame(frame) => frame.part,
        };
        let i = part.index();
        if waiting[i] || (readings.fresh[i] && matches!(event, ReaderEvent::Frame(_))) {
            waiting[i] = true;
            if held.0.len() == MAX_HELD_OVER {
                held.0.pop_front();
            }
            held.0.push_back(event);
            continue;
        }
        match event {
            ReaderEvent::Connected { part, path } => {
                let status = &mut statuses.0[part.index()];
                status.new_connection();
                status.connected = true;
                status.problem = None;
                notices.write(SuitNotice(format!(
                    "{part}: connected on {}",
                    path.display()
                )));
                status.path = Some(path);
            }
            ReaderEvent::Disconnected { part, reason } => {
                let status = &mut statuses.0[part.index()];
                if status.connected {
                    notices.write(SuitNotice(format!("{part}: {reason}")));
                }
                status.connected = false;
                status.rate_hz = 0.0;
                status.window = None;
                status.problem = Some(reason);
                readings.angles[part.index()] = None;
            }
            ReaderEvent::Frame(frame) => {
                let status = &mut statuses.0[i];
                status.frames += 1;
                status.serial = Some(frame.frame.serial);
                status.inputs = frame.frame.inputs;
                status.decoded(frame.decode);
                readings.latest[i] = Some(frame);
                readings.fresh[i] = true;
                readings.received.push(frame);
            }
        }
    }
    if held.0.is_empty() {
        // keep the allocation for the next time something is held over
        held.0 = earlier;
    }
    for status in statuses.0.iter_mut().filter(|s| s.connected) {
        status.count_rate(now);
    }
}

fn apply_calibration(
    dir: Res<CalibrationDir>,
    mut calibrations: ResMut<Calibrations>,
    mut readings: ResMut<TapeReadings>,
    mut statuses: ResMut<TapeStatuses>,
) {
    for part in BodyPart::ALL {
        let i = part.index();
        if !readings.fresh[i] {
            continue;
        }
        let Some(received) = readings.latest[i] else {
            continue;
        };
        let serial = received.frame.serial;
        if calibrations.0[i].as_ref().map(|c| c.serial) != Some(serial) {
            calibrations.0[i] = None;
            let status = &mut statuses.0[i];
            match &dir.0 {
                None => {
                    status.problem = Some(format!("no calibration directory for tape {serial}"))
                }
                Some(dir) => match TapeCalibration::load_for(dir, serial) {
                    Ok(cal) => {
                        calibrations.0[i] = Some(cal);
                        status.problem = None;
                    }
                    Err(e) => status.problem = Some(e.to_string()),
                },
            }
        }
        let Some(cal) = &calibrations.0[i] else {
            readings.angles[i] = None;
            continue;
        };
        let mut angles = readings.angles[i].take().unwrap_or_default();
        match cal.angles_into(received.frame.counts(), &mut angles) {
            Ok(()) => readings.angles[i] = Some(angles),
            Err(e) => statuses.0[i].problem = Some(e.to_string()),
        }
    }
}

fn capture_flat(
    mut commands: MessageReader<SuitCommand>,
    mut state: ResMut<FlatCaptureState>,
    readings: Res<TapeReadings>,
    statuses: Res<TapeStatuses>,
    dir: Res<CalibrationDir>,
    mut calibrations: ResMut<Calibrations>,
    mut notices: MessageWriter<SuitNotice>,
) {
    for command in commands.read() {
        if let SuitCommand::CaptureFlat { frames } = command {
            for part in BodyPart::ALL {
                let i = part.index();
                if statuses.0[i].connected {
                    state.remaining[i] = (*frames).max(1);
                    state.captures[i] = FlatCapture::default();
                }
            }
        }
    }
    for part in BodyPart::ALL {
        let i = part.index();
        if state.remaining[i] == 0 || !readings.fresh[i] {
            continue;
        }
        let Some(received) = &readings.latest[i] else {
            continue;
        };
        state.captures[i].add(received.frame.counts());
        state.remaining[i] -= 1;
        if state.remaining[i] > 0 {
            continue;
        }
        let Some(cal) = calibrations.0[i].as_mut() else {
            notices.write(SuitNotice(format!(
                "{part}: flat offsets not stored: the tape has no calibration file"
            )));
            continue;
        };
        if !state.captures[i].apply_to(cal) {
            notices.write(SuitNotice(format!(
                "{part}: flat capture does not fit the calibration"
            )));
            continue;
        }
        let saved = match &dir.0 {
            Some(dir) => match cal.save(dir) {
                Ok(path) => format!(", saved to {}", path.display()),
                Err(e) => format!(", but {e}"),
            },
            None => String::new(),
        };
        notices.write(SuitNotice(format!(
            "{part}: flat offsets captured from {} frames{saved}",
            state.captures[i].frames()
        )));
    }
}

fn capture_homing(
    mut commands: MessageReader<SuitCommand>,
    readings: Res<TapeReadings>,
    mut model: ResMut<BodyModel>,
    mut homing_counts: ResMut<HomingCounts>,
    mut notices: MessageWriter<SuitNotice>,
) {
    for command in commands.read() {
        match command {
            SuitCommand::CaptureHoming => {
                let angles: TapeAngles = std::array::from_fn(|i| readings.angles[i].as_deref());
                model.capture_homing(&angles);
                homing_counts.0 = Some(std::array::from_fn(|i| {
                    angles[i].and(readings.latest[i].map(|r| r.frame.counts().to_vec()))
                }));
                let parts: Vec<&str> = BodyPart::ALL
                    .iter()
                    .filter(|p| angles[p.index()].is_some())
                    .map(|p| p.name())
                    .collect();
                notices.write(SuitNotice(format!(
                    "homing captured for {}",
                    parts.join(", ")
                )));
            }
            SuitCommand::ClearHoming => {
                model.clear_homing();
                homing_counts.0 = None;
                notices.write(SuitNotice("homing cleared".into()));
            }
            SuitCommand::CaptureFlat { .. } => {}
        }
    }
}

fn solve_pose(
    readings: Res<TapeReadings>,
    mut model: ResMut<BodyModel>,
    mut pose: ResMut<BodyPose>,
) {
    if !readings.fresh.iter().any(|f| *f) {
        return;
    }
    let angles: TapeAngles = std::array::from_fn(|i| readings.angles[i].as_deref());
    model.solve(&angles, &mut pose);
}
