//! The console's panels clicked as a user does (`egui_kittest`, by their labels): what
//! each button asks for, what is greyed out when, and what the Output Settings dialog
//! keeps and refuses.

use console::dialog::SettingsDialog;
use console::panels::{
    calibration_panel, takes_panel, transport_panel, CalibrationAction, CalibrationPhase,
    PlaybackView, TakeEntry, TakesAction, TransportView,
};
use egui::accesskit::Role;
use egui_kittest::kittest::{NodeT, Queryable};
use egui_kittest::Harness;
use std::path::PathBuf;
use takes::TakeCommand;

struct Transport {
    view: TransportView,
    new_take: String,
    asked: Vec<TakeCommand>,
}

fn transport(view: TransportView) -> Harness<'static, Transport> {
    let mut harness = Harness::new_ui_state(
        |ui, t: &mut Transport| {
            if let Some(command) = transport_panel(ui, &t.view, &mut t.new_take) {
                t.asked.push(command);
            }
        },
        Transport {
            view,
            new_take: "walk-01".into(),
            asked: Vec::new(),
        },
    );
    harness.run();
    harness
}

fn enabled(harness: &Harness<'_, Transport>, button: &str) -> bool {
    !harness
        .get_by_role_and_label(Role::Button, button)
        .accesskit_node()
        .is_disabled()
}

const BUTTONS: [&str; 7] = ["⏮", "⏴", "⏺", "⏵", "▶", "⏩", "⏹"];

#[test]
fn with_no_take_open_only_record_works_and_it_records_the_named_take() {
    let mut harness = transport(TransportView::default());
    let on: Vec<&str> = BUTTONS
        .into_iter()
        .filter(|b| enabled(&harness, b))
        .collect();
    assert_eq!(on, ["⏺"]);
    harness.get_by_role_and_label(Role::Button, "⏺").click();
    harness.run();
    assert_eq!(
        harness.state().asked,
        [TakeCommand::StartRecording(PathBuf::from("walk-01"))]
    );
}

#[test]
fn while_recording_only_stop_works() {
    let mut harness = transport(TransportView {
        recording: Some(PathBuf::from("takes/walk-01")),
        playing: None,
    });
    let on: Vec<&str> = BUTTONS
        .into_iter()
        .filter(|b| enabled(&harness, b))
        .collect();
    assert_eq!(on, ["⏹"]);
    harness.get_by_label_contains("recording takes/walk-01");
    harness.get_by_role_and_label(Role::Button, "⏹").click();
    harness.run();
    assert_eq!(harness.state().asked, [TakeCommand::Stop]);
}

#[test]
fn an_open_take_plays_steps_and_closes() {
    let view = TransportView {
        recording: None,
        playing: Some(PlaybackView {
            take: PathBuf::from("takes/walk-01"),
            position: Some(50),
            frames: 300,
            rate_hz: 100.0,
            playing: false,
        }),
    };
    let mut harness = transport(view);
    assert!(!enabled(&harness, "⏺"), "no recording over an open take");
    assert!(!enabled(&harness, "⏹"), "stopped already");
    for button in ["⏮", "⏴", "⏵", "▶", "⏩"] {
        harness.get_by_role_and_label(Role::Button, button).click();
        harness.run();
    }
    harness.get_by_label("Close take").click();
    harness.run();
    assert_eq!(
        harness.state().asked,
        [
            TakeCommand::Rewind,
            TakeCommand::StepBack,
            TakeCommand::StepForward,
            TakeCommand::Play,
            TakeCommand::FastForward,
            TakeCommand::Close,
        ]
    );
    assert!(
        harness.get_all_by_label_contains("0.50 s").next().is_some(),
        "the timeline at frame 50 of 100 Hz"
    );
}

#[test]
fn calibration_buttons_and_the_homing_countdown() {
    let mut harness = Harness::new_ui_state(
        |ui, asked: &mut Vec<CalibrationAction>| {
            let phase = CalibrationPhase::CountingDown { seconds_left: 3 };
            asked.extend(calibration_panel(ui, &phase));
        },
        Vec::new(),
    );
    harness.run();
    harness.get_by_label_contains("homing in 3");
    for button in ["Capture flat offsets", "Home in 5 s", "Clear homing"] {
        harness.get_by_label(button).click();
        harness.run();
    }
    assert_eq!(
        harness.state(),
        &[
            CalibrationAction::CaptureFlat,
            CalibrationAction::HomeIn(5),
            CalibrationAction::ClearHoming
        ]
    );
}

