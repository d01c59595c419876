//! The avatar driven by the pose in a headless app: its joints' world positions are the
//! pose's; a retargeted character's bones point as the performer's; mirror mode.

use avatar::mannequin::Character;
use avatar::mirror::{counterpart, mirror};
use avatar::plugin::spawn_rig;
use avatar::retarget::{BoneMap, Retarget, Rig};
use avatar::space::gltf_point;
use avatar::{Avatar, AvatarBones, AvatarPlugin};
use bevy_app::App;
use bevy_ecs::prelude::*;
use bevy_transform::prelude::*;
use bevy_transform::TransformPlugin;
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyModel, BodyPose, Joint, ShapeWrapPlugin, Subject};

fn app_with(character: Character, map: BoneMap, mirrored: bool) -> (App, Entity) {
    let model = BodyModel::new(Subject::default(), 5);
    let rig = Rig::from_gltf(&character.glb(&model)).unwrap();
    let mut avatar = Avatar::new(
        Retarget::new(rig.clone(), &map, &model),
        model.subject().standing_hip_height() / 1000.0,
    );
    avatar.mirror = mirrored;
    let mut app = App::new();
    app.add_plugins((TransformPlugin, ShapeWrapPlugin, AvatarPlugin));
    let root = app.world_mut().spawn((Transform::default(), avatar)).id();
    let mut queue = bevy_ecs::world::CommandQueue::default();
    let mut commands = Commands::new(&mut queue, app.world());
    spawn_rig(&mut commands, root, &rig);
    queue.apply(app.world_mut());
    (app, root)
}

/// World positions of the avatar's bones, by name.
fn bone_positions(app: &mut App, root: Entity) -> std::collections::HashMap<String, glam::Vec3> {
    let world = app.world_mut();
    let bones = world
        .get::<AvatarBones>(root)
        .expect("bones found")
        .0
        .clone();
    let names = world
        .get::<Avatar>(root)
        .unwrap()
        .retarget
        .rig()
        .names
        .clone();
    names
        .into_iter()
        .zip(bones)
        .map(|(name, e)| (name, world.get::<GlobalTransform>(e).unwrap().translation()))
        .collect()
}

#[test]
fn the_mannequins_joints_are_where_the_pose_puts_them() {
    let (mut app, root) = app_with(Character::mannequin(), BoneMap::mannequin(), false);
    let performer = SimPerformer::new(Subject::default(), 1);
    for (k, motion) in [Motion::Walk, Motion::Squat, Motion::ArmWave]
        .into_iter()
        .enumerate()
    {
        let mut pose = performer.truth(motion, 0.37 * k as f32 + 0.2);
        pose.sequence = k as u64 + 1;
        app.insert_resource(pose.clone());
        app.update();
        let positions = bone_positions(&mut app, root);
        for joint in Joint::ALL {
            let want = gltf_point(pose.position(*joint));
            let off = (positions[joint.name()] - want).length() * 1000.0;
            assert!(off < 1.0, "{motion}: {joint} {off} mm from the pose");
        }
    }
}

#[test]
fn a_mixamo_character_follows_and_a_mirrored_one_swaps_sides() {
    let performer = SimPerformer::new(Subject::default(), 1);
    let mut pose = performer.truth(Motion::Reach, 0.6);
    pose.sequence = 1;
    let direction = |p: &std::collections::HashMap<String, glam::Vec3>, a: &str, b: &str| {
        (p[b] - p[a]).normalize()
    };
    let want = |pose: &BodyPose, a: Joint, b: Joint| {
        gltf_point(pose.position(b) - pose.position(a)).normalize()
    };
    let (mut app, root) = app_with(Character::mixamo_test(), BoneMap::mixamo(), false);
    app.insert_resource(pose.clone());
    app.update();
    let positions = bone_positions(&mut app, root);
    let forearm = direction(&positions, "mixamorig:LeftForeArm", "mixamorig:LeftHand");
    let off = forearm
        .angle_between(want(&pose, Joint::LeftElbow, Joint::LeftWrist))
        .to_degrees();
    assert!(off < 0.1, "forearm off by {off}°");

    // mirrored: the character's left arm does what the performer's right arm does,
    // reflected
    let (mut app, root) = app_with(Character::mannequin(), BoneMap::mannequin(), true);
    app.insert_resource(pose.clone());
    app.update();
    let positions = bone_positions(&mut app, root);
    let mirrored = mirror(&pose);
    for joint in Joint::ALL {
        let off =
            (positions[joint.name()] - gltf_point(mirrored.position(*joint))).length() * 1000.0;
        assert!(off < 1.0, "mirrored {joint} {off} mm off");
    }
    let right = pose.position(Joint::RightWrist);
    let left_in_mirror = mirrored.position(Joint::LeftWrist);
    assert!((left_in_mirror - glam::Vec3::new(right.x, right.y, -right.z)).length() < 1e-3);
    assert_eq!(counterpart(Joint::LeftSmallDip), Joint::RightSmallDip);
    assert_eq!(counterpart(Joint::Head), Joint::Head);
}
