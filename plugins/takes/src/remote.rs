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
//! Packets are taken only from [`AllowedSources`] (`--remote-trigger-from`), since a
//! forged `CaptureStop` would end a running take. Others are refused unread and
//! counted. By default ([`AllowedSources::default_for`]): bound to a loopback address,
//! loopback only; bound to a specific address, the hosts of its subnet (its /24, or /64
//! for IPv6); bound to every address (`0.0.0.0`, `::`), loopback only, since nothing
//! says which network the optical system is on: name it.

use crossbeam_channel::{Receiver, Sender};
use std::collections::VecDeque;
use std::fmt;
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr, UdpSocket};
use std::str::FromStr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// The optical system's port for these packets in Vicon's default setup.
pub const DEFAULT_PORT: u16 = 30_000;
/// Packet ids remembered for spotting duplicates.
const REMEMBERED_IDS: usize = 64;

/// A capture event from the network.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RemoteCapture {
    Start {
        name: String,
        database_path: String,
        delay: Duration,
    },
    Stop {
        name: String,
    },
}

/// Parses one datagram.
pub fn parse_packet(bytes: &[u8]) -> Result<(RemoteCapture, Option<u64>), String> {
    let text = std::str::from_utf8(bytes).map_err(|_| "not UTF-8".to_string())?;
    let mut rest = text.trim_start_matches('\u{feff}').trim();
    if rest.starts_with("<?") {
        let end = rest.find("?>").ok_or("an unclosed XML declaration")?;
        rest = rest[end + 2..].trim_start();
    }
    let root_end = rest.find('>').ok_or("no root element")?;
    let root = rest
        .strip_prefix('<')
        .map(|r| r[..root_end - 1].trim())
        .ok_or("no root element")?;
    let body = &rest[root_end + 1..];
    let closing = format!("</{root}>");
    let body = body
        .trim_end()
        .strip_suffix(&closing)
        .ok_or_else(|| format!("<{root}> is not closed"))?;
    let mut fields = Vec::new();
    let mut at = body;
    while let Some(start) = at.find('<') {
        let end = at[start..]
            .find("/>")
            .ok_or("an element that is not <Name VALUE=\"…\"/>")?;
        let element = &at[start + 1..start + end];
        let (tag, attributes) = element
            .split_once(char::is_whitespace)
            .unwrap_or((element, ""));
        fields.push((tag.to_string(), attribute(attributes, "VALUE")?));
        at = &at[start + end + 2..];
    }
    let field = |name: &str| {
        fields
            .iter()
            .find(|(t, _)| t == name)
            .map(|(_, v)| v.clone())
    };
    let id = match field("PacketID") {
        Some(id) => Some(id.trim().parse().map_err(|_| format!("PacketID `{id}`"))?),
        None => None,
    };
    let name = field("Name").ok_or("no Name")?;
    let event = match root {
        "CaptureStart" => {
            let delay = match field("Delay") {
                Some(ms) => ms
                    .trim()
                    .parse::<u64>()
                    .map_err(|_| format!("Delay `{ms}`"))?,
                None => 0,
            };
            RemoteCapture::Start {
                name,
                database_path: field("DatabasePath").unwrap_or_default(),
                delay: Duration::from_millis(delay.min(60_000)),
            }
        }
        "CaptureStop" => RemoteCapture::Stop { name },
        other => return Err(format!("<{other}> is not CaptureStart or CaptureStop")),
    };
    Ok((event, id))
}

/// `NAME="value"` (or single quotes) among an element's attributes, unescaped.
fn attribute(attributes: &str, name: &str) -> Result<String, String> {
    let mut rest = attributes.trim();
    while !rest.is_empty() {
        let (key, after) = rest.split_once('=').ok_or("an attribute without a value")?;
        let after = after.trim_start();
        let quote = after.chars().next().filter(|q| *q == '"' || *q == '\'');
        let quote = quote.ok_or("an attribute value without quotes")?;
        let end = after[1..]
            .find(quote)
            .ok_or("an unclosed attribute value")?;
        if key.trim() == name {
            return Ok(unescape(&after[1..1 + end]));
        }
        rest = after[end + 2..].trim_start();
    }
    Err(format!("no {name} attribute"))
}

fn unescape(text: &str) -> String {
    text.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// A take name from the network as a folder name: refused if it could leave the
/// takes folder or is empty.
pub fn take_folder_name(name: &str) -> Option<&str> {
    let name = name.trim();
    let bad = name.is_empty()
        || name == "."
        || name == ".."
        || name.contains(['/', '\\', '\0'])
        || name.starts_with('.');
    (!bad).then_some(name)
}

/// The sources whose packets are taken: an address and a prefix length
/// (`192.168.1.0/24`, `10.0.0.7/32`, `fe80::/64`). An IPv4 source arriving on a
/// dual-stack socket (`::ffff:a.b.c.d`) is taken as the IPv4 address it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AllowedSources {
    network: IpAddr,
    prefix: u8,
}

