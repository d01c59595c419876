//! The shapestudio app: plugin assembly for the headless and (later) windowed studio.

pub mod app;
