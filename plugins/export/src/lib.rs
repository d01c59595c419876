//! Joint-data writers: each format's file layout and the coordinate conventions it
//! converts to at its boundary. So far: ShapeRecorder's Global Position and Orientation
//! text ([`gpo`]), the MotionBuilder quaternion text ([`mobu`]), Position/Bend/Twist
//! text ([`pbt`]), BVH ([`bvh`]) and C3D ([`c3d`]).

pub mod angles;
pub mod bvh;
pub mod c3d;
pub mod gpo;
pub mod mobu;
pub mod pbt;
pub mod record;
pub mod text;

pub use bvh::{BvhSkeleton, BvhWriter};
pub use c3d::{C3dError, C3dWriter};
pub use gpo::{GpoLayout, GpoWriter};
pub use mobu::{MobuLayout, MobuWriter};
pub use pbt::{PbtLayout, PbtWriter};
pub use record::{ExportPlugin, JointRecording, SampleClock};
pub use text::Delimiter;

use shapewrap::skeleton::{Digit, Joint, Side};
use shapewrap::{BodyPart, BodyPose};

/// The tape (or glove) that measures a joint's bone, `None` for the hips, which no tape
/// measures. An end joint (a tip, the top of the head) carries its parent's bone. The
/// writers use it to tell the columns or points of a tape that is not there.
pub fn tape_of(joint: Joint) -> Option<BodyPart> {
    let joint = if joint.is_end() {
        joint.parent()?
    } else {
        joint
    };
    match joint {
        Joint::Hips => return None,
        Joint::Spine | Joint::Thoracic => return Some(BodyPart::Back),
        Joint::Neck | Joint::Head => return Some(BodyPart::Head),
        _ => {}
    }
    for (side, arm, leg, hand) in [
        (
            Side::Left,
            BodyPart::LeftArm,
            BodyPart::LeftLeg,
            BodyPart::LeftHand,
        ),
        (
            Side::Right,
            BodyPart::RightArm,
            BodyPart::RightLeg,
            BodyPart::RightHand,
        ),
    ] {
        if Joint::arm(side).contains(&joint) {
            return Some(arm);
        }
        if Joint::leg(side).contains(&joint) {
            return Some(leg);
        }
        if Digit::ALL
            .iter()
            .any(|d| Joint::digit(side, *d).contains(&joint))
        {
            return Some(hand);
        }
    }
    None
}

/// A joint-data file being written, one sample at a time.
pub trait PoseWriter {
    fn write_pose(&mut self, pose: &BodyPose, time_ms: f64) -> std::io::Result<()>;
    /// Writes out what is buffered; the file is complete after this.
    fn finish(&mut self) -> std::io::Result<()>;
}

impl<W: std::io::Write> PoseWriter for GpoWriter<W> {
    fn write_pose(&mut self, pose: &BodyPose, time_ms: f64) -> std::io::Result<()> {
        GpoWriter::write_pose(self, pose, time_ms)
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.flush()
    }
}

impl<W: std::io::Write> PoseWriter for MobuWriter<W> {
    fn write_pose(&mut self, pose: &BodyPose, time_ms: f64) -> std::io::Result<()> {
        MobuWriter::write_pose(self, pose, time_ms)
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.flush()
    }
}

impl<W: std::io::Write + std::io::Seek> PoseWriter for BvhWriter<W> {
    fn write_pose(&mut self, pose: &BodyPose, _time_ms: f64) -> std::io::Result<()> {
        BvhWriter::write_pose(self, pose)
    }
    fn finish(&mut self) -> std::io::Result<()> {
        BvhWriter::finish(self)
    }
}

impl<W: std::io::Write + std::io::Seek> PoseWriter for C3dWriter<W> {
    fn write_pose(&mut self, pose: &BodyPose, _time_ms: f64) -> std::io::Result<()> {
        C3dWriter::write_pose(self, pose).map_err(|e| match e {
            C3dError::Io(e) => e,
            refused => std::io::Error::other(refused),
        })
    }
    fn finish(&mut self) -> std::io::Result<()> {
        C3dWriter::finish(self)
    }
}

impl<W: std::io::Write> PoseWriter for PbtWriter<W> {
    fn write_pose(&mut self, pose: &BodyPose, time_ms: f64) -> std::io::Result<()> {
        PbtWriter::write_pose(self, pose, time_ms)
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shapewrap::body::TapeLayout;
    use shapewrap::Subject;

    #[test]
    fn every_joint_but_the_hips_belongs_to_the_tape_that_measures_it() {
        let subject = Subject::default();
        let mut measured = vec![None; Joint::ALL.len()];
        for part in BodyPart::ALL {
            for chain in TapeLayout::standard(part, &subject).chains {
                for segment in chain.segments {
                    measured[segment.joint.index()] = Some(part);
                }
            }
        }
        for joint in Joint::ALL {
            let want = if joint.is_end() {
                measured[joint.parent().unwrap().index()]
            } else {
                measured[joint.index()]
            };
            assert_eq!(tape_of(*joint), want, "{joint}");
            assert_eq!(want.is_none(), *joint == Joint::Hips, "{joint}");
        }
    }
}
