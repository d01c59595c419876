//! `.rsd`: our raw take file, one per tape. ShapeRecorder's own `.rsd` is undocumented;
//! this one is documented here and in the README.
//!
//! All numbers little-endian. A 64-byte header:
//!
//! | bytes | field |
//! | --- | --- |
//! | 0–7 | magic `SWRSD\r\n\x1a` (a text-mode copy or a truncation at 8 bytes shows) |
//! | 8–9 | version, 1 |
//! | 10–11 | header length, 64 |
//! | 12–13 | record length: 28 + 2 × sensors |
//! | 14–15 | tape serial |
//! | 16–17 | sensors per frame (8 to 48, a multiple of 8) |
//! | 18 | body part (0 left arm, 1 right arm, 2 left leg, 3 right leg, 4 back, 5 head, 6 left hand, 7 right hand) |
//! | 19 | 0 |
//! | 20–27 | poll rate, Hz (f64) |
//! | 28–35 | when the take started, ns since the Unix epoch |
//! | 36–59 | 0 |
//! | 60–63 | CRC-32 of bytes 0–59 |
//!
//! then fixed-size records, one per frame, appended as they arrive:
//!
//! | bytes | field |
//! | --- | --- |
//! | 0–3 | record number in this file, from 0 |
//! | 4–7 | tick: the pipeline update that took the frame in (frames of one tick were solved together) |
//! | 8–15 | host time stamp: when the host read the frame, ns since the take started |
//! | 16–19 | tape timer (u24; 0 when the tape sends none) |
//! | 20–21 | tape frame counter |
//! | 22 | bits: 0 counter and timer sent, 1 switch 0, 2 switch 1, 3 external trigger |
//! | 23 | 0 |
//! | 24– | counts, u16 per sensor |
//! | last 4 | CRC-32 of the record's other bytes |
//!
//! Each record goes to the file in one `write`, so a killed process loses at most the
//! record being written; a record cut short at the end is reported, not an error.

