//! The console's panels, docked round the 3-D view (never over it): the systems that
//! hand them the studio's resources and carry out what they return.

use super::link::{CaptureStatus, StudioCommand, StudioLink};
use super::scene::{CharacterEditor, OrbitCamera, UserCharacter, View};
use super::suit_folder::SuitFolder;
use super::Dialog;
use crate::offline::{export_stoppable, RunningExport};
use crate::outputs::take_export;
use avatar::retarget::Retarget;
use avatar::Avatar;
use bevy::prelude::*;
use bevy_egui::{egui, EguiContexts};
use capture::inspect::JointInspector;
use console::panels::BoneMapAction;
use console::panels::{self, CalibrationAction, ExportShown, TakeEntry, TakesAction};
use export::Format;
use shapewrap::BodyModel;
use shapewrap::SuitCommand;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};
use takes::TakeCommand;

/// The capture's latest state for the panels, copied in at the start of each frame.
#[derive(Resource, Default)]
pub struct Shown(pub CaptureStatus);

/// The takes folder, what is in it, and the exports running.
#[derive(Resource)]
pub struct TakesFolder {
    pub dir: PathBuf,
    pub takes: Vec<TakeEntry>,
    pub new_take: String,
    pub exports: Vec<(PathBuf, RunningExport)>,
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
                // joint-data files are told by their formats' endings
                .filter(|name| Format::ALL.iter().any(|f| name.ends_with(f.suffix())))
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
        let (done, frames) = (
            handle.progress.done.load(Ordering::Relaxed),
            handle.progress.frames.load(Ordering::Relaxed),
        );
        let stopped = handle.progress.stop.load(Ordering::Relaxed) && done < frames;
        let message = match handle.join() {
            Ok(Ok(samples)) if stopped => format!(
                "export of {} stopped at frame {done} of {frames}: {samples} samples, files complete",
                take.display()
            ),
            Ok(Ok(samples)) => format!("exported {}: {samples} samples", take.display()),
            Ok(Err(e)) => format!("export of {} failed: {e:#}", take.display()),
            Err(_) => format!("export of {} failed", take.display()),
        };
        folder.last_message = Some(message);
        folder.scanned = None;
    }
}

/// The side panels' widths at first (points); the user drags their inner edges to
/// resize them, between [`SIDE_MIN_WIDTH`] and [`SIDE_MAX_WIDTH`], and never so wide
/// that the 3-D view between them is narrower than [`MIN_VIEW_WIDTH`].
pub const SUIT_WIDTH: f32 = 280.0;
pub const STUDIO_WIDTH: f32 = 280.0;
pub const SIDE_MIN_WIDTH: f32 = 200.0;
pub const SIDE_MAX_WIDTH: f32 = 520.0;
pub const MIN_VIEW_WIDTH: f32 = 320.0;
/// The takes list in the Transport panel shows this many takes (it scrolls for more),
/// so that the panel's height never changes with what it shows.
pub const TAKES_SHOWN: f32 = 3.0;
/// The Suit panel's notices scroll past this height (points).
pub const NOTICES_HEIGHT: f32 = 220.0;

/// The user's character and its bone map, for the Character section.
#[derive(bevy::ecs::system::SystemParam)]
pub struct CharacterEditing<'w, 's> {
    editor: Option<ResMut<'w, CharacterEditor>>,
    model: Res<'w, BodyModel>,
    characters: Query<'w, 's, &'static mut Avatar, With<UserCharacter>>,
}

