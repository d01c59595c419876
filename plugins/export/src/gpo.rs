//! ShapeRecorder's Global Position and Orientation text: one line per sample, the
//! manual's 235 columns in its order (those of absent tapes left out), then the time
//! stamp in ms.
//!
//! Axes: X forward at homing, Y up, Z to the performer's right; millimetres. Angles in
//! degrees, written roll, pitch, yaw: yaw first about +Y, pitch about the rotated +Z,
//! roll about the doubly rotated +X (`R = Ry(yaw) · Rz(pitch) · Rx(roll)`); all zero is
//! a limb along +X. That is the studio's internal frame and bone convention, so no axis
//! changes here. Where pitch is ±90° (a bone straight up or down: the spine and head at
//! homing) yaw and roll turn about the same axis; roll is then written 0.

use crate::text::{Delimiter, TextFile, DEGREES, MM};
use glam::Quat;
use shapewrap::conventions::roll_pitch_yaw_4;
use shapewrap::skeleton::{Digit, Joint, Side};
use shapewrap::{BodyPart, BodyPose};
use std::io::{self, Write};

/// One group of three columns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GpoItem {
    /// X, Y, Z of a joint (mm).
    Position(Joint),
    /// Roll, pitch, yaw of the bone that starts at a joint (degrees).
    Angles(Joint),
}

/// Which columns a file has, from the tapes present.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GpoLayout {
    items: Vec<GpoItem>,
}

impl GpoLayout {
    /// The layout for a suit with these tapes (and gloves).
    pub fn new(parts: &[BodyPart]) -> Self {
        use GpoItem::{Angles, Position};
        use Joint::*;
        let has = |p: BodyPart| parts.contains(&p);
        let mut items = vec![Position(Hips), Angles(Hips)];
        for (side, arm, hand) in [
            (Side::Left, BodyPart::LeftArm, BodyPart::LeftHand),
            (Side::Right, BodyPart::RightArm, BodyPart::RightHand),
        ] {
            if !has(arm) {
                continue;
            }
            let [collar, shoulder, elbow, wrist, knuckle, _] = Joint::arm(side);
            items.push(Angles(collar));
            for joint in [shoulder, elbow, wrist] {
                items.extend([Position(joint), Angles(joint)]);
            }
            // the tape's own finger, unless a ShapeHand gives the fingers
            if !has(hand) {
                items.extend([Position(knuckle), Angles(knuckle)]);
            }
        }
        for (side, leg) in [
            (Side::Left, BodyPart::LeftLeg),
            (Side::Right, BodyPart::RightLeg),
        ] {
            if has(leg) {
                let [hip, knee, ankle, foot_knuckle, _] = Joint::leg(side);
                for joint in [hip, knee, ankle, foot_knuckle] {
                    items.extend([Position(joint), Angles(joint)]);
                }
            }
        }
        if has(BodyPart::Head) {
            items.extend([Position(Head), Angles(Head)]);
        }
        if has(BodyPart::Back) {
            items.extend([Position(Thoracic), Angles(Thoracic)]);
        }
        for (side, hand) in [
            (Side::Left, BodyPart::LeftHand),
            (Side::Right, BodyPart::RightHand),
        ] {
            if !has(hand) {
                continue;
            }
            for digit in Digit::ALL {
                let joints = Joint::digit(side, digit);
                // the thumb's columns start at its MCP joint, a finger's at its knuckle
                let from = if digit == Digit::Thumb { 1 } else { 0 };
                items.extend(joints[from..].iter().map(|j| Position(*j)));
            }
        }
        GpoLayout { items }
    }

    /// The full suit with both ShapeHands.
    pub fn full_suit() -> Self {
        Self::new(&BodyPart::ALL)
    }

    pub fn items(&self) -> &[GpoItem] {
        &self.items
    }

    /// Columns on a line, time stamp included.
    pub fn column_count(&self) -> usize {
        3 * self.items.len() + 1
    }

