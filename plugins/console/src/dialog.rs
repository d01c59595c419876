//! The Output Settings dialog (ShapeRecorder's Options | Output), as an egui form over
//! [`OutputSettings`]. Every change is saved to the settings file at once, so the
//! dialog needs no OK button and a restart finds what was last chosen.

use egui::{Color32, DragValue, Ui};
use settings::{Format, OutputSettings};
use std::net::SocketAddr;
use std::path::PathBuf;
use takes::remote::AllowedSources;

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
        changed |= server_limits_form(ui, s);
    });
    ui.separator();
    ui.heading("Joint data files");
    for format in Format::SETTINGS_ORDER {
        let mut checked = s.checked(format);
        ui.horizontal(|ui| {
            if ui.checkbox(&mut checked, format.label()).changed() {
                s.set_checked(format, checked);
                changed = true;
            }
            // BVH's toes beside its box, as in the manual's dialog
            if format == Format::Bvh {
                ui.add_enabled_ui(checked, |ui| {
                    changed |= ui.checkbox(&mut s.bvh_toes, "with toes").changed();
                });
            }
        });
    }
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
    ui.separator();
    changed |= remote_trigger_from_field(ui, &mut s.remote_trigger_from);
    changed
}

/// Where the remote trigger (`--remote-trigger`) takes capture packets from, as
/// `ADDR[/PREFIX]` text; empty is the default. Applied on Enter or when the field loses
/// focus (never while typing: "192.168.1.0/2" on the way to "/24" is not applied); a
/// parse error is shown meanwhile.
fn remote_trigger_from_field(ui: &mut Ui, allowed: &mut Option<AllowedSources>) -> bool {
    let id = ui.id().with("remote trigger from");
    let mut text = ui
        .data(|d| d.get_temp::<String>(id))
        .unwrap_or_else(|| allowed.map(|a| a.to_string()).unwrap_or_default());
    let mut changed = false;
    ui.horizontal(|ui| {
        let label = ui.label("Remote trigger accepted from");
        let response = ui.text_edit_singleline(&mut text).labelled_by(label.id);
        // a single-line field loses focus on Enter
        let commit = response.lost_focus();
        let parsed = match text.trim() {
            "" => Ok(None),
            text => text.parse::<AllowedSources>().map(Some),
        };
        match parsed {
            Ok(parsed) if parsed != *allowed && commit => {
                *allowed = parsed;
                changed = true;
            }
            Ok(parsed) if parsed != *allowed => {
                ui.label("Enter applies it");
            }
            Ok(_) => {}
            Err(e) => {
                ui.colored_label(Color32::LIGHT_RED, e);
            }
        }
    });
    ui.label(
        "CaptureStart / CaptureStop packets from other sources are refused and counted. \
         Empty: this computer's own addresses and the subnets of its network interfaces \
         (listening on every address: all of them; on one address: its interface's, and \
         loopback). ADDR or ADDR/PREFIX, e.g. 192.168.1.0/24.",
    );
    ui.data_mut(|d| d.insert_temp(id, text));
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
        // as the file and `trigger --stop-after-samples` take it
        settings::MIN_STOP_AFTER_SAMPLES..=u64::MAX,
    );
    changed |= optional_number(
        ui,
        &mut t.stop_after_seconds,
        "Stop collecting data after time limit",
        "s",
        10.0,
        // typed or dragged, the time stays one a take can run for
        settings::STOP_AFTER_SECONDS,
    );
    changed |= ui
        .checkbox(
            &mut t.stop_on_second_transition,
            "Stop collecting data after 2nd high to low transition on RX line",
        )
        .changed();
    ui.label("The first checked rule to come closes the take; none checked: the 2nd transition.");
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

