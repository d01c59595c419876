//! Serial-port triggered recording (ShapeRecorder's "Serial Port Triggered" and its
//! Triggered Output Properties). A trigger is a break on a serial port's receive line
//! (low for at least 10 bit times, 87 µs at 115200 baud), which Linux delivers in raw
//! mode as a NUL byte; the tapes' own external-trigger bit going high counts too. The
//! first trigger starts a raw recording; it stops after N samples, after a time limit,
//! or at the next trigger, as configured. Each take is a new folder `BASE1`, `BASE2`, …
//! numbered on from the last one there, or, appending, every trigger adds to `BASE`.

use crossbeam_channel::{Receiver, Sender};
use shapewrap::reader::ReceivedFrame;
use shapewrap::BodyPart;
use std::io::{self, Read};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The trigger port's speed, as ShapeRecorder sets it.
pub const TRIGGER_BAUD: u32 = 115_200;
const REOPEN_EVERY: Duration = Duration::from_millis(250);

/// What the trigger port reports.
#[derive(Clone, Debug, PartialEq)]
pub enum TriggerEvent {
    /// A break: the receive line went low.
    Pulse,
    Connected(PathBuf),
    Disconnected(String),
}

/// The thread reading the trigger port; reopens it when it fails.
pub struct TriggerLine {
    events: Receiver<TriggerEvent>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl TriggerLine {
    pub fn start(path: PathBuf) -> TriggerLine {
        let (tx, events) = crossbeam_channel::bounded(256);
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let stop = stop.clone();
            std::thread::Builder::new()
                .name("trigger port".into())
                .spawn(move || watch(&path, &tx, &stop))
                .expect("spawning the trigger thread")
        };
        TriggerLine {
            events,
            stop,
            thread: Some(thread),
        }
    }

    pub fn events(&self) -> &Receiver<TriggerEvent> {
        &self.events
    }
}

impl Drop for TriggerLine {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

fn watch(path: &Path, tx: &Sender<TriggerEvent>, stop: &AtomicBool) {
    let mut last_problem = None;
    while !stop.load(Ordering::Relaxed) {
        let opened = serialport::new(path.to_string_lossy(), TRIGGER_BAUD)
            .timeout(Duration::from_millis(50))
            .open();
        let mut port = match opened {
            Ok(port) => port,
            Err(e) => {
                let problem = format!("trigger port {}: {e}", path.display());
                if last_problem.as_ref() != Some(&problem) {
                    let _ = tx.send(TriggerEvent::Disconnected(problem.clone()));
                    last_problem = Some(problem);
                }
                std::thread::sleep(REOPEN_EVERY);
                continue;
            }
        };
        last_problem = None;
        let _ = tx.send(TriggerEvent::Connected(path.to_path_buf()));
        let mut buffer = [0u8; 64];
        while !stop.load(Ordering::Relaxed) {
            match port.read(&mut buffer) {
                Ok(0) => {}
                Ok(n) => {
                    // a break reads as NUL; other bytes are line noise
                    for _ in buffer[..n].iter().filter(|b| **b == 0) {
                        let _ = tx.send(TriggerEvent::Pulse);
                    }
                }
                Err(e) if e.kind() == io::ErrorKind::TimedOut => {}
                Err(e) => {
                    let problem = format!("trigger port {}: {e}", path.display());
                    let _ = tx.send(TriggerEvent::Disconnected(problem.clone()));
                    last_problem = Some(problem);
                    break;
                }
            }
        }
        std::thread::sleep(REOPEN_EVERY);
    }
}

/// When a triggered take stops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StopRule {
    /// After this many samples (frames of a tape).
    Samples(u64),
    /// After this long.
    Time(Duration),
    /// At the next trigger ("2nd high to low transition on RX line").
    SecondPulse,
}

/// The Triggered Output Properties.
#[derive(Clone, Debug, PartialEq)]
pub struct TriggerSettings {
    pub stop: StopRule,
    /// Every trigger adds to the take `base` instead of making `base1`, `base2`, …
    pub append: bool,
    pub base: PathBuf,
    /// The tapes' external-trigger input counts as a trigger too.
    pub from_tapes: bool,
}

/// What a trigger asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum TriggerAction {
    /// Record into this take: a new one, or (appending) the existing one added to.
    Start(PathBuf),
    Stop,
}

/// The triggered-recording state machine: triggers and frames in, actions out.
pub struct TriggeredTakes {
    settings: TriggerSettings,
    /// The recording's start and frames per tape, while one runs.
    recording: Option<(Instant, [u64; BodyPart::ALL.len()])>,
    tape_trigger: [bool; BodyPart::ALL.len()],
    next_number: u32,
}

impl TriggeredTakes {
    pub fn new(settings: TriggerSettings) -> Self {
        let next_number = first_free_number(&settings.base);
        TriggeredTakes {
            settings,
            recording: None,
            tape_trigger: [false; BodyPart::ALL.len()],
            next_number,
        }
    }

    pub fn settings(&self) -> &TriggerSettings {
        &self.settings
    }

    pub fn is_recording(&self) -> bool {
        self.recording.is_some()
    }

    /// A trigger arrived.
    pub fn pulse(&mut self, now: Instant) -> Option<TriggerAction> {
        match self.recording {
            None => {
                self.recording = Some((now, [0; BodyPart::ALL.len()]));
                let dir = if self.settings.append {
                    self.settings.base.clone()
                } else {
                    let dir = numbered(&self.settings.base, self.next_number);
                    self.next_number += 1;
                    dir
                };
                Some(TriggerAction::Start(dir))
            }
            Some(_) if self.settings.stop == StopRule::SecondPulse => self.stop(),
            Some(_) => None,
        }
    }