/// The console's panels docked round the 3-D view (the suit and the inspected joint on
/// the left, the settings, view and character on the right, the transport and takes
/// below), and the 3-D camera drawn in the area they leave free, so that no panel ever
/// covers the characters.
#[allow(clippy::too_many_arguments)]
pub fn panels(
    mut contexts: EguiContexts,
    link: Res<StudioLink>,
    shown: Res<Shown>,
    mut dialog: ResMut<Dialog>,
    mut view: ResMut<View>,
    mut folder: ResMut<TakesFolder>,
    mut inspector: ResMut<JointInspector>,
    mut suit_folder: ResMut<SuitFolder>,
    mut editing: CharacterEditing,
    mut cameras: Query<&mut Camera, With<OrbitCamera>>,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    let capture = &shown.0;
    let mirrored = view.mirror;
    let mut root = egui::Ui::new(
        ctx.clone(),
        "studio".into(),
        egui::UiBuilder::new()
            .layer_id(egui::LayerId::background())
            .max_rect(ctx.viewport_rect()),
    );
    // added first, the side panels run the window's full height; each is resizable by
    // its inner edge, as wide at the most as leaves the 3-D view MIN_VIEW_WIDTH between
    // them; their contents scroll, and wrap to the panel's width
    let window = ctx.viewport_rect().width();
    let widest = |other: &str| {
        let other = ctx
            .data(|d| d.get_temp::<f32>(egui::Id::new(other)))
            .unwrap_or(SIDE_MIN_WIDTH);
        (window - other - MIN_VIEW_WIDTH).clamp(SIDE_MIN_WIDTH, SIDE_MAX_WIDTH)
    };
    let side = |id: &str, width: f32, max: f32, left: bool| {
        let panel = if left {
            egui::Panel::left(id.to_string())
        } else {
            egui::Panel::right(id.to_string())
        };
        panel
            .resizable(true)
            .default_size(width.min(max))
            .size_range(SIDE_MIN_WIDTH..=max)
    };
    let suit = side("suit", SUIT_WIDTH, widest("studio width"), true).show(&mut root, |ui| {
        exactly_its_room(ui, |ui| {
            egui::ScrollArea::vertical()
                .auto_shrink([false, false])
                .show(ui, |ui| {
                    ui.heading("Suit");
                    suit_section(ui, capture, &link, &mut inspector, mirrored);
                    ui.separator();
                    let SuitFolder {
                        form, view, asked, ..
                    } = &mut *suit_folder;
                    if let Some(action) = panels::suit_folder_panel(ui, form, view) {
                        *asked = Some(action);
                    }
                });
        });
    });
    let suit = suit.response.rect.width();
    ctx.data_mut(|d| d.insert_temp(egui::Id::new("suit width"), suit));
    let studio = side("studio", STUDIO_WIDTH, widest("suit width"), false).show(&mut root, |ui| {
        exactly_its_room(ui, |ui| {
            egui::ScrollArea::vertical()
                .auto_shrink([false, false])
                .show(ui, |ui| {
                    // View and Character first, short, where they are seen at once; the long
                    // Output Settings after them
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
                    character_section(ui, &mut editing);
                    egui::CollapsingHeader::new("Output Settings")
                        .default_open(true)
                        .show(ui, |ui| {
                            if dialog.0.show(ui) {
                                link.send(StudioCommand::Settings(Box::new(
                                    dialog.0.settings.clone(),
                                )));
                            }
                        });
                });
        });
    });
    let studio = studio.response.rect.width();
    ctx.data_mut(|d| d.insert_temp(egui::Id::new("studio width"), studio));
    // as tall as its rows, which keep their heights whatever they show: its top, and
    // the buttons along it, stay where they are
    egui::Panel::bottom("transport")
        .resizable(false)
        .show(&mut root, |ui| {
            transport_section(ui, capture, &link, &mut folder, &dialog);
        });
    // the 3-D view: what the panels leave
    let free = root.available_rect_before_wrap();
    let scale = ctx.pixels_per_point();
    let position = (free.min.to_vec2() * scale).round();
    let size = (free.size() * scale).round().max(egui::Vec2::splat(1.0));
    let viewport = bevy::camera::Viewport {
        physical_position: UVec2::new(position.x as u32, position.y as u32),
        physical_size: UVec2::new(size.x as u32, size.y as u32),
        ..default()
    };
    for mut camera in &mut cameras {
        let now = camera
            .viewport
            .as_ref()
            .map(|v| (v.physical_position, v.physical_size));
        if now != Some((viewport.physical_position, viewport.physical_size)) {
            camera.viewport = Some(viewport.clone());
        }
    }
    Ok(())
}

/// Shows `add` in exactly the room `ui` has left, clipped to it: a panel's width is the
/// user's (its edge dragged), never pushed wider by a row too long for it.
fn exactly_its_room(ui: &mut egui::Ui, add: impl FnOnce(&mut egui::Ui)) {
    let room = ui.available_rect_before_wrap();
    let mut inside = ui.new_child(egui::UiBuilder::new().max_rect(room));
    inside.set_clip_rect(room.intersect(ui.clip_rect()));
    add(&mut inside);
    ui.allocate_rect(room, egui::Sense::hover());
}

/// What the joint panel shows of the inspector (the console takes plain data).
fn joint_view(inspector: &JointInspector) -> panels::JointView {
    panels::JointView {
        joint: inspector.joint(),
        latest: inspector.current().map(|s| panels::JointValues {
            position: s.position,
            angles: s.angles,
        }),
        track: inspector
            .history()
            .map(|s| (s.time_s, s.position))
            .collect(),
        span_s: inspector.span.as_secs_f32(),
    }
}

