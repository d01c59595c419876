//! Takes made by hand or damaged on purpose: out-of-range metadata, files of garbage,
//! time stamps and ticks at the ends of their ranges, two recorders after one name.
//! Each is a clear error (or a damaged record) naming the file, never a panic, a hang
//! or memory that grows with the garbage.

use bevy_app::App;
use bevy_ecs::message::Messages;
use shapewrap::protocol::DecodeStats;
use shapewrap::reader::ReceivedFrame;
use shapewrap::sim::SimPerformer;
use shapewrap::{BodyModel, BodyPart, Calibrations, ShapeWrapPlugin, Subject, TapeReadings};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Barrier};
use std::time::{Duration, Instant};
use takes::recorder::RawRecorder;
use takes::rsd::KEPT_ERRORS;
use takes::take::{create_take, rsd_path, META_FILE};
use takes::{
    RecordProblem, RsdError, RsdHeader, RsdReader, RsdWriter, Take, TakeCommand, TakeError,
    TakeNotice, TakePlayer, TakesPlugin,
};

mod common;
use common::{scratch, walk_frame, walk_meta, walk_take};

/// `take.toml` of the take in `dir`, changed by `edit`.
fn edit_meta(dir: &Path, edit: impl FnOnce(&mut toml::Table)) {
    let path = dir.join(META_FILE);
    let mut table: toml::Table = std::fs::read_to_string(&path).unwrap().parse().unwrap();
    edit(&mut table);
    std::fs::write(&path, toml::to_string(&table).unwrap()).unwrap();
}

/// A change to `take.toml`.
type Edit = Box<dyn Fn(&mut toml::Table)>;

fn open_error(dir: &Path) -> TakeError {
    match Take::open(dir) {
        Ok(_) => panic!("{} opened", dir.display()),
        Err(e) => e,
    }
}

/// The file a take's error names, and its reason, for an error of a file's contents (a
/// field out of range, a header that does not fit): the reason is text for people,
/// which names the field.
fn refused_file(error: &TakeError) -> (PathBuf, &str) {
    match error {
        TakeError::Meta { path, reason } | TakeError::Rsd(RsdError::Header { path, reason }) => {
            (path.clone(), reason)
        }
        other => panic!("{other}"),
    }
}

