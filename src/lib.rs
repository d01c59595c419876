//! The shapestudio app: plugin assembly for the headless capture and the studio window,
//! and offline export.

pub mod app;
pub mod offline;
pub mod playback;
pub mod settings;
pub mod studio;
