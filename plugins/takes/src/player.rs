//! Playing a take back: its timeline of frames and the VCR transport over it.
//!
//! What a take's frame and its time are, defined here once and used everywhere a take
//! is shown or counted (the studio's timeline, `shapestudio play`, `check`, and the
//! joint data made from it):
//!
//! - an **update** is what the recording session's pipeline took in together in one
//!   update (one tick), split before a tape's second frame where a tape delivered twice
//!   in a tick (the computer fell behind), so that every raw frame is solved whatever
//!   the speed of the computer. Offline export replays the take one update per
//!   pipeline update, which is why it equals the live session byte for byte;
//! - a **frame** is one sample of the take: frame 0 is each tape's latest frame when
//!   recording started (the state the live solve was in), and frame k ≥ 1 ends with the
//!   update at which joint data takes its k-th sample (one per poll period on the data
//!   clock, [`export::SampleClock`], exactly as the exported files do), so a take's
//!   frames are its joint data's samples, one Step moves one sample, and the frames
//!   after the last sample (less than a period of them) are a last frame of their own;
//! - a frame's **time** is when its newest data arrived, on the data clock (the host
//!   time stamps), since the take's first sample (frame 1): the time stamp its sample
//!   has in the joint data ([`export::SampleClock::time_ms`]); frame 0, the state
//!   before, is at 0. It never goes back from one frame to the next.
//!
//! Playing frame k feeds each tape's latest record in it to the pipeline as the readers
//! would have; landing on frame k out of order (a seek, a step back) feeds each tape's
//! latest record at or before it, so the pose shown is the pose of frame k either way.

use crate::rsd::{Damage, InOrder, RsdRecord};
use crate::take::Take;
use export::SampleClock;
use shapewrap::protocol::DecodeStats;
use shapewrap::reader::{ReaderEvent, ReceivedFrame};
use std::time::{Duration, Instant};

/// Fast-forward's speed, times real time.
pub const FAST_FORWARD: f64 = 4.0;

/// One record in playing order.
#[derive(Clone, Copy)]
struct Entry {
    /// Which of the take's tapes.
    tape: u8,
    record: u32,
}

/// What the transport is doing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Transport {
    Stopped,
    /// Playing at `speed` times real time.
    Playing {
        speed: f64,
    },
}

/// An open take and the transport over it.
pub struct TakePlayer {
    take: Take,
    /// Every intact record, in playing order.
    entries: Vec<Entry>,
    /// Update u is `entries[update_ends[u - 1]..update_ends[u]]`.
    update_ends: Vec<u32>,
    /// Each update's newest host time stamp (what the pipeline's data clock reads).
    update_ns: Vec<u64>,
    /// Each tape's entries, by their index in `entries`.
    tape_entries: Vec<Vec<u32>>,
    /// Frame k is updates `frame_ends[k - 1]..frame_ends[k]`.
    frame_ends: Vec<u32>,
    /// Each frame's newest host time stamp (never going back): playing keeps to these.
    frame_ns: Vec<u64>,
    /// Where frame times count from: the first sample's host time stamp.
    origin_ns: u64,
    /// The frame shown, once one is.
    position: Option<usize>,
    /// The next update to feed, in order.
    next_update: usize,
    transport: Transport,
    /// Playing: the wall-clock instant and take time it started from.
    play_from: Option<(Instant, u64)>,
    /// Arrival instants are made from this plus the host time stamps.
    clock_base: Instant,
    /// Damaged records found on opening, skipped in playback.
    pub damage: Damage,
}

impl TakePlayer {
    /// Reads every tape's records (checking each) and builds the timeline.
    pub fn new(mut take: Take) -> Self {
        let mut damage = Damage::default();
        // (tick, host time, tape, record) of every intact record
        let mut all: Vec<(u32, u64, u8, u32)> = Vec::new();
        for (tape_index, tape) in take.tapes.iter_mut().enumerate() {
            let mut order = InOrder::default();
            for index in 0..tape.len() {
                match tape.read_in_order(index, &mut order) {
                    // an intact record's number is its index, so it fits a u32
                    Ok(record) => {
                        all.push((record.tick, record.host_ns, tape_index as u8, record.index))
                    }
                    Err(e) => damage.push(e),
                }
            }
        }
        all.sort_unstable();
        let mut entries = Vec::with_capacity(all.len());
        let mut update_ends = Vec::new();
        let mut update_ns = Vec::new();
        let mut tape_entries = vec![Vec::new(); take.tapes.len()];
        let mut in_update = vec![false; take.tapes.len()];
        let mut current: Option<u32> = None;
        for (tick, host_ns, tape, record) in all {
            // a new update at a new tick, or where a tape comes a second time in one
            if current != Some(tick) || in_update[tape as usize] {
                if current.is_some() {
                    update_ends.push(entries.len() as u32);
                }
                update_ns.push(0);
                in_update.fill(false);
                current = Some(tick);
            }
            in_update[tape as usize] = true;
            let ns = update_ns.last_mut().expect("pushed above");
            *ns = (*ns).max(host_ns);
            tape_entries[tape as usize].push(entries.len() as u32);
            entries.push(Entry { tape, record });
        }
        if current.is_some() {
            update_ends.push(entries.len() as u32);
        }
        let clock_base = Instant::now();
        let (frame_ends, frame_ns, origin_ns) = frames(&update_ns, take.meta.rate_hz, clock_base);
        TakePlayer {
            take,
            entries,
            update_ends,
            update_ns,
            tape_entries,
            frame_ends,
            frame_ns,
            origin_ns,
            position: None,
            next_update: 0,
            transport: Transport::Stopped,
            play_from: None,
            clock_base,
            damage,
        }
    }

