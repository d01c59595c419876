//! The studio's panels: tapes and ports, calibration, the VCR transport with its
//! timeline, the takes with their export buttons, the inspected joint, and a character's
//! bone map. Each shows plain data and returns what the user asked for; nothing here
//! touches the ECS.

use avatar::retarget::{BoneMap, MappedBone};
use avatar::JointInspector;
use egui::{Color32, Pos2, Sense, Stroke, Ui, Vec2};
use shapewrap::{BodyPart, Joint, TapeStatuses};
use std::path::PathBuf;
use takes::TakeCommand;

/// The tapes' status: connected, rate, frames, dropped, and why one is not delivering.
pub fn tapes_panel(ui: &mut Ui, parts: &[BodyPart], statuses: &TapeStatuses) {
    egui::Grid::new("tapes").striped(true).show(ui, |ui| {
        for heading in ["tape", "serial", "", "Hz", "frames", "dropped"] {
            ui.strong(heading);
        }
        ui.end_row();
        for part in parts {
            let status = statuses.get(*part);
            ui.label(part.name());
            ui.label(status.serial.map_or("–".to_string(), |s| s.to_string()));
            let (colour, word) = if status.connected {
                (Color32::LIGHT_GREEN, "connected")
            } else {
                (Color32::LIGHT_RED, "not connected")
            };
            ui.colored_label(colour, word)
                .on_hover_text(status.problem.clone().unwrap_or_default());
            ui.label(format!("{:.0}", status.rate_hz));
            ui.label(status.frames.to_string());
            ui.label(status.dropped.to_string());
            ui.end_row();
        }
    });
}

/// Where the calibration is.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum CalibrationPhase {
    #[default]
    WaitingForTapes,
    CapturingFlat,
    HoldingHoming,
    /// Homing is captured when this reaches zero.
    CountingDown {
        seconds_left: u64,
    },
    Live,
}

/// What the calibration panel asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum CalibrationAction {
    /// The tapes lie flat: capture their flat offsets.
    CaptureFlat,
    /// Count down this many seconds, then capture homing.
    HomeIn(u64),
    ClearHoming,
}

pub fn calibration_panel(ui: &mut Ui, phase: &CalibrationPhase) -> Option<CalibrationAction> {
    let mut action = None;
    match phase {
        CalibrationPhase::WaitingForTapes => ui.label("waiting for the tapes…"),
        CalibrationPhase::CapturingFlat => ui.label("capturing flat offsets…"),
        CalibrationPhase::HoldingHoming => ui.label("hold the homing pose…"),
        CalibrationPhase::CountingDown { seconds_left } => ui.colored_label(
            Color32::YELLOW,
            format!("homing in {seconds_left}… stand arms forward, palms down"),
        ),
        CalibrationPhase::Live => ui.colored_label(Color32::LIGHT_GREEN, "homed: live"),
    };
    ui.horizontal(|ui| {
        if ui.button("Capture flat offsets").clicked() {
            action = Some(CalibrationAction::CaptureFlat);
        }
        if ui.button("Home in 5 s").clicked() {
            action = Some(CalibrationAction::HomeIn(5));
        }
        if ui.button("Clear homing").clicked() {
            action = Some(CalibrationAction::ClearHoming);
        }
    });
    action
}

/// What the transport shows: the take being recorded or the one open for playback.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TransportView {
    pub recording: Option<PathBuf>,
    pub playing: Option<PlaybackView>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct PlaybackView {
    pub take: PathBuf,
    /// The frame shown, of `frames`.
    pub position: Option<usize>,
    pub frames: usize,
    pub rate_hz: f64,
    pub playing: bool,
}

