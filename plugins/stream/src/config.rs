//! The output server's options, and the defaults that follow from where it binds: on
//! loopback only this machine can send it requests; off loopback, a request's source
//! can be forged, so the caps and the client timeout apply unless told otherwise.

use std::net::{IpAddr, SocketAddr};
use std::time::Duration;

/// The port the server binds unless told otherwise.
pub const DEFAULT_PORT: u16 = 7_000;
/// Continuous clients one target IP address may have, bound off loopback, unless told
/// otherwise: a forged flood naming hundreds of ports of one victim gets this many.
pub const DEFAULT_CLIENTS_PER_HOST: usize = 4;
/// Bytes a second sent to one target IP address, bound off loopback, unless told
/// otherwise: four clients of the longest lines (a full suit's MotionBuilder line,
/// 2,336 bytes; its GPO line is 1,836) at 200 Hz, twice the default poll rate.
pub const DEFAULT_BYTES_PER_HOST: u64 = 2_000_000;

#[derive(Clone, Debug, PartialEq)]
pub struct ServerConfig {
    pub bind: SocketAddr,
    /// Each request is answered with the latest sample (otherwise one request starts a
    /// stream).
    pub per_sample: bool,
    /// Let a request name another host than the one it came from (legacy setups).
    pub allow_forwarding: bool,
    pub max_clients: usize,
    /// Continuous clients per target IP address at most; `None`:
    /// [`DEFAULT_CLIENTS_PER_HOST`] bound off loopback, no cap on loopback.
    pub max_clients_per_host: Option<usize>,
    /// Bytes a second sent to one target IP address at most (the datagrams past it are
    /// not sent); `None`: [`DEFAULT_BYTES_PER_HOST`] bound off loopback, no cap on
    /// loopback.
    pub max_bytes_per_host: Option<u64>,
    /// Bound off loopback, a continuous client is dropped unless it sends its request
    /// again within this (see [`ServerConfig::client_expiry`]).
    pub client_timeout: Duration,
    /// The network is trusted (nobody on it forges requests): continuous clients stay
    /// until the server stops, off loopback too.
    pub trusted_network: bool,
    /// Requests per second from one source address, on average, and in a burst.
    pub requests_per_second: f64,
    pub request_burst: f64,
}

impl Default for ServerConfig {
    fn default() -> Self {
        ServerConfig {
            bind: SocketAddr::from(([127, 0, 0, 1], DEFAULT_PORT)),
            per_sample: false,
            allow_forwarding: false,
            max_clients: 256,
            max_clients_per_host: None,
            max_bytes_per_host: None,
            client_timeout: Duration::from_secs(10),
            trusted_network: false,
            requests_per_second: 1_000.0,
            request_burst: 200.0,
        }
    }
}

impl ServerConfig {
    /// Bound to a loopback address, where only this machine can send it requests.
    pub fn on_loopback(&self) -> bool {
        match self.bind.ip().to_canonical() {
            IpAddr::V4(ip) => ip.is_loopback(),
            IpAddr::V6(ip) => ip.is_loopback(),
        }
    }

    /// Continuous clients one target IP address may have.
    pub fn clients_per_host(&self) -> usize {
        match self.max_clients_per_host {
            Some(n) => n,
            None if self.on_loopback() => usize::MAX,
            None => DEFAULT_CLIENTS_PER_HOST,
        }
    }

    /// Bytes a second one target IP address may be sent, if there is a cap.
    pub fn bytes_per_host(&self) -> Option<u64> {
        match self.max_bytes_per_host {
            Some(n) => Some(n),
            None if self.on_loopback() => None,
            None => Some(DEFAULT_BYTES_PER_HOST),
        }
    }

    /// How long a continuous client is kept without renewing: for ever (until the
    /// server stops, as the manual has it) on loopback or a trusted network, otherwise
    /// `client_timeout`, since a forged request must not start a stream without end.
    pub fn client_expiry(&self) -> Option<Duration> {
        (!self.on_loopback() && !self.trusted_network).then_some(self.client_timeout)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_follow_the_bind_address() {
        let at = |bind: &str| ServerConfig {
            bind: bind.parse().unwrap(),
            ..ServerConfig::default()
        };
        for loopback in [
            "127.0.0.1:7000",
            "127.3.2.1:7000",
            "[::1]:7000",
            "[::ffff:127.0.0.1]:7000",
        ] {
            let config = at(loopback);
            assert!(config.on_loopback(), "{loopback}");
            assert_eq!(config.clients_per_host(), usize::MAX, "{loopback}");
            assert_eq!(config.bytes_per_host(), None, "{loopback}");
            assert_eq!(config.client_expiry(), None, "{loopback}");
        }
        for exposed in ["0.0.0.0:7000", "192.168.1.20:7000", "[::]:7000"] {
            let config = at(exposed);
            assert!(!config.on_loopback(), "{exposed}");
            assert_eq!(config.clients_per_host(), DEFAULT_CLIENTS_PER_HOST);
            assert_eq!(config.bytes_per_host(), Some(DEFAULT_BYTES_PER_HOST));
            assert_eq!(config.client_expiry(), Some(Duration::from_secs(10)));
            let trusted = ServerConfig {
                trusted_network: true,
                max_clients_per_host: Some(9),
                max_bytes_per_host: Some(50_000),
                ..config
            };
            assert_eq!(trusted.client_expiry(), None);
            assert_eq!(trusted.clients_per_host(), 9);
            assert_eq!(trusted.bytes_per_host(), Some(50_000));
        }
    }
}
