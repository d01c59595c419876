//! Network output: ShapeRecorder's output server ([`server`]) with its 6-byte requests
//! ([`request`]), made safe to expose, and [`StreamPlugin`] publishing each solved pose
//! to it as a line of Global Position and Orientation or MotionBuilder text.

pub mod plugin;
pub mod request;
pub mod server;

pub use plugin::{OutputStream, StreamFormat, StreamNotice, StreamPlugin};
pub use request::{decode_request, encode_request};
pub use server::{OutputServer, ServerConfig, ServerCounters};
