//! Serial-port triggered recording over a pty: breaks on the trigger line start and stop
//! takes by each stop rule (and any of them together), numbered or appended; the tapes'
//! trigger bit as a source; line noise and bouncing breaks are not triggers.

use bevy_app::App;
use bevy_ecs::message::Messages;
use shapewrap::protocol::{DecodeStats, TapeFrame};
use shapewrap::reader::{ReaderEvent, ReceivedFrame};
use shapewrap::sim::{SimPerformer, SimTriggerLine};
use shapewrap::{BodyPart, Calibrations, FedEvents, ShapeWrapPlugin, Subject};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};
use takes::trigger::{
    PortProblem, StopRules, TriggerCounters, TriggerLine, TriggerSettings, TriggeredTakes, DEBOUNCE,
};
use takes::{SerialTrigger, Take, TakeClosed, TakeNotice, TakePlayer, Takes, TakesPlugin};

/// Two tapes of 32 sensors.
const TAPES: [BodyPart; 2] = [BodyPart::LeftLeg, BodyPart::RightLeg];

struct Rig {
    app: App,
    line: SimTriggerLine,
    dir: PathBuf,
    trigger_bit: bool,
    serials: [u16; 2],
    notices: Vec<TakeNotice>,
    closed: Vec<PathBuf>,
    /// Breaks written to the line so far.
    breaks: u64,
}

