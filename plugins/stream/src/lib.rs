//! Network output: ShapeRecorder's output server ([`server`]) with its 6-byte requests
//! ([`request`]), made safe to expose; VMC ([`vmc`], OSC over UDP) for today's tools;
//! and [`StreamPlugin`] sending each sample to both.

mod fanout;
mod icmp;
pub mod plugin;
mod recent;
pub mod request;
pub mod server;
pub mod vmc;

pub use plugin::{OutputStream, StreamFormat, StreamNotice, StreamPlugin, VmcOutput};
pub use request::{decode_request, encode_request};
pub use server::{OutputServer, ServerConfig, ServerCounters};
