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

/// The tapes' status: connected (on) or not (off, with why on hover), serial, rate,
/// frames and dropped frames; narrow enough for a side panel about 270 points wide.
pub fn tapes_panel(ui: &mut Ui, parts: &[BodyPart], statuses: &TapeStatuses) {
    egui::Grid::new("tapes")
        .striped(true)
        .spacing([6.0, ui.spacing().item_spacing.y])
        .min_col_width(0.0)
        .show(ui, |ui| {
            for heading in ["tape", "serial", "", "Hz", "frames", "dropped"] {
                ui.strong(heading);
            }
            ui.end_row();
            for part in parts {
                let status = statuses.get(*part);
                ui.label(part.name());
                ui.label(status.serial.map_or("–".to_string(), |s| s.to_string()));
                let (colour, word, hover) = if status.connected {
                    (Color32::LIGHT_GREEN, "on", "connected".to_string())
                } else {
                    let why = status.problem.clone().unwrap_or_default();
                    (Color32::LIGHT_RED, "off", format!("not connected {why}"))
                };
                ui.colored_label(colour, word)
                    .on_hover_text(hover.trim_end());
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
    /// Homed, but the flat offsets changed since: the pose is off until homing is
    /// captured again.
    HomingStale,
}

/// What the calibration panel asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum CalibrationAction {
    /// The tapes lie flat: capture their flat offsets (asked only once confirmed).
    CaptureFlat,
    /// Put back the flat offsets the last capture replaced.
    RestorePreviousFlat,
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
        CalibrationPhase::HomingStale => ui.colored_label(
            Color32::YELLOW,
            "homing stale: the flat offsets changed; home again",
        ),
    };
    // a flat capture overwrites every tape's calibration: asked for twice, the second
    // time knowing what it does
    let confirming_id = ui.id().with("confirm flat capture");
    let mut confirming = ui
        .data(|d| d.get_temp::<bool>(confirming_id))
        .unwrap_or(false);
    if confirming {
        ui.colored_label(
            Color32::YELLOW,
            "Capture flat offsets? Lay every tape flat and straight on a table, still. \
             This replaces the flat offsets in every connected tape's calibration file \
             (the old ones are kept: Restore previous puts them back), and homing must be \
             captured again after. Refused if a tape moves.",
        );
        // Cancel where the capture button was, so that a double click cancels; ids of
        // their own, so that no click meant for the panel's buttons lands on these
        ui.push_id("confirm flat capture", |ui| {
            ui.horizontal_wrapped(|ui| {
                if ui.button("Cancel").clicked() {
                    confirming = false;
                }
                if ui.button("Capture: the tapes lie flat and still").clicked() {
                    action = Some(CalibrationAction::CaptureFlat);
                    confirming = false;
                }
            });
        });
    } else {
        // wrapped: a narrow panel puts the buttons on two rows rather than cut them off
        ui.horizontal_wrapped(|ui| {
            if ui.button("Capture flat offsets").clicked() {
                confirming = true;
            }
            if ui.button("Home in 5 s").clicked() {
                action = Some(CalibrationAction::HomeIn(5));
            }
            if ui.button("Clear homing").clicked() {
                action = Some(CalibrationAction::ClearHoming);
            }
        });
        if ui.button("Restore previous flat offsets").clicked() {
            action = Some(CalibrationAction::RestorePreviousFlat);
        }
    }
    if ui
        .data(|d| d.get_temp::<bool>(confirming_id))
        .unwrap_or(false)
        != confirming
    {
        // the question shows (or goes) at once, not at the next input
        ui.ctx().request_repaint();
    }
    ui.data_mut(|d| d.insert_temp(confirming_id, confirming));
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
    /// The frame shown, of `frames` (a take's frames are its samples: see
    /// `takes::player`).
    pub position: Option<usize>,
    pub frames: usize,
    /// The time of the frame shown and of the last frame: the time stamps their samples
    /// have in the joint data.
    pub time: std::time::Duration,
    pub duration: std::time::Duration,
    pub playing: bool,
}

/// What the transport's status line says while a take is open: the live suit is not
/// shown meanwhile (an open take replaces the live tapes in the pipeline).
pub fn open_take_message(take: &str) -> String {
    format!("Take {take} open: the live suit is paused. Close take to go live again.")
}

/// A take's name as the panels show it: its folder's name.
fn take_name(take: &std::path::Path) -> String {
    take.file_name().map_or_else(
        || take.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// ShapeRecorder's VCR transport (rewind, step back, record, step forward, play,
/// fast-forward, stop) with Close take beside them, a status line (recording, the take
/// open and that the live suit is paused meanwhile, or live), the new take's name and
/// the timeline to seek on. `new_take` is the folder a recording goes to.
///
/// Its rows keep their heights whatever it shows (the status line is as tall as the
/// open take's message needs at this width, open or not), so that the panel's height,
/// and every button in it, stays where it is.
pub fn transport_panel(
    ui: &mut Ui,
    view: &TransportView,
    new_take: &mut String,
) -> Option<TakeCommand> {
    let mut command = None;
    let playing = view.playing.as_ref();
    let can_move = view.recording.is_none() && playing.is_some();
    let row = ui.spacing().interact_size.y;
    ui.horizontal(|ui| {
        ui.set_min_height(row);
        let mut button = |ui: &mut Ui, enabled: bool, text: &str, hover: &str, c: TakeCommand| {
            if ui
                .add_enabled(enabled, egui::Button::new(text))
                .on_hover_text(hover)
                .clicked()
            {
                command = Some(c);
            }
        };
        // glyphs that egui's default fonts have (▶, ⏩ and ● would be drawn as boxes)
        button(ui, can_move, "⏮", "Rewind", TakeCommand::Rewind);
        button(ui, can_move, "|⏴", "Step back", TakeCommand::StepBack);
        // with a take open too, as after the manual's stop (it is closed for recording)
        let record = view.recording.is_none() && !new_take.trim().is_empty();
        button(
            ui,
            record,
            "⏺",
            "Record",
            TakeCommand::StartRecording(PathBuf::from(new_take.trim())),
        );
        button(ui, can_move, "⏵|", "Step forward", TakeCommand::StepForward);
        button(ui, can_move, "⏵", "Play", TakeCommand::Play);
        button(ui, can_move, "⏵⏵", "Fast forward", TakeCommand::FastForward);
        let stop = view.recording.is_some() || playing.is_some_and(|p| p.playing);
        button(ui, stop, "⏹", "Stop", TakeCommand::Stop);
        ui.separator();
        button(
            ui,
            playing.is_some(),
            "Close take",
            "Close the open take: the live suit is shown again",
            TakeCommand::Close,
        );
    });
    // the status line, as tall as the open take's message needs here
    let width = ui.available_width();
    let open = open_take_message(&match (playing, &view.recording) {
        (Some(p), _) => take_name(&p.take),
        (None, Some(recording)) => take_name(recording),
        (None, None) => new_take.trim().to_string(),
    });
    let status: egui::WidgetText = match (&view.recording, playing) {
        (Some(recording), _) => egui::RichText::new(format!("⏺ recording {}", recording.display()))
            .color(Color32::LIGHT_RED)
            .into(),
        (None, Some(_)) => egui::RichText::new(open.clone())
            .color(Color32::YELLOW)
            .into(),
        (None, None) => "Live: the suit is shown. Open a take below to play it back.".into(),
    };
    let height = egui::WidgetText::from(open)
        .into_galley(
            ui,
            Some(egui::TextWrapMode::Wrap),
            width,
            egui::TextStyle::Body,
        )
        .size()
        .y;
    let (rect, _) = ui.allocate_exact_size(Vec2::new(width, height), Sense::hover());
    ui.scope_builder(egui::UiBuilder::new().max_rect(rect), |ui| {
        ui.add(egui::Label::new(status).wrap());
    });
    ui.horizontal(|ui| {
        ui.set_min_height(row);
        ui.add_enabled_ui(view.recording.is_none(), |ui| {
            let label = ui.label("new take");
            ui.text_edit_singleline(new_take).labelled_by(label.id);
        });
    });
    // the timeline: the open take's frames (its samples), greyed out with none open
    ui.horizontal(|ui| {
        ui.set_min_height(row);
        let (mut frame, last, time) = match playing {
            Some(p) => (
                p.position.unwrap_or(0),
                p.frames.saturating_sub(1),
                format!(
                    "{:.2} s of {:.2} s",
                    p.time.as_secs_f64(),
                    p.duration.as_secs_f64()
                ),
            ),
            // the handle at the start, as an open take's is before it plays
            None => (0, 1, "no take open".to_string()),
        };
        // as long as the row leaves it beside its text
        ui.spacing_mut().slider_width = (ui.available_width() - 220.0).max(100.0);
        let slider = egui::Slider::new(&mut frame, 0..=last)
            .prefix("frame ")
            .text(time);
        if ui
            .add_enabled(view.recording.is_none() && playing.is_some(), slider)
            .changed()
        {
            command = Some(TakeCommand::Seek(frame));
        }
    });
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
    /// Stop that take's export where it is, its files completed (the manual's "Stop
    /// Recording").
    StopExport(PathBuf),
}

/// An export running: how far it has got.
#[derive(Clone, Debug, PartialEq)]
pub struct ExportShown {
    pub take: PathBuf,
    /// Frames of the take replayed (a take's frames are its samples, as on the
    /// transport's timeline: see `takes::player`), of `frames`: `frames` once it is done.
    pub done: usize,
    pub frames: usize,
}

/// The takes, each with Open (for playback) and Export (joint data); an export running
/// shows its progress and a button that stops it. The take being recorded (`recording`)
/// is listed as recording, with neither: it is not complete yet.
pub fn takes_panel(
    ui: &mut Ui,
    takes: &[TakeEntry],
    running: &[ExportShown],
    recording: Option<&std::path::Path>,
) -> Option<TakesAction> {
    let mut action = None;
    if takes.is_empty() {
        ui.label("no takes yet");
    }
    // the recorder's folder as it was asked for, the list's as the folder reads: the
    // same take when their names are (the list is one folder's)
    let is_recording = |take: &TakeEntry| {
        recording.is_some_and(|r| r == take.folder || r.file_name() == take.folder.file_name())
    };
    egui::Grid::new("takes").striped(true).show(ui, |ui| {
        for take in takes {
            ui.label(take_name(&take.folder));
            let recorded = !is_recording(take);
            if ui
                .add_enabled(recorded, egui::Button::new("Open"))
                .clicked()
            {
                action = Some(TakesAction::Open(take.folder.clone()));
            }
            if let Some(export) = running.iter().find(|e| e.take == take.folder) {
                let fraction = export.done as f32 / export.frames.max(1) as f32;
                ui.add(
                    egui::ProgressBar::new(fraction)
                        .desired_width(110.0)
                        .text(format!("{}/{} frames", export.done, export.frames)),
                );
                if ui
                    .button("Stop export")
                    .on_hover_text("Stop Recording: the joint data so far is kept, complete")
                    .clicked()
                {
                    action = Some(TakesAction::StopExport(take.folder.clone()));
                }
            } else if ui
                .add_enabled(recorded, egui::Button::new("Export"))
                .clicked()
            {
                action = Some(TakesAction::Export(take.folder.clone()));
            }
            if recorded {
                ui.label(take.exported.join(" "));
            } else {
                ui.colored_label(Color32::LIGHT_RED, "recording");
            }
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
        // in the order `roll_pitch_yaw` gives them, as the GPO file writes them
        let [roll, pitch, yaw] = now.angles;
        // a position and an angle a row, so that it fits a narrow panel
        egui::Grid::new("joint values").show(ui, |ui| {
            for ((axis, mm), (angle, degrees)) in [("x", x), ("y", y), ("z", z)].into_iter().zip([
                ("roll", roll),
                ("pitch", pitch),
                ("yaw", yaw),
            ]) {
                ui.label(axis);
                ui.monospace(format!("{mm:7.1} mm"));
                ui.label(angle);
                ui.monospace(format!("{degrees:6.1}°"));
                ui.end_row();
            }
        });
    }
    let samples: Vec<(f32, [f32; 3])> = inspector
        .history()
        .map(|s| (s.time_s, s.position))
        .collect();
    plot(ui, &samples, inspector.span.as_secs_f32());
}

/// The plot's widest (points); it is as wide as the panel leaves it, down to
/// [`PLOT_MIN_WIDTH`].
const PLOT_WIDTH: f32 = 300.0;
const PLOT_MIN_WIDTH: f32 = 160.0;
const PLOT_HEIGHT: f32 = 120.0;
/// Below the plot: the time axis's ticks and their seconds.
const AXIS_HEIGHT: f32 = 16.0;

/// The least range an axis of the plot spans.
const MIN_RANGE_MM: f32 = 50.0;

/// The axes' names and colours, in the legend and the plot.
const AXES: [(&str, Color32); 3] = [
    ("x", Color32::LIGHT_RED),
    ("y", Color32::LIGHT_GREEN),
    ("z", Color32::LIGHT_BLUE),
];

/// x, y and z against time (seconds since the joint was clicked, on the axis below),
/// each in its own colour and scaled to its own range (at least [`MIN_RANGE_MM`]); the
/// legend under it names each line and the range it spans, bottom to top.
fn plot(ui: &mut Ui, samples: &[(f32, [f32; 3])], span_s: f32) {
    let width = ui.available_width().clamp(PLOT_MIN_WIDTH, PLOT_WIDTH);
    let size = Vec2::new(width, PLOT_HEIGHT + AXIS_HEIGHT);
    let (response, painter) = ui.allocate_painter(size, Sense::hover());
    let area = egui::Rect::from_min_size(response.rect.min, Vec2::new(width, PLOT_HEIGHT));
    painter.rect_filled(area, 2.0, Color32::from_gray(24));
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        return;
    };
    // a margin, so that the extremes are drawn whole
    let rect = area.shrink(4.0);
    let start = first.0.max(last.0 - span_s);
    let x = |t: f32| rect.left() + (t - start) / span_s * rect.width();
    time_axis(&painter, rect, area.bottom(), start, span_s);
    let mut ranges = [(0.0, 0.0); 3];
    for (axis, (_, colour)) in AXES.iter().enumerate() {
        // each axis over its own range, so that a small motion still shows its shape
        let (low, high) = samples
            .iter()
            .map(|(_, p)| p[axis])
            .fold((f32::MAX, f32::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
        // at least MIN_RANGE_MM tall, centred, so that a still axis draws flat
        let height = (high - low).max(MIN_RANGE_MM);
        let low = (low + high - height) / 2.0;
        ranges[axis] = (low, low + height);
        let y = |v: f32| rect.bottom() - (v - low) / height * rect.height();
        // two points a pixel at the most
        let step = samples.len().div_ceil(2 * width as usize).max(1);
        let line: Vec<Pos2> = samples
            .iter()
            .step_by(step)
            .chain(std::iter::once(last))
            .map(|(t, p)| Pos2::new(x(*t), y(p[axis])))
            .collect();
        painter.add(egui::Shape::line(line, Stroke::new(2.0, *colour)));
    }
    ui.horizontal_wrapped(|ui| {
        for ((name, colour), (low, high)) in AXES.iter().zip(ranges) {
            // rounded outwards, so that the range shown holds the whole line
            let (low, high) = (low.floor(), high.ceil());
            let text = egui::RichText::new(format!("{name}: {low:.0} to {high:.0} mm"));
            // an entry wraps whole, not in the middle of a number
            ui.add(egui::Label::new(text.color(*colour)).extend());
        }
    });
}

/// Ticks along the plot's bottom edge (`rect` is the plotted area), labelled in whole
/// seconds since inspection began, about five of them over the span.
fn time_axis(painter: &egui::Painter, rect: egui::Rect, bottom: f32, start: f32, span_s: f32) {
    let colour = Color32::GRAY;
    let x = |t: f32| rect.left() + (t - start) / span_s * rect.width();
    let every = (span_s / 5.0).ceil().max(1.0);
    let mut tick = (start / every).ceil() * every;
    while tick <= start + span_s + 1e-3 {
        let at = x(tick);
        painter.line_segment(
            [Pos2::new(at, bottom - 3.0), Pos2::new(at, bottom + 2.0)],
            Stroke::new(1.0, colour),
        );
        // the end labels kept within the plot's width
        let align = if at - rect.left() < 8.0 {
            egui::Align2::LEFT_TOP
        } else if rect.right() - at < 8.0 {
            egui::Align2::RIGHT_TOP
        } else {
            egui::Align2::CENTER_TOP
        };
        painter.text(
            Pos2::new(at, bottom + 2.0),
            align,
            format!("{tick:.0} s"),
            egui::FontId::proportional(10.0),
            colour,
        );
        tick += every;
    }
}

/// The bone map's column of joint names (points), with the spacing after it and the
/// scroll bar's room.
const BONE_MAP_NAMES_WIDTH: f32 = 120.0;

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
    // as wide as the panel leaves them beside the joints' names (the longest bone names
    // are cut short in the box, whole in its list), so that a narrow panel holds a row
    let combo_width = (ui.available_width() - BONE_MAP_NAMES_WIDTH).max(90.0);
    egui::ScrollArea::vertical()
        .max_height(260.0)
        .show(ui, |ui| {
            egui::Grid::new("bone map").striped(true).show(ui, |ui| {
                for joint in Joint::ALL {
                    ui.label(joint.name());
                    let current = map.bones.iter().position(|b| b.joint == joint.name());
                    let mut chosen = current.map(|i| map.bones[i].bone.clone());
                    egui::ComboBox::from_id_salt(joint.name())
                        .width(combo_width)
                        .truncate()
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
        // room left for the button beside it
        let width = (ui.available_width() - 80.0).max(60.0);
        ui.add(egui::TextEdit::singleline(save_to).desired_width(width))
            .labelled_by(label.id);
        if ui
            .add_enabled(!save_to.trim().is_empty(), egui::Button::new("Save map"))
            .clicked()
        {
            action = Some(BoneMapAction::Save(PathBuf::from(save_to.trim())));
        }
    });
    action
}
