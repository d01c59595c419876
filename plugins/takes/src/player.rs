//! Playing a take back: its timeline of frames and the VCR transport over it.
//!
//! A take's frame is one tick of the recording session: the frames of every tape that
//! the pipeline took in together. Frame 0 is each tape's latest frame when recording
//! started (the state the live solve was in); then one frame per tick that had data.
//! Playing frame k feeds its records to the pipeline as the readers would have; landing
//! on frame k out of order (a seek, a step back) feeds each tape's latest record at or
//! before it, so the pose shown is the pose of frame k either way.

use crate::rsd::{RsdError, RsdRecord};
use crate::take::Take;
use shapewrap::protocol::DecodeStats;
use shapewrap::reader::{ReaderEvent, ReceivedFrame};
use std::time::{Duration, Instant};

/// Fast-forward's speed, times real time.
pub const FAST_FORWARD: f64 = 4.0;

/// Where each tape's intact records are, by tick.
struct TapeTimeline {
    /// (tick, record number), in record order; damaged records are left out.
    ticks: Vec<(u32, u64)>,
}

impl TapeTimeline {
    /// The records of tick `tick`.
    fn at(&self, tick: u32) -> &[(u32, u64)] {
        let from = self.ticks.partition_point(|(t, _)| *t < tick);
        let to = self.ticks.partition_point(|(t, _)| *t <= tick);
        &self.ticks[from..to]
    }

    /// The last record at or before `tick`.
    fn latest(&self, tick: u32) -> Option<u64> {
        let to = self.ticks.partition_point(|(t, _)| *t <= tick);
        to.checked_sub(1).map(|i| self.ticks[i].1)
    }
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
    timelines: Vec<TapeTimeline>,
    /// The take's frames: ticks that hold at least one record, in order.
    frames: Vec<u32>,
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
    /// Reads every tape's record ticks (checking each record) and builds the timeline.
    pub fn new(mut take: Take) -> Self {
        let mut damage = Vec::new();
        let mut timelines = Vec::new();
        let mut frame_ns: std::collections::BTreeMap<u32, u64> = Default::default();
        for tape in &mut take.tapes {
            let mut ticks = Vec::with_capacity(tape.len() as usize);
            for index in 0..tape.len() {
                match tape.read(index) {
                    Ok(record) if ticks.last().is_some_and(|(t, _)| record.tick < *t) => damage
                        .push(RsdError::Record {
                            path: tape.path().to_path_buf(),
                            index,
                            offset: 0,
                            reason: "its tick goes back in time".into(),
                        }),
                    Ok(record) => {
                        ticks.push((record.tick, index));
                        let ns = frame_ns.entry(record.tick).or_default();
                        *ns = (*ns).max(record.host_ns);
                    }
                    Err(e) => damage.push(e),
                }
            }
            timelines.push(TapeTimeline { ticks });
        }
        let (frames, frame_ns) = frame_ns.into_iter().unzip();
        TakePlayer {
            take,
            timelines,
            frames,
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
        self.frames.len()
    }

    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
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
        self.position.map_or(0, |p| p + 1) < self.frames.len()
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
        if next >= self.frames.len() {
            return Vec::new();
        }
        self.show(next, false)
    }

    /// The events that land on `frame` (clamped to the take): each tape's latest record
    /// at or before it.
    pub fn seek(&mut self, frame: usize) -> Vec<ReaderEvent> {
        if self.frames.is_empty() {
            return Vec::new();
        }
        self.show(frame.min(self.frames.len() - 1), true)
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
        let tick = self.frames[frame];
        let mut events = Vec::new();
        for (tape, timeline) in self.take.tapes.iter_mut().zip(&self.timelines) {
            let records: Vec<u64> = if landing {
                timeline.latest(tick).into_iter().collect()
            } else {
                timeline.at(tick).iter().map(|(_, r)| *r).collect()
            };
            for index in records {
                // checked when the take was opened; a file changed since is skipped
                if let Ok(record) = tape.read(index) {
                    events.push(ReaderEvent::Frame(received(
                        tape.header().part,
                        &record,
                        self.clock_base,
                    )));
                }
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
