//! A simulated trigger line: a pty whose far end sends a break when pulsed, as an
//! optical system's sync box does on a serial port's receive line. A pty cannot carry a
//! real break (`tcsendbreak` on one does nothing), so this writes the bytes that Linux
//! delivers for a break on a real port read with `PARMRK`, `\377 \0 \0`; the trigger
//! reader leaves `PARMRK` off on a pty, so they arrive as written and the same parser
//! reads them. A data NUL is line noise ([`SimTriggerLine::noise`]), not a trigger.

use serialport::{SerialPort, TTYPort};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// A break as Linux delivers it with `PARMRK` (`takes::trigger::BREAK_MARKER`).
pub const BREAK_MARKER: [u8; 3] = [0xFF, 0x00, 0x00];

pub struct SimTriggerLine {
    master: TTYPort,
    // kept open so that the line never hangs up between readers
    _slave: TTYPort,
    link: PathBuf,
}

impl SimTriggerLine {
    /// A new pty, reachable at `link`.
    pub fn start(link: &Path) -> io::Result<SimTriggerLine> {
        let (master, slave) = TTYPort::pair().map_err(io::Error::other)?;
        let slave_path = slave
            .name()
            .ok_or_else(|| io::Error::other("a pty slave without a name"))?;
        let _ = std::fs::remove_file(link);
        std::os::unix::fs::symlink(slave_path, link)?;
        Ok(SimTriggerLine {
            master,
            _slave: slave,
            link: link.to_path_buf(),
        })
    }

    /// Where a trigger port reader opens it.
    pub fn path(&self) -> &Path {
        &self.link
    }

    /// One trigger: the line held low for longer than a character.
    pub fn pulse(&mut self) -> io::Result<()> {
        self.noise(&BREAK_MARKER)
    }

    /// These bytes on the line, as data (noise, or a device talking on it).
    pub fn noise(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.master.write_all(bytes)?;
        self.master.flush()
    }
}

impl Drop for SimTriggerLine {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.link);
    }
}