impl AllowedSources {
    /// `address/prefix`, its host bits cleared; the prefix at most the address's bits.
    pub fn new(address: IpAddr, prefix: u8) -> Result<Self, String> {
        let address = address.to_canonical();
        let bits = match address {
            IpAddr::V4(_) => 32,
            IpAddr::V6(_) => 128,
        };
        if prefix > bits {
            return Err(format!(
                "/{prefix} is longer than the {bits} bits of {address}"
            ));
        }
        let network = match address {
            IpAddr::V4(a) => IpAddr::V4(Ipv4Addr::from(u32::from(a) & mask32(prefix))),
            IpAddr::V6(a) => IpAddr::V6(Ipv6Addr::from(u128::from(a) & mask128(prefix))),
        };
        Ok(AllowedSources { network, prefix })
    }

    /// This one host.
    pub fn host(address: IpAddr) -> Self {
        let address = address.to_canonical();
        let prefix = if address.is_ipv4() { 32 } else { 128 };
        AllowedSources {
            network: address,
            prefix,
        }
    }

    /// Loopback only: 127.0.0.0/8 and ::1 (an IPv4 loopback source on a dual-stack
    /// socket is IPv4).
    pub fn loopback() -> Self {
        AllowedSources {
            network: IpAddr::V4(Ipv4Addr::new(127, 0, 0, 0)),
            prefix: 8,
        }
    }

    /// The default for a listener bound to `bind`: loopback bound, loopback only; a
    /// specific address, its /24 (IPv6: /64); every address, loopback only.
    pub fn default_for(bind: SocketAddr) -> Self {
        match bind.ip().to_canonical() {
            ip if ip.is_loopback() || ip.is_unspecified() => AllowedSources::loopback(),
            ip @ IpAddr::V4(_) => AllowedSources::new(ip, 24).expect("24 ≤ 32"),
            ip @ IpAddr::V6(_) => AllowedSources::new(ip, 64).expect("64 ≤ 128"),
        }
    }

    /// Whether a packet from `source` is taken.
    pub fn contains(&self, source: IpAddr) -> bool {
        let source = source.to_canonical();
        // the default's loopback takes ::1 too
        if *self == AllowedSources::loopback() && source == IpAddr::V6(Ipv6Addr::LOCALHOST) {
            return true;
        }
        match (self.network, source) {
            (IpAddr::V4(net), IpAddr::V4(ip)) => {
                u32::from(ip) & mask32(self.prefix) == u32::from(net)
            }
            (IpAddr::V6(net), IpAddr::V6(ip)) => {
                u128::from(ip) & mask128(self.prefix) == u128::from(net)
            }
            _ => false,
        }
    }
}

fn mask32(prefix: u8) -> u32 {
    u32::MAX.checked_shl(32 - u32::from(prefix)).unwrap_or(0)
}

fn mask128(prefix: u8) -> u128 {
    u128::MAX.checked_shl(128 - u32::from(prefix)).unwrap_or(0)
}

impl fmt::Display for AllowedSources {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.network, self.prefix)
    }
}

impl FromStr for AllowedSources {
    type Err = String;

    /// `ADDR` (that host) or `ADDR/PREFIX`.
    fn from_str(text: &str) -> Result<Self, String> {
        let text = text.trim();
        let (address, prefix) = match text.split_once('/') {
            Some((address, prefix)) => (address, Some(prefix)),
            None => (text, None),
        };
        let address: IpAddr = address
            .trim()
            .parse()
            .map_err(|_| format!("`{text}` is not an IP address or ADDRESS/PREFIX"))?;
        match prefix {
            None => Ok(AllowedSources::host(address)),
            Some(prefix) => {
                let prefix = prefix.trim().parse::<u8>().map_err(|_| {
                    format!("`{text}`: the prefix `{prefix}` is not a number of bits")
                })?;
                AllowedSources::new(address, prefix).map_err(|e| format!("`{text}`: {e}"))
            }
        }
    }
}

