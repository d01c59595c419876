//! What can go wrong with a `.rsd` file, each error naming the file.

use std::io;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum RsdError {
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: io::Error },
    #[error("{}: not a usable .rsd file: {reason}", path.display())]
    Header { path: PathBuf, reason: String },
    /// No `.rsd` magic at the start: the file is not one of ours.
    #[error("{}", foreign_text(path, *vendor_text))]
    Foreign {
        path: PathBuf,
        /// It reads as the vendor's raw-data text (`frame time count…` lines).
        vendor_text: bool,
    },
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

impl RsdError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            RsdError::Io { path, .. }
            | RsdError::Header { path, .. }
            | RsdError::Foreign { path, .. }
            | RsdError::Record { path, .. }
            | RsdError::OutOfRange { path, .. }
            | RsdError::Full { path, .. }
            | RsdError::WrongTape { path, .. } => path,
        }
    }
}

fn foreign_text(path: &Path, vendor_text: bool) -> String {
    if vendor_text {
        format!(
            "{} is not a shapestudio raw take file: it reads as the vendor's raw-data text \
             (frame, time, counts); make a take of it with `shapestudio import-raw`",
            path.display()
        )
    } else {
        format!(
            "{} is not a shapestudio .rsd file (no .rsd magic at the start), nor the vendor's \
             raw-data text",
            path.display()
        )
    }
}

pub(super) fn io_error(path: &Path) -> impl FnOnce(io::Error) -> RsdError + '_ {
    move |source| RsdError::Io {
        path: path.to_path_buf(),
        source,
    }
}
