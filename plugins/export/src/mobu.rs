//! The MotionBuilder / Quest3D / Virtools quaternion text: one line per sample in the
//! manual's 256-column order, time stamp in ms last.
//!
//! Axes: X to the performer's left, Y up, Z forward; positions in millimetres (as every
//! other format here). Each quaternion `w x y z` is the bone's turn from the base pose,
//! standing straight with the arms at the sides (palms to the thighs) and the head up,
//! in world axes: the base pose is all `1 0 0 0`.
//!
//! The table has no presence footnotes: Measurand's plug-ins read fixed positions, so
//! every line has all 256 columns, and those of a tape that is not there (not in the
//! suit, or not connected for that sample) carry the base pose: its quaternions are
//! `1 0 0 0` and its joints stand where the base pose puts them (an arm hanging at the
//! side). The numbers are always separated by spaces: the manual's "Comma delimited"
//! names only the Global Position and Orientation and Position/Bend/Twist files.

use crate::tapes::tape_of;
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

/// The columns of a line: always the manual's 256, whichever tapes there are.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MobuLayout {
    items: Vec<MobuItem>,
}

impl MobuLayout {
    pub fn full_suit() -> Self {
        use Joint::*;
        use MobuItem::{Position as P, Rotation as R};
        let mut items = vec![P(Hips), R(Hips)];
        for side in [Side::Left, Side::Right] {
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
        items.extend([P(Head), R(Head)]);
        for side in [Side::Left, Side::Right] {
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
        items.extend([P(Thoracic), R(Thoracic)]);
        for side in [Side::Left, Side::Right] {
            items.push(R(Joint::arm(side)[3]));
            for digit in Digit::ALL {
                items.extend(Joint::digit(side, digit)[..3].iter().map(|j| R(*j)));
            }
        }
        MobuLayout { items }
    }

    pub fn items(&self) -> &[MobuItem] {
        &self.items
    }

    /// Columns on a line, time stamp included.
    pub fn column_count(&self) -> usize {
        self.items.iter().map(|i| i.columns()).sum::<usize>() + 1
    }
}

impl Default for MobuLayout {
    fn default() -> Self {
        Self::full_suit()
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

/// Whether the tape measuring this joint's bone fed the pose (the hips: always).
fn measured(tapes: &[Option<BodyPart>; JOINT_COUNT], pose: &BodyPose, joint: Joint) -> bool {
    tapes[joint.index()].is_none_or(|part| pose.is_present(part))
}

/// Writes MotionBuilder quaternion lines.
pub struct MobuWriter<W: Write> {
    layout: MobuLayout,
    base: [Quat; JOINT_COUNT],
    offsets: [Vec3; JOINT_COUNT],
    /// The tape measuring each joint's bone ([`tape_of`]).
    tapes: [Option<BodyPart>; JOINT_COUNT],
    /// The positions written: the pose's, or the base pose's below a missing tape.
    positions: [Vec3; JOINT_COUNT],
    file: TextFile<W>,
}

impl<W: Write> MobuWriter<W> {
    /// `model` gives the base pose (its subject's homing pose, arms lowered) and the
    /// link lengths that place a missing tape's joints in it.
    pub fn new(out: W, model: &BodyModel) -> Self {
        MobuWriter {
            layout: MobuLayout::full_suit(),
            base: base_pose(model),
            offsets: *model.offsets(),
            tapes: std::array::from_fn(|j| tape_of(Joint::ALL[j])),
            positions: [Vec3::ZERO; JOINT_COUNT],
            // the plug-ins read spaces, whatever the Output Settings say
            file: TextFile::new(out, Delimiter::Space),
        }
    }

    pub fn layout(&self) -> &MobuLayout {
        &self.layout
    }

    /// The joint positions to write: the pose's, except below a bone of a missing tape
    /// that the base pose holds differently (an arm hangs rather than points forward),
    /// which are placed from their parent along the base pose's bones.
    fn place_joints(&mut self, pose: &BodyPose) {
        let mut moved = [false; JOINT_COUNT];
        for joint in Joint::ALL {
            let j = joint.index();
            let Some(parent) = joint.parent() else {
                self.positions[j] = pose.positions[j];
                continue;
            };
            let p = parent.index();
            let bone = if measured(&self.tapes, pose, parent) {
                pose.rotations[p]
            } else {
                self.base[p]
            };
            moved[j] = moved[p] || bone != pose.rotations[p];
            self.positions[j] = if moved[j] {
                self.positions[p] + bone * self.offsets[j]
            } else {
                pose.positions[j]
            };
        }
    }

    pub fn write_pose(&mut self, pose: &BodyPose, time_ms: f64) -> io::Result<()> {
        self.place_joints(pose);
        let line = self.file.line();
        for item in &self.layout.items {
            match *item {
                MobuItem::Position(j) => {
                    line.push_vec3::<MM>(mobu_position(self.positions[j.index()]).to_array())
                }
                MobuItem::Rotation(j) => {
                    let q = if measured(&self.tapes, pose, j) {
                        mobu_rotation(pose.rotation(j), self.base[j.index()])
                    } else {
                        Quat::IDENTITY
                    };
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

    /// The values of one line.
    fn values(line: &str) -> Vec<f32> {
        line.trim_end()
            .split(' ')
            .map(|v| v.parse().unwrap())
            .collect()
    }

    #[test]
    fn a_partial_suit_writes_all_256_columns_with_the_base_pose_where_a_tape_is_missing() {
        use shapewrap::sim::{Motion, SimPerformer};
        let performer = SimPerformer::new(Subject::default(), 1);
        let mut model = performer.homed_model();
        let base = base_pose(&model);
        let subject = Subject::default();
        // the legs and the back, solved; then the right leg comes loose
        let angles = performer.all_region_angles(Motion::Walk, 0.4);
        let solve = |model: &mut BodyModel, parts: &[BodyPart]| {
            let mut pose = BodyPose::homing(model);
            let fed = std::array::from_fn(|i| {
                parts.contains(&BodyPart::ALL[i]).then_some(&angles[i][..])
            });
            model.solve(&fed, &mut pose);
            pose
        };
        let pose = solve(
            &mut model,
            &[BodyPart::LeftLeg, BodyPart::RightLeg, BodyPart::Back],
        );
        let loose = solve(&mut model, &[BodyPart::LeftLeg, BodyPart::Back]);
        let mut writer = MobuWriter::new(Vec::new(), &model);
        writer.write_pose(&pose, 0.0).unwrap();
        writer.write_pose(&loose, 10.0).unwrap();
        let text = String::from_utf8(writer.into_inner()).unwrap();
        let lines: Vec<Vec<f32>> = text.lines().map(values).collect();
        assert_eq!(lines.len(), 2);
        let layout = MobuLayout::full_suit();
        let at = |item: MobuItem| {
            let i = layout.items().iter().position(|x| *x == item).unwrap();
            layout.items()[..i]
                .iter()
                .map(|x| x.columns())
                .sum::<usize>()
        };
        let quat = |line: &[f32], j: Joint| {
            let k = at(MobuItem::Rotation(j));
            Quat::from_xyzw(line[k + 1], line[k + 2], line[k + 3], line[k])
        };
        let position = |line: &[f32], j: Joint| {
            let k = at(MobuItem::Position(j));
            Vec3::new(line[k], line[k + 1], line[k + 2])
        };
        for (n, (line, pose)) in lines.iter().zip([&pose, &loose]).enumerate() {
            assert_eq!(line.len(), 256, "sample {n}");
            // the missing arms, head and gloves: the base pose, exactly
            for j in [
                Joint::LeftCollar,
                Joint::LeftShoulder,
                Joint::RightElbow,
                Joint::RightKnuckle,
                Joint::Head,
                Joint::LeftWrist,
                Joint::LeftThumbCmc,
                Joint::RightSmallDip,
            ] {
                assert_eq!(quat(line, j), Quat::IDENTITY, "sample {n}: {j}");
            }
            // an arm hangs at the side: the wrist straight below the shoulder
            for side in [Side::Left, Side::Right] {
                let [_, shoulder, elbow, wrist, knuckle, _] = Joint::arm(side);
                let (s, w) = (position(line, shoulder), position(line, wrist));
                let drop = subject.upper_arm + subject.forearm;
                assert!(
                    (s - w).abs_diff_eq(Vec3::new(0.0, drop, 0.0), 2e-3),
                    "{side:?}: {s} {w}"
                );
                assert!(position(line, elbow).y < s.y && position(line, knuckle).y < w.y);
                assert_eq!(s, mobu_position(pose.position(shoulder)).round_mm());
            }
            // the head sits on the measured back, where the pose has it
            assert_eq!(
                position(line, Joint::Head),
                mobu_position(pose.position(Joint::Head)).round_mm()
            );
        }
        // a leg that is there carries its turn; once it comes loose, the base pose
        let knee = Joint::RightKnee;
        let measured = mobu_rotation(pose.rotation(knee), base[knee.index()]);
        assert!(quat(&lines[0], knee).abs_diff_eq(measured, 1e-5));
        assert!(!quat(&lines[0], knee).abs_diff_eq(Quat::IDENTITY, 1e-3));
        assert_eq!(quat(&lines[1], knee), Quat::IDENTITY);
        let left_knee = Joint::LeftKnee;
        assert_eq!(quat(&lines[0], left_knee), quat(&lines[1], left_knee));
    }

    trait RoundMm {
        fn round_mm(self) -> Self;
    }

    impl RoundMm for Vec3 {
        /// As the text has it: three decimals.
        fn round_mm(self) -> Self {
            let r = |v: f32| ((v as f64 * 1000.0).round() / 1000.0) as f32;
            Vec3::new(r(self.x), r(self.y), r(self.z))
        }
    }

    #[test]
    fn the_numbers_are_spaced_whatever_the_delimiter_option() {
        // no delimiter to pass: the manual's "Comma delimited" is for GPO and PBT
        let model = BodyModel::new(Subject::default(), 5);
        let mut writer = MobuWriter::new(Vec::new(), &model);
        writer.write_pose(&BodyPose::homing(&model), 10.0).unwrap();
        let text = String::from_utf8(writer.into_inner()).unwrap();
        assert!(!text.contains(','), "{text}");
        assert_eq!(text.trim_end().split(' ').count(), 256);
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
        let pose = BodyPose::homing(&model);
        let layout = MobuLayout::full_suit();
        let mut writer = MobuWriter::new(Vec::new(), &model);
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
