//! The console's panels clicked as a user does (`egui_kittest`, by their labels): what
//! each button asks for, what is greyed out when, and what the Output Settings dialog
//! keeps and refuses.

use console::dialog::SettingsDialog;
use console::panels::{
    calibration_panel, takes_panel, transport_panel, CalibrationAction, CalibrationPhase,
    JointValues, JointView, PlaybackView, TakeEntry, TakesAction, TransportView,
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

/// Rewind, step back, record, step forward, play, fast forward, stop: glyphs egui's
/// default fonts have.
const BUTTONS: [&str; 7] = ["⏮", "|⏴", "⏺", "⏵|", "⏵", "⏵⏵", "⏹"];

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
            time: std::time::Duration::from_millis(500),
            duration: std::time::Duration::from_millis(2990),
            playing: false,
        }),
    };
    let mut harness = transport(view);
    // the manual: after stop, every button but stop is enabled, record too (the open
    // take is closed for it)
    assert!(enabled(&harness, "⏺"), "recording works with a take open");
    assert!(!enabled(&harness, "⏹"), "stopped already");
    for button in ["⏮", "|⏴", "⏵|", "⏵", "⏵⏵"] {
        harness.get_by_role_and_label(Role::Button, button).click();
        harness.run();
    }
    harness.get_by_label("Close take").click();
    harness.run();
    harness.get_by_role_and_label(Role::Button, "⏺").click();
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
            TakeCommand::StartRecording(PathBuf::from("walk-01")),
        ]
    );
    assert!(
        harness
            .get_all_by_label_contains("0.50 s of 2.99 s")
            .next()
            .is_some(),
        "the timeline at frame 50: its time and the take's"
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
    for button in [
        "Capture flat offsets",
        "Capture: the tapes lie flat and still",
        "Home in 5 s",
        "Clear homing",
        "Restore previous flat offsets",
    ] {
        harness.get_by_label(button).click();
        harness.run();
    }
    assert_eq!(
        harness.state(),
        &[
            CalibrationAction::CaptureFlat,
            CalibrationAction::HomeIn(5),
            CalibrationAction::ClearHoming,
            CalibrationAction::RestorePreviousFlat,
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
            let running = [console::panels::ExportShown {
                take: PathBuf::from("takes/a"),
                done: 10,
                frames: 100,
            }];
            asked.extend(takes_panel(ui, &takes, &running, None));
        },
        Vec::new(),
    );
    harness.run_steps(3);
    // take a is exporting already: its button is its progress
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
    let saved = settings::OutputSettings::load(&path).unwrap();
    assert!(saved.output_server && saved.serial_port_triggered);
    assert_eq!(saved.trigger.stop_after_samples, Some(1000));
    assert!(saved.trigger.append);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_inspected_joint_is_plotted() {
    use shapewrap::sim::{Motion, SimPerformer};
    use shapewrap::Joint;
    let performer = SimPerformer::new(shapewrap::Subject::default(), 1);
    let poses = (0..50).map(|k| performer.truth(Motion::Walk, k as f32 / 10.0));
    let view = inspecting(Joint::LeftWrist, poses);
    let mut harness = Harness::new_ui(move |ui| console::panels::joint_panel(ui, &view));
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

/// Every piece of text the last frame painted (labels, buttons, painted axis labels).
fn painted_texts(output: &egui::FullOutput) -> Vec<String> {
    fn collect(shape: &egui::Shape, out: &mut Vec<String>) {
        match shape {
            egui::Shape::Text(text) => out.push(text.galley.text().to_string()),
            egui::Shape::Vec(shapes) => shapes.iter().for_each(|s| collect(s, out)),
            _ => {}
        }
    }
    let mut out = Vec::new();
    for clipped in &output.shapes {
        collect(&clipped.shape, &mut out);
    }
    out
}

/// The characters of `texts` that egui's default fonts cannot draw (they would show as
/// a box).
fn missing_glyphs(ctx: &egui::Context, texts: &[String]) -> Vec<char> {
    let font = egui::FontId::proportional(14.0);
    let mut missing: Vec<char> = texts
        .iter()
        .flat_map(|t| t.chars())
        .filter(|c| !c.is_whitespace())
        .filter(|c| !ctx.fonts_mut(|f| f.has_glyph(&font, *c)))
        .collect();
    missing.sort();
    missing.dedup();
    missing
}

#[test]
fn the_transport_draws_every_glyph_it_uses() {
    for view in [
        TransportView {
            recording: Some(PathBuf::from("takes/walk-01")),
            playing: None,
        },
        TransportView::default(),
    ] {
        let harness = transport(view);
        let texts = painted_texts(harness.output());
        assert!(
            texts.iter().any(|t| t.contains("⏹")),
            "the buttons are painted: {texts:?}"
        );
        assert_eq!(
            missing_glyphs(&harness.ctx, &texts),
            Vec::<char>::new(),
            "drawn as boxes: {texts:?}"
        );
    }
}

/// What the studio hands the joint panel after inspecting `joint` through `poses`, a
/// tenth of a second apart (the capture's inspector keeps the last 10 s: all of them).
fn inspecting(
    joint: shapewrap::Joint,
    poses: impl IntoIterator<Item = shapewrap::BodyPose>,
) -> JointView {
    let mut view = JointView {
        joint: Some(joint),
        span_s: 10.0,
        ..JointView::default()
    };
    for (k, pose) in poses.into_iter().enumerate() {
        let position = pose.position(joint).to_array();
        view.track.push((k as f32 / 10.0, position));
        view.latest = Some(JointValues {
            position,
            angles: shapewrap::conventions::roll_pitch_yaw(pose.rotation(joint)),
        });
    }
    view
}

/// The number after `name` in `text`: "roll   10.0°" → 10.0.
fn number_after(text: &str, name: &str) -> f32 {
    let rest = &text[text
        .find(name)
        .unwrap_or_else(|| panic!("{name} in {text}"))
        + name.len()..];
    let number: String = rest
        .trim_start()
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.' || *c == '-')
        .collect();
    number
        .parse()
        .unwrap_or_else(|_| panic!("{name} in {text}"))
}

#[test]
fn the_joint_window_names_roll_pitch_and_yaw_as_the_gpo_file_does() {
    use shapewrap::Joint;
    let mut pose = shapewrap::BodyPose::homing(&shapewrap::BodyModel::default());
    pose.rotations[Joint::LeftElbow.index()] =
        shapewrap::conventions::from_roll_pitch_yaw([10.0, 20.0, 30.0]);
    let view = inspecting(Joint::LeftElbow, [pose]);
    let harness = Harness::new_ui(move |ui| console::panels::joint_panel(ui, &view));
    // each name beside its value, in painting order
    let angles = painted_texts(harness.output()).join(" ");
    assert!(
        (number_after(&angles, "roll") - 10.0).abs() < 0.05,
        "{angles}"
    );
    assert!(
        (number_after(&angles, "pitch") - 20.0).abs() < 0.05,
        "{angles}"
    );
    assert!(
        (number_after(&angles, "yaw") - 30.0).abs() < 0.05,
        "{angles}"
    );
}

#[test]
fn the_joint_plot_has_a_legend_and_a_time_axis() {
    use shapewrap::sim::{Motion, SimPerformer};
    use shapewrap::Joint;
    let performer = SimPerformer::new(shapewrap::Subject::default(), 1);
    let poses = (0..100).map(|k| performer.truth(Motion::Walk, k as f32 / 10.0));
    let view = inspecting(Joint::LeftWrist, poses);
    let (low, high) = view
        .track
        .iter()
        .map(|(_, p)| p[1])
        .fold((f32::MAX, f32::MIN), |(l, h), v| (l.min(v), h.max(v)));
    let mut harness = Harness::new_ui(move |ui| console::panels::joint_panel(ui, &view));
    harness.run();
    // the legend: each line's axis and the range it spans (its scale), in its colour
    let texts = painted_texts(harness.output());
    let legend = |axis: &str| -> String {
        texts
            .iter()
            .find(|t| t.starts_with(&format!("{axis}:")) && t.ends_with("mm"))
            .unwrap_or_else(|| panic!("a legend for {axis} in {texts:?}"))
            .clone()
    };
    for axis in ["x", "y", "z"] {
        legend(axis);
    }
    let y = legend("y");
    let shown_low = number_after(&y, "y:");
    assert!(shown_low <= low + 0.5, "{y}: from {low}");
    let shown_high = number_after(&y, "to");
    assert!(shown_high >= high - 0.5, "{y}: to {high}");
    // the time axis: seconds since the joint was clicked, 0 to 10 s
    for tick in ["0 s", "4 s", "8 s"] {
        assert!(texts.iter().any(|t| t == tick), "{tick} in {texts:?}");
    }
    assert_eq!(
        missing_glyphs(&harness.ctx, &texts),
        Vec::<char>::new(),
        "drawn as boxes: {texts:?}"
    );
}

#[test]
fn a_running_export_shows_its_progress_and_can_be_stopped() {
    use console::panels::ExportShown;
    let takes = vec![TakeEntry {
        folder: PathBuf::from("takes/a"),
        exported: Vec::new(),
    }];
    let running = vec![ExportShown {
        take: PathBuf::from("takes/a"),
        done: 250,
        frames: 1000,
    }];
    let mut harness = Harness::new_ui_state(
        move |ui, asked: &mut Vec<TakesAction>| {
            asked.extend(takes_panel(ui, &takes, &running, None));
        },
        Vec::new(),
    );
    harness.run_steps(3);
    assert!(
        harness.query_by_label("Export").is_none(),
        "exporting already"
    );
    harness.get_by_label_contains("250/1000");
    harness.get_by_label("Stop export").click();
    harness.run_steps(3);
    assert_eq!(
        harness.state(),
        &[TakesAction::StopExport(PathBuf::from("takes/a"))]
    );
}

#[test]
fn the_dialogs_position_bend_twist_box_is_saved() {
    let dir = scratch("dialog-pbt");
    let path = dir.join("output-settings.toml");
    let mut harness = Harness::new_ui_state(
        |ui, dialog: &mut SettingsDialog| {
            dialog.show(ui);
        },
        SettingsDialog::open(path.clone()).unwrap(),
    );
    harness.run();
    assert!(!settings::OutputSettings::load(&path)
        .unwrap()
        .checked(settings::Format::Pbt));
    harness.get_by_label("Position/Bend/Twist").click();
    harness.run();
    let saved = settings::OutputSettings::load(&path).unwrap();
    assert!(saved.checked(settings::Format::Pbt));
    // and back off again
    harness.get_by_label("Position/Bend/Twist").click();
    harness.run();
    assert!(!settings::OutputSettings::load(&path)
        .unwrap()
        .checked(settings::Format::Pbt));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn capturing_flat_offsets_asks_first_and_can_be_cancelled() {
    let mut harness = Harness::new_ui_state(
        |ui, asked: &mut Vec<CalibrationAction>| {
            asked.extend(calibration_panel(ui, &CalibrationPhase::Live));
        },
        Vec::new(),
    );
    harness.run();
    harness.get_by_label("Capture flat offsets").click();
    harness.run();
    assert!(harness.state().is_empty(), "one click overwrites nothing");
    harness.get_by_label_contains("replaces the flat offsets in every connected tape");
    harness.get_by_label("Cancel").click();
    harness.run();
    assert!(harness.state().is_empty());
    harness.get_by_label("Capture flat offsets").click();
    harness.run();
    harness
        .get_by_label("Capture: the tapes lie flat and still")
        .click();
    harness.run();
    assert_eq!(harness.state(), &[CalibrationAction::CaptureFlat]);
    // asked once, and the question is gone
    assert!(harness
        .query_by_label("Capture: the tapes lie flat and still")
        .is_none());
}

#[test]
fn stale_homing_is_shown() {
    let harness = Harness::new_ui(|ui| {
        calibration_panel(ui, &CalibrationPhase::HomingStale);
    });
    harness.get_by_label_contains("homing stale");
}

#[test]
fn the_dialogs_time_limit_stays_one_a_take_can_run_for() {
    let dir = scratch("dialog-time-limit");
    let path = dir.join("output-settings.toml");
    let mut dialog = SettingsDialog::open(path.clone()).unwrap();
    dialog.settings.serial_port_triggered = true;
    // what typing 1e300 into the field gives it
    dialog.settings.trigger.stop_after_seconds = Some(1e300);
    let mut harness = Harness::new_ui_state(
        |ui, dialog: &mut SettingsDialog| {
            dialog.show(ui);
        },
        dialog,
    );
    harness.run();
    harness.get_by_label("Triggered Output Properties").click();
    harness.run();
    let limit = harness.state().settings.trigger.stop_after_seconds.unwrap();
    assert!(settings::STOP_AFTER_SECONDS.contains(&limit), "{limit} s");
    // what the field saved, the next launch reads
    let saved = settings::OutputSettings::load(&path).unwrap();
    assert_eq!(saved.trigger.stop_after_seconds, Some(limit));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_dialog_keeps_the_servers_caps_and_explains_the_trusted_network() {
    let dir = scratch("dialog-server");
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
    harness.get_by_label_contains("can forge a request naming another machine");
    // the client timeout: greyed out on loopback, where clients never expire
    let timeout_off = |h: &Harness<'_, SettingsDialog>| {
        h.get_by_role(Role::SpinButton)
            .accesskit_node()
            .is_disabled()
    };
    assert!(timeout_off(&harness));
    let address = harness
        .get_all_by_role(Role::TextInput)
        .find(|n| n.value().as_deref() == Some("127.0.0.1:7000"))
        .unwrap()
        .accesskit_node()
        .id();
    harness.get_by(|n| n.id() == address).focus();
    harness.run();
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    harness
        .get_by(|n| n.id() == address)
        .type_text("0.0.0.0:7000");
    harness.run();
    assert!(!timeout_off(&harness), "bound to every address, it applies");
    harness.get_by_label("Trusted network").click();
    harness.run();
    assert!(timeout_off(&harness), "a trusted network keeps its clients");
    harness.get_by_label("Clients per host at most").click();
    harness
        .get_by_label("Bytes per second per host at most")
        .click();
    harness.run();
    let saved = settings::OutputSettings::load(&path).unwrap();
    assert_eq!(saved.server_address.to_string(), "0.0.0.0:7000");
    assert!(saved.trusted_network);
    assert_eq!(saved.max_clients_per_host, Some(4));
    assert_eq!(saved.max_bytes_per_host, Some(2_000_000));
    assert_eq!(saved.client_timeout, 10.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The transport with a take open at frame 50 of 300.
fn open_take() -> TransportView {
    TransportView {
        recording: None,
        playing: Some(PlaybackView {
            take: PathBuf::from("takes/walk-01"),
            position: Some(50),
            frames: 300,
            time: std::time::Duration::from_millis(500),
            duration: std::time::Duration::from_millis(2990),
            playing: false,
        }),
    }
}

#[test]
fn an_open_take_says_the_live_suit_is_paused_beside_close_take() {
    let mut harness = transport(open_take());
    let message = harness
        .get_by_label_contains("Take walk-01 open: the live suit is paused")
        .rect();
    let again = harness
        .get_by_label_contains("Close take to go live again")
        .rect();
    assert_eq!(message, again, "one line says both");
    assert!(enabled(&harness, "Close take"));
    let close = harness
        .get_by_role_and_label(Role::Button, "Close take")
        .rect();
    // next to each other: the button on the row just above the line
    assert!(
        message.top() - close.bottom() < 10.0,
        "{close:?} above {message:?}"
    );
    harness
        .get_by_role_and_label(Role::Button, "Close take")
        .click();
    harness.run();
    assert_eq!(harness.state().asked, [TakeCommand::Close]);
    // live, nothing to close, and nothing says it is paused
    let harness = transport(TransportView::default());
    assert!(!enabled(&harness, "Close take"));
    assert!(harness.query_by_label_contains("paused").is_none());
    harness.get_by_label_contains("Live");
}

/// The panel's height, and where each button is, as it shows `view`.
fn transport_layout(view: TransportView) -> (f32, Vec<egui::Rect>) {
    let mut harness = Harness::new_ui_state(
        |ui, (view, height): &mut (TransportView, f32)| {
            let mut name = "walk-02".to_string();
            let response = ui.scope(|ui| transport_panel(ui, view, &mut name)).response;
            *height = response.rect.height();
        },
        (view, 0.0),
    );
    harness.run();
    let rects = BUTTONS
        .iter()
        .chain(&["Close take"])
        .map(|b| harness.get_by_role_and_label(Role::Button, b).rect())
        .collect();
    (harness.state().1, rects)
}

#[test]
fn the_transports_buttons_and_height_stay_put_whatever_it_shows() {
    let live = transport_layout(TransportView::default());
    let recording = transport_layout(TransportView {
        recording: Some(PathBuf::from(
            "takes/a-take-with-a-long-name-being-recorded",
        )),
        playing: None,
    });
    let open = transport_layout(open_take());
    assert_eq!(live, recording, "live, then recording");
    assert_eq!(live, open, "live, then a take open");
    // no taller than its rows: buttons, status line, name, timeline
    let (height, _) = live;
    assert!(height < 4.0 * 30.0, "{height}");
}

#[test]
fn the_take_being_recorded_cannot_be_opened_or_exported() {
    let takes = vec![
        TakeEntry {
            folder: PathBuf::from("/studio/takes/walk-01"),
            exported: vec!["walk-01.bvh".into()],
        },
        TakeEntry {
            folder: PathBuf::from("/studio/takes/walk-02"),
            exported: Vec::new(),
        },
    ];
    let mut harness = Harness::new_ui_state(
        move |ui, asked: &mut Vec<TakesAction>| {
            // the recorder's folder as it was asked for
            let recording = PathBuf::from("takes/walk-02");
            asked.extend(takes_panel(ui, &takes, &[], Some(&recording)));
        },
        Vec::new(),
    );
    harness.run();
    let disabled = |role: &str| -> Vec<bool> {
        harness
            .get_all_by_role_and_label(Role::Button, role)
            .map(|n| n.accesskit_node().is_disabled())
            .collect()
    };
    assert_eq!(disabled("Open"), [false, true]);
    assert_eq!(disabled("Export"), [false, true]);
    harness.get_by_label("recording");
    for button in harness.get_all_by_role_and_label(Role::Button, "Open") {
        button.click();
    }
    harness.run();
    assert_eq!(
        harness.state(),
        &[TakesAction::Open(PathBuf::from("/studio/takes/walk-01"))]
    );
}

#[test]
fn a_finished_export_counts_every_frame_as_the_timeline_names_them() {
    use console::panels::ExportShown;
    let takes = vec![TakeEntry {
        folder: PathBuf::from("takes/a"),
        exported: Vec::new(),
    }];
    let running = vec![ExportShown {
        take: PathBuf::from("takes/a"),
        done: 1000,
        frames: 1000,
    }];
    let harness = Harness::new_ui(move |ui| {
        takes_panel(ui, &takes, &running, None);
    });
    harness.get_by_label_contains("1000/1000 frames");
    // the timeline counts the same frames
    let harness = transport(open_take());
    let texts = painted_texts(harness.output());
    assert!(texts.concat().contains("frame 50"), "{texts:?}");
}

/// The colour a painted text containing `needle` is drawn in.
fn text_colour(output: &egui::FullOutput, needle: &str) -> Option<egui::Color32> {
    fn find(shape: &egui::Shape, needle: &str) -> Option<egui::Color32> {
        match shape {
            egui::Shape::Text(text) if text.galley.text().contains(needle) => {
                let vertex = text.galley.rows.iter().find_map(|r| {
                    r.visuals
                        .mesh
                        .vertices
                        .iter()
                        .find(|v| v.color != egui::Color32::PLACEHOLDER)
                });
                Some(vertex.map_or(text.fallback_color, |v| v.color))
            }
            egui::Shape::Vec(shapes) => shapes.iter().find_map(|s| find(s, needle)),
            _ => None,
        }
    }
    output.shapes.iter().find_map(|c| find(&c.shape, needle))
}

#[test]
fn the_output_servers_explanations_stay_readable_while_its_fields_are_greyed_out() {
    let dir = scratch("dialog-readable");
    let mut harness = Harness::new_ui_state(
        |ui, dialog: &mut SettingsDialog| {
            dialog.show(ui);
        },
        SettingsDialog::open(dir.join("output-settings.toml")).unwrap(),
    );
    harness.run();
    assert!(!harness.state().settings.output_server, "unticked at first");
    let normal = harness.ctx.global_style().visuals.text_color();
    for explanation in ["can forge a request naming another machine", "Unchecked:"] {
        let colour = text_colour(harness.output(), explanation)
            .unwrap_or_else(|| panic!("{explanation} is painted"));
        assert_eq!(colour, normal, "{explanation}: in the normal text colour");
    }
    // the fields themselves are greyed out
    let field = text_colour(harness.output(), "Clients per host at most").unwrap();
    assert_ne!(field, normal);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_typed_suit_folder_is_opened_with_the_ports_to_probe_and_what_was_found_shown() {
    use console::panels::{
        suit_folder_panel, FoundTapeLine, SuitFolderAction, SuitFolderForm, SuitFolderView,
    };
    use shapewrap::BodyPart;
    struct Suit {
        form: SuitFolderForm,
        view: SuitFolderView,
        asked: Vec<SuitFolderAction>,
    }
    let mut harness = Harness::new_ui_state(
        |ui, s: &mut Suit| {
            s.asked.extend(suit_folder_panel(ui, &mut s.form, &s.view));
        },
        Suit {
            form: SuitFolderForm::default(),
            view: SuitFolderView::default(),
            asked: Vec::new(),
        },
    );
    harness.run();
    for (label, text) in [
        ("Suit folder", "/studio/suit"),
        ("Also probe", "/dev/pts/7 /dev/pts/9"),
    ] {
        harness
            .get_by_role_and_label(Role::TextInput, label)
            .focus();
        harness.run();
        harness
            .get_by_role_and_label(Role::TextInput, label)
            .type_text(text);
        harness.run();
    }
    harness.get_by_label("Open").click();
    harness.run();
    assert_eq!(
        harness.state().asked,
        [SuitFolderAction::Open {
            folder: PathBuf::from("/studio/suit"),
            probe: vec![PathBuf::from("/dev/pts/7"), PathBuf::from("/dev/pts/9")],
        }]
    );
    harness.state_mut().view = SuitFolderView {
        in_use: Some("/studio/suit".into()),
        tapes: vec![FoundTapeLine {
            part: BodyPart::Back,
            port: "/dev/pts/7".into(),
            serial: Some(1234),
        }],
        problems: vec!["a problem".into()],
        failed: None,
        searching: None,
    };
    harness.run();
    harness.get_by_label("suit folder in use: /studio/suit");
    harness.get_by_label("back  /dev/pts/7  tape 1234");
    harness.get_by_label("a problem");
    // while the ports are searched the panel says so, and another open waits
    harness.state_mut().view.searching = Some("/studio/other".into());
    harness.run();
    harness.get_by_label("looking for the tapes of /studio/other on this machine's ports…");
    harness.get_by_label("Open").click();
    harness.run();
    assert_eq!(
        harness.state().asked.len(),
        1,
        "no second open while searching"
    );
}
