//! Joint-data writers: each format's file layout and the coordinate conventions it
//! converts to at its boundary. So far: ShapeRecorder's Global Position and Orientation
//! text ([`gpo`]).

pub mod gpo;
pub mod text;

pub use gpo::{GpoLayout, GpoWriter};
pub use text::Delimiter;