/// The Suit panel: the tapes, the calibration, the inspected joint, the output server
/// and the notices.
fn suit_section(
    ui: &mut egui::Ui,
    capture: &CaptureStatus,
    link: &StudioLink,
    inspector: &mut JointInspector,
    mirrored: bool,
) {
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
        Some(CalibrationAction::RestorePreviousFlat) => {
            link.send(StudioCommand::Suit(SuitCommand::RestorePreviousFlat))
        }
        None => {}
    }
    if inspector.joint().is_some() {
        ui.separator();
        ui.horizontal(|ui| {
            ui.strong("Joint");
            if ui.small_button("Close").clicked() {
                inspector.select(None);
                link.send(StudioCommand::Inspect(None));
            }
        });
        if mirrored {
            // the sphere clicked sits where the mirror shows this joint: its own side's
            ui.weak("mirrored: the performer's joint, shown on the other side");
        }
        panels::joint_panel(ui, &joint_view(inspector));
    }
    if let Some(stream) = &capture.stream {
        ui.label(format!("output server:{stream}"));
    }
    ui.separator();
    // the latest at the bottom, in view; the older ones scrolled to
    egui::ScrollArea::vertical()
        .id_salt("notices")
        .max_height(NOTICES_HEIGHT)
        .stick_to_bottom(true)
        .show(ui, |ui| {
            for notice in &capture.notices {
                let line = egui::RichText::new(notice.to_string()).small();
                ui.add(egui::Label::new(line).wrap());
            }
        });
}

/// The Transport panel: the VCR buttons first (they stay where they are), then the open
/// take or the new take's name, then the takes with their exports.
fn transport_section(
    ui: &mut egui::Ui,
    capture: &CaptureStatus,
    link: &StudioLink,
    folder: &mut TakesFolder,
    dialog: &Dialog,
) {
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
    // a fixed height: the panel does not grow or shrink with the takes
    let row = ui.spacing().interact_size.y + ui.spacing().item_spacing.y;
    egui::ScrollArea::vertical()
        .id_salt("takes")
        .auto_shrink([false, false])
        .max_height(TAKES_SHOWN * row)
        .show(ui, |ui| {
            let recording = capture.transport.recording.as_deref();
            takes_list(ui, link, folder, dialog, recording)
        });
}

/// The takes, each with Open and Export (or its export's progress and Stop).
fn takes_list(
    ui: &mut egui::Ui,
    link: &StudioLink,
    folder: &mut TakesFolder,
    dialog: &Dialog,
    recording: Option<&Path>,
) {
    let running: Vec<ExportShown> = folder
        .exports
        .iter()
        .map(|(take, export)| ExportShown {
            take: take.clone(),
            done: export.progress.done.load(Ordering::Relaxed),
            frames: export.progress.frames.load(Ordering::Relaxed),
        })
        .collect();
    if let Some(message) = &folder.last_message {
        ui.small(message);
    }
    match panels::takes_panel(ui, &folder.takes, &running, recording) {
        Some(TakesAction::Open(take)) => link.send(StudioCommand::Take(TakeCommand::Open(take))),
        Some(TakesAction::Export(take)) => {
            let handle = start_export(&take, &dialog.0.settings);
            folder.exports.push((take, handle));
        }
        Some(TakesAction::StopExport(take)) => {
            for (_, export) in folder.exports.iter().filter(|(t, _)| *t == take) {
                export.stop();
            }
        }
        None => {}
    }
}

/// The Character section (with `--avatar`): the user's character's bone map, edited;
/// each change retargets the character at once; Save map writes the file `--bone-map`
/// reads.
fn character_section(ui: &mut egui::Ui, editing: &mut CharacterEditing) {
    let CharacterEditing {
        editor,
        model,
        characters,
    } = editing;
    let Some(editor) = editor.as_deref_mut() else {
        return;
    };
    egui::CollapsingHeader::new("Character")
        .default_open(false)
        .show(ui, |ui| {
            ui.label("Each of our joints drives the character's bone chosen here.");
            match panels::bone_map_panel(
                ui,
                &mut editor.map,
                &editor.rig.names,
                &mut editor.save_to,
            ) {
                Some(BoneMapAction::Changed) => {
                    for mut avatar in characters.iter_mut() {
                        avatar.retarget = Retarget::new(editor.rig.clone(), &editor.map, model);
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
}

/// Records joint data from `take` in the formats the settings check, beside the take;
/// it can be stopped part-way with its files complete.
pub fn start_export(take: &Path, settings: &crate::settings::OutputSettings) -> RunningExport {
    export_stoppable(take, take_export(settings).files_for(take))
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
