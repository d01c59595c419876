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

use crossbeam_channel::{Receiver, Sender};
use std::collections::VecDeque;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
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

/// Counters of the listener.
#[derive(Debug, Default)]
pub struct RemoteCounters {
    pub packets: AtomicU64,
    pub malformed: AtomicU64,
    pub duplicates: AtomicU64,
}

/// The listening thread.
pub struct RemoteTrigger {
    events: Receiver<RemoteCapture>,
    counters: Arc<RemoteCounters>,
    stop: Arc<AtomicBool>,
    address: SocketAddr,
    thread: Option<JoinHandle<()>>,
}

impl RemoteTrigger {
    /// Listens on `bind` (for broadcasts, `0.0.0.0:PORT`).
    pub fn start(bind: SocketAddr) -> std::io::Result<RemoteTrigger> {
        let socket = UdpSocket::bind(bind)?;
        socket.set_read_timeout(Some(Duration::from_millis(100)))?;
        let address = socket.local_addr()?;
        let (tx, events) = crossbeam_channel::bounded(256);
        let counters = Arc::new(RemoteCounters::default());
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let (counters, stop) = (counters.clone(), stop.clone());
            std::thread::Builder::new()
                .name("remote trigger".into())
                .spawn(move || listen(socket, tx, &counters, &stop))?
        };
        Ok(RemoteTrigger {
            events,
            counters,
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
}

impl Drop for RemoteTrigger {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

fn listen(
    socket: UdpSocket,
    tx: Sender<RemoteCapture>,
    counters: &RemoteCounters,
    stop: &AtomicBool,
) {
    let mut buffer = [0u8; 2048];
    let mut seen: VecDeque<u64> = VecDeque::new();
    while !stop.load(Ordering::Relaxed) {
        let Ok((len, _from)) = socket.recv_from(&mut buffer) else {
            continue;
        };
        counters.packets.fetch_add(1, Ordering::Relaxed);
        match parse_packet(&buffer[..len]) {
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
}
