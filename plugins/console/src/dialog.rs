//! The Output Settings dialog (ShapeRecorder's Options | Output), as an egui form over
//! [`OutputSettings`]. Every change is saved to the settings file at once, so the
//! dialog needs no OK button and a restart finds what was last chosen.

use crate::settings::OutputSettings;
use egui::{Color32, DragValue, Ui};
use std::net::SocketAddr;
use std::path::PathBuf;

/// The settings being edited and the file they live in.
pub struct SettingsDialog {
    pub settings: OutputSettings,
    pub path: PathBuf,
    /// Why the last save failed.
    pub error: Option<String>,
}

impl SettingsDialog {
    /// The dialog over the settings saved at `path` (the defaults if none are).
    pub fn open(path: PathBuf) -> anyhow::Result<Self> {
        Ok(SettingsDialog {
            settings: OutputSettings::load(&path)?,
            path,
            error: None,
        })
    }

    /// Shows the form; returns true when the settings changed (and were saved).
    pub fn show(&mut self, ui: &mut Ui) -> bool {
        let changed = output_settings_form(ui, &mut self.settings);
        if changed {
            self.error = self
                .settings
                .save(&self.path)
                .err()
                .map(|e| format!("{e:#}"));
        }
        if let Some(error) = &self.error {
            ui.colored_label(Color32::LIGHT_RED, error);
        }
        changed
    }
}

/// Every option of the manual's Output Settings and Triggered Output Properties.
pub fn output_settings_form(ui: &mut Ui, s: &mut OutputSettings) -> bool {
    let mut changed = false;
    ui.heading("Output server");
    changed |= ui
        .checkbox(&mut s.output_server, "Implement output server")
        .changed();
    ui.add_enabled_ui(s.output_server, |ui| {
        changed |= address_field(ui, &mut s.server_address);
        changed |= ui
            .checkbox(&mut s.request_per_sample, "Client must request each sample")
            .changed();
    });
    ui.separator();
    ui.heading("Joint data files");
    changed |= ui
        .checkbox(
            &mut s.global_position_and_orientation,
            "Global Position and Orientation",
        )
        .changed();
    changed |= ui.checkbox(&mut s.c3d, "C3D").changed();
    ui.horizontal(|ui| {
        changed |= ui.checkbox(&mut s.bvh, "BVH").changed();
        ui.add_enabled_ui(s.bvh, |ui| {
            changed |= ui.checkbox(&mut s.bvh_toes, "with toes").changed();
        });
    });
    changed |= ui.checkbox(&mut s.motionbuilder, "MotionBuilder").changed();
    changed |= ui
        .checkbox(&mut s.comma_delimited, "Comma delimited")
        .changed();
    ui.separator();
    changed |= ui
        .checkbox(&mut s.serial_port_triggered, "Serial Port Triggered")
        .changed();
    ui.add_enabled_ui(s.serial_port_triggered, |ui| {
        egui::CollapsingHeader::new("Triggered Output Properties")
            .default_open(false)
            .show(ui, |ui| changed |= triggered_output_form(ui, s));
    });
    changed
}

fn triggered_output_form(ui: &mut Ui, s: &mut OutputSettings) -> bool {
    let t = &mut s.trigger;
    let mut changed = false;
    ui.horizontal(|ui| {
        let label = ui.label("Trigger port");
        let mut port = t
            .port
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        if ui
            .text_edit_singleline(&mut port)
            .labelled_by(label.id)
            .changed()
        {
            t.port = (!port.trim().is_empty()).then(|| PathBuf::from(port.trim()));
            changed = true;
        }
    });
    changed |= optional_number(
        ui,
        &mut t.stop_after_samples,
        "Stop collecting data after",
        "samples",
        1000,
    );
    changed |= optional_number(
        ui,
        &mut t.stop_after_seconds,
        "Stop collecting data after time limit",
        "s",
        10.0,
    );
    changed |= ui
        .checkbox(
            &mut t.stop_on_second_transition,
            "Stop collecting data after 2nd high to low transition on RX line",
        )
        .changed();
    changed |= ui
        .checkbox(&mut t.append, "Append data to current file")
        .changed();
    ui.horizontal(|ui| {
        let label = ui.label("Base file name");
        let mut base = t.base.display().to_string();
        let edit = ui.text_edit_singleline(&mut base).labelled_by(label.id);
        if edit.changed() && !base.trim().is_empty() {
            t.base = PathBuf::from(base.trim());
            changed = true;
        }
    });
    changed |= ui
        .checkbox(&mut t.save_cartesian, "Save Cartesian data after each file")
        .changed();
    changed |= ui
        .checkbox(&mut t.save_joint_data, "Save joint data after each file")
        .changed();
    changed
}

/// The server's IP address and port, edited as text and taken once it parses.
fn address_field(ui: &mut Ui, address: &mut SocketAddr) -> bool {
    let id = ui.id().with("server address");
    let mut text = ui
        .data(|d| d.get_temp::<String>(id))
        .unwrap_or_else(|| address.to_string());
    let mut changed = false;
    ui.horizontal(|ui| {
        let label = ui.label("IP address and port");
        ui.text_edit_singleline(&mut text).labelled_by(label.id);
        match text.trim().parse::<SocketAddr>() {
            Ok(parsed) if parsed != *address => {
                *address = parsed;
                changed = true;
            }
            Ok(_) => {}
            Err(_) => {
                ui.colored_label(Color32::LIGHT_RED, "not an address:port");
            }
        }
    });
    ui.data_mut(|d| d.insert_temp(id, text));
    changed
}

/// A "stop after N" option: a box, and the number when it is checked.
fn optional_number<T>(
    ui: &mut Ui,
    value: &mut Option<T>,
    label: &str,
    unit: &str,
    default: T,
) -> bool
where
    T: egui::emath::Numeric,
{
    let mut changed = false;
    ui.horizontal(|ui| {
        let mut on = value.is_some();
        if ui.checkbox(&mut on, label).changed() {
            *value = on.then_some(value.unwrap_or(default));
            changed = true;
        }
        if let Some(number) = value {
            changed |= ui
                .add(DragValue::new(number).range(T::from_f64(0.0)..=T::MAX))
                .changed();
            ui.label(unit);
        }
    });
    changed
}
