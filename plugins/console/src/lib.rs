//! The studio's console: its egui panels, as plain functions over the data they show
//! and edit. A panel takes a `&mut egui::Ui` and plain values (a view struct, a list, a
//! string it edits) and returns what the user asked for (an action enum, a
//! `TakeCommand`), so that every panel is tested without a window (`egui_kittest`) and
//! none touches the ECS: the studio's systems hand them the resources and carry out
//! what they return.
//!
//! # Stages
//!
//! 1. **The view in.** The studio copies what the capture published (tape statuses,
//!    the calibration phase, the transport, the inspected joint) into the panels' view
//!    types ([`panels::TransportView`], [`panels::JointView`], …).
//! 2. **The panels.** [`panels`]: the tapes and calibration, the VCR transport and the
//!    takes list, the inspected joint and its plot, a character's bone map.
//! 3. **The dialog.** [`dialog`]: the Output Settings form over
//!    [`settings::OutputSettings`] (the model, its file and its ranges are the
//!    `shapestudio-settings` crate's), saved to the settings file on every change.
//! 4. **The asks out.** Each panel's return value ([`panels::CalibrationAction`],
//!    [`panels::TakesAction`], …), which the studio turns into commands to the capture.

pub mod dialog;
pub mod panels;
