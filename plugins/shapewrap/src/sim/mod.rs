//! The simulated suit: a performer playing motions from a small library, answering
//! polls on pseudo-terminals exactly like real tapes.

pub mod design;
pub mod device;
pub mod factory;
mod inverse;
pub mod motion;
pub mod performer;
pub mod synthesis;
pub mod trigger;
mod voice;

pub use device::{script_sample, SimClock, SimConfig, SimError, SimSuit};
pub use factory::SimTape;
pub use motion::Motion;
pub use performer::{SimPerformer, SIM_SERIALS};
pub use trigger::SimTriggerLine;
