//! Serial-port triggered recording over a pty: breaks on the trigger line start and stop
//! takes by each stop rule, numbered or appended; the tapes' trigger bit as a source.

use bevy_app::App;
use bevy_ecs::message::Messages;
use shapewrap::protocol::{DecodeStats, TapeFrame};
use shapewrap::reader::{ReaderEvent, ReceivedFrame};
use shapewrap::sim::{SimPerformer, SimTriggerLine};
use shapewrap::{BodyPart, Calibrations, FedEvents, ShapeWrapPlugin, Subject};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use takes::trigger::{StopRule, TriggerLine, TriggerSettings, TriggeredTakes};
use takes::{SerialTrigger, Take, TakeClosed, TakeNotice, TakePlayer, Takes, TakesPlugin};

const TAPES: [BodyPart; 2] = [BodyPart::LeftArm, BodyPart::Back];

struct Rig {
    app: App,
    line: SimTriggerLine,
    dir: PathBuf,
    trigger_bit: bool,
    serials: [u16; 2],
    notices: Vec<String>,
    closed: Vec<PathBuf>,
}

impl Rig {
    fn new(name: &str, stop: StopRule, append: bool) -> Rig {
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
                machine: TriggeredTakes::new(settings),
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
        };
        rig.until("the trigger port opens", |r| {
            r.notices
                .iter()
                .any(|n| n.contains("trigger port") && n.ends_with("open"))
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
        let notices: Vec<String> = world
            .resource_mut::<Messages<TakeNotice>>()
            .drain()
            .map(|n| n.0)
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

    fn pulse_and_start(&mut self) {
        self.line.pulse().unwrap();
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
    let mut rig = Rig::new("samples", StopRule::Samples(25), false);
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
        stop: StopRule::SecondPulse,
        append: false,
        base: rig.take("shot"),
        from_tapes: false,
    });
    let mut next = next;
    assert_eq!(
        next.pulse(Instant::now()),
        Some(takes::trigger::TriggerAction::Start(rig.take("shot3")))
    );
}

#[test]
fn stop_after_a_time_limit() {
    let limit = Duration::from_millis(300);
    let mut rig = Rig::new("time", StopRule::Time(limit), false);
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
    let mut rig = Rig::new("append", StopRule::SecondPulse, true);
    rig.pulse_and_start();
    for _ in 0..10 {
        rig.update();
    }
    rig.line.pulse().unwrap();
    rig.until("the second trigger stops it", |r| !r.recording());
    let first = records(&rig.take("shot"));
    for _ in 0..5 {
        rig.update(); // not recorded: between takes
    }
    rig.pulse_and_start();
    for _ in 0..10 {
        rig.update();
    }
    rig.line.pulse().unwrap();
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
    assert!(player.len() as u64 >= both[0]);
}

#[test]
fn the_tapes_trigger_bit_starts_and_stops_takes() {
    let mut rig = Rig::new("tape-bit", StopRule::SecondPulse, false);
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
