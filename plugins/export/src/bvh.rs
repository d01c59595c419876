//! Biovision hierarchy (BVH) of the ShapeWrap skeleton.
//!
//! Axes as the manual defines them: X to the performer's left, Y up, Z forward;
//! centimetres. The hips carry six channels (`Xposition Yposition Zposition Zrotation
//! Xrotation Yrotation`), every other joint three (`Zrotation Xrotation Yrotation`: first
//! about +Z, then the rotated +X, then the doubly rotated +Y). End joints (finger and toe
//! tips, the top of the head) are End Sites. Offsets come from the subject's link
//! lengths in a T-pose (arms straight out to the sides, palms down, legs straight, feet
//! forward): all channels zero is that T-pose, which retargeting tools expect. Without
//! `toes` the foot knuckle is the foot's End Site; with them it is a joint and the toe tip
//! its End Site. Joint names are letters only (see the README).

use crate::angles::{atan2_4, degrees_by_rotation, ScaledMatrices};
use crate::text::{Delimiter, TextLine, CM, DEGREES};
use glam::{Quat, Vec3, Vec4};
use shapewrap::body::forward_kinematics;
use shapewrap::conventions::t_pose;
use shapewrap::skeleton::{Joint, JOINT_COUNT};
use shapewrap::{BodyModel, BodyPose};
use std::io::{self, Seek, SeekFrom, Write};

/// A point in BVH axes and centimetres, from the internal frame in millimetres: BVH's
/// X left, Y up, Z forward is a quarter turn about Y from the internal X forward, Y up,
/// Z right.
pub fn bvh_point(p: Vec3) -> Vec3 {
    Vec3::new(-p.z, p.y, p.x) / 10.0
}

/// One joint of the BVH hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct BvhJoint {
    pub joint: Joint,
    /// Index of the parent in [`BvhSkeleton::joints`].
    pub parent: Option<usize>,
    /// From the parent, in the T-pose (cm, BVH axes).
    pub offset: Vec3,
    /// The End Site's offset, for a joint whose only child is an end joint.
    pub end_site: Option<(Joint, Vec3)>,
}

/// The hierarchy in file order (depth first), and the T-pose it rests in.
#[derive(Clone, Debug)]
pub struct BvhSkeleton {
    joints: Vec<BvhJoint>,
    rest: [Quat; JOINT_COUNT],
}

impl BvhSkeleton {
    pub fn new(model: &BodyModel, toes: bool) -> Self {
        let rest = t_pose(model);
        let mut rest_positions = [Vec3::ZERO; JOINT_COUNT];
        forward_kinematics(model.subject(), model.offsets(), &rest, &mut rest_positions);
        let is_end = |j: Joint| {
            j.is_end()
                || (!toes && matches!(j, Joint::LeftFootKnuckle | Joint::RightFootKnuckle))
                || (!toes && matches!(j, Joint::LeftToeTip | Joint::RightToeTip))
        };
        let children = |j: Joint| {
            Joint::ALL
                .iter()
                .copied()
                .filter(move |c| c.parent() == Some(j))
        };
        let mut joints = Vec::new();
        let mut stack = vec![(Joint::Hips, None)];
        while let Some((joint, parent)) = stack.pop() {
            let offset = match parent {
                None => Vec3::ZERO,
                Some(p) => {
                    let from: Joint = joints
                        .get(p)
                        .map(|b: &BvhJoint| b.joint)
                        .expect("parent first");
                    bvh_point(rest_positions[joint.index()])
                        - bvh_point(rest_positions[from.index()])
                }
            };
            let ends: Vec<Joint> = children(joint).filter(|c| is_end(*c)).collect();
            let inner: Vec<Joint> = children(joint).filter(|c| !is_end(*c)).collect();
            // an End Site only where the end joint is the only child
            let end_site = match (ends.as_slice(), inner.is_empty()) {
                ([end], true) => Some((
                    *end,
                    bvh_point(rest_positions[end.index()])
                        - bvh_point(rest_positions[joint.index()]),
                )),
                _ => None,
            };
            let index = joints.len();
            joints.push(BvhJoint {
                joint,
                parent,
                offset,
                end_site,
            });
            // push in reverse so that children come out in the skeleton's order
            for child in inner.iter().rev() {
                stack.push((*child, Some(index)));
            }
        }
        BvhSkeleton { joints, rest }
    }

    pub fn joints(&self) -> &[BvhJoint] {
        &self.joints
    }

    /// The T-pose bone orientations (internal frame).
    pub fn rest(&self) -> &[Quat; JOINT_COUNT] {
        &self.rest
    }

    /// Channels per frame.
    pub fn channel_count(&self) -> usize {
        3 + 3 * self.joints.len()
    }

