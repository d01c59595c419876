//! The suit's panels: the tapes' status and the calibration (flat offsets, homing).

use egui::{Color32, Ui};
use shapewrap::{BodyPart, TapeStatuses};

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
                    let why = status
                        .problem
                        .as_ref()
                        .map(ToString::to_string)
                        .unwrap_or_default();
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
