//! [`RsdReader`]: reads a `.rsd` file's records by number, each checked on its own and
//! against the ones before it; [`Damage`], what a scan of every record found.

use super::error::{io_error, RsdError};
use super::format::{decode_record, RsdHeader, RsdRecord, HEADER_LEN, MAGIC};
use shapewrap::vendor::raw_data::starts_as_raw_data;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// Records read from the file at a time when reading in order.
const READ_AHEAD: usize = 256;
/// Bytes read to tell a file that is not a `.rsd` (a line of 48 counts fits).
const FOREIGN_LOOK: usize = 1024;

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
        // enough of the start to tell a file of another program by its first line
        let mut start = Vec::new();
        (&mut file)
            .take(FOREIGN_LOOK as u64)
            .read_to_end(&mut start)
            .map_err(io_error(path))?;
        let magic_len = start.len().min(MAGIC.len());
        if start[..magic_len] != MAGIC[..magic_len] {
            return Err(RsdError::Foreign {
                path: path.to_path_buf(),
                vendor_text: starts_as_raw_data(&start),
            });
        }
        let Some(bytes) = start.get(..HEADER_LEN) else {
            return Err(RsdError::Header {
                path: path.to_path_buf(),
                reason: format!("{len} bytes, shorter than the {HEADER_LEN}-byte header"),
            });
        };
        let bytes: &[u8; HEADER_LEN] = bytes.try_into().expect("HEADER_LEN bytes");
        let header = RsdHeader::decode(bytes).map_err(|reason| RsdError::Header {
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
