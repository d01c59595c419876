//! The console's panels in egui windows over the scene: the systems that hand them the
//! studio's resources and carry out what they return.

use super::link::{CaptureStatus, StudioCommand, StudioLink};
use super::scene::{CharacterEditor, UserCharacter, View};
use crate::offline::export_in_background;
use crate::settings::take_export;
use avatar::retarget::Retarget;
use avatar::Avatar;
use avatar::JointInspector;
use bevy::prelude::*;
use bevy_egui::{egui, EguiContexts};
use console::dialog::SettingsDialog;
use console::panels::BoneMapAction;
use console::panels::{self, CalibrationAction, TakeEntry, TakesAction};
use shapewrap::BodyModel;
use shapewrap::SuitCommand;
use std::path::{Path, PathBuf};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use takes::TakeCommand;

/// The capture's latest state for the panels, copied in at the start of each frame.
#[derive(Resource, Default)]
pub struct Shown(pub CaptureStatus);

/// The Output Settings dialog's state.
#[derive(Resource)]
pub struct Dialog(pub SettingsDialog);

/// The takes folder, what is in it, and the exports running.
#[derive(Resource)]
pub struct TakesFolder {
    pub dir: PathBuf,
    pub takes: Vec<TakeEntry>,
    pub new_take: String,
    pub exports: Vec<(PathBuf, JoinHandle<anyhow::Result<u64>>)>,
    pub last_message: Option<String>,
    scanned: Option<Instant>,
}

impl TakesFolder {
    pub fn new(dir: PathBuf) -> Self {
        TakesFolder {
            dir,
            takes: Vec::new(),
            new_take: "take-1".to_string(),
            exports: Vec::new(),
            last_message: None,
            scanned: None,
        }
    }
}

/// The takes folder is looked at again this often.
const RESCAN: Duration = Duration::from_secs(2);

/// Joint-data files are told by these endings.
const JOINT_DATA: [&str; 3] = [".bvh", ".c3d", ".txt"];

/// Every take in `dir` (a folder with a `take.toml`), by name.
pub fn scan_takes(dir: &Path) -> Vec<TakeEntry> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut takes: Vec<TakeEntry> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.join("take.toml").is_file())
        .map(|folder| {
            let mut exported: Vec<String> = std::fs::read_dir(&folder)
                .into_iter()
                .flatten()
                .flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|name| JOINT_DATA.iter().any(|end| name.ends_with(end)))
                .collect();
            exported.sort();
            TakeEntry { folder, exported }
        })
        .collect();
    takes.sort_by(|a, b| a.folder.cmp(&b.folder));
    takes
}

/// Keeps the takes list current and reports exports as they finish.
pub fn watch_takes(mut folder: ResMut<TakesFolder>) {
    let now = Instant::now();
    if folder.scanned.is_none_or(|at| now - at >= RESCAN) {
        folder.takes = scan_takes(&folder.dir);
        folder.scanned = Some(now);
        // the record button offers a name no take has yet (takes are never overwritten)
        while folder.dir.join(folder.new_take.trim()).exists() {
            folder.new_take = next_take_name(folder.new_take.trim());
        }
    }
    let running = std::mem::take(&mut folder.exports);
    for (take, handle) in running {
        if !handle.is_finished() {
            folder.exports.push((take, handle));
            continue;
        }
        let message = match handle.join() {
            Ok(Ok(samples)) => format!("exported {}: {samples} samples", take.display()),
            Ok(Err(e)) => format!("export of {} failed: {e:#}", take.display()),
            Err(_) => format!("export of {} failed", take.display()),
        };
        folder.last_message = Some(message);
        folder.scanned = None;
    }
}