impl Rig {
    fn new(name: &str, stop: StopRules, append: bool) -> Rig {
        let dir = std::env::temp_dir().join(format!("trigger-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let line = SimTriggerLine::start(&dir.join("trigger-port")).unwrap();
        let settings = TriggerSettings {
            stop,
            append,
            base: dir.join("shot"),
            from_tapes: true,
        };
        // the tapes' calibrations, as a calibrated session has them
        let performer = SimPerformer::new(Subject::default(), 2);
        let serials = TAPES.map(|p| performer.calibration(p).serial);
        let mut calibrations = Calibrations::default();
        for part in TAPES {
            calibrations.0[part.index()] = Some(performer.calibration(part).clone());
        }
        let mut app = App::new();
        app.add_plugins((ShapeWrapPlugin, TakesPlugin))
            .insert_resource(calibrations)
            .insert_resource(SerialTrigger {
                line: Some(TriggerLine::start(line.path().to_path_buf())),
                machine: TriggeredTakes::new(settings).unwrap(),
                armed: true,
            });
        let mut rig = Rig {
            app,
            line,
            dir,
            trigger_bit: false,
            serials,
            notices: Vec::new(),
            closed: Vec::new(),
            breaks: 0,
        };
        rig.until("the trigger port opens", |r| {
            r.notices
                .iter()
                .any(|n| matches!(n, TakeNotice::TriggerPortOpen { .. }))
        });
        rig
    }

    /// One update with a frame of each tape.
    fn update(&mut self) {
        let now = Instant::now();
        let events = [0, 1].map(|k| {
            let (part, serial) = (TAPES[k], self.serials[k]);
            let mut frame = TapeFrame::new(serial, &[2000; 32]);
            frame.inputs.trigger = self.trigger_bit;
            ReaderEvent::Frame(ReceivedFrame {
                part,
                frame,
                received: now,
                decode: DecodeStats::default(),
            })
        });
        self.app
            .world_mut()
            .resource_mut::<FedEvents>()
            .0
            .extend(events);
        self.app.update();
        let world = self.app.world_mut();
        let notices: Vec<TakeNotice> = world
            .resource_mut::<Messages<TakeNotice>>()
            .drain()
            .collect();
        self.notices.extend(notices);
        let closed: Vec<PathBuf> = world
            .resource_mut::<Messages<TakeClosed>>()
            .drain()
            .map(|c| c.0)
            .collect();
        self.closed.extend(closed);
        std::thread::sleep(Duration::from_millis(2));
    }

    fn until(&mut self, what: &str, done: impl Fn(&Rig) -> bool) {
        let started = Instant::now();
        while !done(self) {
            assert!(
                started.elapsed() < Duration::from_secs(10),
                "never: {what} ({:?})",
                self.notices
            );
            self.update();
        }
    }

    fn recording(&self) -> bool {
        self.app.world().resource::<Takes>().is_recording()
    }

    /// The trigger line's counters.
    fn counter(&self, which: fn(&TriggerCounters) -> &std::sync::atomic::AtomicU64) -> u64 {
        let trigger = self.app.world().resource::<SerialTrigger>();
        which(trigger.line.as_ref().unwrap().counters()).load(Ordering::Relaxed)
    }

    /// Breaks written at once, in one write (a bouncing contact when more than one).
    fn breaks(&mut self, n: u64) {
        let markers = takes::trigger::BREAK_MARKER.repeat(n as usize);
        self.line.noise(&markers).unwrap();
        self.breaks += n;
    }

    /// A break, well past the debounce gap after the last one (as any real trigger is).
    /// The gap is timed from when the reader read the last break, so it is waited for
    /// from when the reader has read them all, however late that is on a loaded machine.
    fn pulse(&mut self) {
        if self.breaks > 0 {
            let written = self.breaks;
            self.until("the reader reads the breaks written", |r| {
                r.counter(|c| &c.breaks) >= written
            });
            let read = Instant::now();
            while read.elapsed() <= 3 * DEBOUNCE {
                self.update();
            }
        }
        self.breaks(1);
    }

    fn pulse_and_start(&mut self) {
        self.pulse();
        self.until("recording starts", Rig::recording);
    }

    fn take(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }
}

impl Drop for Rig {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn rules(samples: Option<u64>, time: Option<Duration>, second_pulse: bool) -> StopRules {
    StopRules {
        samples,
        time,
        second_pulse,
    }
}

/// Frames per tape in a take (frame 0, the state at the start, included).
fn records(take: &Path) -> Vec<u64> {
    Take::open(take)
        .unwrap()
        .tapes
        .iter()
        .map(|t| t.len())
        .collect()
}

#[test]
fn stop_after_samples_makes_numbered_takes() {
    let mut rig = Rig::new("samples", rules(Some(25), None, false), false);
    rig.pulse_and_start();
    rig.until("25 samples", |r| !r.recording());
    rig.pulse_and_start();
    rig.until("25 more", |r| !r.recording());
    assert_eq!(rig.closed, vec![rig.take("shot1"), rig.take("shot2")]);
    for take in ["shot1", "shot2"] {
        // the trigger's 25 samples of each tape, after frame 0
        assert_eq!(records(&rig.take(take)), vec![26, 26], "{take}");
    }
    // numbers go on from the highest there, in a new session too
    drop(rig.app.world_mut().remove_resource::<SerialTrigger>());
    let next = TriggeredTakes::new(TriggerSettings {
        stop: StopRules::SECOND_PULSE,
        append: false,
        base: rig.take("shot"),
        from_tapes: false,
    })
    .unwrap();
    let mut next = next;
    assert_eq!(
        next.pulse(Instant::now()),
        Some(takes::trigger::TriggerAction::Start(rig.take("shot3")))
    );
}

#[test]
fn stop_after_a_time_limit() {
    let limit = Duration::from_millis(300);
    let mut rig = Rig::new("time", rules(None, Some(limit), false), false);
    rig.pulse_and_start();
    rig.until("the time limit", |r| !r.recording());
    let mut take = Take::open(&rig.take("shot1")).unwrap();
    let tape = &mut take.tapes[0];
    let (first, last) = (tape.read(1).unwrap(), tape.read(tape.len() - 1).unwrap());
    let span = Duration::from_nanos(last.host_ns - first.host_ns);
    assert!(
        span + Duration::from_millis(30) >= limit,
        "stopped after {span:?}"
    );
}

#[test]
fn the_second_trigger_stops_and_appending_adds_to_one_take() {
    let mut rig = Rig::new("append", StopRules::SECOND_PULSE, true);
    rig.pulse_and_start();
    for _ in 0..10 {
        rig.update();
    }
    rig.pulse();
    rig.until("the second trigger stops it", |r| !r.recording());
    let first = records(&rig.take("shot"));
    for _ in 0..5 {
        rig.update(); // not recorded: between takes
    }
    rig.pulse_and_start();
    for _ in 0..10 {
        rig.update();
    }
    rig.pulse();
    rig.until("stopped again", |r| !r.recording());
    assert_eq!(rig.closed, vec![rig.take("shot"), rig.take("shot")]);
    let both = records(&rig.take("shot"));
    for (first, both) in first.iter().zip(&both) {
        assert!(*first >= 11 && *both >= first + 11, "{first} then {both}");
    }
    // one take, numbered on without gaps, ticks going on, and it plays
    let mut take = Take::open(&rig.take("shot")).unwrap();
    let scan = take.tapes[0].scan();
    assert!(scan.damaged.is_empty(), "{:?}", scan.damaged);
    let player = TakePlayer::new(take);
    assert!(player.damage.is_empty());
    // every record replays: one update of the recording each (a frame is a sample)
    assert!(player.updates() as u64 >= both[0]);
}

#[test]
fn the_tapes_trigger_bit_starts_and_stops_takes() {
    let mut rig = Rig::new("tape-bit", StopRules::SECOND_PULSE, false);
    rig.trigger_bit = true;
    rig.until("the bit going high starts a take", Rig::recording);
    for _ in 0..5 {
        rig.update(); // held high: no new trigger
    }
    assert!(rig.recording());
    rig.trigger_bit = false;
    rig.update();
    rig.trigger_bit = true;
    rig.until("the next rising edge stops it", |r| !r.recording());
    assert_eq!(rig.closed, vec![rig.take("shot1")]);
}

#[test]
fn line_noise_is_not_a_trigger() {
    let mut rig = Rig::new("noise", StopRules::SECOND_PULSE, false);
    // 64 data NULs (and other bytes), then a real break: only the break is a trigger
    rig.line.noise(&[0; 64]).unwrap();
    rig.line.noise(b"\x01\x7f\0 sync box talking \0").unwrap();
    rig.pulse_and_start();
    for _ in 0..10 {
        rig.update();
    }
    assert!(rig.recording(), "{:?}", rig.notices);
    assert!(rig.closed.is_empty(), "{:?}", rig.closed);
    let started: Vec<_> = rig
        .notices
        .iter()
        .filter_map(|n| match n {
            TakeNotice::Recording { dir } | TakeNotice::Appending { dir } => Some(dir),
            _ => None,
        })
        .collect();
    assert_eq!(started.len(), 1, "{:?}", rig.notices);
    assert!(started[0].ends_with("shot1"), "{started:?}");
    assert!(!rig.take("shot2").exists());
}

#[test]
fn a_burst_of_breaks_within_the_debounce_gap_is_one_trigger() {
    let mut rig = Rig::new("bounce", StopRules::SECOND_PULSE, false);
    // a bouncing contact: five breaks at once
    rig.breaks(5);
    rig.until("recording starts", Rig::recording);
    for _ in 0..10 {
        rig.update();
    }
    assert!(rig.recording(), "the bounces stopped it: {:?}", rig.notices);
    assert!(rig.closed.is_empty(), "{:?}", rig.closed);
    // a break after the gap is the second trigger
    rig.pulse();
    rig.until("the second trigger stops it", |r| !r.recording());
    assert_eq!(rig.closed, vec![rig.take("shot1")]);
    assert!(!rig.take("shot2").exists());
    assert_eq!(rig.counter(|c| &c.breaks), 6);
    assert_eq!(rig.counter(|c| &c.triggers), 2);
    assert_eq!(rig.counter(|c| &c.debounced), 4);
}

#[test]
fn nul_bytes_alone_are_told_of_and_start_no_take() {
    let mut rig = Rig::new("nul-only", StopRules::SECOND_PULSE, false);
    // an adapter that delivers each break as a plain 0x00 byte
    rig.line.noise(&[0; 12]).unwrap();
    let noise = |n: &TakeNotice| matches!(n, TakeNotice::TriggerPort(PortProblem::Noise { .. }));
    rig.until("the noise is told of", |r| r.notices.iter().any(noise));
    rig.until("the reader counts all 12", |r| r.counter(|c| &c.data) == 12);
    for _ in 0..20 {
        rig.update();
    }
    let told: Vec<_> = rig.notices.iter().filter(|n| noise(n)).collect();
    assert_eq!(told.len(), 1, "rate-limited: {:?}", rig.notices);
    // told at the first bytes read, naming the port (what it says of breaks and
    // adapters, the notice's own test reads)
    assert!(
        matches!(told[0], TakeNotice::TriggerPort(PortProblem::Noise { path, data: 1..=12 })
            if path == rig.line.path()),
        "{told:?}"
    );
    assert!(!rig.recording(), "{:?}", rig.notices);
    assert!(rig.closed.is_empty());
    assert!(!rig.take("shot1").exists());
    let trigger = rig.app.world().resource::<SerialTrigger>();
    let summary = trigger.line.as_ref().unwrap().counters().summary();
    assert_eq!(
        summary,
        "0 triggers (0 debounced), 12 data bytes, 0 framing/parity errors"
    );
}

#[test]
fn samples_or_the_second_trigger_whichever_comes_first() {
    let mut rig = Rig::new("samples-or-pulse", rules(Some(1000), None, true), false);
    // the second trigger before 1000 samples closes the take
    rig.pulse_and_start();
    for _ in 0..5 {
        rig.update();
    }
    rig.pulse();
    rig.until("the second trigger stops it", |r| !r.recording());
    // … and without one, 1000 samples do
    rig.pulse_and_start();
    for _ in 0..1001 {
        rig.update(); // a frame of each tape each
    }
    assert!(!rig.recording(), "1000 samples did not close it");
    assert_eq!(rig.closed, vec![rig.take("shot1"), rig.take("shot2")]);
    let first = records(&rig.take("shot1"));
    assert!(first.iter().all(|n| *n < 1001), "{first:?}");
    assert_eq!(records(&rig.take("shot2")), vec![1001, 1001]);
}
