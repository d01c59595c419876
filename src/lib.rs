//! The shapestudio app: plugin assembly for the headless and (later) windowed studio,
//! and offline export.

pub mod app;
pub mod offline;
pub mod playback;
pub mod settings;