/// ShapeRecorder's VCR transport (rewind, step back, record, step forward, play,
/// fast-forward, stop) and a timeline to seek on. `new_take` is the folder a recording
/// goes to.
pub fn transport_panel(
    ui: &mut Ui,
    view: &TransportView,
    new_take: &mut String,
) -> Option<TakeCommand> {
    let mut command = None;
    let playing = view.playing.as_ref();
    let can_move = view.recording.is_none() && playing.is_some();
    ui.horizontal(|ui| {
        let mut button = |ui: &mut Ui, enabled: bool, text: &str, hover: &str, c: TakeCommand| {
            if ui
                .add_enabled(enabled, egui::Button::new(text))
                .on_hover_text(hover)
                .clicked()
            {
                command = Some(c);
            }
        };
        button(ui, can_move, "⏮", "Rewind", TakeCommand::Rewind);
        button(ui, can_move, "⏴", "Step back", TakeCommand::StepBack);
        let record = view.recording.is_none() && playing.is_none() && !new_take.trim().is_empty();
        button(
            ui,
            record,
            "⏺",
            "Record",
            TakeCommand::StartRecording(PathBuf::from(new_take.trim())),
        );
        button(ui, can_move, "⏵", "Step forward", TakeCommand::StepForward);
        button(ui, can_move, "▶", "Play", TakeCommand::Play);
        button(ui, can_move, "⏩", "Fast forward", TakeCommand::FastForward);
        let stop = view.recording.is_some() || playing.is_some_and(|p| p.playing);
        button(ui, stop, "⏹", "Stop", TakeCommand::Stop);
    });
    if let Some(recording) = &view.recording {
        ui.colored_label(
            Color32::LIGHT_RED,
            format!("● recording {}", recording.display()),
        );
    } else if playing.is_none() {
        ui.horizontal(|ui| {
            ui.label("new take");
            ui.text_edit_singleline(new_take);
        });
    }
    if let Some(p) = playing {
        ui.label(p.take.display().to_string());
        let mut frame = p.position.unwrap_or(0);
        let last = p.frames.saturating_sub(1);
        let time = format!("{:.2} s", frame as f64 / p.rate_hz.max(1.0));
        let slider = egui::Slider::new(&mut frame, 0..=last).text(time);
        if ui.add_enabled(view.recording.is_none(), slider).changed() {
            command = Some(TakeCommand::Seek(frame));
        }
        if ui.button("Close take").clicked() {
            command = Some(TakeCommand::Close);
        }
    }
    command
}