    /// The frames the pipeline took in this update: tape triggers, and the stop rules.
    pub fn frames(&mut self, received: &[ReceivedFrame], now: Instant) -> Vec<TriggerAction> {
        let mut actions = Vec::new();
        for frame in received {
            // the tapes' inputs are one line wired to all of them: a trigger is the
            // first tape seeing it go high
            let was_high = self.tape_trigger.iter().any(|h| *h);
            let i = frame.part.index();
            self.tape_trigger[i] = frame.frame.inputs.trigger;
            if let Some((_, frames)) = &mut self.recording {
                frames[i] += 1;
            }
            if frame.frame.inputs.trigger && !was_high && self.settings.from_tapes {
                actions.extend(self.pulse(now));
            }
        }
        if let Some((since, frames)) = &self.recording {
            let done = match self.settings.stop {
                StopRule::Samples(n) => frames.iter().any(|f| *f >= n),
                StopRule::Time(limit) => now.duration_since(*since) >= limit,
                StopRule::SecondPulse => false,
            };
            if done {
                actions.extend(self.stop());
            }
        }
        actions
    }

    /// The recording ended for another reason (the user stopped it).
    pub fn stopped(&mut self) {
        self.recording = None;
    }

    fn stop(&mut self) -> Option<TriggerAction> {
        self.recording.take().map(|_| TriggerAction::Stop)
    }
}

/// `base` with a number: `takes/shot` and 3 make `takes/shot3`.
pub fn numbered(base: &Path, number: u32) -> PathBuf {
    let mut name = base.file_name().unwrap_or_default().to_os_string();
    name.push(number.to_string());
    base.with_file_name(name)
}

/// One past the highest number already taken: numbers stay consecutive across runs.
fn first_free_number(base: &Path) -> u32 {
    let (Some(parent), Some(stem)) = (base.parent(), base.file_name()) else {
        return 1;
    };
    let parent = if parent.as_os_str().is_empty() {
        Path::new(".")
    } else {
        parent
    };
    let stem = stem.to_string_lossy();
    let highest = std::fs::read_dir(parent)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|entry| {
            let name = entry.file_name().to_string_lossy().into_owned();
            name.strip_prefix(stem.as_ref())?.parse::<u32>().ok()
        })
        .max()
        .unwrap_or(0);
    highest + 1
}

#[cfg(test)]
mod tests {
    use super::*;
    use shapewrap::protocol::{DecodeStats, TapeFrame};

    fn frame(part: BodyPart, trigger: bool) -> ReceivedFrame {
        let mut frame = TapeFrame::new(5001, &[0; 32]);
        frame.inputs.trigger = trigger;
        ReceivedFrame {
            part,
            frame,
            received: Instant::now(),
            decode: DecodeStats::default(),
        }
    }

    fn settings(stop: StopRule, append: bool, base: &Path) -> TriggerSettings {
        TriggerSettings {
            stop,
            append,
            base: base.to_path_buf(),
            from_tapes: true,
        }
    }

    #[test]
    fn numbered_takes_continue_from_the_highest_there() {
        let dir = std::env::temp_dir().join(format!("trigger-numbers-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("shot2")).unwrap();
        std::fs::create_dir_all(dir.join("shot7")).unwrap();
        std::fs::create_dir_all(dir.join("other9")).unwrap();
        let base = dir.join("shot");
        let mut machine = TriggeredTakes::new(settings(StopRule::SecondPulse, false, &base));
        let now = Instant::now();
        assert_eq!(
            machine.pulse(now),
            Some(TriggerAction::Start(dir.join("shot8")))
        );
        assert_eq!(machine.pulse(now), Some(TriggerAction::Stop));
        assert_eq!(
            machine.pulse(now),
            Some(TriggerAction::Start(dir.join("shot9")))
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn stop_rules() {
        let base = PathBuf::from("/nowhere/take");
        let now = Instant::now();
        let arm = BodyPart::LeftArm;

        let mut samples = TriggeredTakes::new(settings(StopRule::Samples(3), true, &base));
        assert_eq!(samples.pulse(now), Some(TriggerAction::Start(base.clone())));
        assert_eq!(
            samples.pulse(now),
            None,
            "a trigger while recording is not a stop here"
        );
        assert!(samples
            .frames(&[frame(arm, false), frame(arm, false)], now)
            .is_empty());
        assert_eq!(
            samples.frames(&[frame(arm, false)], now),
            vec![TriggerAction::Stop]
        );
        assert_eq!(
            samples.pulse(now),
            Some(TriggerAction::Start(base.clone())),
            "appends"
        );

        let mut time = TriggeredTakes::new(settings(
            StopRule::Time(Duration::from_secs(2)),
            true,
            &base,
        ));
        time.pulse(now);
        assert!(time
            .frames(&[], now + Duration::from_millis(1999))
            .is_empty());
        assert_eq!(
            time.frames(&[], now + Duration::from_secs(2)),
            vec![TriggerAction::Stop]
        );

        // the tapes' trigger bit: its rising edges are triggers
        let mut tapes = TriggeredTakes::new(settings(StopRule::SecondPulse, true, &base));
        assert_eq!(
            tapes.frames(&[frame(arm, true), frame(arm, true)], now),
            vec![TriggerAction::Start(base.clone())]
        );
        assert!(tapes.frames(&[frame(arm, false)], now).is_empty());
        assert_eq!(
            tapes.frames(&[frame(arm, true)], now),
            vec![TriggerAction::Stop]
        );
    }
}