    /// A name per column, for documentation and checks (the file itself has none).
    pub fn column_names(&self) -> Vec<String> {
        let mut names = Vec::with_capacity(self.column_count());
        for item in &self.items {
            match item {
                GpoItem::Position(j) => names.extend(["X", "Y", "Z"].map(|a| format!("{j}.{a}"))),
                GpoItem::Angles(j) => {
                    names.extend(["roll", "pitch", "yaw"].map(|a| format!("{j}.{a}")))
                }
            }
        }
        names.push("time_ms".into());
        names
    }
}

/// Writes Global Position and Orientation lines.
pub struct GpoWriter<W: Write> {
    layout: GpoLayout,
    file: TextFile<W>,
    /// Each item's three values for the line being written.
    values: Vec<[f32; 3]>,
    /// The angle items: their place in the line and their joint.
    angle_items: Vec<(usize, Joint)>,
}

impl<W: Write> GpoWriter<W> {
    /// A writer with this layout; wrap files in a `BufWriter`.
    pub fn new(out: W, layout: GpoLayout, delimiter: Delimiter) -> Self {
        let angle_items = layout
            .items
            .iter()
            .enumerate()
            .filter_map(|(i, item)| match item {
                GpoItem::Angles(joint) => Some((i, *joint)),
                GpoItem::Position(_) => None,
            })
            .collect();
        GpoWriter {
            values: vec![[0.0; 3]; layout.items.len()],
            angle_items,
            layout,
            file: TextFile::new(out, delimiter),
        }
    }

    pub fn layout(&self) -> &GpoLayout {
        &self.layout
    }

    /// Appends one sample's line.
    pub fn write_pose(&mut self, pose: &BodyPose, time_ms: f64) -> io::Result<()> {
        // all angles first, then all digits: the bones' angles are independent of each
        // other and overlap in the processor
        for (values, item) in self.values.iter_mut().zip(&self.layout.items) {
            if let GpoItem::Position(joint) = *item {
                *values = pose.position(joint).to_array();
            }
        }
        for chunk in self.angle_items.chunks(4) {
            let rotations = std::array::from_fn(|k| {
                chunk
                    .get(k)
                    .map_or(Quat::IDENTITY, |(_, j)| pose.rotation(*j))
            });
            for ((at, _), angles) in chunk.iter().zip(roll_pitch_yaw_4(rotations)) {
                self.values[*at] = angles;
            }
        }
        let line = self.file.line();
        for (values, item) in self.values.iter().zip(&self.layout.items) {
            match item {
                GpoItem::Position(_) => line.push_vec3::<MM>(*values),
                GpoItem::Angles(_) => line.push_vec3::<DEGREES>(*values),
            }
        }
        self.file.end_line(time_ms)
    }

    pub fn into_inner(self) -> W {
        self.file.into_inner()
    }

    /// The output, for taking what was written (a line for a datagram).
    pub fn get_mut(&mut self) -> &mut W {
        self.file.get_mut()
    }

    pub fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use shapewrap::conventions::from_roll_pitch_yaw;

    fn parts(list: &[BodyPart]) -> Vec<BodyPart> {
        list.to_vec()
    }

    #[test]
    fn the_full_suit_without_shapehands_has_the_manuals_first_120_columns() {
        use BodyPart::*;
        let layout = GpoLayout::new(&parts(&[LeftArm, RightArm, LeftLeg, RightLeg, Back, Head]));
        assert_eq!(layout.column_count(), 120 + 1);
        let names = layout.column_names();
        // spot checks against the manual's numbering (1-based)
        assert_eq!(names[0], "Hips.X");
        assert_eq!(names[6], "LeftCollar.roll"); // 7. left collarbone roll
        assert_eq!(names[9], "LeftShoulder.X"); // 10. left shoulder X
        assert_eq!(names[27], "LeftKnuckle.X"); // 28. left hand knuckle X
        assert_eq!(names[33], "RightCollar.roll"); // 34.
        assert_eq!(names[60], "LeftHip.X"); // 61. left hip centre X
        assert_eq!(names[84], "RightHip.X"); // 85.
        assert_eq!(names[108], "Head.X"); // 109. centre of head X
        assert_eq!(names[114], "Thoracic.X"); // 115.
        assert_eq!(names[119], "Thoracic.yaw"); // 120.
        assert_eq!(names[120], "time_ms");
    }

