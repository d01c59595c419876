//! The MotionBuilder / Quest3D / Virtools quaternion text: one line per sample in the
//! manual's 256-column order, time stamp in ms last.
//!
//! Axes: X to the performer's left, Y up, Z forward; positions in millimetres (as every
//! other format here). Each quaternion `w x y z` is the bone's turn from the base pose,
//! standing straight with the arms at the sides (palms to the thighs) and the head up,
//! in world axes: the base pose is all `1 0 0 0`. A missing tape's columns are left out,
//! as in the Global Position and Orientation format: an arm tape's 32, a leg's 21, the
//! head's and the back's (chest) 7, a ShapeHand's 64.

use crate::text::{Delimiter, TextFile, MM, UNIT};
use glam::{Quat, Vec3};
use shapewrap::skeleton::{Digit, Joint, Side, JOINT_COUNT};
use shapewrap::{BodyModel, BodyPart, BodyPose};
use std::f32::consts::FRAC_PI_2;
use std::io::{self, Write};

/// One group of columns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MobuItem {
    /// X, Y, Z of a joint.
    Position(Joint),
    /// `w x y z` of the bone that starts at a joint.
    Rotation(Joint),
}

impl MobuItem {
    fn columns(self) -> usize {
        match self {
            MobuItem::Position(_) => 3,
            MobuItem::Rotation(_) => 4,
        }
    }
}

/// Which columns a file has, from the tapes present.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MobuLayout {
    items: Vec<MobuItem>,
}

impl MobuLayout {
    pub fn new(parts: &[BodyPart]) -> Self {
        use Joint::*;
        use MobuItem::{Position as P, Rotation as R};
        let has = |p: BodyPart| parts.contains(&p);
        let mut items = vec![P(Hips), R(Hips)];
        for (side, arm) in [
            (Side::Left, BodyPart::LeftArm),
            (Side::Right, BodyPart::RightArm),
        ] {
            if has(arm) {
                let [collar, shoulder, elbow, wrist, knuckle, _] = Joint::arm(side);
                items.extend([
                    P(shoulder),
                    R(collar),
                    P(elbow),
                    R(shoulder),
                    P(wrist),
                    R(elbow),
                ]);
                items.extend([P(knuckle), R(wrist), R(knuckle)]);
            }
        }
        if has(BodyPart::Head) {
            items.extend([P(Head), R(Head)]);
        }
        for (side, leg) in [
            (Side::Left, BodyPart::LeftLeg),
            (Side::Right, BodyPart::RightLeg),
        ] {
            if has(leg) {
                let [_, knee, ankle, foot_knuckle, _] = Joint::leg(side);
                items.extend([
                    P(knee),
                    R(knee),
                    P(ankle),
                    R(ankle),
                    P(foot_knuckle),
                    R(foot_knuckle),
                ]);
            }
        }
        if has(BodyPart::Back) {
            items.extend([P(Thoracic), R(Thoracic)]);
        }
        for (side, hand) in [
            (Side::Left, BodyPart::LeftHand),
            (Side::Right, BodyPart::RightHand),
        ] {
            if has(hand) {
                items.push(R(Joint::arm(side)[3]));
                for digit in Digit::ALL {
                    items.extend(Joint::digit(side, digit)[..3].iter().map(|j| R(*j)));
                }
            }
        }
        MobuLayout { items }
    }

    pub fn full_suit() -> Self {
        Self::new(&BodyPart::ALL)
    }

    pub fn items(&self) -> &[MobuItem] {
        &self.items
    }

    /// Columns on a line, time stamp included.
    pub fn column_count(&self) -> usize {
        self.items.iter().map(|i| i.columns()).sum::<usize>() + 1
    }
}

/// From the internal frame (X forward, Y up, Z right) to MotionBuilder's (X left, Y up,
/// Z forward): a quarter turn about Y.
fn to_mobu() -> Quat {
    Quat::from_rotation_y(-FRAC_PI_2)
}

