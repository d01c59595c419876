//! [`ShapeWrapPlugin`]: moves the suit's data through the ECS. The reader threads' frames
//! are drained into [`TapeReadings`] and [`TapeStatuses`], turned into angles with each
//! tape's calibration, and solved into the [`BodyPose`] resource, in that order, every
//! update. Calibration steps are asked for with [`SuitCommand`] messages and answered
//! with [`SuitNotice`] messages.

use crate::body::{BodyModel, BodyPose, TapeAngles};
use crate::calibration::{
    CalibrationError, FlatCapture, RegionAngles, TapeCalibration, MAX_FLAT_SPREAD,
};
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

/// While set, the reader threads' events are taken off their channel and dropped, their
/// ports left open: an open take replaces the live tapes in the pipeline, which only
/// [`FedEvents`] feed (as ShapeRecorder does while a raw data file is open). Each tape's
/// last connection change meanwhile is kept, and taken in once this is cleared.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ReadersMuted(pub bool);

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
    /// offsets, and save its calibration file (the one it replaces kept as
    /// `tape-<serial>.toml.previous`). Refused, every file left as it was, unless every
    /// tape lay still ([`crate::calibration::MAX_FLAT_SPREAD`]) and every tape gave its
    /// frames in time ([`FlatCaptureLimit`]); once captured, homing is stale. Cancelled
    /// if a take is opened (or the calibration folder changes) meanwhile.
    CaptureFlat { frames: usize },
    /// Put back the calibrations the last flat capture (or restore) replaced, keeping
    /// those as the previous ones in turn; homing is stale after.
    RestorePreviousFlat,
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
    /// Whether its reader thread runs at a raised priority (`Err`: why not; see
    /// [`crate::reader::raise_thread_priority`]); `None` until the thread has tried.
    pub priority: Option<Result<crate::reader::Raised, String>>,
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

/// How long a flat capture waits for a tape's next frame (from the start, then from its
/// last frame) before it is refused, naming the silent tapes: a tape whose port opens but
/// never answers (switched off, the wrong port) must not keep the capture waiting for
/// good. 3 s by default.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Eq)]
pub struct FlatCaptureLimit(pub Duration);

impl Default for FlatCaptureLimit {
    fn default() -> Self {
        FlatCaptureLimit(Duration::from_secs(3))
    }
}

