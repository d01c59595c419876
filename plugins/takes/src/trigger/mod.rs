//! Serial-port triggered recording (ShapeRecorder's "Serial Port Triggered" and its
//! Triggered Output Properties). A trigger is a break on a serial port's receive line
//! (low for at least 10 bit times, 87 µs at 115200 baud); the tapes' own
//! external-trigger bit going high counts too. The first trigger starts a raw
//! recording; it closes at whichever checked stop rule comes first: N samples, a time
//! limit, the next trigger. Each take is a new folder `BASE1`, `BASE2`, … numbered on
//! from the last one there, or, appending, every trigger adds to `BASE`.
//!
//! Three jobs, one file each: `line.rs` reads the trigger port on its own thread and
//! tells breaks from noise ([`TriggerLine`], [`BreakParser`]); `machine.rs` is the state
//! machine from triggers and frames to starts and stops ([`TriggeredTakes`]);
//! `systems.rs` runs both in the ECS ([`SerialTrigger`]).

mod line;
mod machine;
pub(crate) mod systems;

pub use line::{
    BreakParser, Debounce, PortProblem, TriggerCounters, TriggerEvent, TriggerLine, BREAK_MARKER,
    DEBOUNCE, REOPEN_EVERY, TELL_NOISE_EVERY, TRIGGER_BAUD,
};
pub use machine::{
    numbered, StopRules, TriggerAction, TriggerError, TriggerSettings, TriggeredTakes,
};
pub use systems::SerialTrigger;