/// A position in MotionBuilder's axes.
pub fn mobu_position(p: Vec3) -> Vec3 {
    Vec3::new(-p.z, p.y, p.x)
}

/// The base pose's bone orientations: the homing pose with the arms and hands hanging
/// at the sides, palms to the thighs.
pub fn base_pose(model: &BodyModel) -> [Quat; JOINT_COUNT] {
    let mut base = *model.homing_rotations();
    let down = Quat::from_rotation_z(-FRAC_PI_2);
    for side in [Side::Left, Side::Right] {
        let inward = Quat::from_rotation_y(if side == Side::Left {
            FRAC_PI_2
        } else {
            -FRAC_PI_2
        });
        let arm = Joint::arm(side);
        let digits = Digit::ALL.iter().flat_map(|d| Joint::digit(side, *d));
        for joint in arm[1..].iter().copied().chain(digits) {
            base[joint.index()] = inward * down * base[joint.index()];
        }
    }
    base
}

/// A bone's MotionBuilder quaternion: its turn from the base pose, in MotionBuilder's axes.
pub fn mobu_rotation(rotation: Quat, base: Quat) -> Quat {
    let q = to_mobu() * (rotation * base.inverse()) * to_mobu().inverse();
    // one sign for a quaternion and its negative, so that curves stay continuous
    if q.w < 0.0 {
        -q
    } else {
        q
    }
}

/// Writes MotionBuilder quaternion lines.
pub struct MobuWriter<W: Write> {
    layout: MobuLayout,
    base: [Quat; JOINT_COUNT],
    file: TextFile<W>,
}

impl<W: Write> MobuWriter<W> {
    /// `model` gives the base pose (its subject's homing pose, arms lowered).
    pub fn new(out: W, layout: MobuLayout, model: &BodyModel, delimiter: Delimiter) -> Self {
        MobuWriter {
            layout,
            base: base_pose(model),
            file: TextFile::new(out, delimiter),
        }
    }

    pub fn layout(&self) -> &MobuLayout {
        &self.layout
    }

    pub fn write_pose(&mut self, pose: &BodyPose, time_ms: f64) -> io::Result<()> {
        let line = self.file.line();
        for item in &self.layout.items {
            match *item {
                MobuItem::Position(j) => {
                    line.push_vec3::<MM>(mobu_position(pose.position(j)).to_array())
                }
                MobuItem::Rotation(j) => {
                    let q = mobu_rotation(pose.rotation(j), self.base[j.index()]);
                    for v in [q.w, q.x, q.y, q.z] {
                        line.push::<UNIT>(v as f64);
                    }
                }
            }
        }
        self.file.end_line(time_ms)
    }