    #[test]
    fn the_full_suit_with_shapehands_has_all_235() {
        let layout = GpoLayout::full_suit();
        // with both gloves the tapes' own knuckle and finger columns go (2 × 6)
        assert_eq!(layout.column_count(), 235 - 12);
        let names = layout.column_names();
        let first_finger = names.iter().position(|n| n == "LeftThumbMcp.X").unwrap();
        assert_eq!(names[first_finger - 1], "Thoracic.yaw");
        assert_eq!(names[first_finger + 3], "LeftThumbIp.X");
        assert_eq!(names[first_finger + 6], "LeftThumbTip.X");
        assert_eq!(names[first_finger + 9], "LeftIndexMcp.X");
        let right = names.iter().position(|n| n == "RightThumbMcp.X").unwrap();
        assert_eq!(right - first_finger, 57, "19 left-hand points");
        assert_eq!(names.len() - 1 - right, 57);
    }

    #[test]
    fn column_counts_follow_the_presence_rules() {
        use BodyPart::*;
        // the manual's numbering, less what the footnotes take out
        let full_no_hands = 120 + 1;
        let cases: &[(&[BodyPart], usize)] = &[
            (
                &[LeftArm, RightArm, LeftLeg, RightLeg, Back, Head],
                full_no_hands,
            ),
            (&BodyPart::ALL, 235 - 12),
            (
                &[RightArm, LeftLeg, RightLeg, Back, Head],
                full_no_hands - 27,
            ),
            (
                &[LeftArm, RightArm, LeftLeg, RightLeg, Back, Head, LeftHand],
                full_no_hands - 6 + 57,
            ),
            (&[LeftLeg, RightLeg], 6 + 48 + 1),
            (&[], 6 + 1),
            // a glove without its arm tape: the fingers, and no knuckle either way
            (&[LeftHand], 6 + 57 + 1),
        ];
        for (parts, count) in cases {
            assert_eq!(GpoLayout::new(parts).column_count(), *count, "{parts:?}");
        }
    }

    #[test]
    fn a_line_carries_the_pose() {
        let mut pose = BodyPose::homing(&shapewrap::BodyModel::default());
        pose.positions[Joint::Hips.index()] = Vec3::new(1.5, 930.25, -2.0);
        pose.rotations[Joint::Hips.index()] = from_roll_pitch_yaw([10.0, 20.0, 30.0]);
        let layout = GpoLayout::new(&[BodyPart::LeftLeg]);
        let mut writer = GpoWriter::new(Vec::new(), layout.clone(), Delimiter::Comma);
        writer.write_pose(&pose, 1234.5).unwrap();
        writer.write_pose(&pose, 1244.5).unwrap();
        let text = String::from_utf8(writer.into_inner()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2);
        let values: Vec<f64> = lines[0].split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(values.len(), layout.column_count());
        assert_eq!(&values[..3], &[1.5, 930.25, -2.0]);
        for (got, want) in values[3..6].iter().zip([10.0, 20.0, 30.0]) {
            assert!((got - want).abs() < 1e-3, "{got} vs {want}");
        }
        let knee = pose.position(Joint::LeftKnee);
        let at = 3 * layout
            .items()
            .iter()
            .position(|i| *i == GpoItem::Position(Joint::LeftKnee))
            .unwrap();
        assert!((values[at + 1] - knee.y as f64).abs() < 1e-3);
        assert_eq!(*values.last().unwrap(), 1234.5);
        assert!(lines[1].ends_with(",1244.500"));
        let spaced = {
            let mut w = GpoWriter::new(Vec::new(), layout, Delimiter::Space);
            w.write_pose(&pose, 0.0).unwrap();
            String::from_utf8(w.into_inner()).unwrap()
        };
        assert!(!spaced.contains(',') && spaced.split(' ').count() == values.len());
    }
}
