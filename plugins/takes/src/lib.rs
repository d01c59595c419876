//! Takes: raw recording of the suit's tapes, and playback of what was recorded through
//! the same pipeline, so that a take replays into exactly the joint data the live
//! session made.
//!
//! # Stages
//!
//! 1. **Raw recording** ([`recorder`]): every frame the pipeline takes in goes, tagged
//!    with the update (tick) that took it in, to its tape's file; frames of another
//!    tape are skipped and counted, and what a recording meets is a [`RecordProblem`].
//! 2. **The `.rsd` format** ([`rsd`]): one file per tape, a checked header and
//!    fixed-size records each with its CRC-32, appended in one write each, so a killed
//!    recording loses at most a record.
//! 3. **Takes folders** ([`take`]): a take is a folder of `.rsd` files with `take.toml`
//!    (subject, rate, homing) and the tapes' calibrations copied in: all the solve needs.
//! 4. **Playback** ([`player`]): [`TakePlayer`] walks a take's frames with the VCR
//!    transport (play, fast forward, step, seek, rewind) and feeds them to the pipeline.
//! 5. **Triggers** ([`trigger`], [`remote`]): a break on a serial port, the tapes'
//!    trigger bit, or an optical system's capture packets start and stop takes.
//!
//! [`TakesPlugin`] runs them in the ECS: [`TakeCommand`]s in (the record button, the
//! transport), [`TakeNotice`]s and [`TakeClosed`] out, the state in [`Takes`]; the
//! triggers' resources ([`SerialTrigger`], [`RemoteTakes`]) drive it when they are there.
//! A notice is data (tests and systems match its variant) whose `Display` is the line the
//! user reads; the library prints nothing itself.

pub mod messages;
pub mod notice;
pub mod player;
pub mod plugin;
pub mod recorder;
pub mod remote;
pub mod rsd;
pub mod state;
pub mod take;
pub mod trigger;

pub use messages::{TakeClosed, TakeCommand};
pub use notice::{RecordProblem, TakeFailure, TakeNotice};
pub use player::{TakePlayer, Transport};
pub use plugin::{TakeSystems, TakesPlugin};
pub use remote::RemoteTakes;
pub use rsd::{Damage, RsdError, RsdHeader, RsdReader, RsdRecord, RsdWriter};
pub use state::Takes;
pub use take::{Take, TakeError, TakeMeta};
pub use trigger::SerialTrigger;
