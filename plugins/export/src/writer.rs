//! What every writer is to the rest of the program: a [`PoseWriter`] takes one sample at
//! a time into its file; a [`LineWriter`] turns each sample into one line of its own
//! (a datagram of the output server's).

use crate::bvh::BvhWriter;
use crate::c3d::{C3dError, C3dWriter};
use crate::gpo::GpoWriter;
use crate::mobu::MobuWriter;
use crate::pbt::PbtWriter;
use shapewrap::BodyPose;
use std::io::{self, Seek, Write};

/// A joint-data file being written, one sample at a time.
pub trait PoseWriter {
    fn write_pose(&mut self, pose: &BodyPose, time_ms: f64) -> io::Result<()>;
    /// Writes out what is buffered; the file is complete after this.
    fn finish(&mut self) -> io::Result<()>;
}

impl<W: Write> PoseWriter for GpoWriter<W> {
    fn write_pose(&mut self, pose: &BodyPose, time_ms: f64) -> io::Result<()> {
        GpoWriter::write_pose(self, pose, time_ms)
    }
    fn finish(&mut self) -> io::Result<()> {
        self.flush()
    }
}

impl<W: Write> PoseWriter for MobuWriter<W> {
    fn write_pose(&mut self, pose: &BodyPose, time_ms: f64) -> io::Result<()> {
        MobuWriter::write_pose(self, pose, time_ms)
    }
    fn finish(&mut self) -> io::Result<()> {
        self.flush()
    }
}

impl<W: Write + Seek> PoseWriter for BvhWriter<W> {
    fn write_pose(&mut self, pose: &BodyPose, _time_ms: f64) -> io::Result<()> {
        BvhWriter::write_pose(self, pose)
    }
    fn finish(&mut self) -> io::Result<()> {
        BvhWriter::finish(self)
    }
}

impl<W: Write + Seek> PoseWriter for C3dWriter<W> {
    fn write_pose(&mut self, pose: &BodyPose, _time_ms: f64) -> io::Result<()> {
        C3dWriter::write_pose(self, pose).map_err(|e| match e {
            C3dError::Io(e) => e,
            refused => io::Error::other(refused),
        })
    }
    fn finish(&mut self) -> io::Result<()> {
        C3dWriter::finish(self)
    }
}

impl<W: Write> PoseWriter for PbtWriter<W> {
    fn write_pose(&mut self, pose: &BodyPose, time_ms: f64) -> io::Result<()> {
        PbtWriter::write_pose(self, pose, time_ms)
    }
    fn finish(&mut self) -> io::Result<()> {
        self.flush()
    }
}

/// A text format written one line per sample into memory, each line taken as it is
/// written: the output server sends each as a datagram.
pub trait LineWriter {
    /// The pose's line, time-stamped `time_ms`, with its line end.
    fn line(&mut self, pose: &BodyPose, time_ms: f64) -> Vec<u8>;
}

impl LineWriter for GpoWriter<Vec<u8>> {
    fn line(&mut self, pose: &BodyPose, time_ms: f64) -> Vec<u8> {
        // writing into a Vec cannot fail
        let _ = self.write_pose(pose, time_ms);
        std::mem::take(self.get_mut())
    }
}

impl LineWriter for MobuWriter<Vec<u8>> {
    fn line(&mut self, pose: &BodyPose, time_ms: f64) -> Vec<u8> {
        let _ = self.write_pose(pose, time_ms);
        std::mem::take(self.get_mut())
    }
}
