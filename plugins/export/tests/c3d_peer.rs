//! C3D files read back by a reader someone else wrote (`c3dio`).

use export::c3d::{labels, C3dWriter, AXIS_MM};
use glam::Vec3;
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyPose, Joint, Subject};
use std::io::Cursor;

fn write(poses: &[BodyPose], joints: Vec<Joint>) -> Vec<u8> {
    let mut writer = C3dWriter::new(Cursor::new(Vec::new()), joints, 100.0).unwrap();
    for pose in poses {
        writer.write_pose(pose).unwrap();
    }
    writer.finish().unwrap();
    writer.into_inner().into_inner()
}

#[test]
fn c3dio_reads_points_labels_units_and_rate() {
    let performer = SimPerformer::new(Subject::default(), 1);
    let poses: Vec<BodyPose> = (0..150)
        .map(|k| performer.truth(Motion::Walk, k as f32 / 100.0))
        .collect();
    let joints = Joint::ALL.to_vec();
    let bytes = write(&poses, joints.clone());
    assert_eq!(bytes.len() % 512, 0);
    let c3d = c3dio::C3d::from_bytes(&bytes).expect("c3dio reads it");
    assert_eq!(c3d.points.frame_rate, 100.0);
    assert_eq!(c3d.points.units.iter().collect::<String>().trim(), "mm");
    assert_eq!(c3d.points.labels.len(), 3 * joints.len());
    for (i, joint) in joints.iter().enumerate() {
        for (k, label) in labels(*joint).iter().enumerate() {
            assert_eq!(c3d.points.labels[3 * i + k].trim(), label);
        }
    }
    assert_eq!(c3d.points.rows(), poses.len(), "frames");
    assert_eq!(c3d.points.cols(), 3 * joints.len());
    // ANALOG:USED 0 and RATE 0, as c3dio reads them
    assert_eq!(c3d.analog.labels.len(), 0);
    assert_eq!(c3d.analog.rate, 0.0);
    assert_eq!(c3d.analog.analog.rows() * c3d.analog.analog.cols(), 0);
    let mut worst = (0f32, 0f32);
    for (frame, pose) in poses.iter().enumerate() {
        for (i, joint) in joints.iter().enumerate() {
            let point = |k: usize| Vec3::from(c3d.points.get(frame, 3 * i + k).unwrap().point);
            let (at, x, y) = (point(0), point(1), point(2));
            worst.0 = worst.0.max((at - pose.position(*joint)).length());
            // the orientation, recovered from the three points
            let (bone_x, bone_y) = ((x - at) / AXIS_MM, (y - at) / AXIS_MM);
            let want = pose.rotation(*joint);
            worst.1 = worst
                .1
                .max((bone_x - want * Vec3::X).length())
                .max((bone_y - want * Vec3::Y).length());
        }
    }
    assert!(worst.0 < 1e-3 && worst.1 < 1e-5, "{worst:?}");
}

#[test]
fn a_take_longer_than_65535_frames_is_written_whole() {
    use export::c3d::SHORT_FRAMES;
    let frames = SHORT_FRAMES + 4465; // 70,000: 11 min 40 s at 100 Hz
    let mut pose = BodyPose::homing(&shapewrap::BodyModel::default());
    let mut writer = C3dWriter::new(Cursor::new(Vec::new()), vec![Joint::Hips], 100.0).unwrap();
    for k in 0..frames {
        pose.positions[Joint::Hips.index()] = Vec3::new(k as f32, 900.0, 0.0);
        writer.write_pose(&pose).unwrap();
    }
    writer.finish().unwrap();
    let bytes = writer.into_inner().into_inner();
    let c3d = c3dio::C3d::from_bytes(&bytes).expect("c3dio reads it");
    assert_eq!(
        c3d.points.rows() as u64,
        frames,
        "every frame, none wrapped"
    );
    assert_eq!(
        c3d.points.last_frame,
        u16::MAX,
        "the 16-bit count saturates"
    );
    for k in [0, 65_534, 65_535, 65_536, frames - 1] {
        let x = c3d.points.get(k as usize, 0).unwrap().point[0];
        assert_eq!(x, k as f32, "frame {k}");
    }
}

#[test]
fn joints_of_a_missing_or_disconnected_tape_are_invalid_points() {
    use shapewrap::BodyPart;
    let performer = SimPerformer::new(Subject::default(), 1);
    let mut model = performer.homed_model();
    let angles = performer.all_region_angles(Motion::Walk, 0.3);
    // no head tape or gloves in the suit; the left arm is disconnected in frame 1
    let suit = [
        BodyPart::LeftArm,
        BodyPart::RightArm,
        BodyPart::LeftLeg,
        BodyPart::RightLeg,
        BodyPart::Back,
    ];
    let poses: Vec<BodyPose> = [&suit[..], &suit[1..], &suit[..]]
        .iter()
        .map(|parts| {
            let mut pose = BodyPose::homing(&model);
            let fed = std::array::from_fn(|i| {
                parts.contains(&BodyPart::ALL[i]).then_some(&angles[i][..])
            });
            model.solve(&fed, &mut pose);
            pose
        })
        .collect();
    let joints = Joint::ALL.to_vec();
    let c3d = c3dio::C3d::from_bytes(&write(&poses, joints.clone())).expect("c3dio reads it");
    assert_eq!(c3d.points.rows(), 3);
    let residual = |frame: usize, joint: Joint, k: usize| {
        let i = joints.iter().position(|j| *j == joint).unwrap();
        c3d.points.get(frame, 3 * i + k).unwrap().residual
    };
    for frame in 0..3 {
        for k in 0..3 {
            // measured: residual 0
            for joint in [
                Joint::Hips,
                Joint::Thoracic,
                Joint::RightElbow,
                Joint::LeftKnee,
                Joint::RightToeTip,
            ] {
                assert_eq!(residual(frame, joint, k), 0.0, "frame {frame}: {joint}");
            }
            // a tape not in the suit: invalid in every frame
            for joint in [
                Joint::Neck,
                Joint::Head,
                Joint::HeadTop,
                Joint::LeftThumbCmc,
                Joint::RightSmallTip,
            ] {
                assert!(residual(frame, joint, k) < 0.0, "frame {frame}: {joint}");
            }
            // the disconnected left arm, in its frame only
            for joint in Joint::arm(shapewrap::skeleton::Side::Left) {
                let r = residual(frame, joint, k);
                assert_eq!(r < 0.0, frame == 1, "frame {frame}: {joint} {r}");
            }
        }
    }
}