/// What keeps the server from being turned on a third party (a request's source
/// address can be forged): caps per target address, and the client timeout.
fn server_limits_form(ui: &mut Ui, s: &mut OutputSettings) -> bool {
    let mut changed = false;
    let loopback = s.server_address.ip().to_canonical().is_loopback();
    changed |= optional_number(
        ui,
        &mut s.max_clients_per_host,
        "Clients per host at most",
        "",
        stream::server::DEFAULT_CLIENTS_PER_HOST,
        settings::MIN_CLIENTS..=usize::MAX,
    );
    changed |= optional_number(
        ui,
        &mut s.max_bytes_per_host,
        "Bytes per second per host at most",
        "B/s",
        stream::server::DEFAULT_BYTES_PER_HOST,
        settings::MIN_BYTES_PER_HOST..=u64::MAX,
    );
    if s.max_clients_per_host.is_none() || s.max_bytes_per_host.is_none() {
        explanation(
            ui,
            format!(
                "Unchecked: {} clients and {} B/s per host bound off loopback, no cap on loopback.",
                stream::server::DEFAULT_CLIENTS_PER_HOST,
                stream::server::DEFAULT_BYTES_PER_HOST
            ),
        );
    }
    changed |= ui
        .checkbox(&mut s.trusted_network, "Trusted network")
        .changed();
    explanation(
        ui,
        "Continuous clients stream until the server stops when it is bound to loopback \
         (only this computer can ask). Bound to a network address they are dropped unless \
         they renew their request, since anyone who can send this computer a packet can \
         forge a request naming another machine. Tick \"Trusted network\" only where \
         nobody would: clients then stream until the server stops there too.",
    );
    ui.add_enabled_ui(!loopback && !s.trusted_network, |ui| {
        ui.horizontal_wrapped(|ui| {
            let label = ui.label("Drop clients that stop renewing after");
            let range = settings::CLIENT_TIMEOUT_SECONDS;
            changed |= ui
                .add(
                    DragValue::new(&mut s.client_timeout)
                        .range(*range.start()..=*range.end())
                        .speed(0.1),
                )
                .labelled_by(label.id)
                .changed();
            ui.label("s");
        });
    });
    changed
}

/// Text that explains the fields round it: small, in the normal text colour, and as
/// readable while those fields are greyed out (a disabled `Ui` fades what it paints).
pub fn explanation(ui: &mut Ui, text: impl Into<String>) {
    ui.scope(|ui| {
        ui.set_opacity(1.0);
        let text = egui::RichText::new(text.into())
            .small()
            .color(ui.visuals().text_color());
        ui.add(egui::Label::new(text).wrap());
    });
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

/// An optional number (a "stop after N" rule, a cap): a box, and the number when it is
/// checked.
fn optional_number<T>(
    ui: &mut Ui,
    value: &mut Option<T>,
    label: &str,
    unit: &str,
    default: T,
    range: std::ops::RangeInclusive<T>,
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
            changed |= ui.add(DragValue::new(number).range(range)).changed();
            ui.label(unit);
        }
    });
    changed
}

#[cfg(test)]
mod remote_trigger_tests {
    use super::*;
    use egui::accesskit::Role;
    use egui_kittest::kittest::Queryable;
    use egui_kittest::Harness;

    #[test]
    fn the_remote_trigger_sources_field_refuses_bad_text_and_saves_good() {
        let dir = std::env::temp_dir().join(format!("dialog-remote-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join("output-settings.toml");
        // tall enough for the whole form: what is scrolled off is not in the tree
        let mut harness = Harness::builder()
            .with_size(egui::vec2(900.0, 2000.0))
            .build_ui_state(
                |ui, dialog: &mut SettingsDialog| {
                    dialog.show(ui);
                },
                SettingsDialog::open(path.clone()).unwrap(),
            );
        harness.run();
        let label = "Remote trigger accepted from";
        harness
            .get_by_role_and_label(Role::TextInput, label)
            .focus();
        harness.run();
        harness
            .get_by_role_and_label(Role::TextInput, label)
            .type_text("10.0.0.1/33");
        harness.run();
        harness.get_by_label("`10.0.0.1/33`: /33 is longer than the 32 bits of 10.0.0.1");
        assert_eq!(harness.state().settings.remote_trigger_from, None);
        harness.key_press(egui::Key::Backspace);
        harness.key_press(egui::Key::Backspace);
        harness
            .get_by_role_and_label(Role::TextInput, label)
            .type_text("2");
        harness.run();
        // "10.0.0.1/2" parses, but is not applied while typing
        assert_eq!(harness.state().settings.remote_trigger_from, None);
        let saved = OutputSettings::load(&path).unwrap();
        assert_eq!(saved.remote_trigger_from, None);
        harness
            .get_by_role_and_label(Role::TextInput, label)
            .type_text("4");
        harness.run();
        assert_eq!(harness.state().settings.remote_trigger_from, None);
        // Enter applies it
        harness.key_press(egui::Key::Enter);
        harness.run();
        let saved = OutputSettings::load(&path).unwrap();
        assert_eq!(
            saved.remote_trigger_from.map(|a| a.to_string()).as_deref(),
            Some("10.0.0.0/24")
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
