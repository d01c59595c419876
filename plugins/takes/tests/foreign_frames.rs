//! A frame of another tape on a tape's line (after a reconnect, or junk the decoder
//! took for a frame) is skipped and counted; the tape's own frames go on being recorded.

use bevy_app::App;
use bevy_ecs::message::Messages;
use shapewrap::protocol::{DecodeStats, TapeFrame};
use shapewrap::reader::{ReaderEvent, ReceivedFrame};
use shapewrap::sim::SimPerformer;
use shapewrap::{BodyPart, Calibrations, FedEvents, ShapeWrapPlugin, Subject};
use std::time::Instant;
use takes::{RecordProblem, Take, TakeCommand, TakeNotice, Takes, TakesPlugin};

fn feed(app: &mut App, part: BodyPart, serial: u16, sensors: usize) -> Vec<TakeNotice> {
    let frame = TapeFrame::new(serial, &vec![2000; sensors]);
    app.world_mut()
        .resource_mut::<FedEvents>()
        .0
        .push(ReaderEvent::Frame(ReceivedFrame {
            part,
            frame,
            received: Instant::now(),
            decode: DecodeStats::default(),
        }));
    app.update();
    app.world_mut()
        .resource_mut::<Messages<TakeNotice>>()
        .drain()
        .collect()
}

/// What the recording met: told as it went, and at its close.
fn problems(notices: &[TakeNotice]) -> Vec<&RecordProblem> {
    notices
        .iter()
        .flat_map(|notice| match notice {
            TakeNotice::Recorder(problem) => std::slice::from_ref(problem),
            TakeNotice::Finished { problems, .. } => problems.as_slice(),
            _ => &[],
        })
        .collect()
}

/// A frame of tape `serial` was told of as skipped.
fn told_skipped(notices: &[TakeNotice], serial: u16) -> bool {
    problems(notices)
        .iter()
        .any(|p| matches!(p, RecordProblem::ForeignFrame { serial: s, .. } if *s == serial))
}

/// The count of frames of another tape skipped, told at the close.
fn skipped_at_the_close(notices: &[TakeNotice]) -> Option<u64> {
    problems(notices).iter().find_map(|p| match p {
        RecordProblem::ForeignSkipped { frames, .. } => Some(*frames),
        _ => None,
    })
}

