//! The user's character's bone map: which of its bones follows each of our joints.

use avatar::retarget::{BoneMap, MappedBone};
use egui::Ui;
use shapewrap::Joint;
use std::path::PathBuf;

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
