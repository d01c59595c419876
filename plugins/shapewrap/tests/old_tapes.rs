//! The older 57600-baud tapes (`VENDOR.md` §4.2): simulated ones captured through their
//! own reader, alone and beside 115200-baud tapes; a reader of the wrong protocol gets no
//! frames; a hand-played tape that cuts an answer short or says too much costs that frame
//! only; and the protocol comes from the tape's settings file.

use serialport::{SerialPort, TTYPort};
use shapewrap::protocol::old::{poll_byte, OldTape};
use shapewrap::protocol::{Protocol, ProtocolError, TapeFrame};
use shapewrap::reader::{PortConfig, ReaderConfig, ReaderEvent, ReceivedFrame, SuitReader};
use shapewrap::sim::{script_sample, Motion, SimClock, SimConfig, SimSuit};
use shapewrap::vendor::container::Document;
use shapewrap::vendor::tape_settings::SettingsFile;
use shapewrap::BodyPart;
use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const RATE: f32 = 100.0;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A lockstep suit of these tapes, `old` of them on the 57600-baud protocol, walking.
fn suit(name: &str, parts: &[BodyPart], old: &[BodyPart], samples: usize, garbage: f64) -> SimSuit {
    SimSuit::start(SimConfig {
        parts: parts.to_vec(),
        old_protocol: old.to_vec(),
        clock: SimClock::Lockstep {
            rate_hz: RATE,
            script: vec![(Motion::Walk, samples)],
        },
        garbage,
        link_dir: Some(temp_dir(name)),
        ..SimConfig::default()
    })
    .expect("simulated suit")
}

/// Polling as fast as the tapes answer, with time to spare for each answer: on a busy
/// machine a late answer would cost a 57600-baud frame.
fn reader(ports: Vec<PortConfig>, response_timeout: Duration) -> SuitReader {
    SuitReader::start(
        ports,
        ReaderConfig {
            poll_hz: 0.0,
            response_timeout,
            raise_priority: false,
            ..ReaderConfig::default()
        },
    )
}

/// Every tape's frames until each of `parts` has `n`.
fn frames(
    reader: &SuitReader,
    parts: &[BodyPart],
    n: usize,
) -> BTreeMap<BodyPart, Vec<ReceivedFrame>> {
    let mut got: BTreeMap<BodyPart, Vec<ReceivedFrame>> = BTreeMap::new();
    let deadline = Instant::now() + Duration::from_secs(120);
    while parts.iter().any(|p| got.get(p).map_or(0, Vec::len) < n) {
        assert!(Instant::now() < deadline, "frames so far: {got:?}");
        match reader.events().recv_timeout(Duration::from_secs(10)) {
            Ok(ReaderEvent::Frame(f)) => got.entry(f.part).or_default().push(f),
            Ok(_) => {}
            Err(e) => panic!("no frames: {e}"),
        }
    }
    got
}

/// The counts the simulated tape sent for lockstep sample `k`.
fn sample_counts(sim: &SimSuit, part: BodyPart, k: usize) -> Vec<u16> {
    let (motion, t) = script_sample(&[(Motion::Walk, usize::MAX)], k as u64, RATE);
    sim.performer().counts(part, motion, t)
}

#[test]
fn a_57600_baud_simulated_tape_is_captured_through_its_own_reader() {
    let part = BodyPart::LeftArm;
    let sim = suit("old-tape-alone", &[part], &[part], 1000, 0.0);
    let serial = sim.performer().calibration(part).serial;
    let ports = sim.port_configs();
    let sensors = sim.performer().calibration(part).sensors();
    let tape = OldTape::new(sensors, serial).unwrap();
    assert_eq!(ports[0].protocol, Protocol::Old57600(tape));
    assert_eq!(ports[0].baud(), 57_600);

    let reader = reader(ports, Duration::from_secs(1));
    let got = frames(&reader, &[part], 120);
    drop(reader);
    let list = &got[&part];
    for (k, received) in list.iter().enumerate() {
        let frame = &received.frame;
        assert_eq!(frame.serial, serial, "frame {k}: the configured serial");
        assert_eq!(frame.sensor_count(), sensors);
        assert_eq!((frame.counter, frame.timer), (None, None));
        assert_eq!(frame.counts(), sample_counts(&sim, part, k), "frame {k}");
        assert_eq!(received.decode.frames, k as u64 + 1);
        assert_eq!(received.decode.dropped_frames, 0, "frame {k}");
        assert_eq!(received.decode.skipped_bytes, 0, "frame {k}");
    }
    assert!(sim.frames_sent(part) >= list.len() as u64);
    // each frame a poll per LED group, every one the byte the vendor sends for its group
    assert!(sim.polls_answered() >= (sensors / 8) as u64 * list.len() as u64);
    assert_eq!(sim.unanswered_bytes(part), 0);
}

