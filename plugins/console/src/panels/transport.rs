//! ShapeRecorder's VCR transport: record, play back and seek the open take.

use super::take_list::take_name;
use egui::{Color32, Sense, Ui, Vec2};
use std::path::PathBuf;
use takes::TakeCommand;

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
