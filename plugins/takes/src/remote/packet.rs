//! The optical systems' capture packets: one UDP datagram of XML per event, read with
//! `roxmltree` (entities, character references, comments and CDATA as XML has them; a
//! DTD is refused, and so is a packet of more than [`MAX_NODES`] nodes, before it costs
//! memory).

use std::time::Duration;

/// The most XML nodes (elements, text between them, comments) a packet may have. A
/// Vicon packet has about fifteen; the cap keeps what parsing holds in proportion to a
/// real packet, whatever a datagram carries.
pub const MAX_NODES: u32 = 256;
/// The longest delay a `CaptureStart` may ask for; a longer one is cut to it.
pub const MAX_DELAY: Duration = Duration::from_secs(60);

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

/// Parses one datagram: its root element `CaptureStart` or `CaptureStop`, and its
/// fields, each an element `<Field VALUE="…"/>` (the first of a name counts); with its
/// `PacketID`, if it has one.
pub fn parse_packet(bytes: &[u8]) -> Result<(RemoteCapture, Option<u64>), String> {
    let text = std::str::from_utf8(bytes).map_err(|_| "not UTF-8".to_string())?;
    // a byte-order mark, and blank space before the declaration, as some senders put them
    let text = text.trim_start_matches('\u{feff}').trim_start();
    let options = roxmltree::ParsingOptions {
        allow_dtd: false,
        nodes_limit: MAX_NODES,
        ..Default::default()
    };
    let document = roxmltree::Document::parse_with_options(text, options).map_err(|e| match e {
        roxmltree::Error::NodesLimitReached => format!("more than {MAX_NODES} XML nodes"),
        roxmltree::Error::DtdDetected => "a DTD, which no capture packet has".to_string(),
        e => format!("not XML: {e}"),
    })?;
    let root = document.root_element();
    let mut fields = Vec::new();
    for element in root.children().filter(roxmltree::Node::is_element) {
        let tag = element.tag_name().name();
        let value = element
            .attribute("VALUE")
            .ok_or_else(|| format!("<{tag}> has no VALUE attribute"))?;
        fields.push((tag, value));
    }
    let field = |name: &str| fields.iter().find(|(tag, _)| *tag == name).map(|f| f.1);
    let id = match field("PacketID") {
        Some(id) => Some(id.trim().parse().map_err(|_| format!("PacketID `{id}`"))?),
        None => None,
    };
    let name = field("Name").ok_or("no Name")?.to_string();
    let event = match root.tag_name().name() {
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
                database_path: field("DatabasePath").unwrap_or_default().to_string(),
                delay: Duration::from_millis(delay).min(MAX_DELAY),
            }
        }
        "CaptureStop" => RemoteCapture::Stop { name },
        other => return Err(format!("<{other}> is not CaptureStart or CaptureStop")),
    };
    Ok((event, id))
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

    /// What XML allows in a packet reads as XML means it: a comment, a CDATA section and
    /// character references.
    #[test]
    fn comments_cdata_and_character_references_are_xml() {
        let commented = br#"<CaptureStart><!-- from the Vicon PC --><Name VALUE="walk"/><!-- <Name VALUE="not this"/> --><PacketID VALUE="7"/></CaptureStart>"#;
        assert_eq!(
            parse_packet(commented).unwrap(),
            (
                RemoteCapture::Start {
                    name: "walk".into(),
                    database_path: String::new(),
                    delay: Duration::ZERO,
                },
                Some(7)
            )
        );
        let cdata = br#"<CaptureStop><Name VALUE="walk"/><Notes VALUE=""><![CDATA[<Name VALUE="not this"/> & more]]></Notes></CaptureStop>"#;
        assert_eq!(
            parse_packet(cdata).unwrap(),
            (
                RemoteCapture::Stop {
                    name: "walk".into()
                },
                None
            )
        );
        let references =
            br#"<CaptureStart><Name VALUE="caf&#233; &#x26; bar&#x21;"/><Delay VALUE="&#49;0"/></CaptureStart>"#;
        assert_eq!(
            parse_packet(references).unwrap(),
            (
                RemoteCapture::Start {
                    name: "caf\u{e9} & bar!".into(),
                    database_path: String::new(),
                    delay: Duration::from_millis(10),
                },
                None
            )
        );
    }

    #[test]
    fn dtds_unknown_entities_and_floods_of_nodes_are_refused() {
        let dtd = br#"<?xml version="1.0"?><!DOCTYPE CaptureStart [<!ENTITY lol "lol">]><CaptureStart><Name VALUE="&lol;"/></CaptureStart>"#;
        assert!(parse_packet(dtd).unwrap_err().contains("DTD"));
        let unknown = br#"<CaptureStart><Name VALUE="&nbsp;"/></CaptureStart>"#;
        assert!(parse_packet(unknown).unwrap_err().starts_with("not XML"));
        let flood = format!(
            "<CaptureStart><Name VALUE=\"a\"/>{}</CaptureStart>",
            "<X VALUE=\"\"/>".repeat(MAX_NODES as usize)
        );
        assert_eq!(
            parse_packet(flood.as_bytes()).unwrap_err(),
            format!("more than {MAX_NODES} XML nodes")
        );
        let no_value = br#"<CaptureStart><Name VALUE="a"/><Notes/></CaptureStart>"#;
        assert_eq!(
            parse_packet(no_value).unwrap_err(),
            "<Notes> has no VALUE attribute"
        );
    }

    #[test]
    fn names_that_leave_the_folder_are_refused() {
        assert_eq!(take_folder_name(" walk-01 "), Some("walk-01"));
        for bad in ["", "..", "../etc", "a/b", "a\\b", ".hidden"] {
            assert_eq!(take_folder_name(bad), None, "{bad}");
        }
    }
}