#[test]
fn a_reader_of_the_other_protocol_gets_no_frames() {
    let (old, new) = (BodyPart::RightArm, BodyPart::RightLeg);
    let sim = suit("old-tape-wrong-reader", &[old, new], &[old], 1000, 0.0);
    let tape = OldTape::new(32, sim.performer().calibration(new).serial).unwrap();
    // each port read with the other's protocol
    let ports = vec![
        PortConfig::new(old, sim.port_path(old)),
        PortConfig::new(new, sim.port_path(new)).with_protocol(Protocol::Old57600(tape)),
    ];
    let reader = reader(ports, Duration::from_millis(20));
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut events = Vec::new();
    while sim.unanswered_bytes(old) < 20 || sim.unanswered_bytes(new) < 20 {
        assert!(
            Instant::now() < deadline,
            "the tapes heard no polls: {events:?}"
        );
        events.extend(reader.events().recv_timeout(Duration::from_millis(100)));
    }
    events.extend(reader.events().try_iter());
    drop(reader);
    assert!(
        !events.iter().any(|e| matches!(e, ReaderEvent::Frame(_))),
        "{events:?}"
    );
    assert!(events
        .iter()
        .any(|e| matches!(e, ReaderEvent::Connected { part, .. } if *part == old)));
    assert_eq!((sim.frames_sent(old), sim.frames_sent(new)), (0, 0));
}

#[test]
fn a_mixed_suit_reads_its_old_tape_beside_the_new_ones() {
    let parts = [BodyPart::Back, BodyPart::LeftArm, BodyPart::RightLeg];
    let sim = suit("old-tape-mixed", &parts, &[BodyPart::LeftArm], 1000, 0.0);
    let ports = sim.port_configs();
    let protocols: Vec<bool> = ports
        .iter()
        .map(|p| matches!(p.protocol, Protocol::Old57600(_)))
        .collect();
    assert_eq!(protocols, [false, true, false]);
    let reader = reader(ports, Duration::from_secs(1));
    let got = frames(&reader, &parts, 80);
    drop(reader);
    for part in parts {
        let serial = sim.performer().calibration(part).serial;
        for (k, received) in got[&part].iter().enumerate() {
            let frame: &TapeFrame = &received.frame;
            assert_eq!(frame.serial, serial, "{part} frame {k}");
            assert_eq!(
                frame.counts(),
                sample_counts(&sim, part, k),
                "{part} frame {k}"
            );
            // the new tapes' serials are extended: their frames carry the sample index
            let old = part == BodyPart::LeftArm;
            assert_eq!(frame.counter.is_none(), old, "{part}");
            if let Some(counter) = frame.counter {
                assert_eq!(counter as usize, k, "{part} frame {k}");
            }
        }
    }
}

/// Answers cut short and answers with bytes nobody asked for, now and then: every frame
/// that comes through is one the tape sent, whole and in order, and the faults are
/// counted.
#[test]
fn a_noisy_57600_baud_line_loses_only_the_damaged_frames() {
    let part = BodyPart::Head;
    let sim = suit("old-tape-noisy", &[part], &[part], 100_000, 0.08);
    let reader = reader(sim.port_configs(), Duration::from_millis(200));
    let got = frames(&reader, &[part], 150);
    drop(reader);
    let list = &got[&part];
    let mut next = 0;
    for (n, received) in list.iter().enumerate() {
        let counts = received.frame.counts();
        let k = (next..next + 60)
            .find(|k| sample_counts(&sim, part, *k) == counts)
            .unwrap_or_else(|| panic!("frame {n} is no sample from {next} on"));
        next = k + 1;
    }
    let stats = list.last().unwrap().decode;
    assert_eq!(stats.frames as usize, list.len());
    assert!(
        stats.cut_short > 0 && stats.dropped_frames > stats.cut_short,
        "{stats:?}"
    );
    assert!(next > list.len(), "samples were lost to the faults");
}

