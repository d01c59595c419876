//! The VCR transport over a take, through the suit pipeline as the studio runs it: each
//! landing shows exactly the pose of its frame.

use bevy_app::App;
use bevy_ecs::message::Messages;
use shapewrap::sim::SimPerformer;
use shapewrap::{BodyPose, Joint, ShapeWrapPlugin, Subject};
use std::time::{Duration, Instant};
use takes::{Take, TakeCommand, TakeError, TakeNotice, TakePlayer, TakesPlugin};

mod common;
use common::{expected_pose, walk_take, FRAMES};

fn scratch(name: &str) -> std::path::PathBuf {
    common::scratch(&format!("vcr-{name}"))
}

fn command(app: &mut App, command: TakeCommand) -> Vec<TakeNotice> {
    app.world_mut().write_message(command);
    app.update();
    app.world_mut()
        .resource_mut::<Messages<TakeNotice>>()
        .drain()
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
    assert!(
        matches!(
            notices[0],
            TakeNotice::Opened {
                frames: 50,
                tapes: 8,
                ..
            }
        ),
        "{notices:?}"
    );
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
    assert!(
        matches!(notices[0], TakeNotice::CannotOpen { .. }),
        "{notices:?}"
    );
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
    assert_eq!(notices[0], TakeNotice::Recording { dir: dir.clone() });
    for refused in [
        TakeCommand::Play,
        TakeCommand::Rewind,
        TakeCommand::Open(dir.clone()),
    ] {
        let notices = command(&mut app, refused.clone());
        assert_eq!(notices[0], TakeNotice::Refused { command: refused });
    }
    let notices = command(&mut app, TakeCommand::Stop);
    assert!(
        matches!(notices[0], TakeNotice::Finished { frames: 0, .. }),
        "{notices:?}"
    );
    // the folder is a take now, and recording into it again is refused
    assert!(dir.join("take.toml").exists());
    let notices = command(&mut app, TakeCommand::StartRecording(dir.clone()));
    assert!(
        matches!(&notices[0], TakeNotice::CannotRecord { dir: named, why }
            if *named == dir && matches!(**why, TakeError::Exists { .. })),
        "{notices:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The joint data written from a take: each sample's time stamp and pose.
struct Samples(std::sync::Arc<std::sync::Mutex<Vec<(f64, BodyPose)>>>);

impl export::PoseWriter for Samples {
    fn write_pose(&mut self, pose: &BodyPose, time_ms: f64) -> std::io::Result<()> {
        self.0.lock().unwrap().push((time_ms, pose.clone()));
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// A take as the studio records one: the tapes' frames arrive one at a time, each
/// taken in by an update of its own (eight updates a period), 10 ms apart per tape
/// with a little jitter, and one period where the computer stalled for 35 ms.
fn studio_take(dir: &std::path::Path, performer: &SimPerformer, samples: usize) {
    let meta = common::walk_meta(performer);
    let mut writers = common::take_writers(dir, performer, &meta);
    let mut tick = 0;
    for k in 0..samples {
        let stall = if k >= 40 { 35_000_000 } else { 0 };
        for (i, part) in shapewrap::BodyPart::ALL.iter().enumerate() {
            let jitter = [0, 300_000, 700_000][(k + i) % 3];
            let host_ns = (k as u64 * 10_000_000) + i as u64 * 1_100_000 + jitter + stall;
            writers[i]
                .append(tick, host_ns, &common::walk_frame(performer, *part, k))
                .unwrap();
            tick += 1;
        }
    }
}

#[test]
fn a_frame_is_a_sample_of_the_joint_data_and_its_time_the_samples_time_stamp() {
    let dir = scratch("samples");
    let performer = SimPerformer::new(Subject::default(), 4);
    studio_take(&dir, &performer, 120);

    // the joint data made from it, as `shapestudio export` makes it
    let written = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let mut recording = export::JointRecording::new(100.0);
    recording.add(Box::new(Samples(written.clone())), "samples".into());
    let mut app = App::new();
    app.insert_resource(takes::Takes {
        offline: true,
        ..takes::Takes::new(100.0)
    })
    .add_plugins((ShapeWrapPlugin, TakesPlugin, export::ExportPlugin))
    .insert_resource(recording);
    command(&mut app, TakeCommand::Open(dir.clone()));
    app.world_mut()
        .resource_mut::<export::JointRecording>()
        .start();
    let player = |app: &App| {
        let takes = app.world().resource::<takes::Takes>();
        let player = takes.player.as_ref().unwrap();
        (player.has_next_update(), player.updates(), player.len())
    };
    while player(&app).0 {
        app.update();
    }
    let (_, updates, frames) = player(&app);
    let samples = std::mem::take(&mut *written.lock().unwrap());
    assert_eq!(updates, 120 * 8);
    // frame 0, then one frame per sample (and at most one after the last sample)
    assert!(
        frames == samples.len() + 1 || frames == samples.len() + 2,
        "{frames} frames, {} samples",
        samples.len()
    );
    assert!(samples.len() > 100, "{} samples", samples.len());

    // opened for playback: each frame's time is its sample's time stamp, and one Step
    // lands on the next sample's pose
    let mut app = App::new();
    app.add_plugins((ShapeWrapPlugin, TakesPlugin));
    command(&mut app, TakeCommand::Open(dir.clone()));
    for (k, (time_ms, pose)) in samples.iter().enumerate() {
        let frame = k + 1;
        command(&mut app, TakeCommand::StepForward);
        assert_eq!(position(&app), Some(frame));
        let takes = app.world().resource::<takes::Takes>();
        let player = takes.player.as_ref().unwrap();
        let time = player.frame_time(frame).as_secs_f64() * 1000.0;
        assert!(
            (time - time_ms).abs() < 1e-6,
            "frame {frame}: {time} ms, its sample {time_ms} ms"
        );
        let error = common::pose_error(app.world().resource::<BodyPose>(), pose);
        assert!(error < 1e-3, "frame {frame}: {error} mm from its sample");
    }
    let takes = app.world().resource::<takes::Takes>();
    let player = takes.player.as_ref().unwrap();
    let last_sample_ms = samples.last().unwrap().0;
    let duration_ms = player.duration().as_secs_f64() * 1000.0;
    assert!(
        duration_ms >= last_sample_ms && duration_ms < last_sample_ms + 10.0,
        "{duration_ms} ms, the last sample at {last_sample_ms} ms"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
