//! One take written to GPO, BVH and C3D: every joint's position and orientation, read
//! back from each file (BVH by `bvh_anim` and forward kinematics, C3D by `c3dio`), agree.

use bvh_anim::ChannelType;
use export::bvh::{from_zxy_degrees, BvhSkeleton, BvhWriter};
use export::c3d::{C3dWriter, AXIS_MM};
use export::gpo::{GpoItem, GpoLayout, GpoWriter};
use export::Delimiter;
use glam::{Quat, Vec3};
use shapewrap::conventions::from_roll_pitch_yaw;
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyModel, BodyPart, BodyPose, Joint, Subject};
use std::collections::HashMap;
use std::io::Cursor;

type Frame = HashMap<Joint, (Vec3, Quat)>;

fn from_gpo(text: &str, layout: &GpoLayout) -> Vec<Frame> {
    text.lines()
        .map(|line| {
            let v: Vec<f32> = line.split(' ').map(|x| x.parse().unwrap()).collect();
            let mut frame = Frame::new();
            for (i, item) in layout.items().iter().enumerate() {
                let t = [v[3 * i], v[3 * i + 1], v[3 * i + 2]];
                match item {
                    GpoItem::Position(j) => {
                        frame.entry(*j).or_insert((Vec3::ZERO, Quat::IDENTITY)).0 = Vec3::from(t)
                    }
                    GpoItem::Angles(j) => {
                        frame.entry(*j).or_insert((Vec3::ZERO, Quat::IDENTITY)).1 =
                            from_roll_pitch_yaw(t)
                    }
                }
            }
            frame
        })
        .collect()
}

fn from_bvh(bytes: &[u8], skeleton: &BvhSkeleton) -> Vec<Frame> {
    let bvh = bvh_anim::from_bytes(bytes).unwrap();
    let to_bvh = Quat::from_rotation_y(-std::f32::consts::FRAC_PI_2);
    bvh.frames()
        .map(|frame| {
            let mut global: Vec<(Vec3, Quat)> = Vec::new();
            let mut out = Frame::new();
            for (joint, ours) in bvh.joints().zip(skeleton.joints()) {
                let data = joint.data();
                let value = |t: ChannelType| {
                    frame[data
                        .channels()
                        .iter()
                        .find(|c| c.channel_type() == t)
                        .unwrap()]
                };
                let o = data.offset();
                let offset = Vec3::new(o.x, o.y, o.z);
                let local = from_zxy_degrees([
                    value(ChannelType::RotationZ),
                    value(ChannelType::RotationX),
                    value(ChannelType::RotationY),
                ]);
                let (p, r) = match data.parent_index() {
                    None => (
                        Vec3::new(
                            value(ChannelType::PositionX),
                            value(ChannelType::PositionY),
                            value(ChannelType::PositionZ),
                        ) + offset,
                        local,
                    ),
                    Some(i) => (global[i].0 + global[i].1 * offset, global[i].1 * local),
                };
                global.push((p, r));
                // back to the internal frame (mm; X forward, Z right), onto the T-pose
                let position = Vec3::new(p.z, p.y, -p.x) * 10.0;
                let bone = to_bvh.inverse() * r * to_bvh * skeleton.rest()[ours.joint.index()];
                out.insert(ours.joint, (position, bone));
            }
            out
        })
        .collect()
}

fn from_c3d(bytes: &[u8], joints: &[Joint]) -> Vec<Frame> {
    let points = c3dio::C3d::from_bytes(bytes).unwrap().points;
    (0..points.rows())
        .map(|f| {
            let mut frame = Frame::new();
            for (i, joint) in joints.iter().enumerate() {
                let p = |k: usize| Vec3::from(points.get(f, 3 * i + k).unwrap().point);
                let (x, y) = ((p(1) - p(0)) / AXIS_MM, (p(2) - p(0)) / AXIS_MM);
                let rotation = Quat::from_mat3(&glam::Mat3::from_cols(x, y, x.cross(y)));
                frame.insert(*joint, (p(0), rotation));
            }
            frame
        })
        .collect()
}

#[test]
fn gpo_bvh_and_c3d_agree_on_every_joint() {
    let performer = SimPerformer::new(Subject::default(), 1);
    let model = BodyModel::new(Subject::default(), 5);
    let motions = [Motion::Walk, Motion::Squat, Motion::Reach, Motion::ArmWave];
    let poses: Vec<BodyPose> = motions
        .iter()
        .flat_map(|m| (0..40).map(|k| performer.truth(*m, k as f32 * 0.07)))
        .collect();

    let layout = GpoLayout::new(&BodyPart::ALL[..6]); // no gloves: the tapes' own fingers
    let mut gpo = GpoWriter::new(Vec::new(), layout.clone(), Delimiter::Space);
    let skeleton = BvhSkeleton::new(&model, true);
    let mut bvh = BvhWriter::new(Cursor::new(Vec::new()), skeleton.clone(), 0.01).unwrap();
    let joints = Joint::ALL.to_vec();
    let mut c3d = C3dWriter::new(Cursor::new(Vec::new()), joints.clone(), 100.0).unwrap();
    for (k, pose) in poses.iter().enumerate() {
        gpo.write_pose(pose, k as f64 * 10.0).unwrap();
        bvh.write_pose(pose).unwrap();
        c3d.write_pose(pose).unwrap();
    }
    bvh.finish().unwrap();
    c3d.finish().unwrap();
    let gpo = from_gpo(&String::from_utf8(gpo.into_inner()).unwrap(), &layout);
    let bvh = from_bvh(&bvh.into_inner().into_inner(), &skeleton);
    let c3d = from_c3d(&c3d.into_inner().into_inner(), &joints);
    assert_eq!(
        (gpo.len(), bvh.len(), c3d.len()),
        (poses.len(), poses.len(), poses.len())
    );

    let (mut worst_mm, mut worst_deg, mut compared) = (0f32, 0f32, 0);
    for ((g, b), c) in gpo.iter().zip(&bvh).zip(&c3d) {
        for (joint, (c_pos, c_rot)) in c {
            let Some((b_pos, b_rot)) = b.get(joint) else {
                continue;
            };
            worst_mm = worst_mm.max((*b_pos - *c_pos).length());
            worst_deg = worst_deg.max(shapewrap::body::angle_between(*b_rot, *c_rot).to_degrees());
            if let Some((g_pos, g_rot)) = g.get(joint) {
                // GPO has no position for some bones (the collarbones): angles only
                if layout.items().contains(&GpoItem::Position(*joint)) {
                    worst_mm = worst_mm
                        .max((*g_pos - *c_pos).length())
                        .max((*g_pos - *b_pos).length());
                }
                let has_angles = layout.items().contains(&GpoItem::Angles(*joint));
                if has_angles {
                    worst_deg = worst_deg
                        .max(shapewrap::body::angle_between(*g_rot, *c_rot).to_degrees())
                        .max(shapewrap::body::angle_between(*g_rot, *b_rot).to_degrees());
                }
            }
            compared += 1;
        }
    }
    println!("GPO, BVH and C3D over {compared} joint samples: {worst_mm:.4} mm, {worst_deg:.5}°");
    assert!(compared > 40 * poses.len());
    assert!(worst_mm < 0.1, "{worst_mm} mm");
    assert!(worst_deg < 0.01, "{worst_deg}°");
}
