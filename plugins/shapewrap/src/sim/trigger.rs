//! A simulated trigger line: a pty whose far end sends a break when pulsed, as an
//! optical system's sync box does on a serial port's receive line. Linux delivers a
//! break to a port in raw mode as a NUL byte; so does this.

use serialport::{SerialPort, TTYPort};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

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
        self.master.write_all(&[0])?;
        self.master.flush()
    }
}

impl Drop for SimTriggerLine {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.link);
    }
}
