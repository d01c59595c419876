//! VMC output decoded with the OSC crate: bone names, Unity's frame, values against the
//! pose, bundles within 1,500 bytes; and over real UDP through the plugin.

use bevy_app::App;
use glam::{Quat, Vec3};
use rosc::{OscPacket, OscType};
use shapewrap::body::angle_between;
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyModel, BodyPose, Joint, ShapeWrapPlugin, Subject};
use std::collections::HashMap;
use std::net::UdpSocket;
use std::time::Duration;
use stream::vmc::{unity_point, unity_rotation, VmcSkeleton, BONES, MAX_BUNDLE};
use stream::{StreamPlugin, VmcOutput};

/// Every message of the bundles: address → (name, floats) or other arguments.
fn decode(bundles: &[Vec<u8>]) -> Vec<(String, Vec<OscType>)> {
    let mut messages = Vec::new();
    for bytes in bundles {
        assert!(
            bytes.len() <= MAX_BUNDLE,
            "a bundle of {} bytes",
            bytes.len()
        );
        let (_, packet) = rosc::decoder::decode_udp(bytes).expect("rosc decodes it");
        let OscPacket::Bundle(bundle) = packet else {
            panic!("not a bundle")
        };
        for element in bundle.content {
            let OscPacket::Message(message) = element else {
                panic!("a nested bundle")
            };
            messages.push((message.addr, message.args));
        }
    }
    messages
}

/// `/VMC/Ext/Bone/Pos` by bone name: position and rotation.
fn bones(messages: &[(String, Vec<OscType>)]) -> HashMap<String, (Vec3, Quat)> {
    messages
        .iter()
        .filter(|(address, _)| address == "/VMC/Ext/Bone/Pos")
        .map(|(_, args)| {
            let OscType::String(name) = &args[0] else {
                panic!("no bone name")
            };
            let f: Vec<f32> = args[1..]
                .iter()
                .map(|a| match a {
                    OscType::Float(v) => *v,
                    other => panic!("{other:?}"),
                })
                .collect();
            (
                name.clone(),
                (
                    Vec3::new(f[0], f[1], f[2]),
                    Quat::from_xyzw(f[3], f[4], f[5], f[6]),
                ),
            )
        })
        .collect()
}

#[test]
fn bundles_carry_every_bone_in_unitys_frame() {
    let model = BodyModel::new(Subject::default(), 5);
    let skeleton = VmcSkeleton::new(&model);
    let performer = SimPerformer::new(Subject::default(), 1);
    let pose = performer.truth(Motion::Walk, 0.73);
    let messages = decode(&skeleton.bundles(&pose, 1.5));
    let addresses: Vec<&str> = messages.iter().map(|(a, _)| a.as_str()).collect();
    assert_eq!(
        &addresses[..3],
        ["/VMC/Ext/OK", "/VMC/Ext/T", "/VMC/Ext/Root/Pos"]
    );
    assert_eq!(messages[0].1, vec![OscType::Int(1)]);
    assert_eq!(messages[1].1, vec![OscType::Float(1.5)]);
    let bones = bones(&messages);
    assert_eq!(bones.len(), BONES.len());
    for name in [
        "Hips",
        "Chest",
        "LeftUpperArm",
        "RightLowerLeg",
        "LeftLittleDistal",
        "RightThumbProximal",
    ] {
        assert!(bones.contains_key(name), "{name}");
    }

    // the hips: world position in metres, X right, Y up, Z forward
    let (hips, _) = bones["Hips"];
    let ours = pose.position(Joint::Hips);
    assert!((hips - Vec3::new(ours.z, ours.y, ours.x) / 1000.0).length() < 1e-6);
    assert!(hips.y > 0.8 && hips.y < 1.1, "{hips}");

    // chaining the local rotations gives each bone's turn from the T-pose
    let rest = shapewrap::conventions::t_pose(&model);
    for (bone, (joint, name)) in BONES.iter().enumerate() {
        let mut world = Quat::IDENTITY;
        let mut chain = vec![bone];
        while let Some(parent) = skeleton.parent(*chain.last().unwrap()) {
            chain.push(parent);
        }
        for b in chain.iter().rev() {
            world *= bones[BONES[*b].1].1;
        }
        let i = joint.index();
        let expected = unity_rotation(pose.rotations[i] * rest[i].inverse());
        let error = angle_between(world, expected).to_degrees();
        assert!(error < 0.01, "{name}: off by {error}°");
    }

    // the left forearm points along Unity's −X (the performer's left) in the T-pose
    let t_pose = BodyPose {
        rotations: rest,
        ..pose.clone()
    };
    let still = bones_of(&skeleton, &t_pose);
    for (name, (_, rotation)) in &still {
        if name != "Hips" {
            assert!(
                angle_between(*rotation, Quat::IDENTITY).to_degrees() < 0.01,
                "{name}"
            );
        }
    }
    let (forearm, _) = still["LeftLowerArm"];
    assert!(forearm.x < -0.2 && forearm.y.abs() < 1e-4, "{forearm}");
    let (shin, _) = still["LeftLowerLeg"];
    assert!(shin.y < -0.3, "{shin}");
    assert!(unity_point(Vec3::new(1000.0, 0.0, 0.0)).z == 1.0);
}

fn bones_of(skeleton: &VmcSkeleton, pose: &BodyPose) -> HashMap<String, (Vec3, Quat)> {
    bones(&decode(&skeleton.bundles(pose, 0.0)))
}

#[test]
fn the_plugin_sends_bundles_over_udp() {
    let receiver = UdpSocket::bind("127.0.0.1:0").unwrap();
    receiver
        .set_read_timeout(Some(Duration::from_millis(500)))
        .unwrap();
    let model = BodyModel::new(Subject::default(), 5);
    let mut app = App::new();
    app.add_plugins((ShapeWrapPlugin, StreamPlugin))
        .insert_resource(VmcOutput::new(receiver.local_addr().unwrap(), 60.0, &model).unwrap());
    let performer = SimPerformer::new(Subject::default(), 1);
    let mut pose = performer.truth(Motion::ArmWave, 0.4);
    pose.sequence = 1;
    app.insert_resource(pose.clone());
    app.update();
    let mut buffer = [0u8; 2048];
    let mut bundles = Vec::new();
    while let Ok((len, _)) = receiver.recv_from(&mut buffer) {
        bundles.push(buffer[..len].to_vec());
        if bones(&decode(&bundles)).len() == BONES.len() {
            break;
        }
    }
    let received = bones(&decode(&bundles));
    let expected = bones_of(&VmcSkeleton::new(&model), &pose);
    assert_eq!(received.len(), BONES.len());
    for (name, (p, q)) in &expected {
        let (rp, rq) = received[name];
        assert!(
            (rp - *p).length() < 1e-6 && angle_between(rq, *q) < 1e-5,
            "{name}"
        );
    }
    assert!(app.world().resource::<VmcOutput>().bundles_sent as usize >= bundles.len());
}
