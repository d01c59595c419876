//! [`StreamNotice`]: what the output server tells the operator (refused requests,
//! dropped clients, a few a second at most; a server that could not start); its
//! `Display` is the line printed.

use bevy_ecs::prelude::Message;
use std::fmt;
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4};

#[derive(Message, Clone, Debug, PartialEq, Eq)]
pub enum StreamNotice {
    /// A request from `source` named another host, `target` (forwarding is off).
    RefusedForwarding {
        source: SocketAddr,
        target: SocketAddrV4,
    },
    /// A new continuous client refused: the server has `max_clients` already.
    ServerFull {
        target: SocketAddrV4,
        max_clients: usize,
    },
    /// A new continuous client refused: its address has `per_host` already.
    HostFull {
        target: SocketAddrV4,
        per_host: usize,
    },
    /// A continuous client dropped: its port answered "unreachable".
    PortUnreachable { target: SocketAddrV4 },
    /// `dropped` continuous clients at `ip` dropped: the host answered "unreachable".
    HostUnreachable { ip: Ipv4Addr, dropped: usize },
    /// The output server (or its VMC sender) could not start where the Output Settings
    /// changed: why, each cause after the last (`cannot start the output server on
    /// 0.0.0.0:9763: Address in use`). The capture goes on without it.
    CannotStart { why: String },
}

impl fmt::Display for StreamNotice {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            StreamNotice::RefusedForwarding { source, target } => write!(
                f,
                "output server: refused a request from {source} naming {target} (another host)"
            ),
            StreamNotice::ServerFull {
                target,
                max_clients,
            } => write!(
                f,
                "output server: refused {target}: {max_clients} clients already"
            ),
            StreamNotice::HostFull { target, per_host } => write!(
                f,
                "output server: refused {target}: {per_host} clients at {} already",
                target.ip()
            ),
            StreamNotice::PortUnreachable { target } => {
                write!(f, "output server: dropped {target}: port unreachable")
            }
            StreamNotice::HostUnreachable { ip, dropped } => write!(
                f,
                "output server: dropped {dropped} clients at {ip}: host unreachable"
            ),
            StreamNotice::CannotStart { why } => f.write_str(why),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_notice_reads_as_it_always_has() {
        let target: SocketAddrV4 = "127.0.0.2:9000".parse().unwrap();
        let said = [
            StreamNotice::RefusedForwarding {
                source: "127.0.0.1:5000".parse().unwrap(),
                target,
            },
            StreamNotice::ServerFull {
                target,
                max_clients: 256,
            },
            StreamNotice::HostFull {
                target,
                per_host: 4,
            },
            StreamNotice::PortUnreachable { target },
            StreamNotice::HostUnreachable {
                ip: *target.ip(),
                dropped: 3,
            },
            StreamNotice::CannotStart {
                why: "cannot start the output server on 127.0.0.2:9000: Address in use".into(),
            },
        ]
        .map(|n| n.to_string());
        assert_eq!(
            said,
            [
                "output server: refused a request from 127.0.0.1:5000 naming 127.0.0.2:9000 (another host)",
                "output server: refused 127.0.0.2:9000: 256 clients already",
                "output server: refused 127.0.0.2:9000: 4 clients at 127.0.0.2 already",
                "output server: dropped 127.0.0.2:9000: port unreachable",
                "output server: dropped 3 clients at 127.0.0.2: host unreachable",
                "cannot start the output server on 127.0.0.2:9000: Address in use",
            ]
        );
    }
}
