//! A take opened while the suit is live: the take replaces the live tapes in the
//! pipeline until it is closed (the readers keep their ports but feed nothing), as in
//! ShapeRecorder; then live capture comes back as it was.

use bevy_app::App;
use bevy_ecs::message::Messages;
use shapewrap::reader::{ReaderConfig, SuitReader};
use shapewrap::sim::{Motion, SimConfig, SimPerformer, SimSuit};
use shapewrap::{
    BodyPart, BodyPose, CalibrationDir, HomingCounts, ShapeWrapPlugin, Subject, SuitCommand,
    SuitInput, SuitNotice, TapeStatuses,
};
use std::time::{Duration, Instant};
use takes::{TakeCommand, TakeNotice, Takes, TakesPlugin};

mod common;
use common::{expected_pose, pose_error, scratch, walk_take, FRAMES};

/// One update a few milliseconds after the last, as the studio's capture runs: the
/// live tapes' frames (100 a second each) arrive between them.
fn update(app: &mut App) {
    std::thread::sleep(Duration::from_millis(3));
    app.update();
    app.world_mut()
        .resource_mut::<Messages<TakeNotice>>()
        .clear();
}

fn frames_taken_in(app: &App) -> u64 {
    app.world()
        .resource::<TapeStatuses>()
        .0
        .iter()
        .map(|s| s.frames)
        .sum()
}

#[test]
fn an_open_take_replaces_the_live_suit_until_it_is_closed() {
    let take = scratch("live-take");
    let performer = SimPerformer::new(Subject::default(), 4);
    walk_take(&take, &performer);
    let expected: Vec<BodyPose> = (0..FRAMES).map(|k| expected_pose(&performer, k)).collect();

    // the live suit walking, calibrated and homed
    let calibration_dir = scratch("live-cal");
    let sim = SimSuit::start(SimConfig {
        motion: Motion::Walk,
        ..SimConfig::default()
    })
    .unwrap();
    sim.write_calibrations(&calibration_dir).unwrap();
    let mut app = App::new();
    app.add_plugins((ShapeWrapPlugin, TakesPlugin))
        .insert_resource(SuitInput(SuitReader::start(
            sim.port_configs(),
            ReaderConfig::default(),
        )))
        .insert_resource(CalibrationDir(Some(calibration_dir.clone())));
    let deadline = Instant::now() + Duration::from_secs(30);
    while !app
        .world()
        .resource::<TapeStatuses>()
        .0
        .iter()
        .all(|s| s.connected && s.frames > 20)
    {
        assert!(
            Instant::now() < deadline,
            "the simulated suit never came up"
        );
        update(&mut app);
    }
    app.world_mut().write_message(SuitCommand::CaptureHoming);
    update(&mut app);
    let live_homing = app.world().resource::<HomingCounts>().clone();
    assert!(live_homing.0.is_some());

    // the take open: every update shows the take's pose of the frame it is on, and
    // nothing of the live suit comes in, whatever the transport does
    app.world_mut()
        .write_message(TakeCommand::Open(take.clone()));
    update(&mut app);
    // the take's calibrations are its own: no flat capture into them
    let calibration_files = |dir: &std::path::Path| -> Vec<Vec<u8>> {
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        files.sort();
        files.iter().map(|p| std::fs::read(p).unwrap()).collect()
    };
    let take_files = calibration_files(&take);
    app.world_mut()
        .write_message(SuitCommand::CaptureFlat { frames: 1 });
    app.update();
    let said: Vec<SuitNotice> = app
        .world_mut()
        .resource_mut::<Messages<SuitNotice>>()
        .drain()
        .collect();
    assert!(
        said.contains(&SuitNotice::FlatNotChangedTakeOpen),
        "{said:?}"
    );
    let taken_in_at_open = frames_taken_in(&app);
    let script = [
        TakeCommand::StepForward,
        TakeCommand::StepForward,
        TakeCommand::Seek(30),
        TakeCommand::StepBack,
        TakeCommand::Play,
    ];
    let mut shown = Vec::new();
    for k in 0..150 {
        if k % 20 == 0 {
            if let Some(command) = script.get(k / 20) {
                app.world_mut().write_message(command.clone());
            }
        }
        update(&mut app);
        let takes = app.world().resource::<Takes>();
        let frame = takes.player.as_ref().unwrap().position().unwrap();
        let pose = app.world().resource::<BodyPose>();
        let error = pose_error(pose, &expected[frame]);
        assert!(
            error < 1e-3,
            "update {k}: the pose is {error} mm from frame {frame} of the take"
        );
        shown.push(frame);
    }
    assert!(shown.contains(&2) && shown.contains(&29), "{shown:?}");
    assert_eq!(*shown.last().unwrap(), FRAMES - 1, "played to the end");
    // the take's own frames only: each tape's are at most the take's
    let taken_in = frames_taken_in(&app) - taken_in_at_open;
    assert!(
        taken_in <= 8 * 2 * FRAMES as u64,
        "{taken_in} frames taken in from a take of {FRAMES} frames of 8 tapes"
    );
    assert!(
        calibration_files(&take) == take_files,
        "the take's calibrations changed"
    );
    let statuses = app.world().resource::<TapeStatuses>();
    let head = statuses.get(BodyPart::Head);
    assert!(
        head.path.as_ref().is_some_and(|p| p.starts_with(&take)),
        "{:?}",
        head.path
    );

    // closed: the live suit again, with its calibration and homing
    app.world_mut().write_message(TakeCommand::Close);
    update(&mut app);
    let before = frames_taken_in(&app);
    let pose_at_close = app.world().resource::<BodyPose>().clone();
    let deadline = Instant::now() + Duration::from_secs(10);
    while frames_taken_in(&app) < before + 80 {
        assert!(Instant::now() < deadline, "live capture never came back");
        update(&mut app);
    }
    let statuses = app.world().resource::<TapeStatuses>();
    assert!(statuses.0.iter().all(|s| s.connected));
    assert_eq!(
        statuses.get(BodyPart::Head).path.as_deref(),
        Some(sim.port_path(BodyPart::Head).as_path())
    );
    assert_eq!(*app.world().resource::<HomingCounts>(), live_homing);
    assert_eq!(
        app.world().resource::<CalibrationDir>().0.as_deref(),
        Some(calibration_dir.as_path())
    );
    let pose = app.world().resource::<BodyPose>();
    assert!(
        pose_error(pose, &pose_at_close) > 1.0,
        "the pose follows the live walk"
    );
    for dir in [take, calibration_dir] {
        let _ = std::fs::remove_dir_all(dir);
    }
}