#[allow(clippy::too_many_arguments)]
pub fn panels(
    mut contexts: EguiContexts,
    link: Res<StudioLink>,
    shown: Res<Shown>,
    mut dialog: ResMut<Dialog>,
    mut view: ResMut<View>,
    mut folder: ResMut<TakesFolder>,
    mut inspector: ResMut<JointInspector>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    let capture = &shown.0;
    egui::Window::new("Suit")
        .default_pos([8.0, 8.0])
        .show(ctx, |ui| {
            panels::tapes_panel(ui, &capture.parts, &capture.statuses);
            ui.separator();
            match panels::calibration_panel(ui, &capture.phase) {
                Some(CalibrationAction::CaptureFlat) => {
                    link.send(StudioCommand::Suit(SuitCommand::CaptureFlat {
                        frames: 100,
                    }))
                }
                Some(CalibrationAction::HomeIn(s)) => {
                    link.send(StudioCommand::HomeIn(Duration::from_secs(s)))
                }
                Some(CalibrationAction::ClearHoming) => {
                    link.send(StudioCommand::Suit(SuitCommand::ClearHoming))
                }
                None => {}
            }
            if let Some(stream) = &capture.stream {
                ui.label(format!("output server:{stream}"));
            }
            for notice in &capture.notices {
                ui.small(notice);
            }
        });
    egui::Window::new("Transport")
        .anchor(egui::Align2::LEFT_BOTTOM, [8.0, -8.0])
        .show(ctx, |ui| {
            let mut name = folder.new_take.clone();
            let command = panels::transport_panel(ui, &capture.transport, &mut name);
            folder.new_take = name;
            match command {
                Some(TakeCommand::StartRecording(name)) => {
                    let take = folder.dir.join(name);
                    link.send(StudioCommand::Take(TakeCommand::StartRecording(take)));
                    folder.new_take = next_take_name(&folder.new_take);
                    folder.scanned = None;
                }
                Some(command) => link.send(StudioCommand::Take(command)),
                None => {}
            }
            ui.separator();
            let busy: Vec<PathBuf> = folder.exports.iter().map(|(t, _)| t.clone()).collect();
            match panels::takes_panel(ui, &folder.takes, &busy) {
                Some(TakesAction::Open(take)) => {
                    link.send(StudioCommand::Take(TakeCommand::Open(take)))
                }
                Some(TakesAction::Export(take)) => {
                    let handle = start_export(&take, &dialog.0.settings);
                    folder.exports.push((take, handle));
                }
                None => {}
            }
            if let Some(message) = &folder.last_message {
                ui.small(message);
            }
        });
    // one column on the right, growing downwards as sections open
    egui::Window::new("Studio")
        .anchor(egui::Align2::RIGHT_TOP, [-8.0, 8.0])
        .resizable(false)
        .default_width(320.0)
        .show(ctx, |ui| {
            egui::CollapsingHeader::new("Output Settings")
                .default_open(true)
                .show(ui, |ui| {
                    if dialog.0.show(ui) {
                        link.send(StudioCommand::Settings(dialog.0.settings.clone()));
                    }
                });
            egui::CollapsingHeader::new("View")
                .default_open(true)
                .show(ui, |ui| {
                    // written back only when changed: the mirror system follows changes
                    let mut v = view.clone();
                    ui.checkbox(&mut v.mirror, "Mirror (left and right swapped)");
                    ui.checkbox(&mut v.tapes, "Tapes");
                    ui.checkbox(&mut v.grid, "Grid");
                    if v != *view {
                        *view = v;
                    }
                });
        });
    if inspector.joint().is_some() {
        let mut open = true;
        egui::Window::new("Joint")
            .default_pos([360.0, 8.0])
            .resizable(false)
            .open(&mut open)
            .show(ctx, |ui| panels::joint_panel(ui, &inspector));
        if !open {
            inspector.select(None);
            link.send(StudioCommand::Inspect(None));
        }
    }
    Ok(())
}

/// The user's character's bone map, edited: each change retargets the character at
/// once; Save map writes the file `--bone-map` reads.
pub fn character_panel(
    mut contexts: EguiContexts,
    mut editor: ResMut<CharacterEditor>,
    model: Res<BodyModel>,
    mut characters: Query<&mut Avatar, With<UserCharacter>>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    let editor = &mut *editor;
    egui::Window::new("Character")
        .default_pos([690.0, 8.0])
        .default_open(false)
        .show(ctx, |ui| {
            ui.label("Each of our joints drives the character's bone chosen here.");
            match panels::bone_map_panel(
                ui,
                &mut editor.map,
                &editor.rig.names,
                &mut editor.save_to,
            ) {
                Some(BoneMapAction::Changed) => {
                    for mut avatar in &mut characters {
                        avatar.retarget = Retarget::new(editor.rig.clone(), &editor.map, &model);
                    }
                    editor.message = None;
                }
                Some(BoneMapAction::Save(path)) => {
                    editor.message = Some(match editor.map.save(&path) {
                        Ok(()) => format!("saved {}", path.display()),
                        Err(e) => format!("not saved: {e}"),
                    });
                }
                None => {}
            }
            if let Some(message) = &editor.message {
                ui.small(message);
            }
        });
    Ok(())
}

/// Records joint data from `take` in the formats the settings check, beside the take.
pub fn start_export(
    take: &Path,
    settings: &crate::settings::OutputSettings,
) -> JoinHandle<anyhow::Result<u64>> {
    export_in_background(take, take_export(settings).files_for(take))
}

/// `take-1` → `take-2`; a name without a number gets `-2`.
pub fn next_take_name(name: &str) -> String {
    let (base, number) = match name.rsplit_once('-') {
        Some((base, n)) if n.parse::<u64>().is_ok() => (base, n.parse::<u64>().unwrap_or(1)),
        _ => (name, 1),
    };
    format!("{base}-{}", number + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_next_take_name_counts_on() {
        assert_eq!(next_take_name("take-1"), "take-2");
        assert_eq!(next_take_name("walk-09"), "walk-10");
        assert_eq!(next_take_name("walk"), "walk-2");
        assert_eq!(next_take_name("a-b"), "a-b-2");
    }

    #[test]
    fn takes_are_found_with_their_joint_data() {
        let dir = std::env::temp_dir().join(format!("studio-takes-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        for (take, files) in [
            ("b", &["take.toml", "b.bvh", "b.txt"][..]),
            ("a", &["take.toml"]),
        ] {
            std::fs::create_dir_all(dir.join(take)).unwrap();
            for file in files {
                std::fs::write(dir.join(take).join(file), "").unwrap();
            }
        }
        std::fs::create_dir_all(dir.join("not-a-take")).unwrap();
        let takes = scan_takes(&dir);
        let names: Vec<_> = takes
            .iter()
            .map(|t| t.folder.file_name().unwrap().to_owned())
            .collect();
        assert_eq!(names, ["a", "b"]);
        assert_eq!(takes[1].exported, ["b.bvh", "b.txt"]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
