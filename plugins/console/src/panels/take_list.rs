//! The takes folder's list: each take with Open and Export, and the exports running.

use egui::{Color32, Ui};
use std::path::PathBuf;

/// A take's name as the panels show it: its folder's name.
pub(super) fn take_name(take: &std::path::Path) -> String {
    take.file_name().map_or_else(
        || take.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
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
