//! The VCR transport over a take, through the suit pipeline as the studio runs it: each
//! landing shows exactly the pose of its frame.

use bevy_app::App;
use bevy_ecs::message::Messages;
use shapewrap::protocol::TapeFrame;
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyModel, BodyPart, BodyPose, Joint, ShapeWrapPlugin, Subject};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use takes::take::{create_take, rsd_path, HomingCounts, TakeMeta};
use takes::{RsdHeader, RsdWriter, Take, TakeCommand, TakeNotice, TakePlayer, TakesPlugin};

const FRAMES: usize = 50;

/// A take of a walk, one frame of every tape per tick, 10 ms apart.
fn walk_take(dir: &Path, performer: &SimPerformer) {
    let homing = performer.all_counts(Motion::Homing, 0.0);
    let meta = TakeMeta {
        name: "walk".into(),
        started_unix_ns: 1_765_000_000_000_000_000,
        rate_hz: 100.0,
        interval: 5,
        subject: Subject::default(),
        homing: BodyPart::ALL
            .iter()
            .map(|p| HomingCounts {
                part: p.name().into(),
                counts: homing[p.index()].clone(),
            })
            .collect(),
    };
    let calibrations: Vec<_> = BodyPart::ALL
        .iter()
        .map(|p| performer.calibration(*p))
        .collect();
    create_take(dir, &meta, &calibrations).unwrap();
    let mut writers: Vec<RsdWriter> = BodyPart::ALL
        .iter()
        .map(|part| {
            let header = RsdHeader {
                part: *part,
                serial: performer.calibration(*part).serial,
                sensors: homing[part.index()].len() as u16,
                rate_hz: 100.0,
                started_unix_ns: meta.started_unix_ns,
            };
            RsdWriter::create(&rsd_path(dir, *part), header).unwrap()
        })
        .collect();
    for k in 0..FRAMES {
        let counts = performer.all_counts(Motion::Walk, k as f32 / 100.0);
        for (part, writer) in BodyPart::ALL.iter().zip(&mut writers) {
            let frame = TapeFrame::new(writer.header().serial, &counts[part.index()]);
            writer
                .append(k as u32, k as u64 * 10_000_000, &frame)
                .unwrap();
        }
    }
}

