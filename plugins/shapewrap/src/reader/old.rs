//! Reading a 57600-baud tape ([`crate::protocol::old`]): for each LED group, its poll
//! byte, then its 16 bytes.
//!
//! There is no header to find a frame by, so the only place a frame can start is its
//! first poll: after any fault the reader throws away what it has and what is waiting on
//! the line, and starts again with the next frame's first poll. That is also what keeps a
//! late answer from shifting every later block. The faults it can see, each a dropped
//! frame in [`DecodeStats`]:
//!
//! * **cut short**: a group's answer stops short of 16 bytes for the response timeout
//!   (also counted in [`DecodeStats::cut_short`]); a first group that says nothing at all
//!   is a tape that did not answer, as at 115200 baud, and not counted;
//! * **bytes left over**: bytes waiting before a group's poll or after the last group,
//!   which no poll asked for: the frame's bytes cannot be trusted to be its own.
//!
//! Bytes waiting before a frame's first poll (the tail of a dropped frame, noise) are
//! skipped and counted.

use crate::protocol::old::{poll_byte, OldTape, BLOCK_LEN};
use crate::protocol::{DecodeStats, TapeFrame};
use serialport::{ClearBuffer, SerialPort};
use std::io;
use std::time::{Duration, Instant};

/// One old tape's frames, read a poll at a time, with the counts of what was thrown away.
pub(super) struct OldPoller {
    tape: OldTape,
    bytes: Vec<u8>,
    stats: DecodeStats,
}

impl OldPoller {
    pub(super) fn new(tape: OldTape) -> OldPoller {
        OldPoller {
            tape,
            bytes: Vec::with_capacity(tape.frame_len()),
            stats: DecodeStats::default(),
        }
    }

    /// The running totals of this connection.
    pub(super) fn stats(&self) -> DecodeStats {
        self.stats
    }

    /// Polls and reads one frame. `Ok(None)`: no whole frame this time (no answer, a
    /// fault counted, or `stopped`); the next call starts a new frame. `Err`: the port
    /// failed.
    pub(super) fn read_frame(
        &mut self,
        port: &mut dyn SerialPort,
        timeout: Duration,
        stopped: &dyn Fn() -> bool,
    ) -> io::Result<Option<TapeFrame>> {
        self.bytes.clear();
        let stray = waiting(port)?;
        if stray > 0 {
            self.stats.skipped_bytes += stray;
            port.clear(ClearBuffer::Input)?;
        }
        for group in 0..self.tape.led_groups() as usize {
            if group > 0 && waiting(port)? > 0 {
                return self.drop_frame(port, false);
            }
            port.write_all(&[poll_byte(group)])?;
            let want = (group + 1) * BLOCK_LEN;
            let deadline = Instant::now() + timeout;
            let mut chunk = [0u8; BLOCK_LEN];
            while self.bytes.len() < want {
                // no more than this group's bytes: any more stay waiting, to be seen
                match port.read(&mut chunk[..want - self.bytes.len()]) {
                    Ok(0) => {
                        return Err(io::Error::new(io::ErrorKind::UnexpectedEof, "end of file"))
                    }
                    Ok(n) => self.bytes.extend_from_slice(&chunk[..n]),
                    Err(e) if e.kind() == io::ErrorKind::TimedOut => {}
                    Err(e) => return Err(e),
                }
                if self.bytes.len() < want && stopped() {
                    return Ok(None);
                }
                if self.bytes.len() < want && Instant::now() >= deadline {
                    if self.bytes.is_empty() {
                        return Ok(None); // the tape did not answer
                    }
                    return self.drop_frame(port, true);
                }
            }
        }
        if waiting(port)? > 0 {
            return self.drop_frame(port, false);
        }
        self.stats.frames += 1;
        Ok(Some(self.tape.frame(&self.bytes)))
    }

    /// Counts the frame under way as dropped, with its bytes and those waiting, and
    /// throws them away.
    fn drop_frame(
        &mut self,
        port: &mut dyn SerialPort,
        cut_short: bool,
    ) -> io::Result<Option<TapeFrame>> {
        self.stats.dropped_frames += 1;
        self.stats.cut_short += u64::from(cut_short);
        self.stats.skipped_bytes += self.bytes.len() as u64 + waiting(port)?;
        port.clear(ClearBuffer::Input)?;
        self.bytes.clear();
        Ok(None)
    }
}

/// Bytes received and not yet read.
fn waiting(port: &dyn SerialPort) -> io::Result<u64> {
    Ok(port.bytes_to_read().map_err(io::Error::from)?.into())
}