/// A take found in the takes folder.
#[derive(Clone, Debug, PartialEq)]
pub struct TakeEntry {
    pub folder: PathBuf,
    /// Joint-data files already in its folder.
    pub exported: Vec<String>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum TakesAction {
    Open(PathBuf),
    /// Record joint data from the take, in the formats the Output Settings check.
    Export(PathBuf),
}

/// The takes, each with Open (for playback) and Export (joint data).
pub fn takes_panel(ui: &mut Ui, takes: &[TakeEntry], busy: &[PathBuf]) -> Option<TakesAction> {
    let mut action = None;
    if takes.is_empty() {
        ui.label("no takes yet");
    }
    egui::Grid::new("takes").striped(true).show(ui, |ui| {
        for take in takes {
            let name = take
                .folder
                .file_name()
                .unwrap_or_default()
                .to_string_lossy();
            ui.label(name.as_ref());
            if ui.button("Open").clicked() {
                action = Some(TakesAction::Open(take.folder.clone()));
            }
            if busy.contains(&take.folder) {
                ui.spinner();
            } else if ui.button("Export").clicked() {
                action = Some(TakesAction::Export(take.folder.clone()));
            }
            ui.label(take.exported.join(" "));
            ui.end_row();
        }
    });
    action
}

/// The inspected joint: position (mm) and orientation (degrees) in GPO units, and a plot
/// of its position over the inspector's span (x red, y green, z blue).
pub fn joint_panel(ui: &mut Ui, inspector: &JointInspector) {
    let Some(joint) = inspector.joint() else {
        ui.label("click a joint to inspect it");
        return;
    };
    ui.strong(joint.name());
    if let Some(now) = inspector.current() {
        let [x, y, z] = now.position;
        let [yaw, pitch, roll] = now.angles;
        ui.monospace(format!("x {x:8.1}  y {y:8.1}  z {z:8.1} mm"));
        ui.monospace(format!(
            "yaw {yaw:6.1}°  pitch {pitch:6.1}°  roll {roll:6.1}°"
        ));
    }
    let samples: Vec<(f32, [f32; 3])> = inspector
        .history()
        .map(|s| (s.time_s, s.position))
        .collect();
    plot(ui, &samples, inspector.span.as_secs_f32());
}

/// The plot's width (points): fixed, so that a window sized to its content stays put.
const PLOT_WIDTH: f32 = 300.0;

/// The least range an axis of the plot spans.
const MIN_RANGE_MM: f32 = 50.0;

/// x, y and z against time, each in its own colour and scaled to its own range (at
/// least [`MIN_RANGE_MM`]).
fn plot(ui: &mut Ui, samples: &[(f32, [f32; 3])], span_s: f32) {
    let (response, painter) = ui.allocate_painter(Vec2::new(PLOT_WIDTH, 120.0), Sense::hover());
    let rect = response.rect;
    painter.rect_filled(rect, 2.0, Color32::from_gray(24));
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        return;
    };
    // a margin, so that the extremes are drawn whole
    let rect = rect.shrink(4.0);
    let start = first.0.max(last.0 - span_s);
    let x = |t: f32| rect.left() + (t - start) / span_s * rect.width();
    let colours = [
        Color32::LIGHT_RED,
        Color32::LIGHT_GREEN,
        Color32::LIGHT_BLUE,
    ];
    for (axis, colour) in colours.iter().enumerate() {
        // each axis over its own range, so that a small motion still shows its shape
        let (low, high) = samples
            .iter()
            .map(|(_, p)| p[axis])
            .fold((f32::MAX, f32::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
        // at least MIN_RANGE_MM tall, centred, so that a still axis draws flat
        let height = (high - low).max(MIN_RANGE_MM);
        let low = (low + high - height) / 2.0;
        let y = |v: f32| rect.bottom() - (v - low) / height * rect.height();
        // two points a pixel at the most
        let step = samples.len().div_ceil(2 * PLOT_WIDTH as usize).max(1);
        let line: Vec<Pos2> = samples
            .iter()
            .step_by(step)
            .chain(std::iter::once(last))
            .map(|(t, p)| Pos2::new(x(*t), y(p[axis])))
            .collect();
        painter.add(egui::Shape::line(line, Stroke::new(2.0, *colour)));
    }
}

/// What the bone map panel asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum BoneMapAction {
    /// The map was edited: retarget with it.
    Changed,
    /// Save the map to this file.
    Save(PathBuf),
}

/// The user's character's bone map: for each of our joints, the character's bone that
/// follows it (or none), chosen from the character's own bones; and a file to save the
/// map to, for `--bone-map` next time.
pub fn bone_map_panel(
    ui: &mut Ui,
    map: &mut BoneMap,
    bones: &[String],
    save_to: &mut String,
) -> Option<BoneMapAction> {
    let mut action = None;
    egui::ScrollArea::vertical()
        .max_height(260.0)
        .show(ui, |ui| {
            egui::Grid::new("bone map").striped(true).show(ui, |ui| {
                for joint in Joint::ALL {
                    ui.label(joint.name());
                    let current = map.bones.iter().position(|b| b.joint == joint.name());
                    let mut chosen = current.map(|i| map.bones[i].bone.clone());
                    egui::ComboBox::from_id_salt(joint.name())
                        .selected_text(chosen.as_deref().unwrap_or("(none)"))
                        .show_ui(ui, |ui| {
                            ui.selectable_value(&mut chosen, None, "(none)");
                            for bone in bones {
                                ui.selectable_value(&mut chosen, Some(bone.clone()), bone);
                            }
                        })
                        .response
                        .widget_info(|| {
                            egui::WidgetInfo::labeled(
                                egui::WidgetType::ComboBox,
                                true,
                                joint.name(),
                            )
                        });
                    let before = current.map(|i| map.bones[i].bone.clone());
                    if chosen != before {
                        if let Some(i) = current {
                            map.bones.remove(i);
                        }
                        if let Some(bone) = chosen {
                            map.bones.push(MappedBone {
                                joint: joint.name().to_string(),
                                bone,
                            });
                        }
                        action = Some(BoneMapAction::Changed);
                    }
                    ui.end_row();
                }
            });
        });
    ui.horizontal(|ui| {
        let label = ui.label("Map file");
        ui.text_edit_singleline(save_to).labelled_by(label.id);
        if ui
            .add_enabled(!save_to.trim().is_empty(), egui::Button::new("Save map"))
            .clicked()
        {
            action = Some(BoneMapAction::Save(PathBuf::from(save_to.trim())));
        }
    });
    action
}
