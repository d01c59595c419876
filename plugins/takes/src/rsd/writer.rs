//! [`RsdWriter`]: appends records to a `.rsd` file, each in one write.

use super::error::{io_error, RsdError};
use super::format::{encode_record, RsdHeader, HEADER_LEN};
use super::reader::RsdReader;
use shapewrap::protocol::TapeFrame;
use std::fs::{File, OpenOptions};
use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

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