    fn write_hierarchy(&self, out: &mut impl Write) -> io::Result<()> {
        let mut numbers = ryu::Buffer::new();
        let mut vec3 = |v: Vec3| -> String {
            [v.x, v.y, v.z]
                .map(|c| {
                    numbers
                        .format_finite(if c == 0.0 { 0.0 } else { c })
                        .to_owned()
                })
                .join(" ")
        };
        writeln!(out, "HIERARCHY")?;
        // close the braces of joints whose subtree has ended
        let mut open: Vec<usize> = Vec::new();
        for (i, joint) in self.joints.iter().enumerate() {
            while open.last().is_some_and(|o| Some(*o) != joint.parent) {
                open.pop();
                writeln!(out, "{}}}", "\t".repeat(open.len()))?;
            }
            let indent = "\t".repeat(open.len());
            let kind = if joint.parent.is_none() {
                "ROOT"
            } else {
                "JOINT"
            };
            writeln!(out, "{indent}{kind} {}", joint.joint.name())?;
            writeln!(out, "{indent}{{")?;
            writeln!(out, "{indent}\tOFFSET {}", vec3(joint.offset))?;
            if joint.parent.is_none() {
                writeln!(
                    out,
                    "{indent}\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
                )?;
            } else {
                writeln!(out, "{indent}\tCHANNELS 3 Zrotation Xrotation Yrotation")?;
            }
            if let Some((_, site)) = joint.end_site {
                writeln!(out, "{indent}\tEnd Site")?;
                writeln!(out, "{indent}\t{{")?;
                writeln!(out, "{indent}\t\tOFFSET {}", vec3(site))?;
                writeln!(out, "{indent}\t}}")?;
            }
            open.push(i);
        }
        while open.pop().is_some() {
            writeln!(out, "{}}}", "\t".repeat(open.len()))?;
        }
        Ok(())
    }
}

/// `Rz(z) · Rx(x) · Ry(y)` → `[z, x, y]` in degrees (BVH's channel order).
pub fn zxy_degrees(q: Quat) -> [f32; 3] {
    zxy_degrees_4([q, Quat::IDENTITY, Quat::IDENTITY, Quat::IDENTITY])[0]
}

/// [`zxy_degrees`] of four rotations at once, one per lane: the matrix entries, the
/// square root and the three atan2s of four joints in the same instructions.
pub fn zxy_degrees_4(q: [Quat; 4]) -> [[f32; 3]; 4] {
    let m = ScaledMatrices::new(q);
    let (m20, m22) = (m.entry(2, 0), m.entry(2, 2));
    // the third row of Rz·Rx·Ry is (−cos x sin y, sin x, cos x cos y); atan2 rather than
    // asin keeps full precision near ±90°
    let cos_x = (m20 * m20 + m22 * m22).sqrt();
    let x = atan2_4(m.entry(2, 1), cos_x);
    let mut z = atan2_4(-m.entry(0, 1), m.entry(1, 1));
    let mut y = atan2_4(-m20, m22);
    let gimbal = cos_x.cmple(Vec4::splat(1e-6) * m.norm());
    if gimbal.any() {
        // Y folded into Z
        z = Vec4::select(gimbal, atan2_4(m.entry(1, 0), m.entry(0, 0)), z);
        y = Vec4::select(gimbal, Vec4::ZERO, y);
    }
    degrees_by_rotation(z, x, y)
}

/// The rotation of BVH channel values `[z, x, y]` in degrees.
pub fn from_zxy_degrees([z, x, y]: [f32; 3]) -> Quat {
    Quat::from_rotation_z(z.to_radians())
        * Quat::from_rotation_x(x.to_radians())
        * Quat::from_rotation_y(y.to_radians())
}

/// Width of the frame count, written first as a placeholder and filled in at the end.
const FRAMES_WIDTH: usize = 10;

/// Writes a BVH file: the hierarchy first, then one line of channels per pose; the frame
/// count is filled in by [`BvhWriter::finish`].
pub struct BvhWriter<W: Write + Seek> {
    out: W,
    skeleton: BvhSkeleton,
    frames: u64,
    frames_at: u64,
    line: TextLine,
    deltas: [Quat; JOINT_COUNT],
    /// Each hierarchy joint's channels, in hierarchy order.
    angles: Vec<[f32; 3]>,
}

impl<W: Write + Seek> BvhWriter<W> {
    pub fn new(mut out: W, skeleton: BvhSkeleton, frame_time_s: f64) -> io::Result<Self> {
        skeleton.write_hierarchy(&mut out)?;
        writeln!(out, "MOTION")?;
        write!(out, "Frames: ")?;
        let frames_at = out.stream_position()?;
        writeln!(out, "{:0width$}", 0, width = FRAMES_WIDTH)?;
        writeln!(out, "Frame Time: {frame_time_s:.6}")?;
        Ok(BvhWriter {
            out,
            frames: 0,
            frames_at,
            line: TextLine::new(Delimiter::Space),
            deltas: [Quat::IDENTITY; JOINT_COUNT],
            angles: vec![[0.0; 3]; skeleton.joints.len()],
            skeleton,
        })
    }

    pub fn skeleton(&self) -> &BvhSkeleton {
        &self.skeleton
    }