/// The pose of frame `k`, solved directly from the simulator's counts.
fn expected_pose(performer: &SimPerformer, k: usize) -> BodyPose {
    let angles = |motion, t| -> Vec<Vec<_>> {
        let counts = performer.all_counts(motion, t);
        BodyPart::ALL
            .iter()
            .map(|p| {
                performer
                    .calibration(*p)
                    .angles(&counts[p.index()])
                    .unwrap()
            })
            .collect()
    };
    let mut model = BodyModel::new(Subject::default(), 5);
    let homing = angles(Motion::Homing, 0.0);
    model.capture_homing(&std::array::from_fn(|i| Some(homing[i].as_slice())));
    let sample = angles(Motion::Walk, k as f32 / 100.0);
    let mut pose = BodyPose::default();
    model.solve(
        &std::array::from_fn(|i| Some(sample[i].as_slice())),
        &mut pose,
    );
    pose
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vcr-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn command(app: &mut App, command: TakeCommand) -> Vec<String> {
    app.world_mut().write_message(command);
    app.update();
    app.world_mut()
        .resource_mut::<Messages<TakeNotice>>()
        .drain()
        .map(|n| n.0)
        .collect()
}

fn position(app: &App) -> Option<usize> {
    app.world()
        .resource::<takes::Takes>()
        .player
        .as_ref()
        .and_then(|p| p.position())
}

fn assert_shows(app: &App, performer: &SimPerformer, k: usize) {
    assert_eq!(position(app), Some(k));
    let pose = app.world().resource::<BodyPose>();
    let expected = expected_pose(performer, k);
    for &joint in Joint::ALL.iter() {
        let error = pose.position(joint).distance(expected.position(joint));
        assert!(error < 1e-3, "frame {k}: {joint} off by {error} mm");
    }
}

#[test]
fn steps_seeks_and_rewind_land_on_exact_frames() {
    let dir = scratch("steps");
    let performer = SimPerformer::new(Subject::default(), 4);
    walk_take(&dir, &performer);
    let mut app = App::new();
    app.add_plugins((ShapeWrapPlugin, TakesPlugin));

    let notices = command(&mut app, TakeCommand::Open(dir.clone()));
    assert!(notices[0].contains("50 frames of 8 tapes"), "{notices:?}");
    assert_shows(&app, &performer, 0);
    for _ in 0..3 {
        command(&mut app, TakeCommand::StepForward);
    }
    assert_shows(&app, &performer, 3);
    command(&mut app, TakeCommand::StepBack);
    assert_shows(&app, &performer, 2);
    command(&mut app, TakeCommand::Seek(40));
    assert_shows(&app, &performer, 40);
    command(&mut app, TakeCommand::StepBack);
    assert_shows(&app, &performer, 39);
    command(&mut app, TakeCommand::Seek(1000));
    assert_shows(&app, &performer, FRAMES - 1);
    command(&mut app, TakeCommand::StepForward);
    assert_shows(&app, &performer, FRAMES - 1);
    command(&mut app, TakeCommand::Rewind);
    assert_shows(&app, &performer, 0);
    command(&mut app, TakeCommand::StepBack);
    assert_shows(&app, &performer, 0);

    // a bad path is a notice, not a crash; the open take stays
    let notices = command(&mut app, TakeCommand::Open(dir.join("nothing")));
    assert!(notices[0].contains("cannot open the take"), "{notices:?}");
    assert_eq!(position(&app), Some(0));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn play_and_fast_forward_follow_the_take_clock() {
    let dir = scratch("play");
    let performer = SimPerformer::new(Subject::default(), 4);
    walk_take(&dir, &performer);
    let mut player = TakePlayer::new(Take::open(&dir).unwrap());
    let start = Instant::now();
    assert_eq!(player.seek(0).len(), 8);
    player.play(1.0);
    assert!(player.due(start).is_empty(), "frame 0 is shown already");
    // 100 ms of real time: ten frames of 10 ms, each of 8 tapes
    assert_eq!(player.due(start + Duration::from_millis(100)).len(), 80);
    assert_eq!(player.position(), Some(10));
    player.stop();
    assert!(player.due(start + Duration::from_secs(5)).is_empty());
    assert_eq!(player.position(), Some(10));
    // fast-forward: four times as far in the same time
    let again = start + Duration::from_secs(10);
    player.play(takes::player::FAST_FORWARD);
    player.due(again);
    player.due(again + Duration::from_millis(50));
    assert_eq!(player.position(), Some(30));
    // playing to the end stops there
    player.due(again + Duration::from_secs(60));
    assert_eq!(player.position(), Some(FRAMES - 1));
    assert_eq!(player.transport(), takes::Transport::Stopped);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn while_recording_only_stop_works() {
    let dir = scratch("recording");
    let mut app = App::new();
    app.add_plugins((ShapeWrapPlugin, TakesPlugin));
    let notices = command(&mut app, TakeCommand::StartRecording(dir.clone()));
    assert!(notices[0].contains("recording raw data"), "{notices:?}");
    for refused in [
        TakeCommand::Play,
        TakeCommand::Rewind,
        TakeCommand::Open(dir.clone()),
    ] {
        let notices = command(&mut app, refused);
        assert!(notices[0].contains("refused: recording"), "{notices:?}");
    }
    let notices = command(&mut app, TakeCommand::Stop);
    assert!(notices[0].contains("0 raw frames"), "{notices:?}");
    // the folder is a take now, and recording into it again is refused
    assert!(dir.join("take.toml").exists());
    let notices = command(&mut app, TakeCommand::StartRecording(dir.clone()));
    assert!(notices[0].contains("never overwritten"), "{notices:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
