//! The ECS pipeline on a simulated suit running in real time: statuses, calibration
//! commands, an unplugged tape, a noisy line.

use bevy_app::{App, Update};
use bevy_ecs::prelude::*;
use shapewrap::body::FitError;
use shapewrap::plugin::{CalibrationChange, FlatCancel, FlatSaved, TapeRefusal};
use shapewrap::reader::{PortProblem, ReaderConfig, SuitReader};
use shapewrap::sim::{Motion, SimConfig, SimSuit, SIM_SERIALS};
use shapewrap::{
    BodyPart, BodyPose, CalibrationDir, ShapeWrapPlugin, SuitCommand, SuitInput, SuitNotice,
    TapeCalibration, TapeProblem, TapeStatuses,
};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Each tape's files written into `dir`, their flat counts 123 off the truth (stale, so
/// that a capture visibly changes them); the calibrations as saved.
fn write_stale(sim: &SimSuit, parts: &[BodyPart], dir: &Path) -> Vec<TapeCalibration> {
    parts
        .iter()
        .map(|part| {
            sim.performer().tape(*part).write_into(dir).unwrap();
            let mut cal = TapeCalibration::load_for(dir, SIM_SERIALS[part.index()]).unwrap();
            let flat = cal.flat().iter().map(|f| f + 123).collect();
            assert!(cal.set_flat(flat));
            cal.save_flat().unwrap();
            cal
        })
        .collect()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Everything the suit said, kept for the test to read.
#[derive(Resource, Default)]
struct Said(Vec<SuitNotice>);

fn keep_notices(mut notices: MessageReader<SuitNotice>, mut said: ResMut<Said>) {
    said.0.extend(notices.read().cloned());
}

/// The tape a notice is about, for the notices that name one.
fn part_of(notice: &SuitNotice) -> Option<BodyPart> {
    match notice {
        SuitNotice::Connected { part, .. }
        | SuitNotice::Disconnected { part, .. }
        | SuitNotice::TapeSilent { part, .. }
        | SuitNotice::FlatTapeRefused { part, .. }
        | SuitNotice::FlatCaptured { part, .. }
        | SuitNotice::PreviousFlatRestored { part, .. }
        | SuitNotice::PreviousFlatNotRestored { part, .. } => Some(*part),
        _ => None,
    }
}

fn flat_captured(notice: &SuitNotice) -> bool {
    matches!(notice, SuitNotice::FlatCaptured { .. })
}

fn flat_not_captured(notice: &SuitNotice) -> bool {
    matches!(notice, SuitNotice::FlatNotCaptured { .. })
}

fn app_on(sim: &SimSuit, cal_dir: PathBuf) -> App {
    let ports = sim.port_configs();
    let mut app = App::new();
    app.add_plugins(ShapeWrapPlugin)
        .insert_resource(SuitInput(SuitReader::start(ports, ReaderConfig::default())))
        .insert_resource(CalibrationDir(Some(cal_dir)))
        .init_resource::<Said>()
        .add_systems(Update, keep_notices);
    app
}

/// Updates the app until `done` holds, failing after `limit`.
fn run_until(app: &mut App, limit: Duration, what: &str, mut done: impl FnMut(&mut App) -> bool) {
    let deadline = Instant::now() + limit;
    loop {
        app.update();
        if done(app) {
            return;
        }
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn statuses(app: &App) -> &TapeStatuses {
    app.world().resource::<TapeStatuses>()
}

fn notices(app: &mut App) -> Vec<SuitNotice> {
    std::mem::take(&mut app.world_mut().resource_mut::<Said>().0)
}

#[test]
fn an_unplugged_tape_is_reported_and_picked_up_again() {
    let cal_dir = temp_dir("pipeline-unplug-cal");
    let mut sim = SimSuit::start(SimConfig {
        link_dir: Some(temp_dir("pipeline-unplug-ports")),
        motion: Motion::Walk,
        ..SimConfig::default()
    })
    .unwrap();
    sim.write_calibrations(&cal_dir).unwrap();
    let mut app = app_on(&sim, cal_dir.clone());

    run_until(&mut app, Duration::from_secs(20), "all tapes", |app| {
        statuses(app)
            .0
            .iter()
            .all(|s| s.connected && s.frames > 120)
    });
    let status = statuses(&app);
    for part in BodyPart::ALL {
        let s = status.get(part);
        assert!(
            (80.0..=120.0).contains(&s.rate_hz),
            "{part}: {} Hz",
            s.rate_hz
        );
        assert_eq!(s.dropped, 0, "{part}");
        assert!(s.problem.is_none(), "{part}: {:?}", s.problem);
    }
    let pose = app.world().resource::<BodyPose>();
    assert!(BodyPart::ALL.iter().all(|p| pose.is_present(*p)));

    let leg_port = sim
        .port_configs()
        .into_iter()
        .find(|port| port.part == BodyPart::LeftLeg)
        .unwrap()
        .path;
    sim.unplug(BodyPart::LeftLeg);
    let before: Vec<u64> = statuses(&app).0.iter().map(|s| s.frames).collect();
    run_until(&mut app, Duration::from_secs(10), "the disconnect", |app| {
        !statuses(app).get(BodyPart::LeftLeg).connected
    });
    let leg = BodyPart::LeftLeg.index();
    let frozen = statuses(&app).0[leg].frames;
    // the other tapes keep delivering while the leg is gone
    let t = Instant::now();
    run_until(&mut app, Duration::from_secs(10), "the others", |_| {
        t.elapsed() > Duration::from_millis(600)
    });
    let s = statuses(&app);
    assert!(!s.0[leg].connected);
    assert_eq!(s.0[leg].frames, frozen);
    // lost, or failing to open again: either way the leg's own port is named
    assert!(
        matches!(
            &s.0[leg].problem,
            Some(TapeProblem::Port(
                PortProblem::Lost { path, .. } | PortProblem::CannotOpen { path, .. }
            )) if *path == leg_port
        ),
        "{:?}",
        s.0[leg].problem
    );
    for part in BodyPart::ALL.iter().filter(|p| **p != BodyPart::LeftLeg) {
        assert!(
            s.0[part.index()].frames > before[part.index()] + 40,
            "{part} stalled"
        );
    }
    assert!(!app
        .world()
        .resource::<BodyPose>()
        .is_present(BodyPart::LeftLeg));
    let said = notices(&mut app);
    assert!(
        said.iter().any(|n| matches!(
            n,
            SuitNotice::Disconnected {
                part: BodyPart::LeftLeg,
                reason: PortProblem::Lost { .. },
            }
        )),
        "{said:?}"
    );

    sim.plug(BodyPart::LeftLeg).unwrap();
    run_until(&mut app, Duration::from_secs(10), "the reconnect", |app| {
        let s = statuses(app).get(BodyPart::LeftLeg);
        s.connected && s.frames > frozen + 20
    });
    assert!(app
        .world()
        .resource::<BodyPose>()
        .is_present(BodyPart::LeftLeg));
    let _ = std::fs::remove_dir_all(cal_dir);
}

#[test]
fn flat_and_homing_capture_through_commands() {
    let cal_dir = temp_dir("pipeline-capture-cal");
    let sim = SimSuit::start(SimConfig {
        link_dir: Some(temp_dir("pipeline-capture-ports")),
        motion: Motion::Flat,
        ..SimConfig::default()
    })
    .unwrap();
    // the files' offsets are stale: a capture must put the true ones back
    write_stale(&sim, &BodyPart::ALL, &cal_dir);
    let mut app = app_on(&sim, cal_dir.clone());
    run_until(&mut app, Duration::from_secs(20), "all tapes", |app| {
        statuses(app).0.iter().all(|s| s.connected && s.frames > 5)
    });
    app.world_mut()
        .write_message(SuitCommand::CaptureFlat { frames: 20 });
    let mut said = Vec::new();
    run_until(&mut app, Duration::from_secs(10), "flat capture", |app| {
        said.extend(notices(app));
        said.iter().filter(|n| flat_captured(n)).count() == 8
    });
    for part in BodyPart::ALL {
        let truth = sim.performer().calibration(part);
        let saved = TapeCalibration::load_for(&cal_dir, truth.serial).unwrap();
        assert_eq!(saved.flat(), truth.flat(), "{part}");
    }

    sim.set_motion(Motion::Homing);
    std::thread::sleep(Duration::from_millis(100));
    let t = Instant::now();
    run_until(&mut app, Duration::from_secs(5), "homing pose", |_| {
        t.elapsed() > Duration::from_millis(200)
    });
    // and every tape's frames of the new pose in, however busy the machine is (frames
    // queued from the flat pose read as flat; the mounts bend every tape but the gloves')
    run_until(&mut app, Duration::from_secs(10), "homing frames", |app| {
        let readings = app.world().resource::<shapewrap::TapeReadings>();
        let calibrations = app.world().resource::<shapewrap::Calibrations>();
        BodyPart::ALL.iter().filter(|p| !p.is_hand()).all(|p| {
            let latest = readings.latest[p.index()].map(|r| r.frame.counts().to_vec());
            let flat = calibrations.0[p.index()]
                .as_ref()
                .map(|c| c.flat().iter().map(|f| *f as u16).collect::<Vec<u16>>());
            latest.is_some() && latest != flat
        })
    });
    app.world_mut().write_message(SuitCommand::CaptureHoming);
    run_until(&mut app, Duration::from_secs(5), "homing", |app| {
        app.world().resource::<shapewrap::BodyModel>().is_homed()
    });
    let model = app.world().resource::<shapewrap::BodyModel>();
    for (j, (found, truth)) in model
        .mounts()
        .iter()
        .zip(sim.performer().mounts())
        .enumerate()
    {
        let off = found.angle_between(*truth);
        assert!(off < 2e-3, "joint {j}: mount {off} rad off");
    }
    let _ = std::fs::remove_dir_all(cal_dir);
}

#[test]
fn garbage_on_the_line_costs_only_damaged_frames() {
    let cal_dir = temp_dir("pipeline-garbage-cal");
    let sim = SimSuit::start(SimConfig {
        link_dir: Some(temp_dir("pipeline-garbage-ports")),
        parts: vec![BodyPart::Back, BodyPart::RightArm],
        garbage: 0.3,
        motion: Motion::ArmWave,
        ..SimConfig::default()
    })
    .unwrap();
    sim.write_calibrations(&cal_dir).unwrap();
    let mut app = app_on(&sim, cal_dir.clone());
    run_until(&mut app, Duration::from_secs(20), "frames", |app| {
        let s = statuses(app);
        [BodyPart::Back, BodyPart::RightArm]
            .iter()
            .all(|p| s.get(*p).frames > 150)
    });
    let s = statuses(&app);
    for part in [BodyPart::Back, BodyPart::RightArm] {
        let st = s.get(part);
        assert!(st.dropped > 0 && st.skipped_bytes > 0, "{part}: {st:?}");
        // three responses in ten carry garbage; one in four or so lands between frames
        let share = st.dropped as f64 / (st.dropped + st.frames) as f64;
        assert!(
            (0.1..0.45).contains(&share),
            "{part}: {} dropped, {} good",
            st.dropped,
            st.frames
        );
    }
    let pose = app.world().resource::<BodyPose>();
    assert!(pose.positions.iter().all(|p| p.is_finite()));
    let _ = std::fs::remove_dir_all(cal_dir);
}

#[test]
fn a_tape_whose_link_file_does_not_fit_is_named_and_the_other_tapes_go_on() {
    let cal_dir = temp_dir("pipeline-short-cal");
    let sim = SimSuit::start(SimConfig {
        link_dir: Some(temp_dir("pipeline-short-ports")),
        motion: Motion::Homing,
        ..SimConfig::default()
    })
    .unwrap();
    sim.write_calibrations(&cal_dir).unwrap();
    // a link file that is valid on its own, with one bone fewer than an arm tape has
    let arm = sim.performer().tape(BodyPart::LeftArm);
    let link = arm.settings.linfile.as_ref().unwrap().file_name().unwrap();
    let link = cal_dir.join(link);
    let text = std::fs::read_to_string(&link).unwrap();
    let mut lines: Vec<String> = text.split("\r\n").map(str::to_owned).collect();
    let bones = lines
        .iter_mut()
        .find(|l| l.starts_with("tape_bonelength_mm"))
        .unwrap();
    let mut tokens: Vec<&str> = bones.split(' ').collect();
    tokens[10] = "0.000000"; // the finger (item 0 is the lead)
    *bones = tokens.join(" ");
    std::fs::write(&link, lines.join("\r\n")).unwrap();
    let mut app = app_on(&sim, cal_dir.clone());
    run_until(&mut app, Duration::from_secs(20), "all tapes", |app| {
        statuses(app).0.iter().all(|s| s.connected && s.frames > 20)
    });
    app.world_mut().write_message(SuitCommand::CaptureHoming);
    run_until(&mut app, Duration::from_secs(5), "homing", |app| {
        app.world().resource::<shapewrap::BodyModel>().is_homed()
    });
    let frames: Vec<u64> = statuses(&app).0.iter().map(|s| s.frames).collect();
    run_until(&mut app, Duration::from_secs(10), "more frames", |app| {
        statuses(app)
            .0
            .iter()
            .zip(&frames)
            .all(|(s, before)| s.frames > before + 20)
    });
    let status = statuses(&app).get(BodyPart::LeftArm);
    match &status.problem {
        Some(TapeProblem::Layout(FitError::BoneCount {
            part,
            placed_by,
            found,
            expected,
            ..
        })) => {
            assert_eq!((*part, *found, *expected), (BodyPart::LeftArm, 8, 9));
            assert!(
                placed_by.contains(&link.display().to_string()),
                "{placed_by}"
            );
        }
        other => panic!("{other:?}"),
    }
    let pose = app.world().resource::<BodyPose>();
    assert!(!pose.is_present(BodyPart::LeftArm));
    for part in BodyPart::ALL.iter().filter(|p| **p != BodyPart::LeftArm) {
        assert!(pose.is_present(*part), "{part}");
        assert!(statuses(&app).get(*part).problem.is_none(), "{part}");
    }
    assert!(pose.positions.iter().all(|p| p.is_finite()));
    let _ = std::fs::remove_dir_all(cal_dir);
}

/// Updates for a while, taking in the frames of the motion just set, so that a capture
/// asked for next reads the new motion rather than frames queued from the old.
fn settle(app: &mut App) {
    let t = Instant::now();
    run_until(app, Duration::from_secs(5), "the new motion", |_| {
        t.elapsed() > Duration::from_millis(300)
    });
}

/// Every tape's calibration file, as its bytes.
fn calibration_files(dir: &std::path::Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "cal"))
        .map(|p| {
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect();
    files.sort();
    files
}

#[test]
fn flat_offsets_are_refused_while_the_performer_moves_and_restorable_once_taken() {
    let cal_dir = temp_dir("pipeline-flat-refused-cal");
    let sim = SimSuit::start(SimConfig {
        motion: Motion::Homing,
        ..SimConfig::default()
    })
    .unwrap();
    // stale offsets on file, so that a capture visibly changes them
    let stale = write_stale(&sim, &BodyPart::ALL, &cal_dir);
    let before = calibration_files(&cal_dir);
    assert_eq!(before.len(), 8);
    let mut app = app_on(&sim, cal_dir.clone());
    run_until(&mut app, Duration::from_secs(20), "all tapes", |app| {
        statuses(app).0.iter().all(|s| s.connected && s.frames > 5)
    });
    app.world_mut().write_message(SuitCommand::CaptureHoming);
    run_until(&mut app, Duration::from_secs(5), "homing", |app| {
        app.world().resource::<shapewrap::BodyModel>().is_homed()
    });
    let model = |app: &App| app.world().resource::<shapewrap::BodyModel>().clone();

    // mid-squat: the tapes bend as the frames come in
    sim.set_motion(Motion::Squat);
    settle(&mut app);
    app.world_mut()
        .write_message(SuitCommand::CaptureFlat { frames: 20 });
    let mut said = Vec::new();
    run_until(&mut app, Duration::from_secs(10), "the refusal", |app| {
        said.extend(notices(app));
        said.iter().any(flat_not_captured)
    });
    assert!(
        said.iter().any(|n| matches!(
            n,
            SuitNotice::FlatTapeRefused {
                why: TapeRefusal::NotStill { .. },
                ..
            }
        )),
        "{said:?}"
    );
    assert!(!said.iter().any(flat_captured), "{said:?}");
    assert_eq!(calibration_files(&cal_dir), before, "no file touched");
    assert!(!model(&app).homing_stale());

    // lying flat and still: taken, the old files kept beside the new
    sim.set_motion(Motion::Flat);
    settle(&mut app);
    notices(&mut app);
    app.world_mut()
        .write_message(SuitCommand::CaptureFlat { frames: 20 });
    let mut said = Vec::new();
    run_until(&mut app, Duration::from_secs(10), "flat capture", |app| {
        said.extend(notices(app));
        said.iter().any(|n| {
            *n == SuitNotice::HomingStale {
                why: CalibrationChange::FlatOffsetsCaptured,
            }
        })
    });
    // each saved, the file it replaced kept as `.previous`
    let kept_previous = |n: &&SuitNotice| {
        matches!(n, SuitNotice::FlatCaptured {
            saved: FlatSaved::To { previous, .. },
            ..
        } if previous.extension().is_some_and(|e| e == "previous"))
    };
    assert_eq!(said.iter().filter(kept_previous).count(), 8, "{said:?}");
    assert!(model(&app).is_homed() && model(&app).homing_stale());
    for (part, old) in BodyPart::ALL.iter().zip(&stale) {
        let truth = sim.performer().calibration(*part);
        let saved = TapeCalibration::load_for(&cal_dir, truth.serial).unwrap();
        assert_eq!(saved.flat(), truth.flat(), "{part}");
        let kept = saved.load_previous().unwrap();
        assert_eq!(&kept, old, "{part}");
    }

    // and back
    app.world_mut()
        .write_message(SuitCommand::RestorePreviousFlat);
    let mut said = Vec::new();
    run_until(&mut app, Duration::from_secs(5), "the restore", |app| {
        said.extend(notices(app));
        said.iter()
            .filter(|n| matches!(n, SuitNotice::PreviousFlatRestored { .. }))
            .count()
            == 8
    });
    for old in &stale {
        assert_eq!(
            &TapeCalibration::load_for(&cal_dir, old.serial).unwrap(),
            old
        );
    }
    assert_eq!(
        calibration_files(&cal_dir),
        before,
        "the files as they were"
    );
    assert!(model(&app).homing_stale());
    // homing again clears it
    app.world_mut().write_message(SuitCommand::CaptureHoming);
    app.update();
    assert!(!model(&app).homing_stale());
    let _ = std::fs::remove_dir_all(cal_dir);
}

#[test]
fn a_poll_rate_too_small_for_a_duration_does_not_stop_the_reader() {
    use shapewrap::reader::ReaderEvent;
    let sim = SimSuit::start(SimConfig {
        parts: vec![BodyPart::Back],
        ..SimConfig::default()
    })
    .unwrap();
    let reader = SuitReader::start(
        sim.port_configs(),
        ReaderConfig {
            poll_hz: 1e-300,
            ..ReaderConfig::default()
        },
    );
    // the first poll goes at once, the next one MAX_POLL_PERIOD later
    let mut frames = 0;
    while frames < 2 {
        match reader.events().recv_timeout(Duration::from_secs(5)) {
            Ok(ReaderEvent::Frame(_)) => frames += 1,
            Ok(_) => {}
            Err(e) => panic!("the reader stopped after {frames} frames: {e}"),
        }
    }
}

#[test]
fn a_silent_tape_refuses_the_flat_capture_and_a_later_one_can_start() {
    use serialport::SerialPort;
    use shapewrap::reader::PortConfig;
    use shapewrap::FlatCaptureLimit;
    let cal_dir = temp_dir("pipeline-silent-cal");
    let sim = SimSuit::start(SimConfig {
        link_dir: Some(temp_dir("pipeline-silent-ports")),
        parts: vec![BodyPart::Back, BodyPart::LeftLeg],
        motion: Motion::Flat,
        ..SimConfig::default()
    })
    .unwrap();
    sim.write_calibrations(&cal_dir).unwrap();
    // the right leg's port opens, but nothing answers on it (the tape switched off)
    let (_master, silent) = serialport::TTYPort::pair().unwrap();
    let mut ports = sim.port_configs();
    ports.push(PortConfig::new(BodyPart::RightLeg, silent.name().unwrap()));
    let mut app = App::new();
    app.add_plugins(ShapeWrapPlugin)
        .insert_resource(SuitInput(SuitReader::start(ports, ReaderConfig::default())))
        .insert_resource(CalibrationDir(Some(cal_dir.clone())))
        .insert_resource(FlatCaptureLimit(Duration::from_millis(500)))
        .init_resource::<Said>()
        .add_systems(Update, keep_notices);
    run_until(&mut app, Duration::from_secs(20), "the tapes", |app| {
        let s = statuses(app);
        s.get(BodyPart::RightLeg).connected
            && [BodyPart::Back, BodyPart::LeftLeg]
                .iter()
                .all(|p| s.get(*p).connected && s.get(*p).frames > 5)
    });
    let before = calibration_files(&cal_dir);
    for attempt in 0..2 {
        notices(&mut app);
        app.world_mut()
            .write_message(SuitCommand::CaptureFlat { frames: 20 });
        let mut said = Vec::new();
        run_until(&mut app, Duration::from_secs(10), "the refusal", |app| {
            said.extend(notices(app));
            said.iter().any(flat_not_captured)
        });
        let silent = SuitNotice::TapeSilent {
            part: BodyPart::RightLeg,
            limit: Duration::from_millis(500),
            got: 0,
            wanted: 20,
        };
        assert!(said.contains(&silent), "attempt {attempt}: {said:?}");
        // nothing about the tapes that answer, and no capture taken or left running
        assert!(
            !said.iter().any(|n| *n == SuitNotice::FlatCaptureUnderWay
                || matches!(part_of(n), Some(BodyPart::Back | BodyPart::LeftLeg))
                || flat_captured(n)),
            "attempt {attempt}: {said:?}"
        );
        assert_eq!(calibration_files(&cal_dir), before, "no file touched");
    }
    drop(silent);
    let _ = std::fs::remove_dir_all(cal_dir);
}

/// Every frame the pipeline took in, as a take records them.
#[derive(Resource, Default)]
struct Taken(Vec<shapewrap::reader::ReceivedFrame>);

fn keep_frames(readings: Res<shapewrap::TapeReadings>, mut taken: ResMut<Taken>) {
    taken.0.extend(readings.received.iter().copied());
}

#[test]
fn opening_a_take_cancels_a_flat_capture_under_way() {
    use shapewrap::reader::ReaderEvent;
    use shapewrap::{FedEvents, ReadersMuted};
    let cal_dir = temp_dir("pipeline-take-cancel-cal");
    let take_dir = temp_dir("pipeline-take-cancel-take");
    let sim = SimSuit::start(SimConfig {
        link_dir: Some(temp_dir("pipeline-take-cancel-ports")),
        parts: vec![BodyPart::Back, BodyPart::RightArm],
        motion: Motion::Flat,
        ..SimConfig::default()
    })
    .unwrap();
    sim.write_calibrations(&cal_dir).unwrap();
    // the take's own calibration files, their offsets unlike the live ones
    write_stale(&sim, sim.parts(), &take_dir);
    let take_files = calibration_files(&take_dir);
    let live_files = calibration_files(&cal_dir);
    let mut app = app_on(&sim, cal_dir.clone());
    app.init_resource::<Taken>()
        .add_systems(Update, keep_frames);
    run_until(&mut app, Duration::from_secs(20), "frames", |app| {
        let s = statuses(app);
        [BodyPart::Back, BodyPart::RightArm]
            .iter()
            .all(|p| s.get(*p).frames > 60)
    });
    let recorded = std::mem::take(&mut app.world_mut().resource_mut::<Taken>().0);
    notices(&mut app);
    app.world_mut()
        .write_message(SuitCommand::CaptureFlat { frames: 20 });
    app.update();
    // the next update opens a take, as the takes plugin does: the readers muted, the
    // take's folder for the calibrations, its frames fed
    {
        let world = app.world_mut();
        world.resource_mut::<ReadersMuted>().0 = true;
        world.resource_mut::<CalibrationDir>().0 = Some(take_dir.clone());
        world
            .resource_mut::<FedEvents>()
            .0
            .extend(recorded.into_iter().map(ReaderEvent::Frame));
    }
    let mut said = Vec::new();
    for _ in 0..60 {
        app.update();
        said.extend(notices(&mut app));
    }
    assert_eq!(calibration_files(&take_dir), take_files, "the take's files");
    assert_eq!(calibration_files(&cal_dir), live_files, "the live files");
    let previous: Vec<_> = std::fs::read_dir(&take_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(".previous"))
        .collect();
    assert!(previous.is_empty(), "{previous:?}");
    assert!(
        said.contains(&SuitNotice::FlatCaptureCancelled {
            why: FlatCancel::TakeOpened,
        }),
        "{said:?}"
    );
    assert!(!said.iter().any(flat_captured), "{said:?}");
    let _ = std::fs::remove_dir_all(cal_dir);
    let _ = std::fs::remove_dir_all(take_dir);
}
