//! A client of the output server ([`Listener`], `shapestudio listen`): it sends its
//! 6-byte request naming where it listens, again as often as its mode asks, and writes
//! each line (datagram) that arrives.

use crate::request::encode_request;
use std::io::{self, Write};
use std::net::{SocketAddr, SocketAddrV4, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How often the request is sent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Asking {
    /// Continuous mode: one request starts the stream; it is sent again every `renew`
    /// to stay a client (a server off loopback drops clients that do not renew).
    Continuous { renew: Duration },
    /// Request per sample (the server runs so): one request for each line, every
    /// `every`.
    PerSample { every: Duration },
}

impl Asking {
    fn every(self) -> Duration {
        match self {
            Asking::Continuous { renew } => renew,
            Asking::PerSample { every } => every,
        }
    }
}

/// What to ask for and when to stop.
#[derive(Clone, Debug, PartialEq)]
pub struct ListenOptions {
    /// The output server.
    pub server: SocketAddr,
    /// Where to listen (the request names this address); port 0 picks one.
    pub listen: SocketAddrV4,
    pub asking: Asking,
    /// Stop after this many lines.
    pub count: Option<u64>,
    /// Stop after this long.
    pub duration: Option<Duration>,
}

#[derive(Debug, thiserror::Error)]
pub enum ListenError {
    #[error("cannot listen on {address}")]
    Bind {
        address: SocketAddrV4,
        #[source]
        source: io::Error,
    },
    #[error("cannot reach {server}")]
    Send {
        server: SocketAddr,
        #[source]
        source: io::Error,
    },
    #[error(transparent)]
    Io(#[from] io::Error),
}

/// A client with its socket bound, before it asks.
pub struct Listener {
    options: ListenOptions,
    socket: UdpSocket,
    address: SocketAddrV4,
}

impl Listener {
    pub fn bind(options: ListenOptions) -> Result<Listener, ListenError> {
        let socket = UdpSocket::bind(options.listen).map_err(|source| ListenError::Bind {
            address: options.listen,
            source,
        })?;
        let SocketAddr::V4(address) = socket.local_addr()? else {
            return Err(io::Error::other("the output server speaks IPv4 only").into());
        };
        // the stop rules are looked at between datagrams
        socket.set_read_timeout(Some(Duration::from_millis(50)))?;
        Ok(Listener {
            options,
            socket,
            address,
        })
    }

    /// Where it listens: the address its request names.
    pub fn address(&self) -> SocketAddrV4 {
        self.address
    }

    /// Asks, and writes each line that arrives into `out`, until the count or the time
    /// is reached or `stop` is set; the number of lines.
    pub fn run(&self, mut out: impl Write, stop: &AtomicBool) -> Result<u64, ListenError> {
        let ListenOptions {
            server,
            asking,
            count,
            duration,
            ..
        } = self.options;
        let request = encode_request(self.address);
        let started = Instant::now();
        let mut next_request = started;
        let mut lines = 0u64;
        let mut buffer = vec![0u8; 65_536];
        loop {
            if count.is_some_and(|n| lines >= n)
                || duration.is_some_and(|d| started.elapsed() >= d)
                || stop.load(Ordering::Relaxed)
            {
                break;
            }
            if Instant::now() >= next_request {
                self.socket
                    .send_to(&request, server)
                    .map_err(|source| ListenError::Send { server, source })?;
                next_request += asking.every();
            }
            if let Ok((len, _)) = self.socket.recv_from(&mut buffer) {
                out.write_all(&buffer[..len])?;
                lines += 1;
            }
        }
        out.flush()?;
        Ok(lines)
    }
}

/// Binds, asks, and writes the lines into `out` ([`Listener::run`]).
pub fn listen(
    options: ListenOptions,
    out: impl Write,
    stop: &AtomicBool,
) -> Result<u64, ListenError> {
    Listener::bind(options)?.run(out, stop)
}