/// A tape played by hand on a pty: each poll byte checked, each answer as scripted.
struct HandTape {
    master: TTYPort,
    _slave: TTYPort,
    path: PathBuf,
}

impl HandTape {
    fn new() -> HandTape {
        let (mut master, slave) = TTYPort::pair().unwrap();
        master.set_timeout(Duration::from_millis(50)).unwrap();
        let path = slave.name().unwrap().into();
        HandTape {
            master,
            _slave: slave,
            path,
        }
    }

    /// Waits for the next poll byte and answers it.
    fn answer(&mut self, expected: u8, answer: &[u8]) {
        let deadline = Instant::now() + Duration::from_secs(30);
        let mut byte = [0u8];
        loop {
            assert!(Instant::now() < deadline, "no poll {expected:#04x}");
            match self.master.read(&mut byte) {
                Ok(1) => break,
                _ => continue,
            }
        }
        assert_eq!(byte[0], expected, "the poll byte");
        self.master.write_all(answer).unwrap();
        self.master.flush().unwrap();
    }
}

/// Two LED groups' blocks whose counts all read `value`.
fn blocks(value: u16) -> Vec<u8> {
    value.to_be_bytes().repeat(16)
}

#[test]
fn a_fault_costs_its_frame_and_the_reader_starts_over_at_the_next_poll() {
    let mut tape = HandTape::new();
    let old = OldTape::new(16, 321).unwrap();
    let reader = reader(
        vec![PortConfig::new(BodyPart::Back, &tape.path).with_protocol(Protocol::Old57600(old))],
        Duration::from_millis(500),
    );
    let (first, second) = (poll_byte(0), poll_byte(1));
    assert_eq!((first, second), (0x21, 0x23));
    // cut short: the second group's answer stops after 5 bytes
    let a = blocks(1111);
    tape.answer(first, &a[..16]);
    tape.answer(second, &a[16..21]);
    // whole
    let b = blocks(2222);
    tape.answer(first, &b[..16]);
    tape.answer(second, &b[16..]);
    // bytes left over: three more than the first group's 16
    let c = blocks(3333);
    let mut overlong = c[..16].to_vec();
    overlong.extend_from_slice(&[0xAA, 0xBB, 0xCC]);
    tape.answer(first, &overlong);
    // whole again: the first poll starts it, whatever came before
    let d = blocks(4444);
    tape.answer(first, &d[..16]);
    tape.answer(second, &d[16..]);

    let got = frames(&reader, &[BodyPart::Back], 2);
    drop(reader);
    let list = &got[&BodyPart::Back];
    let counts: Vec<u16> = list.iter().map(|f| f.frame.counts()[0]).collect();
    assert_eq!(counts, [2222, 4444]);
    assert!(list
        .iter()
        .all(|f| f.frame.serial == 321 && f.frame.sensor_count() == 16));
    let (after_b, after_d) = (list[0].decode, list[1].decode);
    assert_eq!(
        (after_b.frames, after_b.dropped_frames, after_b.cut_short),
        (1, 1, 1)
    );
    assert_eq!(after_b.skipped_bytes, 21, "the cut frame's bytes");
    assert_eq!(
        (after_d.frames, after_d.dropped_frames, after_d.cut_short),
        (2, 2, 1)
    );
    assert_eq!(after_d.skipped_bytes, 21 + 19, "and the overlong frame's");
}

fn settings_with_baud(line: &str) -> Result<Protocol, ProtocolError> {
    let path = Path::new("tests/data/vendor/sdk/back.mst");
    let text = std::fs::read_to_string(path)
        .unwrap()
        .replace("baud rate 115200", line);
    let file = SettingsFile::from_document(path, Document::parse(text.into_bytes())).unwrap();
    Protocol::for_tape(&file.settings)
}

#[test]
fn the_settings_baud_rate_chooses_the_protocol() {
    assert_eq!(
        settings_with_baud("baud rate 115200"),
        Ok(Protocol::New115200)
    );
    let old = settings_with_baud("baud rate 57600").unwrap();
    assert_eq!(old, Protocol::Old57600(OldTape::new(8, 5001).unwrap()));
    assert_eq!(old.baud(), 57_600);
    assert_eq!(
        settings_with_baud("baud rate 0"),
        Err(ProtocolError::Playback)
    );
}