    pub fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }

    pub fn into_inner(self) -> W {
        self.file.into_inner()
    }

    /// The output, for taking what was written (a line for a datagram).
    pub fn get_mut(&mut self) -> &mut W {
        self.file.get_mut()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shapewrap::Subject;

    #[test]
    fn the_full_suit_has_the_manuals_256_columns() {
        assert_eq!(MobuLayout::full_suit().column_count(), 256);
    }

    #[test]
    fn column_counts_follow_the_presence_rules() {
        use BodyPart::*;
        let cases: &[(&[BodyPart], usize)] = &[
            (&BodyPart::ALL, 256),
            (
                &[LeftArm, RightArm, LeftLeg, RightLeg, Back, Head],
                256 - 128,
            ),
            (
                &[RightArm, LeftLeg, RightLeg, Back, Head, LeftHand, RightHand],
                256 - 32,
            ),
            (&[LeftLeg, RightLeg], 7 + 42 + 1),
        ];
        for (parts, count) in cases {
            assert_eq!(MobuLayout::new(parts).column_count(), *count, "{parts:?}");
        }
    }

    #[test]
    fn the_manuals_order() {
        use Joint::*;
        let items = MobuLayout::full_suit().items().to_vec();
        let column = |item| {
            let i = items.iter().position(|x| *x == item).unwrap();
            1 + items[..i].iter().map(|x| x.columns()).sum::<usize>()
        };
        assert_eq!(column(MobuItem::Position(LeftShoulder)), 8);
        assert_eq!(column(MobuItem::Rotation(LeftCollar)), 11);
        assert_eq!(column(MobuItem::Rotation(LeftKnuckle)), 36); // left fingers
        assert_eq!(column(MobuItem::Position(RightShoulder)), 40);
        assert_eq!(column(MobuItem::Position(Head)), 72);
        assert_eq!(column(MobuItem::Position(LeftKnee)), 79);
        assert_eq!(column(MobuItem::Rotation(LeftFootKnuckle)), 96); // left toe
        assert_eq!(column(MobuItem::Position(Thoracic)), 121); // chest
        assert_eq!(column(MobuItem::Rotation(LeftThumbCmc)), 132); // left thumb proximal
        assert_eq!(column(MobuItem::Rotation(RightWrist)), 64); // right hand, with the arm
        assert_eq!(column(MobuItem::Rotation(RightSmallDip)), 252);
    }

    #[test]
    fn the_base_pose_is_identity_and_axes_turn_right() {
        let model = BodyModel::new(Subject::default(), 5);
        let base = base_pose(&model);
        // arms hang down in the base pose
        let upper_arm = base[Joint::LeftShoulder.index()] * Vec3::X;
        assert!(upper_arm.abs_diff_eq(-Vec3::Y, 1e-5), "{upper_arm}");
        for j in [Joint::LeftShoulder, Joint::Head, Joint::RightKnee] {
            let q = mobu_rotation(base[j.index()], base[j.index()]);
            assert!(q.abs_diff_eq(Quat::IDENTITY, 1e-6));
        }
        // forward is +Z, the performer's left +X
        assert_eq!(
            mobu_position(Vec3::new(100.0, 900.0, -50.0)),
            Vec3::new(50.0, 900.0, 100.0)
        );
        // a turn of the head to the left (about +Y) stays a turn about +Y
        let turn = Quat::from_rotation_y(0.3);
        let q = mobu_rotation(turn * base[Joint::Head.index()], base[Joint::Head.index()]);
        assert!(q.abs_diff_eq(turn, 1e-5));
        // raising the arm forward: about the performer's left axis, +X in MotionBuilder
        let raise = Quat::from_rotation_z(0.4); // internal: about +Z (right), forward goes up
        let q = mobu_rotation(
            raise * base[Joint::LeftShoulder.index()],
            base[Joint::LeftShoulder.index()],
        );
        let (axis, angle) = q.to_axis_angle();
        assert!(
            (angle - 0.4).abs() < 1e-4 && axis.abs_diff_eq(-Vec3::X, 1e-4),
            "{axis} {angle}"
        );
    }

    #[test]
    fn a_line_carries_the_pose() {
        let model = BodyModel::new(Subject::default(), 5);
        let pose = BodyPose::default();
        let layout = MobuLayout::new(&[BodyPart::LeftArm]);
        let mut writer = MobuWriter::new(Vec::new(), layout.clone(), &model, Delimiter::Space);
        writer.write_pose(&pose, 20.0).unwrap();
        let text = String::from_utf8(writer.into_inner()).unwrap();
        let values: Vec<f32> = text
            .trim_end()
            .split(' ')
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(values.len(), layout.column_count());
        let hips = mobu_position(pose.position(Joint::Hips));
        assert_eq!(&values[..3], &hips.to_array());
        for (got, want) in values[3..7].iter().zip([1.0, 0.0, 0.0, 0.0]) {
            assert!((got - want).abs() < 1e-6, "the hips at homing are the base");
        }
        assert_eq!(*values.last().unwrap(), 20.0);
    }
}