#[derive(Resource, Default)]
struct FlatCaptureState {
    /// A capture is under way: nothing is stored until every tape in it is done.
    active: bool,
    /// The calibration folder it was asked for in: it saves there or not at all.
    dir: Option<PathBuf>,
    /// When each tape last gave a frame (at first, when the capture started).
    last_frame: [Option<Instant>; PARTS],
    /// The tapes in it (those connected when it was asked for).
    taking_part: [bool; PARTS],
    /// Tapes that went away before their frames were in.
    lost: [bool; PARTS],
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
            .init_resource::<FlatCaptureLimit>()
            .init_resource::<BodyPose>()
            .init_resource::<FedEvents>()
            .init_resource::<ReadersMuted>()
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
/// updates run. Each with whether it came from the readers.
#[derive(Default)]
struct HeldOver(std::collections::VecDeque<(ReaderEvent, bool)>);

/// The readers' connection changes while they are muted: the last one of each tape;
/// and whether they were muted in the last update.
#[derive(Default)]
struct KeptWhileMuted([Option<ReaderEvent>; PARTS], bool);

impl KeptWhileMuted {
    /// A frame is dropped; a connection change is kept.
    fn keep(&mut self, event: ReaderEvent) {
        if let ReaderEvent::Connected { part, .. } | ReaderEvent::Disconnected { part, .. } = event
        {
            self.0[part.index()] = Some(event);
        }
    }
}

/// Held-over events beyond this are dropped, oldest first: the pipeline cannot keep up.
const MAX_HELD_OVER: usize = 4096;

#[allow(clippy::too_many_arguments)]
fn receive_frames(
    input: Option<Res<SuitInput>>,
    mut fed: ResMut<FedEvents>,
    muted: Res<ReadersMuted>,
    mut held: Local<HeldOver>,
    mut kept: Local<KeptWhileMuted>,
    mut statuses: ResMut<TapeStatuses>,
    mut readings: ResMut<TapeReadings>,
    mut notices: MessageWriter<SuitNotice>,
) {
    readings.fresh = [false; PARTS];
    readings.received.clear();
    let now = Instant::now();
    let muted = muted.0;
    let from_readers = input
        .iter()
        .flat_map(|input| input.0.events().try_iter())
        .map(|event| (event, true));
    // once unmuted, the connection changes kept meanwhile come before the readers' new
    let released: Vec<(ReaderEvent, bool)> = match muted {
        true => Vec::new(),
        false => kept
            .0
            .iter_mut()
            .filter_map(Option::take)
            .map(|e| (e, true))
            .collect(),
    };
    // last update's held-over events first; this update's may be held over again
    let mut earlier = std::mem::take(&mut held.0);
    if kept.1 && !muted {
        // what the take that muted the readers fed is stale now that it has closed
        earlier.clear();
    }
    kept.1 = muted;
    // once a tape has a frame this update, its later events wait, in order
    let mut waiting = [false; PARTS];
    let fed_now = fed.0.drain(..).map(|event| (event, false));
    let events = earlier
        .drain(..)
        .chain(fed_now)
        .chain(released)
        .chain(from_readers);
    for (event, live) in events {
        if muted && live {
            // drained all the same, so that the readers never wait on a full channel
            kept.keep(event);
            continue;
        }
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
            held.0.push_back((event, live));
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
    if let Some(input) = &input {
        let mut normal = Vec::new();
        let mut reason = String::new();
        for part in BodyPart::ALL {
            let status = &mut statuses.0[part.index()];
            if status.priority.is_some() {
                continue;
            }
            status.priority = input.0.priority(part);
            if let Some(Err(why)) = &status.priority {
                normal.push(part.name());
                reason.clone_from(why);
            }
        }
        if !normal.is_empty() {
            // said once: a capture under load may then drop polls
            notices.write(SuitNotice(format!(
                "reader threads of {}: {reason}",
                normal.join(", ")
            )));
        }
    }
}

fn apply_calibration(
    dir: Res<CalibrationDir>,
    model: Res<BodyModel>,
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
                Some(dir) => match TapeCalibration::load_for_part(dir, part, serial) {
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
        // one put in place without loading (a take's) is checked here: the solve must
        // never read past a calibration's regions; the other tapes go on
        let needed = model.regions_needed(part);
        if cal.region_count() < needed {
            readings.angles[i] = None;
            let status = &mut statuses.0[i];
            if status.problem.is_none() {
                let name = PathBuf::from(TapeCalibration::file_name(serial));
                let path = dir.0.as_ref().map_or(name.clone(), |d| d.join(&name));
                status.problem = cal
                    .check_fits(part, needed, &path)
                    .err()
                    .map(|e| e.to_string());
            }
            continue;
        }
        let mut angles = readings.angles[i].take().unwrap_or_default();
        match cal.angles_into(received.frame.counts(), &mut angles) {
            Ok(()) => readings.angles[i] = Some(angles),
            Err(e) => statuses.0[i].problem = Some(e.to_string()),
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn capture_flat(
    mut commands: MessageReader<SuitCommand>,
    mut state: ResMut<FlatCaptureState>,
    readings: Res<TapeReadings>,
    statuses: Res<TapeStatuses>,
    dir: Res<CalibrationDir>,
    mut calibrations: ResMut<Calibrations>,
    mut model: ResMut<BodyModel>,
    muted: Res<ReadersMuted>,
    limit: Res<FlatCaptureLimit>,
    mut notices: MessageWriter<SuitNotice>,
) {
    let mut say = |text: String| {
        notices.write(SuitNotice(text));
    };
    let now = Instant::now();
    // a take opened (or the calibration folder changed) under a capture: its frames are
    // not the live tapes', and its folder is not the one to save into
    if state.active && (muted.0 || state.dir != dir.0) {
        state.active = false;
        let why = if muted.0 {
            "a take was opened"
        } else {
            "the calibration folder changed"
        };
        say(format!(
            "flat capture cancelled: {why}; the calibration files are unchanged"
        ));
    }
    for command in commands.read() {
        match command {
            // an open take's tapes are not the live ones, and its calibrations are its own
            SuitCommand::CaptureFlat { .. } | SuitCommand::RestorePreviousFlat if muted.0 => {
                say("flat offsets not changed: a take is open; close it to calibrate the live tapes".into());
            }
            SuitCommand::CaptureFlat { frames } => {
                if state.active {
                    say("a flat capture is under way already".into());
                    continue;
                }
                let state = &mut *state;
                for part in BodyPart::ALL {
                    let i = part.index();
                    let connected = statuses.0[i].connected;
                    state.taking_part[i] = connected;
                    state.lost[i] = false;
                    state.remaining[i] = if connected { (*frames).max(1) } else { 0 };
                    state.captures[i] = FlatCapture::default();
                    state.last_frame[i] = Some(now);
                }
                state.dir.clone_from(&dir.0);
                state.active = state.taking_part.iter().any(|t| *t);
                if !state.active {
                    say("flat offsets not captured: no tape is connected".into());
                }
            }
            SuitCommand::RestorePreviousFlat => {
                let restored =
                    restore_previous_flat(dir.0.as_deref(), &model, &mut calibrations, &mut say);
                if restored && model.is_homed() {
                    model.mark_homing_stale();
                    say("homing is stale: the calibration changed; capture homing again".into());
                }
            }
            SuitCommand::CaptureHoming | SuitCommand::ClearHoming => {}
        }
    }
    if !state.active {
        return;
    }
    let state = &mut *state;
    for part in BodyPart::ALL {
        let i = part.index();
        if state.remaining[i] == 0 {
            continue;
        }
        if !statuses.0[i].connected {
            state.lost[i] = true;
            state.remaining[i] = 0;
            continue;
        }
        let Some(received) = readings.latest[i].as_ref().filter(|_| readings.fresh[i]) else {
            continue;
        };
        state.captures[i].add(received.frame.counts());
        state.remaining[i] -= 1;
        state.last_frame[i] = Some(now);
    }
    // a tape connected but silent (switched off, or another device on its port) would
    // keep the capture waiting for good
    let silent: Vec<String> = BodyPart::ALL
        .iter()
        .filter(|p| state.remaining[p.index()] > 0)
        .filter(|p| state.last_frame[p.index()].is_some_and(|t| now.duration_since(t) > limit.0))
        .map(|part| {
            let i = part.index();
            let secs = limit.0.as_secs_f64();
            match state.captures[i].frames() {
                0 => format!("{part}: no frames in {secs} s (is the tape switched on?)"),
                got => format!(
                    "{part}: no frames in {secs} s after {got} of {} (is the tape switched on?)",
                    got + state.remaining[i]
                ),
            }
        })
        .collect();
    if !silent.is_empty() {
        state.active = false;
        for refusal in silent {
            say(refusal);
        }
        say(
            "flat offsets not captured: a tape gave no frames; check that every configured \
             tape is switched on and on its port, then capture again; the calibration files \
             are unchanged"
                .into(),
        );
        return;
    }
    if state.remaining.iter().any(|r| *r > 0) {
        return;
    }
    state.active = false;
    // all or nothing: one tape moving means the performer was not lying the suit flat
    let mut refusals = Vec::new();
    for part in BodyPart::ALL
        .iter()
        .filter(|p| state.taking_part[p.index()])
    {
        let i = part.index();
        let capture = &state.captures[i];
        let Some(cal) = &calibrations.0[i] else {
            refusals.push(format!("{part}: the tape has no calibration file"));
            continue;
        };
        let sensors = cal.flat_offsets.len();
        if state.lost[i] {
            refusals.push(format!("{part}: disconnected during the capture"));
        } else if let Some((sensor, spread)) =
            capture.spread(sensors).filter(|s| s.1 > MAX_FLAT_SPREAD)
        {
            refusals.push(format!(
                "{part}: not still: sensor {sensor} changed by {spread} counts over {} frames \
                 (at most {MAX_FLAT_SPREAD} when the tape lies still)",
                capture.frames()
            ));
        } else if capture.offsets().is_none_or(|o| o.len() < sensors) {
            refusals.push(format!("{part}: the frames do not fit the calibration"));
        }
    }
    if !refusals.is_empty() {
        for refusal in refusals {
            say(refusal);
        }
        say(
            "flat offsets not captured: lay every tape flat and still, then capture again; \
             the calibration files are unchanged"
                .into(),
        );
        return;
    }
    for part in BodyPart::ALL
        .iter()
        .filter(|p| state.taking_part[p.index()])
    {
        let i = part.index();
        let Some(cal) = calibrations.0[i].as_mut() else {
            continue;
        };
        let previous = cal.clone();
        state.captures[i].apply_to(cal);
        let saved = match &state.dir {
            Some(dir) => match previous
                .save_previous(dir)
                .and_then(|kept| cal.save(dir).map(|path| (path, kept)))
            {
                Ok((path, kept)) => format!(
                    ", saved to {} (the previous ones kept in {})",
                    path.display(),
                    kept.display()
                ),
                Err(e) => format!(", but {e}"),
            },
            None => String::new(),
        };
        say(format!(
            "{part}: flat offsets captured from {} frames{saved}",
            state.captures[i].frames()
        ));
    }
    if model.is_homed() {
        model.mark_homing_stale();
        say("homing is stale: the flat offsets changed; capture homing again".into());
    }
}

/// Puts back every loaded tape's previous calibration, keeping the one it replaces as
/// the previous in turn (so a restore can itself be undone). True if any was restored.
fn restore_previous_flat(
    dir: Option<&std::path::Path>,
    model: &BodyModel,
    calibrations: &mut Calibrations,
    say: &mut impl FnMut(String),
) -> bool {
    let Some(dir) = dir else {
        say("no previous flat offsets: there is no calibration folder".into());
        return false;
    };
    let mut restored = false;
    let mut none = Vec::new();
    for part in BodyPart::ALL {
        let i = part.index();
        let Some(current) = calibrations.0[i].as_ref() else {
            continue;
        };
        let serial = current.serial;
        let path = dir.join(TapeCalibration::previous_file_name(serial));
        let previous = TapeCalibration::load_previous(dir, serial).and_then(|p| {
            p.check_fits(part, model.regions_needed(part), &path)
                .map(|_| p)
        });
        match previous {
            Ok(previous) => match current.save_previous(dir).and_then(|_| previous.save(dir)) {
                Ok(saved) => {
                    say(format!(
                        "{part}: previous flat offsets restored from {} into {}",
                        path.display(),
                        saved.display()
                    ));
                    calibrations.0[i] = Some(previous);
                    restored = true;
                }
                Err(e) => say(format!("{part}: not restored: {e}")),
            },
            Err(CalibrationError::Read { source, .. })
                if source.kind() == std::io::ErrorKind::NotFound =>
            {
                none.push(part.name());
            }
            Err(e) => say(format!("{part}: not restored: {e}")),
        }
    }
    if !none.is_empty() {
        say(format!("no previous flat offsets for {}", none.join(", ")));
    }
    restored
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
            SuitCommand::CaptureFlat { .. } | SuitCommand::RestorePreviousFlat => {}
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