#[test]
fn take_toml_out_of_the_cli_ranges_is_refused_naming_the_field() {
    let dir = scratch("meta-ranges");
    let performer = SimPerformer::new(Subject::default(), 4);
    walk_take(&dir, &performer);
    let original = std::fs::read_to_string(dir.join(META_FILE)).unwrap();
    Take::open(&dir).unwrap();

    let int = toml::Value::Integer;
    let float = toml::Value::Float;
    let cases: Vec<(&str, Edit)> = vec![
        // the hour-long solve: an interval the CLI refuses (--interval 1..=64)
        (
            "interval",
            Box::new(move |t| drop(t.insert("interval".into(), int(4_294_967_295)))),
        ),
        (
            "interval",
            Box::new(move |t| drop(t.insert("interval".into(), int(0)))),
        ),
        (
            "interval",
            Box::new(move |t| drop(t.insert("interval".into(), int(65)))),
        ),
        (
            "rate_hz",
            Box::new(move |t| drop(t.insert("rate_hz".into(), float(1e-300)))),
        ),
        (
            "rate_hz",
            Box::new(move |t| drop(t.insert("rate_hz".into(), float(1e9)))),
        ),
        (
            "rate_hz",
            Box::new(move |t| drop(t.insert("rate_hz".into(), float(f64::NAN)))),
        ),
        (
            "thigh",
            Box::new(move |t| {
                let subject = t["subject"].as_table_mut().unwrap();
                subject.insert("thigh".into(), float(-440.0));
            }),
        ),
        (
            "splay_degrees",
            Box::new(move |t| {
                let subject = t["subject"].as_table_mut().unwrap();
                let hand = subject["hand_geometry"].as_table_mut().unwrap();
                let splay = hand["splay_degrees"].as_array_mut().unwrap();
                splay[0] = float(f64::INFINITY);
            }),
        ),
        (
            "homing",
            Box::new(move |t| {
                let homing = t["homing"].as_array_mut().unwrap();
                homing[0]
                    .as_table_mut()
                    .unwrap()
                    .insert("part".into(), "tail".into());
            }),
        ),
        (
            "homing",
            Box::new(move |t| {
                let homing = t["homing"].as_array_mut().unwrap();
                let counts = homing[1].as_table_mut().unwrap()["counts"]
                    .as_array_mut()
                    .unwrap();
                counts.truncate(3);
            }),
        ),
        (
            "homing",
            Box::new(move |t| {
                let homing = t["homing"].as_array_mut().unwrap();
                let first = homing[0].clone();
                homing.push(first);
            }),
        ),
    ];
    for (field, edit) in cases {
        std::fs::write(dir.join(META_FILE), &original).unwrap();
        edit_meta(&dir, edit);
        let error = open_error(&dir);
        let (file, reason) = refused_file(&error);
        assert_eq!(file, dir.join(META_FILE), "{field}: {error}");
        assert!(reason.contains(field), "{field}: {error}");
    }
    std::fs::write(dir.join(META_FILE), &original).unwrap();
    Take::open(&dir).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_tape_file_out_of_range_or_from_another_take_is_refused() {
    let performer = SimPerformer::new(Subject::default(), 4);
    let meta = walk_meta(&performer);
    for (what, header_edit) in [
        ("rate", (f64::NAN, meta.started_unix_ns)),
        ("rate", (1e-300, meta.started_unix_ns)),
        ("rate", (120.0, meta.started_unix_ns)),
        ("start", (meta.rate_hz, meta.started_unix_ns + 1)),
    ] {
        let dir = scratch("tape-ranges");
        create_take(&dir, &meta, &[performer.calibration(BodyPart::Head)]).unwrap();
        let header = RsdHeader {
            part: BodyPart::Head,
            serial: performer.calibration(BodyPart::Head).serial,
            sensors: walk_frame(&performer, BodyPart::Head, 0).sensor_count() as u16,
            rate_hz: header_edit.0,
            started_unix_ns: header_edit.1,
        };
        let mut writer = RsdWriter::create(&rsd_path(&dir, BodyPart::Head), header).unwrap();
        writer
            .append(0, 0, &walk_frame(&performer, BodyPart::Head, 0))
            .unwrap();
        let error = open_error(&dir);
        let (file, reason) = refused_file(&error);
        assert_eq!(file, rsd_path(&dir, BodyPart::Head), "{what}: {error}");
        assert!(reason.contains(what), "{what}: {error}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// A take whose head tape's file is its header and then `records` records of zeros (a
/// sparse file: no disk used).
fn zero_filled_take(dir: &Path, records: u64) -> std::path::PathBuf {
    let performer = SimPerformer::new(Subject::default(), 4);
    let meta = walk_meta(&performer);
    create_take(dir, &meta, &[performer.calibration(BodyPart::Head)]).unwrap();
    let header = RsdHeader {
        part: BodyPart::Head,
        serial: performer.calibration(BodyPart::Head).serial,
        sensors: walk_frame(&performer, BodyPart::Head, 0).sensor_count() as u16,
        rate_hz: meta.rate_hz,
        started_unix_ns: meta.started_unix_ns,
    };
    let path = rsd_path(dir, BodyPart::Head);
    drop(RsdWriter::create(&path, header).unwrap());
    let file = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
    file.set_len(64 + records * header.record_len() as u64)
        .unwrap();
    path
}

#[test]
fn damaged_records_past_the_first_few_hundred_are_counted_not_kept() {
    // 300,000 damaged records (24 MB of zeros; 10 GB of them is 100 M): the count is
    // exact, the errors kept stop at KEPT_ERRORS, so memory does not grow with the file
    let dir = scratch("zeros");
    const RECORDS: u64 = 300_000;
    let path = zero_filled_take(&dir, RECORDS);
    let mut reader = RsdReader::open(&path).unwrap();
    let scan = reader.scan();
    assert_eq!(scan.intact, 0);
    assert_eq!(scan.damaged.count(), RECORDS);
    assert_eq!(scan.damaged.kept().len(), KEPT_ERRORS);
    let first = &scan.damaged.kept()[0];
    assert!(
        matches!(first, RsdError::Record { path: named, index: 0, offset: 64, .. } if *named == path),
        "{first}"
    );

    let player = TakePlayer::new(Take::open(&dir).unwrap());
    assert!(player.is_empty());
    assert_eq!(player.damage.count(), RECORDS);
    assert_eq!(player.damage.kept().len(), KEPT_ERRORS);

    // what the user sees on opening it: the exact count
    let mut app = App::new();
    app.add_plugins((ShapeWrapPlugin, TakesPlugin));
    app.world_mut()
        .write_message(TakeCommand::Open(dir.clone()));
    app.update();
    let notices: Vec<TakeNotice> = app
        .world_mut()
        .resource_mut::<Messages<TakeNotice>>()
        .drain()
        .collect();
    assert!(
        matches!(
            &notices[0],
            TakeNotice::Opened {
                damaged: Some((RECORDS, _)),
                ..
            }
        ),
        "{notices:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A one-tape take of the head tape whose records carry these ticks and host times.
fn crafted_take(dir: &Path, records: &[(u32, u64)]) {
    let performer = SimPerformer::new(Subject::default(), 4);
    let meta = walk_meta(&performer);
    create_take(dir, &meta, &[performer.calibration(BodyPart::Head)]).unwrap();
    let header = RsdHeader {
        part: BodyPart::Head,
        serial: performer.calibration(BodyPart::Head).serial,
        sensors: walk_frame(&performer, BodyPart::Head, 0).sensor_count() as u16,
        rate_hz: meta.rate_hz,
        started_unix_ns: meta.started_unix_ns,
    };
    let mut writer = RsdWriter::create(&rsd_path(dir, BodyPart::Head), header).unwrap();
    for (k, (tick, host_ns)) in records.iter().enumerate() {
        writer
            .append(*tick, *host_ns, &walk_frame(&performer, BodyPart::Head, k))
            .unwrap();
    }
}

#[test]
fn a_host_time_near_the_end_of_u64_is_damage_not_a_panic_at_play() {
    let dir = scratch("host-ns");
    let started = walk_meta(&SimPerformer::new(Subject::default(), 4)).started_unix_ns;
    // the last one is the latest time stamp the epoch's u64 can hold
    let last_ok = u64::MAX - started;
    crafted_take(
        &dir,
        &[
            (0, 0),
            (1, 10_000_000),
            (2, u64::MAX - 5),
            (3, u64::MAX),
            (4, last_ok),
        ],
    );
    let player = TakePlayer::new(Take::open(&dir).unwrap());
    assert_eq!(player.damage.count(), 2);
    let error = &player.damage.kept()[0];
    // the reason, for people, names the field
    assert!(
        matches!(error, RsdError::Record { path, index: 2, reason, .. }
            if *path == rsd_path(&dir, BodyPart::Head) && reason.contains("host time")),
        "{error}"
    );

    // through the plugin as the studio and `play` run it: land on the last frame, play
    let mut app = App::new();
    app.add_plugins((ShapeWrapPlugin, TakesPlugin));
    for command in [
        TakeCommand::Open(dir.clone()),
        TakeCommand::Seek(usize::MAX),
        TakeCommand::Play,
        TakeCommand::Rewind,
        TakeCommand::FastForward,
    ] {
        app.world_mut().write_message(command);
        app.update();
        std::thread::sleep(Duration::from_millis(2));
        app.update();
    }
    let takes = app.world().resource::<takes::Takes>();
    let player = takes.player.as_ref().unwrap();
    let last = player.len() - 1;
    // counted from the first sample, frame 1, 10 ms into the take
    assert_eq!(
        player.frame_time(last),
        Duration::from_nanos(last_ok - 10_000_000)
    );
    // a frame's time never goes back
    for frame in 1..player.len() {
        assert!(player.frame_time(frame) >= player.frame_time(frame - 1));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn latest_head_frame(performer: &SimPerformer, k: usize) -> TapeReadings {
    let mut readings = TapeReadings::default();
    readings.latest[BodyPart::Head.index()] = Some(ReceivedFrame {
        part: BodyPart::Head,
        frame: walk_frame(performer, BodyPart::Head, k),
        received: Instant::now(),
        decode: DecodeStats::default(),
    });
    readings
}

#[test]
fn appending_after_the_last_tick_or_record_number_is_an_error() {
    let performer = SimPerformer::new(Subject::default(), 4);
    // the last tick there is: no tick is left for the append
    let dir = scratch("last-tick");
    crafted_take(&dir, &[(0, 0), (u32::MAX, 10_000_000)]);
    let error = match RawRecorder::resume(&dir, &latest_head_frame(&performer, 2)) {
        Ok(_) => panic!("appended after tick {}", u32::MAX),
        Err(e) => e,
    };
    let (file, reason) = refused_file(&error);
    assert_eq!(file, rsd_path(&dir, BodyPart::Head), "{error}");
    assert!(reason.contains("tick 4294967295"), "{error}");
    let _ = std::fs::remove_dir_all(&dir);

    // one tick left: the append records it, then says that the ticks ran out
    let dir = scratch("one-tick-left");
    crafted_take(&dir, &[(0, 0), (u32::MAX - 2, 10_000_000)]);
    let mut recorder = RawRecorder::resume(&dir, &latest_head_frame(&performer, 2)).unwrap();
    let readings = latest_head_frame(&performer, 3);
    let frames: Vec<ReceivedFrame> = readings.latest.iter().flatten().copied().collect();
    assert!(recorder.record(&frames).is_empty());
    let problems = recorder.record(&frames);
    assert!(
        matches!(
            problems[..],
            [RecordProblem::OutOfTicks { tick: u32::MAX, .. }]
        ),
        "{problems:?}"
    );
    assert!(recorder.record(&frames).is_empty(), "said once");
    assert!(recorder.finish().is_empty());
    let mut reader = RsdReader::open(&rsd_path(&dir, BodyPart::Head)).unwrap();
    assert_eq!(reader.len(), 4);
    assert_eq!(reader.read(3).unwrap().tick, u32::MAX);
    let _ = std::fs::remove_dir_all(&dir);

    // a file of 2^32 records (sparse) has no record number left for another
    let dir = scratch("last-record");
    let path = zero_filled_take(&dir, u64::from(u32::MAX) + 1);
    let error = match RsdWriter::append_to(&path) {
        Ok(writer) => panic!("appending as record {}", writer.records()),
        Err(e) => e,
    };
    assert!(
        matches!(&error, RsdError::Full { path: named, records: 4_294_967_296 } if *named == path),
        "{error}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn two_recorders_racing_for_one_take_name_never_overwrite_each_other() {
    let performer = SimPerformer::new(Subject::default(), 4);
    let calibrations = Calibrations(std::array::from_fn(|i| {
        Some(performer.calibration(BodyPart::ALL[i]).clone())
    }));
    let calibrations = Arc::new(calibrations);
    let readings = Arc::new(latest_head_frame(&performer, 0));
    for round in 0..40 {
        let dir = scratch(&format!("race-{round}"));
        let barrier = Arc::new(Barrier::new(2));
        let racers: Vec<_> = [100.0, 120.0]
            .into_iter()
            .map(|rate_hz| {
                let (dir, barrier) = (dir.clone(), barrier.clone());
                let (calibrations, readings) = (calibrations.clone(), readings.clone());
                std::thread::spawn(move || {
                    let model = BodyModel::new(Subject::default(), 5);
                    barrier.wait();
                    RawRecorder::start(
                        &dir,
                        rate_hz,
                        &model,
                        &shapewrap::HomingCounts::default(),
                        &calibrations,
                        &readings,
                    )
                    .map(|recorder| (rate_hz, recorder.finish()))
                })
            })
            .collect();
        let results: Vec<_> = racers.into_iter().map(|r| r.join().unwrap()).collect();
        let winners: Vec<f64> = results
            .iter()
            .filter_map(|r| r.as_ref().ok().map(|(rate, _)| *rate))
            .collect();
        assert_eq!(
            winners.len(),
            1,
            "round {round}: both recorded into one take"
        );
        let loser = results.iter().find_map(|r| r.as_ref().err()).unwrap();
        assert!(
            matches!(loser, TakeError::Exists { path } if *path == dir),
            "{loser}"
        );
        // the winner's take, whole
        let take = Take::open(&dir).unwrap();
        assert_eq!(take.meta.rate_hz, winners[0], "round {round}");
        assert_eq!(take.tapes[0].len(), 1);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// A take of an earlier shapestudio keeps its calibrations as `tape-<serial>.toml`: it is
/// refused naming them and the command that converts them, not played without them.
#[test]
fn a_take_with_former_calibration_files_names_the_converter() {
    let dir = scratch("former-calibrations");
    zero_filled_take(&dir, 1);
    let serial = SimPerformer::new(Subject::default(), 4)
        .calibration(BodyPart::Head)
        .serial;
    for name in [format!("tape-{serial}.mst"), format!("tape-{serial}.cal")] {
        std::fs::remove_file(dir.join(name)).unwrap();
    }
    std::fs::write(dir.join(format!("tape-{serial}.toml")), "serial = 1\n").unwrap();
    let error = Take::open(&dir).err().expect("refused");
    assert!(
        matches!(
            &error,
            TakeError::Calibration(shapewrap::calibration::CalibrationError::Suit(
                shapewrap::vendor::suit::SuitError::OnlyProjectCalibrations { .. }
            ))
        ),
        "{error}"
    );
    assert!(
        error
            .to_string()
            .contains("shapestudio convert-calibration"),
        "{error}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
