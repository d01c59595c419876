//! Playing a take back: its timeline of frames and the VCR transport over it.
//!
//! A take's frame is what the recording session's pipeline took in together in one
//! update (one tick), with one change: where a tape delivered twice in a tick (the
//! computer fell behind), the tick is split before the tape's second frame, so every
//! raw frame is solved, whatever the speed of the computer that recorded it. Frame 0
//! is each tape's latest frame when recording started (the state the live solve was
//! in). Playing frame k feeds its records to the pipeline as the readers would have;
//! landing on frame k out of order (a seek, a step back) feeds each tape's latest
//! record at or before it, so the pose shown is the pose of frame k either way.

use crate::rsd::{RsdError, RsdRecord};
use crate::take::Take;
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
    /// Frame k is `entries[ends[k - 1]..ends[k]]`.
    ends: Vec<u32>,
    /// Each tape's entries, by their index in `entries`.
    tape_entries: Vec<Vec<u32>>,
    /// Each frame's time: its newest record's host time stamp.
    frame_ns: Vec<u64>,
    /// The frame shown, once one is.
    position: Option<usize>,
    transport: Transport,
    /// Playing: the wall-clock instant and take time it started from.
    play_from: Option<(Instant, u64)>,
    /// Arrival instants are made from this plus the host time stamps.
    clock_base: Instant,
    /// Damaged records found on opening, skipped in playback.
    pub damage: Vec<RsdError>,
}

impl TakePlayer {
    /// Reads every tape's records (checking each) and builds the timeline.
    pub fn new(mut take: Take) -> Self {
        let mut damage = Vec::new();
        // (tick, host time, tape, record) of every intact record
        let mut all: Vec<(u32, u64, u8, u32)> = Vec::new();
        for (tape_index, tape) in take.tapes.iter_mut().enumerate() {
            let mut last_tick = None;
            for index in 0..tape.len() {
                match tape.read(index) {
                    Ok(record) if last_tick.is_some_and(|t| record.tick < t) => {
                        damage.push(RsdError::Record {
                            path: tape.path().to_path_buf(),
                            index,
                            offset: 0,
                            reason: "its tick goes back in time".into(),
                        })
                    }
                    Ok(record) => {
                        last_tick = Some(record.tick);
                        all.push((record.tick, record.host_ns, tape_index as u8, index as u32));
                    }
                    Err(e) => damage.push(e),
                }
            }
        }
        all.sort_unstable();
        let mut entries = Vec::with_capacity(all.len());
        let mut ends = Vec::new();
        let mut frame_ns = Vec::new();
        let mut tape_entries = vec![Vec::new(); take.tapes.len()];
        let mut in_frame = vec![false; take.tapes.len()];
        let mut current: Option<u32> = None;
        for (tick, host_ns, tape, record) in all {
            // a new frame at a new tick, or where a tape comes a second time in one
            if current != Some(tick) || in_frame[tape as usize] {
                if current.is_some() {
                    ends.push(entries.len() as u32);
                }
                frame_ns.push(0);
                in_frame.fill(false);
                current = Some(tick);
            }
            in_frame[tape as usize] = true;
            let ns = frame_ns.last_mut().expect("pushed above");
            *ns = (*ns).max(host_ns);
            tape_entries[tape as usize].push(entries.len() as u32);
            entries.push(Entry { tape, record });
        }
        if current.is_some() {
            ends.push(entries.len() as u32);
        }
        TakePlayer {
            take,
            entries,
            ends,
            tape_entries,
            frame_ns,
            position: None,
            transport: Transport::Stopped,
            play_from: None,
            clock_base: Instant::now(),
            damage,
        }
    }

    pub fn take(&self) -> &Take {
        &self.take
    }

    /// Frames in the take.
    pub fn len(&self) -> usize {
        self.ends.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ends.is_empty()
    }

    /// The frame shown.
    pub fn position(&self) -> Option<usize> {
        self.position
    }

    pub fn transport(&self) -> Transport {
        self.transport
    }

    /// A frame's time from the start of the take.
    pub fn frame_time(&self, frame: usize) -> Duration {
        Duration::from_nanos(self.frame_ns.get(frame).copied().unwrap_or(0))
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

    /// The events that show the next frame, in order (nothing at the end).
    pub fn next_frame(&mut self) -> Vec<ReaderEvent> {
        let next = self.position.map_or(0, |p| p + 1);
        if next >= self.len() {
            return Vec::new();
        }
        self.show(next, false)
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
        let take_ns = start_ns + (now.duration_since(started).as_nanos() as f64 * speed) as u64;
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

    fn show(&mut self, frame: usize, landing: bool) -> Vec<ReaderEvent> {
        let start = if frame == 0 { 0 } else { self.ends[frame - 1] };
        let end = self.ends[frame];
        let entries: Vec<Entry> = if landing {
            self.tape_entries
                .iter()
                .filter_map(|positions| {
                    let before = positions.partition_point(|&p| p < end);
                    let at = *positions.get(before.checked_sub(1)?)?;
                    Some(self.entries[at as usize])
                })
                .collect()
        } else {
            self.entries[start as usize..end as usize].to_vec()
        };
        let mut events = Vec::with_capacity(entries.len());
        for entry in entries {
            let tape = &mut self.take.tapes[entry.tape as usize];
            // checked when the take was opened; a file changed since is skipped
            if let Ok(record) = tape.read(u64::from(entry.record)) {
                events.push(ReaderEvent::Frame(received(
                    tape.header().part,
                    &record,
                    self.clock_base,
                )));
            }
        }
        self.position = Some(frame);
        events
    }
}

fn received(part: shapewrap::BodyPart, record: &RsdRecord, base: Instant) -> ReceivedFrame {
    ReceivedFrame {
        part,
        frame: record.frame,
        received: base + Duration::from_nanos(record.host_ns),
        decode: DecodeStats::default(),
    }
}
