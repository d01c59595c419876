//! Taking the reader threads' events in: frames into [`TapeReadings`], connection
//! changes into [`TapeStatuses`] and notices, one frame per tape per update.

use super::notice::SuitNotice;
use super::status::TapeStatuses;
use crate::calibration::RegionAngles;
use crate::reader::{ReaderEvent, ReceivedFrame, SuitReader};
use crate::skeleton::BodyPart;
use bevy_ecs::prelude::*;
use std::time::Instant;

const PARTS: usize = BodyPart::ALL.len();

/// The reader threads feeding the pipeline (absent: nothing arrives).
#[derive(Resource)]
pub struct SuitInput(pub SuitReader);

/// Events from a source other than the reader threads (a take being replayed), put here
/// before [`SuitSystems::Receive`](crate::SuitSystems::Receive), which takes them in
/// exactly as the readers' own.
#[derive(Resource, Default)]
pub struct FedEvents(pub Vec<ReaderEvent>);

/// While set, the reader threads' events are taken off their channel and dropped, their
/// ports left open: an open take replaces the live tapes in the pipeline, which only
/// [`FedEvents`] feed (as ShapeRecorder does while a raw data file is open). Each tape's
/// last connection change meanwhile is kept, and taken in once this is cleared.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ReadersMuted(pub bool);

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

/// Events held over to the next update: a tape's second frame in one update waits, so
/// that every frame is solved (and recorded in an update of its own), however late the
/// updates run. Each with whether it came from the readers.
#[derive(Default)]
pub(super) struct HeldOver(std::collections::VecDeque<(ReaderEvent, bool)>);

/// The readers' connection changes while they are muted: the last one of each tape;
/// and whether they were muted in the last update.
#[derive(Default)]
pub(super) struct KeptWhileMuted([Option<ReaderEvent>; PARTS], bool);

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
pub(super) fn receive_frames(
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
                notices.write(SuitNotice::Connected {
                    part,
                    path: path.clone(),
                });
                statuses.0[part.index()].connected_on(path);
            }
            ReaderEvent::Disconnected { part, reason } => {
                let status = &mut statuses.0[part.index()];
                if status.connected {
                    notices.write(SuitNotice::Disconnected {
                        part,
                        reason: reason.clone(),
                    });
                }
                status.disconnected(reason);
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
        let mut why = String::new();
        for part in BodyPart::ALL {
            let status = &mut statuses.0[part.index()];
            if status.priority.is_some() {
                continue;
            }
            status.priority = input.0.priority(part);
            if let Some(Err(reason)) = &status.priority {
                normal.push(part);
                why.clone_from(reason);
            }
        }
        if !normal.is_empty() {
            // said once: a capture under load may then drop polls
            notices.write(SuitNotice::ReaderPriority { parts: normal, why });
        }
    }
}
