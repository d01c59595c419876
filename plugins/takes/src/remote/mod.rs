//! Remote trigger: takes start and stop with an optical system's capture. Vicon,
//! OptiTrack and Qualisys broadcast one UDP datagram of XML per event:
//!
//! ```xml
//! <CaptureStart><Name VALUE="take"/><DatabasePath VALUE="..."/><Delay VALUE="ms"/><PacketID VALUE="n"/></CaptureStart>
//! ```
//!
//! and `CaptureStop` alike. A listener thread parses them; a packet whose `PacketID` was
//! seen already is ignored (they are often sent more than once), malformed ones are
//! counted and dropped.
//!
//! Packets are taken only from the sources allowed ([`SourceFilter`]), since a forged
//! `CaptureStop` would end a running take; others are refused unread and counted. The
//! user names them with `--remote-trigger-from ADDR[/PREFIX]` or the Output Settings'
//! "Remote trigger accepted from" ([`AllowedSources`]). By default
//! ([`SourceFilter::default_for`]) they are this host's own addresses and the subnets
//! of its interfaces, each interface address with its real netmask (as `getifaddrs`
//! reads them when the listener starts, or the setting changes):
//!
//! - bound to every address (`0.0.0.0` or `::`, the usual binding for an optical
//!   system's broadcasts): the subnet of every local interface, loopback included;
//! - bound to one address: the subnet of the interface that has that address, and
//!   loopback (`127.0.0.0/8`, `::1`).
//!
//! An interface whose netmask is not contiguous, or `/0`, contributes its address alone.
//! Where the interfaces cannot be read (not Linux), the default is loopback and the
//! address bound.//!
//! Four jobs, one file each: `packet.rs` parses a datagram ([`parse_packet`]),
//! `sources.rs` says whose are taken, `listener.rs` is the thread on the socket
//! ([`RemoteTrigger`]), and `systems.rs` turns its events into takes in the ECS
//! ([`RemoteTakes`]).

mod listener;
mod packet;
mod sources;
pub(crate) mod systems;

pub use listener::{RemoteCounters, RemoteTrigger, DEFAULT_PORT, MAX_PACKET};
pub use packet::{parse_packet, take_folder_name, RemoteCapture, MAX_DELAY, MAX_NODES};
pub use sources::{
    local_interfaces, prefix_of_netmask, AllowedSources, InterfaceAddress, SourceFilter,
};
pub use systems::RemoteTakes;