#[test]
fn a_foreign_frame_is_skipped_and_the_tape_goes_on_recording() {
    let dir = std::env::temp_dir().join(format!("foreign-frames-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let take = dir.join("take");
    // a tape of 32 sensors
    let part = BodyPart::LeftLeg;
    let performer = SimPerformer::new(Subject::default(), 2);
    let own = performer.calibration(part).serial;
    let sensors = 32;
    let mut calibrations = Calibrations::default();
    calibrations.0[part.index()] = Some(performer.calibration(part).clone());
    let mut app = App::new();
    app.add_plugins((ShapeWrapPlugin, TakesPlugin))
        .insert_resource(calibrations);
    let mut notices = feed(&mut app, part, own, sensors);
    app.world_mut()
        .resource_mut::<Messages<TakeCommand>>()
        .write(TakeCommand::StartRecording(take.clone()));
    for _ in 0..10 {
        notices.extend(feed(&mut app, part, own, sensors));
    }
    assert!(
        app.world().resource::<Takes>().is_recording(),
        "{notices:?}"
    );
    // another serial, then another sensor count, then the tape's own again
    notices.extend(feed(&mut app, part, own + 1, sensors));
    notices.extend(feed(&mut app, part, own, 16));
    for _ in 0..10 {
        notices.extend(feed(&mut app, part, own, sensors));
    }
    app.world_mut()
        .resource_mut::<Messages<TakeCommand>>()
        .write(TakeCommand::Stop);
    notices.extend(feed(&mut app, part, own, sensors));
    assert!(!app.world().resource::<Takes>().is_recording());

    let mut opened = Take::open(&take).unwrap();
    let tape = &mut opened.tapes[0];
    assert_eq!(tape.header().serial, own);
    // frame 0, then the 20 frames of its own
    assert_eq!(tape.len(), 21, "{notices:?}");
    let scan = tape.scan();
    assert!(scan.damaged.is_empty(), "{:?}", scan.damaged);
    assert!(
        !problems(&notices).iter().any(|p| matches!(
            p,
            RecordProblem::TapeStopped { .. } | RecordProblem::OutOfTicks { .. }
        )),
        "{notices:?}"
    );
    assert!(told_skipped(&notices, own + 1), "{notices:?}");
    assert_eq!(
        skipped_at_the_close(&notices),
        Some(2),
        "the count at the end: {notices:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A take started on a suit with `part` calibrated, frames fed by `steps`, stopped; the
/// notices, and the take opened.
fn record(
    name: &str,
    setup: impl FnOnce(&mut App, &std::path::Path),
    before: &[(u16, usize)],
    after: &[(u16, usize)],
) -> (Vec<TakeNotice>, Result<Take, takes::TakeError>) {
    let dir = std::env::temp_dir().join(format!("foreign-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let take = dir.join("take");
    // a tape of 32 sensors
    let part = BodyPart::LeftLeg;
    let mut app = App::new();
    app.add_plugins((ShapeWrapPlugin, TakesPlugin));
    setup(&mut app, &dir);
    let mut notices = Vec::new();
    for (serial, sensors) in before {
        notices.extend(feed(&mut app, part, *serial, *sensors));
    }
    app.world_mut()
        .resource_mut::<Messages<TakeCommand>>()
        .write(TakeCommand::StartRecording(take.clone()));
    for (serial, sensors) in after {
        notices.extend(feed(&mut app, part, *serial, *sensors));
    }
    assert!(
        app.world().resource::<Takes>().is_recording(),
        "{notices:?}"
    );
    app.world_mut()
        .resource_mut::<Messages<TakeCommand>>()
        .write(TakeCommand::Stop);
    app.update();
    notices.extend(
        app.world_mut()
            .resource_mut::<Messages<TakeNotice>>()
            .drain(),
    );
    assert!(!app.world().resource::<Takes>().is_recording());
    let opened = Take::open(&take);
    let _ = std::fs::remove_dir_all(&dir);
    (notices, opened)
}

/// The first frame after Start is another tape's (the tape was reconnecting when the take
/// started): the file is the calibrated tape's all the same, and the take opens.
#[test]
fn a_foreign_first_frame_is_skipped_and_the_take_opens() {
    // a tape of 32 sensors
    let part = BodyPart::LeftLeg;
    let performer = SimPerformer::new(Subject::default(), 2);
    let own = performer.calibration(part).serial;
    let mut calibrations = Calibrations::default();
    calibrations.0[part.index()] = Some(performer.calibration(part).clone());
    let mut after = vec![(own + 1, 32)];
    after.extend([(own, 32); 10]);
    let (notices, opened) = record(
        "first",
        |app, _| {
            app.insert_resource(calibrations);
        },
        &[],
        &after,
    );
    let mut opened = opened.unwrap_or_else(|e| panic!("{e}: {notices:?}"));
    let tape = &mut opened.tapes[0];
    assert_eq!((tape.header().serial, tape.header().sensors), (own, 32));
    // the 10 frames of its own, not the other tape's
    assert_eq!(tape.len(), 10, "{notices:?}");
    assert!(tape.scan().damaged.is_empty());
    assert!(told_skipped(&notices, own + 1), "{notices:?}");
    assert_eq!(
        skipped_at_the_close(&notices),
        Some(1),
        "the count at the end: {notices:?}"
    );
}

/// The port's latest frame when the take started was another tape's, so the pipeline
/// had no calibration for it: the tape is recorded once its own calibration is loaded
/// again (copied into the take then), and the take opens.
#[test]
fn a_tape_calibrated_after_the_start_is_recorded_from_then() {
    // a tape of 32 sensors
    let part = BodyPart::LeftLeg;
    let performer = SimPerformer::new(Subject::default(), 2);
    let own = performer.calibration(part).serial;
    let calibration = performer.calibration(part).clone();
    let mut after = vec![(own + 1, 32)];
    after.extend([(own, 32); 10]);
    let (notices, opened) = record(
        "later",
        |app, dir| {
            let calibrations_dir = dir.join("calibrations");
            std::fs::create_dir_all(&calibrations_dir).unwrap();
            calibration.write_into(&calibrations_dir).unwrap();
            app.insert_resource(shapewrap::CalibrationDir(Some(calibrations_dir)));
        },
        &[(own, 32), (own + 1, 32)],
        &after,
    );
    let mut opened = opened.unwrap_or_else(|e| panic!("{e}: {notices:?}"));
    let tape = &mut opened.tapes[0];
    assert_eq!((tape.header().serial, tape.header().sensors), (own, 32));
    assert_eq!(tape.len(), 10, "{notices:?}");
    assert!(
        problems(&notices)
            .iter()
            .any(|p| matches!(p, RecordProblem::Uncalibrated { .. })),
        "{notices:?}"
    );
}
