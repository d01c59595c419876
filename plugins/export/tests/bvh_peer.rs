//! BVH files read back by a parser someone else wrote (`bvh_anim`), and their joints
//! placed by forward kinematics from what it read: they must land where the pose says.

use bvh_anim::ChannelType;
use export::bvh::{bvh_point, from_zxy_degrees, BvhSkeleton, BvhWriter};
use glam::{Quat, Vec3};
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyPose, Subject};
use std::io::Cursor;

fn vec3(v: &mint::Vector3<f32>) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

fn poses(motion: Motion) -> Vec<BodyPose> {
    let performer = SimPerformer::new(Subject::default(), 1);
    (0..60)
        .map(|k| performer.truth(motion, k as f32 * 0.05))
        .collect()
}

fn write(poses: &[BodyPose], toes: bool) -> (BvhSkeleton, Vec<u8>) {
    let model = shapewrap::BodyModel::new(Subject::default(), 5);
    let skeleton = BvhSkeleton::new(&model, toes);
    let mut writer = BvhWriter::new(Cursor::new(Vec::new()), skeleton.clone(), 0.01).unwrap();
    for pose in poses {
        writer.write_pose(pose).unwrap();
    }
    writer.finish().unwrap();
    (skeleton, writer.into_inner().into_inner())
}

#[test]
fn bvh_anim_reads_our_structure() {
    let poses = poses(Motion::Walk);
    let (skeleton, bytes) = write(&poses, true);
    let bvh = bvh_anim::from_bytes(&bytes[..]).expect("bvh_anim parses it");
    assert_eq!(bvh.frames().len(), poses.len());
    assert_eq!(bvh.frame_time().as_secs_f64(), 0.01);
    let joints: Vec<_> = bvh.joints().collect();
    assert_eq!(joints.len(), skeleton.joints().len());
    for (theirs, ours) in joints.iter().zip(skeleton.joints()) {
        let data = theirs.data();
        assert_eq!(data.name(), ours.joint.name());
        assert_eq!(data.parent_index(), ours.parent);
        let types: Vec<ChannelType> = data.channels().iter().map(|c| c.channel_type()).collect();
        let rotations = [
            ChannelType::RotationZ,
            ChannelType::RotationX,
            ChannelType::RotationY,
        ];
        if ours.parent.is_none() {
            let positions = [
                ChannelType::PositionX,
                ChannelType::PositionY,
                ChannelType::PositionZ,
            ];
            assert_eq!(types[..3], positions);
            assert_eq!(types[3..], rotations);
        } else {
            assert_eq!(types, rotations);
        }
        assert_eq!(
            data.end_site().is_some(),
            ours.end_site.is_some(),
            "{}",
            ours.joint
        );
    }
    // Blender and MotionBuilder take these names as they are
    assert!(joints.iter().all(|j| j
        .data()
        .name()
        .to_string()
        .chars()
        .all(|c| c.is_ascii_alphabetic())));

    let (without, bytes) = write(&poses[..2], false);
    let bvh = bvh_anim::from_bytes(&bytes[..]).unwrap();
    assert_eq!(bvh.joints().count(), without.joints().len());
    assert!(bvh.joints().all(|j| j.data().name() != "LeftFootKnuckle"));
}

#[test]
fn forward_kinematics_of_what_bvh_anim_read_lands_on_the_pose() {
    for motion in [Motion::Walk, Motion::Reach, Motion::Squat, Motion::ArmWave] {
        let poses = poses(motion);
        let (skeleton, bytes) = write(&poses, true);
        let bvh = bvh_anim::from_bytes(&bytes[..]).unwrap();
        let to_bvh = Quat::from_rotation_y(-std::f32::consts::FRAC_PI_2);
        let (mut worst_mm, mut worst_deg) = (0f32, 0f32);
        for (frame, pose) in bvh.frames().zip(&poses) {
            let mut global: Vec<(Vec3, Quat)> = Vec::new();
            for joint in bvh.joints() {
                let data = joint.data();
                let channel = |t: ChannelType| {
                    data.channels()
                        .iter()
                        .find(|c| c.channel_type() == t)
                        .map(|c| frame[c])
                };
                let offset = vec3(data.offset());
                let local = from_zxy_degrees([
                    channel(ChannelType::RotationZ).unwrap(),
                    channel(ChannelType::RotationX).unwrap(),
                    channel(ChannelType::RotationY).unwrap(),
                ]);
                let (position, rotation) = match data.parent_index() {
                    None => {
                        let at = Vec3::new(
                            channel(ChannelType::PositionX).unwrap(),
                            channel(ChannelType::PositionY).unwrap(),
                            channel(ChannelType::PositionZ).unwrap(),
                        );
                        (at + offset, local)
                    }
                    Some(p) => {
                        let (pp, pr) = global[p];
                        (pp + pr * offset, pr * local)
                    }
                };
                global.push((position, rotation));
                let ours = &skeleton.joints()[global.len() - 1];
                let want = bvh_point(pose.position(ours.joint));
                worst_mm = worst_mm.max((position - want).length() * 10.0);
                // the bone: back to the internal frame, onto the T-pose
                let bone =
                    to_bvh.inverse() * rotation * to_bvh * skeleton.rest()[ours.joint.index()];
                worst_deg = worst_deg.max(
                    shapewrap::body::angle_between(bone, pose.rotation(ours.joint)).to_degrees(),
                );
                if let (Some(site), Some((end, _))) = (data.end_site(), ours.end_site) {
                    let tip = position + rotation * vec3(site);
                    worst_mm = worst_mm.max((tip - bvh_point(pose.position(end))).length() * 10.0);
                }
            }
        }
        println!("{motion}: BVH read back by bvh_anim, worst {worst_mm:.4} mm, {worst_deg:.5}°");
        assert!(worst_mm < 0.1, "{motion}: {worst_mm} mm");
        assert!(worst_deg < 0.01, "{motion}: {worst_deg}°");
    }
}
