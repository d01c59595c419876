//! The `.rsd` bytes: the header and a record, encoded and decoded (checksums checked),
//! as the table in the `rsd` module's documentation lays them out. No I/O.

use shapewrap::protocol::{Inputs, TapeFrame, MAX_SENSORS};
use shapewrap::BodyPart;

pub const MAGIC: [u8; 8] = *b"SWRSD\r\n\x1a";
pub const VERSION: u16 = 1;
pub const HEADER_LEN: usize = 64;
/// A record's bytes besides its counts.
const RECORD_FIXED: usize = 28;
const FLAG_EXTENDED: u8 = 1;
const FLAG_SWITCH0: u8 = 1 << 1;
const FLAG_SWITCH1: u8 = 1 << 2;
const FLAG_TRIGGER: u8 = 1 << 3;

/// What a `.rsd` file says about its tape and take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RsdHeader {
    pub part: BodyPart,
    pub serial: u16,
    pub sensors: u16,
    pub rate_hz: f64,
    pub started_unix_ns: u64,
}

impl RsdHeader {
    pub fn record_len(&self) -> usize {
        RECORD_FIXED + 2 * self.sensors as usize
    }

    pub(super) fn encode(&self) -> [u8; HEADER_LEN] {
        let mut h = [0u8; HEADER_LEN];
        h[0..8].copy_from_slice(&MAGIC);
        h[8..10].copy_from_slice(&VERSION.to_le_bytes());
        h[10..12].copy_from_slice(&(HEADER_LEN as u16).to_le_bytes());
        h[12..14].copy_from_slice(&(self.record_len() as u16).to_le_bytes());
        h[14..16].copy_from_slice(&self.serial.to_le_bytes());
        h[16..18].copy_from_slice(&self.sensors.to_le_bytes());
        h[18] = self.part.index() as u8;
        h[20..28].copy_from_slice(&self.rate_hz.to_le_bytes());
        h[28..36].copy_from_slice(&self.started_unix_ns.to_le_bytes());
        let crc = crc32fast::hash(&h[..60]);
        h[60..64].copy_from_slice(&crc.to_le_bytes());
        h
    }

    pub(super) fn decode(h: &[u8; HEADER_LEN]) -> Result<Self, String> {
        let u16_at = |at: usize| u16::from_le_bytes([h[at], h[at + 1]]);
        if h[0..8] != MAGIC {
            return Err("no .rsd magic at the start".into());
        }
        let crc = u32::from_le_bytes([h[60], h[61], h[62], h[63]]);
        if crc32fast::hash(&h[..60]) != crc {
            return Err("header checksum mismatch".into());
        }
        if u16_at(8) != VERSION {
            return Err(format!(
                "version {} (this build reads {VERSION})",
                u16_at(8)
            ));
        }
        let sensors = u16_at(16);
        if sensors == 0 || sensors as usize > MAX_SENSORS || !sensors.is_multiple_of(8) {
            return Err(format!("{sensors} sensors per frame"));
        }
        let part = *BodyPart::ALL
            .get(h[18] as usize)
            .ok_or_else(|| format!("body part {}", h[18]))?;
        let header = RsdHeader {
            part,
            serial: u16_at(14),
            sensors,
            rate_hz: f64::from_le_bytes(h[20..28].try_into().expect("8 bytes")),
            started_unix_ns: u64::from_le_bytes(h[28..36].try_into().expect("8 bytes")),
        };
        if u16_at(10) as usize != HEADER_LEN || u16_at(12) as usize != header.record_len() {
            return Err("header and record lengths do not match the sensors".into());
        }
        Ok(header)
    }
}

/// One raw frame as recorded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RsdRecord {
    pub index: u32,
    pub tick: u32,
    pub host_ns: u64,
    pub frame: TapeFrame,
}

pub(super) fn encode_record(
    header: &RsdHeader,
    index: u32,
    tick: u32,
    host_ns: u64,
    frame: &TapeFrame,
    out: &mut Vec<u8>,
) {
    out.clear();
    out.extend_from_slice(&index.to_le_bytes());
    out.extend_from_slice(&tick.to_le_bytes());
    out.extend_from_slice(&host_ns.to_le_bytes());
    out.extend_from_slice(&frame.timer.unwrap_or(0).to_le_bytes());
    out.extend_from_slice(&frame.counter.unwrap_or(0).to_le_bytes());
    let mut flags = 0;
    if frame.counter.is_some() || frame.timer.is_some() {
        flags |= FLAG_EXTENDED;
    }
    for (on, flag) in [
        (frame.inputs.switch0, FLAG_SWITCH0),
        (frame.inputs.switch1, FLAG_SWITCH1),
        (frame.inputs.trigger, FLAG_TRIGGER),
    ] {
        if on {
            flags |= flag;
        }
    }
    out.extend_from_slice(&[flags, 0]);
    for count in frame.counts() {
        out.extend_from_slice(&count.to_le_bytes());
    }
    let crc = crc32fast::hash(out);
    out.extend_from_slice(&crc.to_le_bytes());
    debug_assert_eq!(out.len(), header.record_len());
}

pub(super) fn decode_record(header: &RsdHeader, bytes: &[u8]) -> Result<RsdRecord, String> {
    let (body, crc) = bytes.split_at(bytes.len() - 4);
    if crc32fast::hash(body) != u32::from_le_bytes(crc.try_into().expect("4 bytes")) {
        return Err("checksum mismatch".into());
    }
    let u32_at = |at: usize| u32::from_le_bytes(body[at..at + 4].try_into().expect("4 bytes"));
    let flags = body[22];
    if flags & !(FLAG_EXTENDED | FLAG_SWITCH0 | FLAG_SWITCH1 | FLAG_TRIGGER) != 0 || body[23] != 0 {
        return Err(format!("unknown flags {flags:#04x}"));
    }
    let counts: Vec<u16> = body[24..]
        .chunks_exact(2)
        .map(|c| u16::from_le_bytes([c[0], c[1]]))
        .collect();
    let mut frame = TapeFrame::new(header.serial, &counts);
    let extended = flags & FLAG_EXTENDED != 0;
    frame.timer = extended.then(|| u32_at(16));
    frame.counter = extended.then(|| u16::from_le_bytes([body[20], body[21]]));
    frame.inputs = Inputs {
        switch0: flags & FLAG_SWITCH0 != 0,
        switch1: flags & FLAG_SWITCH1 != 0,
        trigger: flags & FLAG_TRIGGER != 0,
    };
    Ok(RsdRecord {
        index: u32_at(0),
        tick: u32_at(4),
        host_ns: u64::from_le_bytes(body[8..16].try_into().expect("8 bytes")),
        frame,
    })
}
