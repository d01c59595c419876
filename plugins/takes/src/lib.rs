//! Takes: raw recording of every tape's frames into `.rsd` files ([`rsd`]), the take
//! folder that holds them with what the solve needs ([`take`]), playback with the VCR
//! transport ([`player`]), and [`TakesPlugin`] running both in the ECS.

mod crc;
pub mod player;
pub mod plugin;
pub mod recorder;
pub mod remote;
pub mod rsd;
pub mod take;
pub mod trigger;
mod triggers;

pub use player::{TakePlayer, Transport};
pub use plugin::{TakeClosed, TakeCommand, TakeNotice, TakeSystems, Takes, TakesPlugin};
pub use rsd::{Damage, RsdError, RsdHeader, RsdReader, RsdRecord, RsdWriter};
pub use take::{Take, TakeError, TakeMeta};
pub use triggers::{RemoteTakes, SerialTrigger};