    pub fn take(&self) -> &Take {
        &self.take
    }

    /// Frames in the take.
    pub fn len(&self) -> usize {
        self.frame_ends.len()
    }

    pub fn is_empty(&self) -> bool {
        self.frame_ends.is_empty()
    }

    /// The frame shown.
    pub fn position(&self) -> Option<usize> {
        self.position
    }

    pub fn transport(&self) -> Transport {
        self.transport
    }

    /// A frame's time (see the module's notes): the time stamp its sample has in the
    /// joint data made from the take.
    pub fn frame_time(&self, frame: usize) -> Duration {
        let ns = self.frame_ns.get(frame).copied().unwrap_or(0);
        Duration::from_nanos(ns.saturating_sub(self.origin_ns))
    }

    /// The time of the take's last frame.
    pub fn duration(&self) -> Duration {
        self.frame_time(self.len().saturating_sub(1))
    }

    /// Updates in the take (see the module's notes).
    pub fn updates(&self) -> usize {
        self.update_ends.len()
    }

    /// The update [`TakePlayer::next_update`] feeds next.
    pub fn next_update_index(&self) -> usize {
        self.next_update
    }

    /// Whether an update follows the last one fed.
    pub fn has_next_update(&self) -> bool {
        self.next_update < self.updates()
    }

    /// An update's time, counted as frames' are: its newest record's.
    pub fn update_time(&self, update: usize) -> Duration {
        let ns = self.update_ns.get(update).copied().unwrap_or(0);
        Duration::from_nanos(ns.saturating_sub(self.origin_ns))
    }

    /// The events announcing the take's tapes as connected, on their files.
    pub fn connect_events(&self) -> Vec<ReaderEvent> {
        self.take
            .tapes
            .iter()
            .map(|tape| ReaderEvent::Connected {
                part: tape.header().part,
                path: tape.path().to_path_buf(),
            })
            .collect()
    }

    /// Whether a frame follows the one shown.
    pub fn has_next(&self) -> bool {
        self.position.map_or(0, |p| p + 1) < self.len()
    }

    pub fn play(&mut self, speed: f64) {
        self.transport = Transport::Playing { speed };
        self.play_from = None;
    }

    pub fn stop(&mut self) {
        self.transport = Transport::Stopped;
        self.play_from = None;
    }

    /// The events that show the next frame, in order (nothing at the end): each tape's
    /// latest record in it.
    pub fn next_frame(&mut self) -> Vec<ReaderEvent> {
        let next = self.position.map_or(0, |p| p + 1);
        if next >= self.len() {
            return Vec::new();
        }
        self.show(next, false)
    }

    /// The events of the next update, every record of it, in order (nothing at the
    /// end): offline export feeds one a pipeline update, as the live session took them.
    pub fn next_update(&mut self) -> Vec<ReaderEvent> {
        let Some(&end) = self.update_ends.get(self.next_update) else {
            return Vec::new();
        };
        let start = match self.next_update {
            0 => 0,
            u => self.update_ends[u - 1],
        };
        let update = self.next_update as u32;
        self.next_update += 1;
        // the frame this update belongs to is the one shown (whole once its last is fed)
        self.position = Some(self.frame_ends.partition_point(|&e| e <= update));
        let entries = self.entries[start as usize..end as usize].to_vec();
        self.events(entries)
    }

    /// The events that land on `frame` (clamped to the take): each tape's latest record
    /// at or before it.
    pub fn seek(&mut self, frame: usize) -> Vec<ReaderEvent> {
        if self.is_empty() {
            return Vec::new();
        }
        self.show(frame.min(self.len() - 1), true)
    }