    pub fn write_pose(&mut self, pose: &BodyPose) -> io::Result<()> {
        // each bone's turn from the T-pose, in world axes
        for (delta, (rotation, rest)) in self
            .deltas
            .iter_mut()
            .zip(pose.rotations.iter().zip(&self.skeleton.rest))
        {
            *delta = *rotation * rest.inverse();
        }
        // all angles first, then all digits: the joints' angles are independent of each
        // other and overlap in the processor
        let joints = &self.skeleton.joints;
        let deltas = &self.deltas;
        let local = |i: usize| {
            let Some(joint) = joints.get(i) else {
                return Quat::IDENTITY;
            };
            let own = deltas[joint.joint.index()];
            let local = match joint.parent {
                None => own,
                Some(p) => deltas[joints[p].joint.index()].inverse() * own,
            };
            // turned into BVH's axes: the quarter turn about Y only permutes the vector part
            Quat::from_xyzw(-local.z, local.y, local.x, local.w)
        };
        for (chunk, angles) in self.angles.chunks_mut(4).enumerate() {
            let four = zxy_degrees_4(std::array::from_fn(|k| local(4 * chunk + k)));
            angles.copy_from_slice(&four[..angles.len()]);
        }
        self.line.clear();
        self.line
            .push_vec3::<CM>(bvh_point(pose.position(Joint::Hips)).to_array());
        for angles in &self.angles {
            self.line.push_vec3::<DEGREES>(*angles);
        }
        let line = self.line.finish();
        self.out.write_all(line)?;
        self.frames += 1;
        Ok(())
    }

    /// Fills in the frame count and flushes; the file is complete after this.
    pub fn finish(&mut self) -> io::Result<()> {
        let end = self.out.stream_position()?;
        self.out.seek(SeekFrom::Start(self.frames_at))?;
        write!(self.out, "{:0width$}", self.frames, width = FRAMES_WIDTH)?;
        self.out.seek(SeekFrom::Start(end))?;
        self.out.flush()
    }

    pub fn into_inner(self) -> W {
        self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shapewrap::Subject;

    #[test]
    fn zxy_recomposes() {
        let mut seed = 7u32;
        let mut next = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 8) as f32 / (1 << 24) as f32 * 2.0 - 1.0
        };
        for _ in 0..500 {
            let angles = [175.0 * next(), 85.0 * next(), 175.0 * next()];
            let back = zxy_degrees(from_zxy_degrees(angles));
            for (a, b) in angles.iter().zip(back) {
                assert!((a - b).abs() < 0.01, "{angles:?} {back:?}");
            }
        }
    }

    #[test]
    fn four_lanes_are_four_rotations() {
        let quats = [
            from_zxy_degrees([30.0, 90.0, 20.0]),
            from_zxy_degrees([-120.0, 10.0, 45.0]),
            from_zxy_degrees([5.0, -89.0, -170.0]),
            Quat::from_xyzw(0.1, 0.2, -0.3, 0.9).normalize(),
        ];
        let four = zxy_degrees_4(quats);
        for (lane, q) in four.iter().zip(quats) {
            assert_eq!(*lane, zxy_degrees(q));
        }
        assert_eq!(four[0][2], 0.0, "the gimbal lane folds Y into Z");
        assert!((four[1][0] + 120.0).abs() < 0.01 && (four[1][2] - 45.0).abs() < 0.01);
    }

    #[test]
    fn at_the_gimbal_y_folds_into_z() {
        for x in [90.0, -90.0] {
            let q = from_zxy_degrees([30.0, x, 20.0]);
            let [z, back_x, y] = zxy_degrees(q);
            assert!((back_x - x).abs() < 0.05 && y == 0.0, "{z} {back_x} {y}");
            let same = from_zxy_degrees([z, back_x, y]);
            let off = shapewrap::body::angle_between(q, same).to_degrees();
            assert!(off < 0.05, "{z} {back_x} {y}: {off}°");
        }
    }

    #[test]
    fn the_hierarchy_has_every_joint_once() {
        let model = BodyModel::new(Subject::default(), 5);
        let with_toes = BvhSkeleton::new(&model, true);
        let without = BvhSkeleton::new(&model, false);
        let names = |s: &BvhSkeleton| s.joints().iter().map(|j| j.joint).collect::<Vec<_>>();
        assert!(names(&with_toes).contains(&Joint::LeftFootKnuckle));
        assert!(!names(&without).contains(&Joint::LeftFootKnuckle));
        let ends = Joint::ALL.iter().filter(|j| j.is_end()).count();
        assert_eq!(with_toes.joints().len(), Joint::ALL.len() - ends);
        assert_eq!(without.joints().len(), Joint::ALL.len() - ends - 2);
        // in the T-pose the left arm reaches to the performer's left: +X in BVH
        let elbow = with_toes
            .joints()
            .iter()
            .find(|j| j.joint == Joint::LeftElbow)
            .unwrap();
        assert!(
            elbow.offset.x > 29.0 && elbow.offset.y.abs() < 1e-3,
            "{:?}",
            elbow.offset
        );
        let foot = without
            .joints()
            .iter()
            .find(|j| j.joint == Joint::LeftAnkle)
            .unwrap();
        assert_eq!(foot.end_site.map(|e| e.0), Some(Joint::LeftFootKnuckle));
    }
}
