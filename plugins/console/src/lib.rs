//! The studio's console: egui panels as plain functions over the data they show and
//! edit, so that they are tested without a window. The studio's systems (in the app)
//! hand them the ECS's resources and carry out what they return.

pub mod dialog;
pub mod panels;
pub mod settings;