impl serde::Serialize for AllowedSources {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for AllowedSources {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = String::deserialize(deserializer)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

/// Counters of the listener.
#[derive(Debug, Default)]
pub struct RemoteCounters {
    /// Every datagram received, refused ones included.
    pub packets: AtomicU64,
    pub malformed: AtomicU64,
    pub duplicates: AtomicU64,
    /// From a source outside the allowed ones.
    pub refused: AtomicU64,
}

/// The listening thread.
pub struct RemoteTrigger {
    events: Receiver<RemoteCapture>,
    counters: Arc<RemoteCounters>,
    allowed: Arc<Mutex<AllowedSources>>,
    /// The last refused packet's source.
    last_refused: Arc<Mutex<Option<IpAddr>>>,
    stop: Arc<AtomicBool>,
    address: SocketAddr,
    thread: Option<JoinHandle<()>>,
}

impl RemoteTrigger {
    /// Listens on `bind` (for broadcasts, `0.0.0.0:PORT`), taking packets from
    /// `allowed` (by default [`AllowedSources::default_for`] the address bound).
    pub fn start(
        bind: SocketAddr,
        allowed: Option<AllowedSources>,
    ) -> std::io::Result<RemoteTrigger> {
        let socket = UdpSocket::bind(bind)?;
        socket.set_read_timeout(Some(Duration::from_millis(100)))?;
        let address = socket.local_addr()?;
        let allowed = allowed.unwrap_or_else(|| AllowedSources::default_for(address));
        let allowed = Arc::new(Mutex::new(allowed));
        let last_refused = Arc::new(Mutex::new(None));
        let (tx, events) = crossbeam_channel::bounded(256);
        let counters = Arc::new(RemoteCounters::default());
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let listener = Listener {
                counters: counters.clone(),
                allowed: allowed.clone(),
                last_refused: last_refused.clone(),
                stop: stop.clone(),
            };
            std::thread::Builder::new()
                .name("remote trigger".into())
                .spawn(move || listener.listen(socket, tx))?
        };
        Ok(RemoteTrigger {
            events,
            counters,
            allowed,
            last_refused,
            stop,
            address,
            thread: Some(thread),
        })
    }

    pub fn address(&self) -> SocketAddr {
        self.address
    }

    pub fn events(&self) -> &Receiver<RemoteCapture> {
        &self.events
    }

    pub fn counters(&self) -> &RemoteCounters {
        &self.counters
    }

    /// The sources whose packets are taken.
    pub fn allowed(&self) -> AllowedSources {
        *lock(&self.allowed)
    }

    /// Takes packets from these sources from now on.
    pub fn set_allowed(&self, allowed: AllowedSources) {
        *lock(&self.allowed) = allowed;
    }