use crate::crc::crc32;
use shapewrap::protocol::{Inputs, TapeFrame, MAX_SENSORS};
use shapewrap::BodyPart;
use std::fs::{File, OpenOptions};
use std::io::{self, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

pub const MAGIC: [u8; 8] = *b"SWRSD\r\n\x1a";
pub const VERSION: u16 = 1;
pub const HEADER_LEN: usize = 64;
/// A record's bytes besides its counts.
const RECORD_FIXED: usize = 28;
const FLAG_EXTENDED: u8 = 1;
const FLAG_SWITCH0: u8 = 1 << 1;
const FLAG_SWITCH1: u8 = 1 << 2;
const FLAG_TRIGGER: u8 = 1 << 3;
/// Records read from the file at a time when reading in order.
const READ_AHEAD: usize = 256;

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

    fn encode(&self) -> [u8; HEADER_LEN] {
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
        let crc = crc32(&h[..60]);
        h[60..64].copy_from_slice(&crc.to_le_bytes());
        h
    }

    fn decode(h: &[u8; HEADER_LEN]) -> Result<Self, String> {
        let u16_at = |at: usize| u16::from_le_bytes([h[at], h[at + 1]]);
        if h[0..8] != MAGIC {
            return Err("no .rsd magic at the start".into());
        }
        let crc = u32::from_le_bytes([h[60], h[61], h[62], h[63]]);
        if crc32(&h[..60]) != crc {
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

#[derive(Debug, thiserror::Error)]
pub enum RsdError {
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: io::Error },
    #[error("{}: not a usable .rsd file: {reason}", path.display())]
    Header { path: PathBuf, reason: String },
    #[error("{}: record {index} (byte {offset}) is damaged: {reason}", path.display())]
    Record {
        path: PathBuf,
        index: u64,
        offset: u64,
        reason: String,
    },
    #[error("{}: record {index} is past the end ({records} records)", path.display())]
    OutOfRange {
        path: PathBuf,
        index: u64,
        records: u64,
    },
    #[error("{}: {records} records, as many as a file can number (u32 record numbers): nothing more can be added", path.display())]
    Full { path: PathBuf, records: u64 },
    #[error("{}: tape {serial} with {sensors} sensors cannot go in a file of tape {file_serial} with {file_sensors}", path.display())]
    WrongTape {
        path: PathBuf,
        serial: u16,
        sensors: usize,
        file_serial: u16,
        file_sensors: u16,
    },
}

fn io_error(path: &Path) -> impl FnOnce(io::Error) -> RsdError + '_ {
    move |source| RsdError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn encode_record(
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
    let crc = crc32(out);
    out.extend_from_slice(&crc.to_le_bytes());
    debug_assert_eq!(out.len(), header.record_len());
}

fn decode_record(header: &RsdHeader, bytes: &[u8]) -> Result<RsdRecord, String> {
    let (body, crc) = bytes.split_at(bytes.len() - 4);
    if crc32(body) != u32::from_le_bytes(crc.try_into().expect("4 bytes")) {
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

/// Appends records to a `.rsd` file, each in one write.
pub struct RsdWriter {
    file: File,
    path: PathBuf,
    header: RsdHeader,
    records: u32,
    buffer: Vec<u8>,
}

impl RsdWriter {
    /// A new file; an existing one is never overwritten.
    pub fn create(path: &Path, header: RsdHeader) -> Result<Self, RsdError> {
        let mut file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(io_error(path))?;
        file.write_all(&header.encode()).map_err(io_error(path))?;
        // the header on disk at once: a file that exists is one that opens
        file.sync_data().map_err(io_error(path))?;
        Ok(RsdWriter {
            file,
            path: path.to_path_buf(),
            header,
            records: 0,
            buffer: Vec::with_capacity(header.record_len()),
        })
    }

    /// Reopens a file to add to it: after its last whole record (a record cut short by
    /// a crash is dropped), numbering on.
    pub fn append_to(path: &Path) -> Result<Self, RsdError> {
        let reader = RsdReader::open(path)?;
        let header = *reader.header();
        let records = reader.len();
        // record numbers are u32: a file already holding 2^32 has none left to give
        let Ok(numbered) = u32::try_from(records) else {
            return Err(RsdError::Full {
                path: path.to_path_buf(),
                records,
            });
        };
        let mut file = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(io_error(path))?;
        let end = HEADER_LEN as u64 + records * header.record_len() as u64;
        file.set_len(end).map_err(io_error(path))?;
        file.seek(SeekFrom::Start(end)).map_err(io_error(path))?;
        Ok(RsdWriter {
            file,
            path: path.to_path_buf(),
            header,
            records: numbered,
            buffer: Vec::with_capacity(header.record_len()),
        })
    }

    pub fn header(&self) -> &RsdHeader {
        &self.header
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Records in the file.
    pub fn records(&self) -> u32 {
        self.records
    }

    /// Appends one frame; it is in the operating system's hands when this returns.
    pub fn append(&mut self, tick: u32, host_ns: u64, frame: &TapeFrame) -> Result<(), RsdError> {
        if frame.serial != self.header.serial
            || frame.sensor_count() != self.header.sensors as usize
        {
            return Err(RsdError::WrongTape {
                path: self.path.clone(),
                serial: frame.serial,
                sensors: frame.sensor_count(),
                file_serial: self.header.serial,
                file_sensors: self.header.sensors,
            });
        }
        // the count is a u32 too: at u32::MAX records the file is full
        let Some(next) = self.records.checked_add(1) else {
            return Err(RsdError::Full {
                path: self.path.clone(),
                records: u64::from(self.records),
            });
        };
        encode_record(
            &self.header,
            self.records,
            tick,
            host_ns,
            frame,
            &mut self.buffer,
        );
        self.file
            .write_all(&self.buffer)
            .map_err(io_error(&self.path))?;
        self.records = next;
        Ok(())
    }

    /// Forces what was written onto the disk (against power loss; a killed process
    /// loses nothing that [`RsdWriter::append`] returned from).
    pub fn sync(&mut self) -> Result<(), RsdError> {
        self.file.sync_data().map_err(io_error(&self.path))
    }
}

/// Reads records of a `.rsd` file by number, checking each.
pub struct RsdReader {
    file: File,
    path: PathBuf,
    header: RsdHeader,
    records: u64,
    trailing: u64,
    /// Records read ahead: the first one's number and their bytes.
    ahead_from: u64,
    ahead: Vec<u8>,
}

impl RsdReader {
    pub fn open(path: &Path) -> Result<Self, RsdError> {
        let mut file = File::open(path).map_err(io_error(path))?;
        let len = file.metadata().map_err(io_error(path))?.len();
        let mut bytes = [0u8; HEADER_LEN];
        file.read_exact(&mut bytes).map_err(|e| match e.kind() {
            io::ErrorKind::UnexpectedEof => RsdError::Header {
                path: path.to_path_buf(),
                reason: format!("{len} bytes, shorter than the {HEADER_LEN}-byte header"),
            },
            _ => io_error(path)(e),
        })?;
        let header = RsdHeader::decode(&bytes).map_err(|reason| RsdError::Header {
            path: path.to_path_buf(),
            reason,
        })?;
        let body = len.saturating_sub(HEADER_LEN as u64);
        let record_len = header.record_len() as u64;
        Ok(RsdReader {
            file,
            path: path.to_path_buf(),
            header,
            records: body / record_len,
            trailing: body % record_len,
            ahead_from: 0,
            ahead: Vec::new(),
        })
    }

    pub fn header(&self) -> &RsdHeader {
        &self.header
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whole records in the file.
    pub fn len(&self) -> u64 {
        self.records
    }

    pub fn is_empty(&self) -> bool {
        self.records == 0
    }

    /// Bytes of a record cut short at the end (what a crash mid-write leaves).
    pub fn trailing_bytes(&self) -> u64 {
        self.trailing
    }

    /// Record `index`, checked: its checksum and its own number.
    pub fn read(&mut self, index: u64) -> Result<RsdRecord, RsdError> {
        if index >= self.records {
            return Err(RsdError::OutOfRange {
                path: self.path.clone(),
                index,
                records: self.records,
            });
        }
        let record_len = self.header.record_len();
        let buffered = self.ahead.len() as u64 / record_len as u64;
        if index < self.ahead_from || index >= self.ahead_from + buffered {
            let count = (self.records - index).min(READ_AHEAD as u64) as usize;
            self.ahead.resize(count * record_len, 0);
            let offset = HEADER_LEN as u64 + index * record_len as u64;
            self.file
                .seek(SeekFrom::Start(offset))
                .and_then(|_| self.file.read_exact(&mut self.ahead))
                .map_err(io_error(&self.path))?;
            self.ahead_from = index;
        }
        let at = (index - self.ahead_from) as usize * record_len;
        let offset = HEADER_LEN as u64 + index * record_len as u64;
        let damaged = |reason: String| RsdError::Record {
            path: self.path.clone(),
            index,
            offset,
            reason,
        };
        let record =
            decode_record(&self.header, &self.ahead[at..at + record_len]).map_err(damaged)?;
        if u64::from(record.index) != index {
            return Err(damaged(format!("it is numbered {}", record.index)));
        }
        Ok(record)
    }

    /// The next record in order, checked on its own ([`RsdReader::read`]) and against
    /// the ones before it (`order`): its tick never goes back, and its host time stamp
    /// lies within the take's clock.
    pub fn read_in_order(
        &mut self,
        index: u64,
        order: &mut InOrder,
    ) -> Result<RsdRecord, RsdError> {
        let record = self.read(index)?;
        let reason = if order.last_tick.is_some_and(|t| record.tick < t) {
            "its tick goes back in time".to_string()
        } else if self
            .header
            .started_unix_ns
            .checked_add(record.host_ns)
            .is_none()
        {
            format!(
                "its host time stamp, {} ns after the take's start, is past what the take's clock holds (u64 ns since the Unix epoch)",
                record.host_ns
            )
        } else {
            order.last_tick = Some(record.tick);
            return Ok(record);
        };
        Err(RsdError::Record {
            path: self.path.clone(),
            index,
            offset: HEADER_LEN as u64 + index * self.header.record_len() as u64,
            reason,
        })
    }

    /// Checks every record: how many are intact, and the damaged ones' errors.
    pub fn scan(&mut self) -> Scan {
        let mut scan = Scan::default();
        let mut order = InOrder::default();
        for index in 0..self.records {
            match self.read_in_order(index, &mut order) {
                Ok(_) => scan.intact += 1,
                Err(e) => scan.damaged.push(e),
            }
        }
        scan.trailing_bytes = self.trailing;
        scan
    }
}

/// What [`RsdReader::read_in_order`] keeps of the records before.
#[derive(Debug, Default)]
pub struct InOrder {
    last_tick: Option<u32>,
}

/// What [`RsdReader::scan`] found.
#[derive(Debug, Default)]
pub struct Scan {
    pub intact: u64,
    pub damaged: Damage,
    pub trailing_bytes: u64,
}

/// Damaged records kept with their errors; past these they are only counted.
pub const KEPT_ERRORS: usize = 256;

/// The damaged records found: every one counted, the first [`KEPT_ERRORS`] kept with
/// their errors, so that checking a file of garbage takes flat memory (a 10 GB file of
/// zeros is about 100 million damaged records).
#[derive(Debug, Default)]
pub struct Damage {
    kept: Vec<RsdError>,
    count: u64,
}

impl Damage {
    pub fn push(&mut self, error: RsdError) {
        self.count += 1;
        if self.kept.len() < KEPT_ERRORS {
            self.kept.push(error);
        }
    }

    /// Damaged records in all.
    pub fn count(&self) -> u64 {
        self.count
    }

    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The first damaged records' errors, in the order found.
    pub fn kept(&self) -> &[RsdError] {
        &self.kept
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> RsdHeader {
        RsdHeader {
            part: BodyPart::LeftLeg,
            serial: 5003,
            sensors: 32,
            rate_hz: 100.0,
            started_unix_ns: 1_765_000_000_000_000_000,
        }
    }

    fn frame(k: u16) -> TapeFrame {
        let counts: Vec<u16> = (0..32).map(|i| 1000 + 7 * k + i).collect();
        let mut frame = TapeFrame::new(5003, &counts);
        frame.counter = Some(k);
        frame.timer = Some(0xab_cdef - u32::from(k));
        frame.inputs.trigger = k.is_multiple_of(3);
        frame.inputs.switch1 = k.is_multiple_of(5);
        frame
    }

    #[test]
    fn records_read_back_exactly_and_by_number() {
        let dir = std::env::temp_dir().join(format!("rsd-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("left-leg.rsd");
        let _ = std::fs::remove_file(&path);
        let mut writer = RsdWriter::create(&path, header()).unwrap();
        for k in 0..600 {
            writer
                .append(u32::from(k) / 2, u64::from(k) * 10_000_000, &frame(k))
                .unwrap();
        }
        assert!(
            RsdWriter::create(&path, header()).is_err(),
            "never overwrites"
        );
        let mut reader = RsdReader::open(&path).unwrap();
        assert_eq!(*reader.header(), header());
        assert_eq!(reader.len(), 600);
        for k in [0u16, 599, 300, 1, 257, 256, 255] {
            let record = reader.read(u64::from(k)).unwrap();
            assert_eq!(record.frame, frame(k));
            assert_eq!(
                (record.index, record.tick, record.host_ns),
                (u32::from(k), u32::from(k) / 2, u64::from(k) * 10_000_000)
            );
        }
        assert!(matches!(reader.read(600), Err(RsdError::OutOfRange { .. })));
        let scan = reader.scan();
        assert_eq!(
            (scan.intact, scan.damaged.count(), scan.trailing_bytes),
            (600, 0, 0)
        );

        // appending drops a record cut short and numbers on
        let mut file = OpenOptions::new().append(true).open(&path).unwrap();
        file.write_all(&[1, 2, 3]).unwrap();
        assert_eq!(RsdReader::open(&path).unwrap().trailing_bytes(), 3);
        let mut writer = RsdWriter::append_to(&path).unwrap();
        writer.append(300, 6_000_000_000, &frame(600)).unwrap();
        let mut reader = RsdReader::open(&path).unwrap();
        assert_eq!((reader.len(), reader.trailing_bytes()), (601, 0));
        assert_eq!(reader.read(600).unwrap().frame, frame(600));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_frame_of_another_tape_is_refused() {
        let dir = std::env::temp_dir().join(format!("rsd-wrong-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("left-leg.rsd");
        let _ = std::fs::remove_file(&path);
        let mut writer = RsdWriter::create(&path, header()).unwrap();
        let other = TapeFrame::new(5004, &[0; 32]);
        let error = writer.append(0, 0, &other).unwrap_err().to_string();
        assert!(
            error.contains("tape 5004") && error.contains("left-leg.rsd"),
            "{error}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
