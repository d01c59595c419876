//! What sits on a driven character's joints (the studio's pick spheres, its tapes): where
//! the joint is drawn in the same frame, mirror mode included.

use avatar::mannequin::{tape_lines, Character};
use avatar::mirror::mirror;
use avatar::plugin::{spawn_rig, OnJoint};
use avatar::retarget::{BoneMap, Retarget, Rig};
use avatar::space::gltf_point;
use avatar::{Avatar, AvatarBones, AvatarPlugin};
use bevy_app::App;
use bevy_ecs::prelude::*;
use bevy_transform::prelude::*;
use bevy_transform::TransformPlugin;
use glam::Vec3;
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyPose, Joint, Subject};

/// The mannequin driven by the pose, and a follower on each of its joints.
fn app(mirrored: bool) -> (App, Entity, Vec<(Joint, Entity)>) {
    let model = shapewrap::BodyModel::new(Subject::default(), 5);
    let rig = Rig::from_gltf(&Character::mannequin().glb(&model)).unwrap();
    let mut avatar = Avatar::new(
        Retarget::new(rig.clone(), &BoneMap::mannequin(), &model),
        model.subject().standing_hip_height() / 1000.0,
    );
    avatar.mirror = mirrored;
    let mut app = App::new();
    app.add_plugins((TransformPlugin, AvatarPlugin))
        .insert_resource(BodyPose::homing(&model));
    // off to the side, as the mannequin stands beside a user's character
    let root = app
        .world_mut()
        .spawn((Transform::from_xyz(-0.7, 0.0, 0.0), avatar))
        .id();
    let mut queue = bevy_ecs::world::CommandQueue::default();
    let mut commands = Commands::new(&mut queue, app.world());
    spawn_rig(&mut commands, root, &rig);
    queue.apply(app.world_mut());
    let followers = Joint::ALL
        .iter()
        .map(|joint| {
            let on = OnJoint {
                avatar: root,
                joint: *joint,
            };
            let entity = app
                .world_mut()
                .spawn((on, Transform::from_xyz(0.0, -10.0, 0.0)))
                .id();
            (*joint, entity)
        })
        .collect();
    (app, root, followers)
}

fn world_position(app: &App, entity: Entity) -> Vec3 {
    app.world()
        .get::<GlobalTransform>(entity)
        .unwrap()
        .translation()
}

/// The world position of the character's bone named `name`, as it is drawn.
fn bone(app: &App, root: Entity, name: &str) -> Vec3 {
    let world = app.world();
    let avatar = world.get::<Avatar>(root).unwrap();
    let index = avatar
        .retarget
        .rig()
        .names
        .iter()
        .position(|n| n == name)
        .unwrap();
    let entity = world.get::<AvatarBones>(root).expect("bones found").0[index];
    world_position(app, entity)
}

#[test]
fn a_follower_sits_on_its_joint_as_drawn_in_the_same_update() {
    let (mut app, root, followers) = app(false);
    let performer = SimPerformer::new(Subject::default(), 1);
    // a squat moves the head and hands most: each update a pose far from the last
    for (k, t) in [0.3f32, 1.1, 1.9, 2.6].into_iter().enumerate() {
        let mut pose = performer.truth(Motion::Squat, t);
        pose.sequence = k as u64 + 1;
        app.insert_resource(pose.clone());
        app.update();
        let at = Vec3::new(-0.7, 0.0, 0.0);
        for (joint, entity) in &followers {
            let follower = world_position(&app, *entity);
            let drawn = bone(&app, root, joint.name());
            let off = (follower - drawn).length() * 1000.0;
            assert!(off < 1.0, "t {t}: {joint} {off:.0} mm from its bone");
            let want = at + gltf_point(pose.position(*joint));
            let off = (follower - want).length() * 1000.0;
            assert!(off < 1.0, "t {t}: {joint} {off:.0} mm from the pose");
        }
    }
}

#[test]
fn in_mirror_mode_a_follower_sits_where_its_joint_is_shown() {
    let (mut app, _, followers) = app(true);
    let performer = SimPerformer::new(Subject::default(), 1);
    let mut pose = performer.truth(Motion::ArmWave, 0.5);
    pose.sequence = 1;
    let (left, right) = (
        pose.position(Joint::LeftWrist),
        pose.position(Joint::RightWrist),
    );
    assert!(
        (left.y - right.y).abs() > 100.0,
        "one hand raised, the other lowered: {left} {right}"
    );
    app.insert_resource(pose.clone());
    app.update();
    for (joint, entity) in &followers {
        // the performer's joint, seen in the mirror: reflected through their own plane
        let p = pose.position(*joint);
        let want = Vec3::new(-0.7, 0.0, 0.0) + gltf_point(Vec3::new(p.x, p.y, -p.z));
        let follower = world_position(&app, *entity);
        let off = (follower - want).length() * 1000.0;
        assert!(
            off < 1.0,
            "mirrored {joint} {off:.0} mm from where it is shown"
        );
        // what the Joint window reads for it (the performer's joint) is what is there
        assert!((follower.y * 1000.0 - p.y).abs() < 1.0, "{joint}");
    }
}

#[test]
fn mirrored_tapes_keep_their_place_on_the_mirrored_body() {
    let performer = SimPerformer::new(Subject::default(), 1);
    let model = performer.model().clone();
    let mut solved = BodyPose::homing(&model);
    // the tapes' shapes as the solve leaves them, from the simulator's counts
    let counts = performer.all_counts(Motion::ArmWave, 0.0);
    let homing = performer.all_counts(Motion::Homing, 0.0);
    let angles = |counts: &[Vec<u16>]| -> Vec<Option<Vec<_>>> {
        shapewrap::BodyPart::ALL
            .iter()
            .zip(counts)
            .map(|(part, c)| performer.calibration(*part).angles(c).ok())
            .collect()
    };
    let mut model = model;
    let homing = angles(&homing);
    model.capture_homing(&std::array::from_fn(|i| homing[i].as_deref()));
    let now = angles(&counts);
    model.solve(&std::array::from_fn(|i| now[i].as_deref()), &mut solved);
    let plain = tape_lines(&solved, false);
    let mirrored = tape_lines(&solved, true);
    let mut parts: Vec<_> = plain.iter().map(|(part, _)| *part).collect();
    parts.dedup();
    assert_eq!(parts.len(), 8, "every tape is drawn");
    assert_eq!(
        mirrored.len(),
        plain.len(),
        "mirrored, every tape is drawn too"
    );
    let shown = mirror(&solved);
    for ((part, a), (mirrored_part, b)) in plain.iter().zip(&mirrored) {
        assert_eq!(part, mirrored_part);
        assert_eq!(a.len(), b.len());
        // each point as far from every joint of the body drawn as before
        for (p, q) in a.iter().zip(b) {
            for joint in Joint::ALL {
                let before = (*p - gltf_point(solved.position(*joint))).length();
                let other = avatar::mirror::counterpart(*joint);
                let after = (*q - gltf_point(shown.position(other))).length();
                assert!((before - after).abs() < 1e-4, "{part:?} {joint}");
            }
        }
    }
}
