//! The suit folder in the live pipeline, fed frames directly: each tape's vendor files
//! found by the serial in its frames; a tape whose frames do not fit its files, or whose
//! serial has no `.mst`, or a folder that cannot be used, is a clear problem on the
//! tapes it concerns, and the other tapes go on.

use bevy_app::App;
use shapewrap::calibration::CalibrationError;
use shapewrap::protocol::{DecodeStats, TapeFrame};
use shapewrap::reader::{ReaderEvent, ReceivedFrame};
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::vendor::suit::SuitError;
use shapewrap::{
    BodyPart, CalibrationDir, FedEvents, ShapeWrapPlugin, Subject, TapeProblem, TapeReadings,
    TapeStatuses,
};
use std::path::Path;
use std::time::Instant;

fn app_on(dir: &Path) -> App {
    let mut app = App::new();
    app.add_plugins(ShapeWrapPlugin)
        .insert_resource(CalibrationDir(Some(dir.to_path_buf())));
    app
}

/// One update fed a frame of `counts` from tape `serial` on each of `parts`.
fn feed(app: &mut App, frames: &[(BodyPart, u16, Vec<u16>)]) {
    let events = frames.iter().map(|(part, serial, counts)| {
        ReaderEvent::Frame(ReceivedFrame {
            part: *part,
            frame: TapeFrame::new(*serial, counts),
            received: Instant::now(),
            decode: DecodeStats::default(),
        })
    });
    app.world_mut().resource_mut::<FedEvents>().0.extend(events);
    app.update();
}

fn problem(app: &App, part: BodyPart) -> Option<&CalibrationError> {
    match &app.world().resource::<TapeStatuses>().get(part).problem {
        Some(TapeProblem::Calibration(error)) => Some(error),
        None => None,
        Some(other) => panic!("{other}"),
    }
}

fn has_angles(app: &App, part: BodyPart) -> bool {
    app.world().resource::<TapeReadings>().angles[part.index()].is_some()
}

#[test]
fn a_tape_whose_frames_do_not_fit_its_files_is_named_and_the_others_go_on() {
    let dir = tempfile::tempdir().unwrap();
    let performer = SimPerformer::new(Subject::default(), 1);
    for part in [BodyPart::Back, BodyPart::Head] {
        performer.tape(part).write_into(dir.path()).unwrap();
    }
    let back = performer.calibration(BodyPart::Back).serial;
    let head = performer.calibration(BodyPart::Head).serial;
    let mut app = app_on(dir.path());
    let good = performer.counts(BodyPart::Back, Motion::Homing, 0.0);
    // the head sends 8 sensors more than its .mst says; a tape of a serial with no .mst
    let mut long = performer.counts(BodyPart::Head, Motion::Homing, 0.0);
    long.extend([32_768; 8]);
    feed(
        &mut app,
        &[
            (BodyPart::Back, back, good.clone()),
            (BodyPart::Head, head, long),
            (BodyPart::LeftArm, 4321, good.clone()),
        ],
    );
    assert!(has_angles(&app, BodyPart::Back));
    assert!(problem(&app, BodyPart::Back).is_none());
    assert!(
        matches!(
            problem(&app, BodyPart::Head),
            Some(CalibrationError::SensorCount { serial, sensors: 16, calibrated: 8 }) if *serial == head
        ),
        "{:?}",
        problem(&app, BodyPart::Head)
    );
    assert!(!has_angles(&app, BodyPart::Head));
    assert!(
        matches!(
            problem(&app, BodyPart::LeftArm),
            Some(CalibrationError::NoSettings { serial: 4321, .. })
        ),
        "{:?}",
        problem(&app, BodyPart::LeftArm)
    );
    let text = problem(&app, BodyPart::LeftArm).unwrap().to_string();
    assert!(
        text.contains("no tape settings (.mst) for tape 4321"),
        "{text}"
    );
}

#[test]
fn a_folder_with_two_settings_of_one_serial_is_refused_on_its_tapes() {
    let dir = tempfile::tempdir().unwrap();
    let performer = SimPerformer::new(Subject::default(), 1);
    let (mst, _) = performer
        .tape(BodyPart::Back)
        .write_into(dir.path())
        .unwrap();
    std::fs::copy(&mst, dir.path().join("copy.mst")).unwrap();
    let mut app = app_on(dir.path());
    let serial = performer.calibration(BodyPart::Back).serial;
    let counts = performer.counts(BodyPart::Back, Motion::Homing, 0.0);
    feed(&mut app, &[(BodyPart::Back, serial, counts)]);
    assert!(
        matches!(
            problem(&app, BodyPart::Back),
            Some(CalibrationError::Suit(SuitError::DuplicateSerial { .. }))
        ),
        "{:?}",
        problem(&app, BodyPart::Back)
    );
    assert!(!has_angles(&app, BodyPart::Back));
}
