//! The Suit panel's "Open suit folder…": a folder of a studio's `.mst` files (and the
//! files they name) typed in, with ports to probe beside the system's, and what the
//! studio found of that suit on this machine's ports.

use egui::{Color32, Ui};
use shapewrap::BodyPart;
use std::path::PathBuf;

/// What the user has typed (kept between frames by the studio).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SuitFolderForm {
    pub folder: String,
    /// Ports the system does not list, probed too: paths separated by spaces.
    pub also_probe: String,
}

/// A tape of the suit found on a port.
#[derive(Clone, Debug, PartialEq)]
pub struct FoundTapeLine {
    pub part: BodyPart,
    pub port: PathBuf,
    pub serial: Option<u16>,
}

/// What the last open found, and the folder the capture runs on.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SuitFolderView {
    /// The suit folder the running capture was started on, if any.
    pub in_use: Option<PathBuf>,
    /// The tapes the last open found on their ports.
    pub tapes: Vec<FoundTapeLine>,
    /// Each problem of the last open, as the command line words it.
    pub problems: Vec<String>,
    /// Why the last open did not restart the capture, if it did not.
    pub failed: Option<String>,
    /// The folder whose tapes are being looked for on the ports, while they are.
    pub searching: Option<PathBuf>,
}

/// What the panel asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum SuitFolderAction {
    /// Restart the capture on this suit folder's tapes, found on the system's ports and
    /// on `probe`.
    Open {
        folder: PathBuf,
        probe: Vec<PathBuf>,
    },
}

pub fn suit_folder_panel(
    ui: &mut Ui,
    form: &mut SuitFolderForm,
    view: &SuitFolderView,
) -> Option<SuitFolderAction> {
    let mut action = None;
    ui.strong("Open suit folder…");
    let width = (ui.available_width() - 90.0).max(60.0);
    ui.horizontal(|ui| {
        let label = ui.label("Suit folder");
        ui.add(egui::TextEdit::singleline(&mut form.folder).desired_width(width))
            .labelled_by(label.id);
    });
    ui.horizontal(|ui| {
        let label = ui.label("Also probe");
        ui.add(egui::TextEdit::singleline(&mut form.also_probe).desired_width(width))
            .labelled_by(label.id);
    });
    let can_open = !form.folder.trim().is_empty() && view.searching.is_none();
    if ui
        .add_enabled(can_open, egui::Button::new("Open"))
        .clicked()
    {
        action = Some(SuitFolderAction::Open {
            folder: PathBuf::from(form.folder.trim()),
            probe: form
                .also_probe
                .split_whitespace()
                .map(PathBuf::from)
                .collect(),
        });
    }
    match &view.in_use {
        Some(folder) => ui.label(format!("suit folder in use: {}", folder.display())),
        None => ui.label("no suit folder in use"),
    };
    if let Some(folder) = &view.searching {
        ui.label(format!(
            "looking for the tapes of {} on this machine's ports…",
            folder.display()
        ));
    }
    for tape in &view.tapes {
        let serial = tape.serial.map_or("–".to_string(), |s| s.to_string());
        ui.label(format!(
            "{}  {}  tape {serial}",
            tape.part.name(),
            tape.port.display()
        ));
    }
    for problem in &view.problems {
        ui.colored_label(Color32::YELLOW, problem);
    }
    if let Some(why) = &view.failed {
        ui.colored_label(Color32::LIGHT_RED, why);
    }
    action
}
