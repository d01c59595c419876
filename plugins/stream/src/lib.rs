//! Network output: ShapeRecorder's output server, made safe to expose, and VMC for
//! today's tools; and a client of the server.
//!
//! ## Stages
//!
//! 1. **Lines.** [`StreamPlugin`] takes each solved pose, once per sample period, after
//!    the suit's solve, and writes it as one line of a streamed [`export::Format`]
//!    (Global Position and Orientation or MotionBuilder: the files' writers) into the
//!    [`OutputStream`]; and, if asked, as VMC bundles (OSC over UDP, [`vmc`]) to one
//!    receiver ([`VmcOutput`]).
//! 2. **Requests.** The [`OutputServer`]'s requests thread takes clients' 6-byte
//!    requests ([`request`]) and admits, renews or refuses them under its
//!    [`ServerConfig`]: only a request's own address, caps per server and per address,
//!    a rate limit per source, a timeout off loopback; every refusal is counted
//!    ([`ServerCounters`]) and the worth-telling ones become [`StreamNotice`]s.
//! 3. **Fan-out.** Each published line goes to every continuous client within its
//!    address's byte budget, from sender threads that share out the clients (one per
//!    core, pinned, batched sends); in "request per sample" mode each request is
//!    answered with the latest line instead.
//! 4. **Listening.** [`Listener`] is the other end (`shapestudio listen`): it asks a
//!    server for data and writes the lines that arrive.

mod client;
mod clients;
mod config;
mod counters;
mod fanout;
mod icmp;
mod limits;
mod notice;
pub mod plugin;
mod recent;
pub mod request;
pub mod server;
pub mod vmc;

pub use client::{listen, Asking, ListenError, ListenOptions, Listener};
pub use counters::ServerCounters;
pub use notice::StreamNotice;
pub use plugin::{streamed, NotStreamed, OutputStream, StreamPlugin, VmcOutput};
pub use request::{decode_request, encode_request};
pub use server::{OutputServer, ServerConfig};