    /// The source of the last packet refused, if any was.
    pub fn last_refused(&self) -> Option<IpAddr> {
        *lock(&self.last_refused)
    }
}

/// A lock whose holder cannot leave it inconsistent (a `Copy` value written whole).
fn lock<T>(mutex: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

impl Drop for RemoteTrigger {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// The listening thread's share of the trigger.
struct Listener {
    counters: Arc<RemoteCounters>,
    allowed: Arc<Mutex<AllowedSources>>,
    last_refused: Arc<Mutex<Option<IpAddr>>>,
    stop: Arc<AtomicBool>,
}

impl Listener {
    fn listen(self, socket: UdpSocket, tx: Sender<RemoteCapture>) {
        let mut buffer = [0u8; 2048];
        let mut seen: VecDeque<u64> = VecDeque::new();
        while !self.stop.load(Ordering::Relaxed) {
            let Ok((len, from)) = socket.recv_from(&mut buffer) else {
                continue;
            };
            self.counters.packets.fetch_add(1, Ordering::Relaxed);
            // refused unread: a forger's packet ids never reach the duplicates list
            if !lock(&self.allowed).contains(from.ip()) {
                *lock(&self.last_refused) = Some(from.ip().to_canonical());
                self.counters.refused.fetch_add(1, Ordering::Relaxed);
                continue;
            }
            accept(&buffer[..len], &tx, &self.counters, &mut seen);
        }
    }
}

/// A packet from an allowed source: parsed, duplicates and malformed ones counted.
fn accept(
    packet: &[u8],
    tx: &Sender<RemoteCapture>,
    counters: &RemoteCounters,
    seen: &mut VecDeque<u64>,
) {
    match parse_packet(packet) {
        Ok((_, Some(id))) if seen.contains(&id) => {
            counters.duplicates.fetch_add(1, Ordering::Relaxed);
        }
        Ok((event, id)) => {
            if let Some(id) = id {
                if seen.len() == REMEMBERED_IDS {
                    seen.pop_front();
                }
                seen.push_back(id);
            }
            let _ = tx.try_send(event);
        }
        Err(_) => {
            counters.malformed.fetch_add(1, Ordering::Relaxed);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vicon_packets_parse() {
        let start = br#"<?xml version="1.0" encoding="UTF-8" standalone="no" ?><CaptureStart><Name VALUE="walk &amp; run"/><Notes VALUE=""/><Description VALUE=""/><DatabasePath VALUE="D:/Data/Session 1"/><Delay VALUE="250"/><PacketID VALUE="17"/></CaptureStart>"#;
        assert_eq!(
            parse_packet(start).unwrap(),
            (
                RemoteCapture::Start {
                    name: "walk & run".into(),
                    database_path: "D:/Data/Session 1".into(),
                    delay: Duration::from_millis(250),
                },
                Some(17)
            )
        );
        let stop = b"<CaptureStop>\r\n  <Name VALUE='walk'/>\r\n  <PacketID VALUE='18' />\r\n</CaptureStop>\r\n";
        assert_eq!(
            parse_packet(stop).unwrap(),
            (
                RemoteCapture::Stop {
                    name: "walk".into()
                },
                Some(18)
            )
        );
    }

    #[test]
    fn malformed_packets_are_refused() {
        for bad in [
            &b""[..],
            b"\xff\xfe",
            b"<CaptureStart>",
            b"<CaptureStart><Name VALUE=\"a\"/>",
            b"<CaptureStart><PacketID VALUE=\"1\"/></CaptureStart>",
            b"<Hello><Name VALUE=\"a\"/></Hello>",
            b"<CaptureStart><Name VALUE=a/></CaptureStart>",
            b"<CaptureStart><Name VALUE=\"a\"/><PacketID VALUE=\"x\"/></CaptureStart>",
            b"<CaptureStart><Name VALUE=\"a\"/><Delay VALUE=\"-5\"/></CaptureStart>",
        ] {
            assert!(
                parse_packet(bad).is_err(),
                "{:?}",
                String::from_utf8_lossy(bad)
            );
        }
    }

    #[test]
    fn names_that_leave_the_folder_are_refused() {
        assert_eq!(take_folder_name(" walk-01 "), Some("walk-01"));
        for bad in ["", "..", "../etc", "a/b", "a\\b", ".hidden"] {
            assert_eq!(take_folder_name(bad), None, "{bad}");
        }
    }

    #[test]
    fn allowed_sources_parse_and_match() {
        let ip = |s: &str| s.parse::<IpAddr>().unwrap();
        let net: AllowedSources = "192.168.1.77/24".parse().unwrap();
        assert_eq!(net.to_string(), "192.168.1.0/24");
        assert!(net.contains(ip("192.168.1.5")));
        assert!(
            net.contains(ip("::ffff:192.168.1.200")),
            "IPv4 on a dual-stack socket"
        );
        assert!(!net.contains(ip("192.168.2.5")));
        let host: AllowedSources = "127.0.0.1".parse().unwrap();
        assert_eq!(host.to_string(), "127.0.0.1/32");
        assert!(host.contains(ip("127.0.0.1")) && !host.contains(ip("127.0.0.2")));
        let everyone: AllowedSources = "0.0.0.0/0".parse().unwrap();
        assert!(everyone.contains(ip("8.8.8.8")) && !everyone.contains(ip("::2")));
        let v6: AllowedSources = "fe80::1:2/64".parse().unwrap();
        assert_eq!(v6.to_string(), "fe80::/64");
        assert!(v6.contains(ip("fe80::9")) && !v6.contains(ip("fe81::9")));
        for bad in [
            "",
            "host",
            "10.0.0.1/33",
            "::1/129",
            "10.0.0.1/x",
            "10.0.0/8",
        ] {
            let error = bad.parse::<AllowedSources>().unwrap_err();
            assert!(error.contains(&format!("`{}`", bad.trim())), "{error}");
        }
    }

    #[test]
    fn the_default_is_the_bind_address_host_or_subnet() {
        let default = |s: &str| AllowedSources::default_for(s.parse().unwrap()).to_string();
        assert_eq!(default("127.0.0.1:30000"), "127.0.0.0/8");
        assert_eq!(default("0.0.0.0:30000"), "127.0.0.0/8");
        assert_eq!(default("[::]:30000"), "127.0.0.0/8");
        assert_eq!(default("192.168.1.20:30000"), "192.168.1.0/24");
        assert_eq!(default("[2001:db8::5]:30000"), "2001:db8::/64");
        let loopback = AllowedSources::loopback();
        for source in ["127.0.0.1", "127.9.9.9", "::1", "::ffff:127.0.0.1"] {
            assert!(loopback.contains(source.parse().unwrap()), "{source}");
        }
        assert!(!loopback.contains("10.0.0.1".parse().unwrap()));
    }
}