#[test]
fn a_takes_export_button_asks_for_that_take() {
    let takes = vec![
        TakeEntry {
            folder: PathBuf::from("takes/a"),
            exported: vec!["a.bvh".into()],
        },
        TakeEntry {
            folder: PathBuf::from("takes/b"),
            exported: Vec::new(),
        },
    ];
    let mut harness = Harness::new_ui_state(
        move |ui, asked: &mut Vec<TakesAction>| {
            asked.extend(takes_panel(ui, &takes, &[PathBuf::from("takes/a")]));
        },
        Vec::new(),
    );
    harness.run_steps(3);
    // take a is exporting already: its button is a spinner
    let exports: Vec<_> = harness.get_all_by_label("Export").collect();
    assert_eq!(exports.len(), 1);
    exports[0].click();
    harness.run_steps(3);
    harness.get_all_by_label("Open").next().unwrap().click();
    harness.run_steps(3);
    assert_eq!(
        harness.state(),
        &[
            TakesAction::Export(PathBuf::from("takes/b")),
            TakesAction::Open(PathBuf::from("takes/a"))
        ]
    );
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("console-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_dialog_refuses_a_bad_address_and_keeps_the_trigger_properties() {
    let dir = scratch("dialog");
    let path = dir.join("output-settings.toml");
    let mut harness = Harness::new_ui_state(
        |ui, dialog: &mut SettingsDialog| {
            dialog.show(ui);
        },
        SettingsDialog::open(path.clone()).unwrap(),
    );
    harness.run();
    harness.get_by_label("Implement output server").click();
    harness.run();
    let field = |h: &Harness<'_, SettingsDialog>| {
        h.get_all_by_role(Role::TextInput)
            .find(|n| n.value().as_deref() == Some("127.0.0.1:7000"))
            .unwrap()
            .accesskit_node()
            .id()
    };
    let id = field(&harness);
    harness.get_by(|n| n.id() == id).focus();
    harness.run();
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    harness.get_by(|n| n.id() == id).type_text("localhost:x");
    harness.run();
    harness.get_by_label("not an address:port");
    assert_eq!(
        harness.state().settings.server_address.to_string(),
        "127.0.0.1:7000",
        "a bad address is not taken"
    );

    harness.get_by_label("Serial Port Triggered").click();
    harness.run();
    harness.get_by_label("Triggered Output Properties").click();
    harness.run();
    harness.get_by_label("Stop collecting data after").click();
    harness.get_by_label("Append data to current file").click();
    harness.run();
    let saved = console::settings::OutputSettings::load(&path).unwrap();
    assert!(saved.output_server && saved.serial_port_triggered);
    assert_eq!(saved.trigger.stop_after_samples, Some(1000));
    assert!(saved.trigger.append);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_inspected_joint_is_plotted() {
    use avatar::JointInspector;
    use shapewrap::sim::{Motion, SimPerformer};
    use shapewrap::Joint;
    let performer = SimPerformer::new(shapewrap::Subject::default(), 1);
    let mut inspector = JointInspector::default();
    inspector.select(Some(Joint::LeftWrist));
    let start = std::time::Instant::now();
    for k in 0..50 {
        let pose = performer.truth(Motion::Walk, k as f32 / 10.0);
        inspector.record(&pose, start + std::time::Duration::from_millis(100 * k));
    }
    let mut harness = Harness::new_ui(move |ui| console::panels::joint_panel(ui, &inspector));
    harness.run();
    harness.get_by_label("LeftWrist");
    let lines: Vec<usize> = harness
        .output()
        .shapes
        .iter()
        .filter_map(|s| match &s.shape {
            egui::Shape::Path(path) => Some(path.points.len()),
            _ => None,
        })
        .collect();
    // every sample, and the latest once more at the end
    assert_eq!(lines, [51, 51, 51], "x, y and z plotted");
}

#[test]
fn a_bone_is_remapped_and_the_map_saved() {
    use avatar::retarget::{BoneMap, MappedBone};
    use console::panels::{bone_map_panel, BoneMapAction};
    struct Editor {
        map: BoneMap,
        save_to: String,
        asked: Vec<BoneMapAction>,
    }
    let bones: Vec<String> = ["hips", "spine", "arm.L", "forearm.L"]
        .map(String::from)
        .to_vec();
    let mut harness = Harness::new_ui_state(
        move |ui, e: &mut Editor| {
            e.asked
                .extend(bone_map_panel(ui, &mut e.map, &bones, &mut e.save_to));
        },
        Editor {
            map: BoneMap {
                bones: vec![MappedBone {
                    joint: "LeftElbow".into(),
                    bone: "arm.L".into(),
                }],
            },
            save_to: "character.bonemap.toml".into(),
            asked: Vec::new(),
        },
    );
    harness.run();
    // the elbow's bone is the forearm, not the upper arm
    harness
        .get_by_role_and_label(Role::ComboBox, "LeftElbow")
        .click();
    harness.run();
    harness.get_by_label("forearm.L").click();
    harness.run();
    assert_eq!(
        harness.state().map.bones,
        [MappedBone {
            joint: "LeftElbow".into(),
            bone: "forearm.L".into()
        }]
    );
    harness.get_by_label("Save map").click();
    harness.run();
    assert_eq!(
        harness.state().asked,
        [
            BoneMapAction::Changed,
            BoneMapAction::Save(PathBuf::from("character.bonemap.toml"))
        ]
    );
}