    pub fn step_forward(&mut self) -> Vec<ReaderEvent> {
        self.stop();
        self.next_frame()
    }

    pub fn step_back(&mut self) -> Vec<ReaderEvent> {
        self.stop();
        match self.position {
            Some(p) if p > 0 => self.seek(p - 1),
            _ => Vec::new(),
        }
    }

    pub fn rewind(&mut self) -> Vec<ReaderEvent> {
        self.stop();
        self.seek(0)
    }

    /// While playing: the events of every frame due by `now`.
    pub fn due(&mut self, now: Instant) -> Vec<ReaderEvent> {
        let Transport::Playing { speed } = self.transport else {
            return Vec::new();
        };
        let from_ns = self.position.map_or(0, |p| self.frame_ns[p]);
        let (started, start_ns) = *self.play_from.get_or_insert((now, from_ns));
        // saturating: a take's times may run to the end of the u64 range
        let played = (now.duration_since(started).as_nanos() as f64 * speed) as u64;
        let take_ns = start_ns.saturating_add(played);
        let mut events = Vec::new();
        while self.has_next() {
            let next = self.position.map_or(0, |p| p + 1);
            if self.frame_ns[next] > take_ns {
                break;
            }
            events.extend(self.next_frame());
        }
        if !self.has_next() {
            self.stop();
        }
        events
    }

    /// Where frame `frame`'s records start and end in `entries`.
    fn frame_entries(&self, frame: usize) -> (u32, u32) {
        let entry_end = |updates: u32| match updates {
            0 => 0,
            u => self.update_ends[u as usize - 1],
        };
        let first_update = if frame == 0 {
            0
        } else {
            self.frame_ends[frame - 1]
        };
        (entry_end(first_update), entry_end(self.frame_ends[frame]))
    }

    fn show(&mut self, frame: usize, landing: bool) -> Vec<ReaderEvent> {
        let (start, end) = self.frame_entries(frame);
        // each tape's latest record before the frame's end (in the frame, unless landing)
        let entries: Vec<Entry> = self
            .tape_entries
            .iter()
            .filter_map(|positions| {
                let before = positions.partition_point(|&p| p < end);
                let at = *positions.get(before.checked_sub(1)?)?;
                (landing || at >= start).then(|| self.entries[at as usize])
            })
            .collect();
        self.position = Some(frame);
        self.next_update = self.frame_ends[frame] as usize;
        self.events(entries)
    }

    fn events(&mut self, entries: Vec<Entry>) -> Vec<ReaderEvent> {
        let mut events = Vec::with_capacity(entries.len());
        for entry in entries {
            let tape = &mut self.take.tapes[entry.tape as usize];
            // checked when the take was opened; a file changed since is skipped
            if let Ok(record) = tape.read(u64::from(entry.record)) {
                if let Some(frame) = received(tape.header().part, &record, self.clock_base) {
                    events.push(ReaderEvent::Frame(frame));
                }
            }
        }
        events
    }
}

/// The frames over the updates (see the module's notes): where each ends, in updates,
/// its newest host time stamp (never going back), and the first sample's host time
/// stamp, which frame times count from.
fn frames(update_ns: &[u64], rate_hz: f64, clock_base: Instant) -> (Vec<u32>, Vec<u64>, u64) {
    let mut ends = Vec::new();
    let mut newest_ns = Vec::new();
    let mut clock = SampleClock::new(rate_hz);
    let mut newest = 0;
    for (u, &ns) in update_ns.iter().enumerate() {
        newest = newest.max(ns);
        // frame 0 is update 0; the others end where joint data samples, on its clock:
        // the instant the pipeline sees the update's records arrive at
        let sampled = u == 0
            || clock_base
                .checked_add(Duration::from_nanos(ns))
                .is_none_or(|arrival| clock.due(arrival));
        if sampled {
            ends.push(u as u32 + 1);
            newest_ns.push(newest);
        }
    }
    // the updates after the last sample: a last frame of their own
    if !update_ns.is_empty() && ends.last().map(|&end| end as usize) != Some(update_ns.len()) {
        ends.push(update_ns.len() as u32);
        newest_ns.push(newest);
    }
    let origin = clock.origin().map_or(0, |origin| {
        origin.duration_since(clock_base).as_nanos() as u64
    });
    (ends, newest_ns, origin)
}

fn received(part: shapewrap::BodyPart, record: &RsdRecord, base: Instant) -> Option<ReceivedFrame> {
    Some(ReceivedFrame {
        part,
        frame: record.frame,
        received: base.checked_add(Duration::from_nanos(record.host_ns))?,
        decode: DecodeStats::default(),
    })
}
