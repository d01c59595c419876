//! Retargeting onto characters made by the same program with Mixamo and Unity humanoid
//! (VRM) bone names, in A-poses and at other sizes: every mapped bone points as the
//! performer's does, within 0.1°; the mannequin's joints land where the pose's are,
//! within 1 mm.

use avatar::mannequin::Character;
use avatar::retarget::{BoneMap, BoneMapError, GltfNode, Retarget, Rig, RigError};
use avatar::space::gltf_point;
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyModel, Joint, Subject};

#[test]
fn mixamo_and_vrm_characters_follow_the_pose() {
    let model = BodyModel::new(Subject::default(), 5);
    let performer = SimPerformer::new(Subject::default(), 1);
    for (character, map) in [
        (Character::mannequin(), BoneMap::mannequin()),
        (Character::mixamo_test(), BoneMap::mixamo()),
        (Character::vrm_test(), BoneMap::vrm()),
    ] {
        let rig = Rig::from_gltf(&character.glb(&model)).unwrap();
        assert_eq!(BoneMap::guess(&rig), map, "{}", character.name);
        let retarget = Retarget::new(rig, &map, &model);
        let mapped: Vec<(usize, Joint)> = retarget.mapped().collect();
        assert!(
            mapped.len() >= 50,
            "{}: {} bones mapped",
            character.name,
            mapped.len()
        );
        let mut worst = 0f32;
        for (motion, t) in [
            (Motion::Walk, 0.4),
            (Motion::ArmWave, 1.1),
            (Motion::Squat, 0.8),
            (Motion::Reach, 0.5),
        ] {
            let pose = performer.truth(motion, t);
            let world = retarget.rig().world(&retarget.local_rotations(&pose));
            for &(b, joint) in &mapped {
                for &(c, child) in mapped
                    .iter()
                    .filter(|(c, _)| retarget.rig().parents[*c] == Some(b))
                {
                    let want = gltf_point(pose.position(child) - pose.position(joint));
                    if want.length() < 1e-4 {
                        continue; // a joint at its parent's place (the spine's base at the hips)
                    }
                    let have = (world[c].0 - world[b].0).normalize();
                    let want = want.normalize();
                    let off = have.angle_between(want).to_degrees();
                    worst = worst.max(off);
                    assert!(
                        off < 0.1,
                        "{}: {joint}→{child} off by {off}° in {motion}",
                        character.name
                    );
                }
            }
            if character.name == "Mannequin" {
                let hips = world[retarget.rig().find("Hips").unwrap()].0;
                for &(b, joint) in &mapped {
                    let want = gltf_point(pose.position(joint) - pose.position(Joint::Hips));
                    let off = ((world[b].0 - hips) - want).length() * 1000.0;
                    assert!(off < 1.0, "{joint} {off} mm away");
                }
            }
        }
        println!("{}: worst bone direction {worst:.4}°", character.name);
    }
}

#[test]
fn a_bone_map_survives_a_file_and_bad_ones_are_refused() {
    let dir = std::env::temp_dir().join(format!("bone-map-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("character.toml");
    let mut map = BoneMap::mixamo();
    map.bones[0].bone = "Armature|Hips".into();
    map.save(&path).unwrap();
    assert_eq!(BoneMap::load(&path).unwrap(), map);
    std::fs::write(&path, "[[bones]]\njoint = \"Tail\"\nbone = \"x\"\n").unwrap();
    let error = BoneMap::load(&path).unwrap_err();
    assert!(
        matches!(&error, BoneMapError::UnknownJoint { path: p, joint } if *p == path && joint == "Tail"),
        "{error:?}"
    );
    std::fs::write(&path, "not toml [").unwrap();
    let error = BoneMap::load(&path).unwrap_err();
    assert!(
        matches!(&error, BoneMapError::Parse { path: p, .. } if *p == path),
        "{error:?}"
    );
    let missing = dir.join("missing.toml");
    let error = BoneMap::load(&missing).unwrap_err();
    assert!(
        matches!(&error, BoneMapError::Read { path: p, error } if *p == missing && error.kind() == std::io::ErrorKind::NotFound),
        "{error:?}"
    );
    let error = map
        .save(&dir.join("no-such-dir").join("x.toml"))
        .unwrap_err();
    assert!(matches!(error, BoneMapError::Write { .. }), "{error:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The messages the studio shows, word for word (the other tests match variants).
#[test]
fn refusals_read_as_the_studio_shows_them() {
    let unknown = BoneMapError::UnknownJoint {
        path: "maps/character.toml".into(),
        joint: "Tail".into(),
    };
    assert_eq!(
        unknown.to_string(),
        "maps/character.toml: `Tail` is not a joint"
    );
    let read = BoneMapError::Read {
        path: "maps/character.toml".into(),
        error: std::io::Error::other("gone"),
    };
    assert_eq!(read.to_string(), "maps/character.toml: gone");
    let node = |index, name: Option<&str>| GltfNode {
        index,
        name: name.map(str::to_string),
    };
    let two = RigError::TwoParents {
        node: node(2, Some("Hips")),
        first: node(0, None),
        second: node(1, Some("Armature")),
    };
    assert_eq!(
        two.to_string(),
        "node 2 (`Hips`) has two parents, node 0 and node 1 (`Armature`): glTF nodes must \
         form trees"
    );
    let cycle = rig_of(gltf_with(&[&[], &[1]], &[0, 1])).unwrap_err();
    assert_eq!(
        cycle.to_string(),
        "the glTF nodes' children form a cycle through node 1 (`n1`): nodes must form trees"
    );
    assert_eq!(RigError::NoSkin.to_string(), "the file has no skin");
    // the inner error is in the message, so it is no `source()` too (said once by anyhow)
    assert!(std::error::Error::source(&read).is_none());
    // what the studio's `?` into `anyhow::Error` needs
    fn app_error<E: std::error::Error + Send + Sync + 'static>() {}
    app_error::<BoneMapError>();
    app_error::<RigError>();
}

/// A hand-made glTF (JSON) with these nodes' children and one skin over `joints`.
fn gltf_with(children: &[&[usize]], joints: &[usize]) -> Vec<u8> {
    let nodes: Vec<String> = children
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let list: Vec<String> = c.iter().map(|k| k.to_string()).collect();
            format!(r#"{{"name":"n{i}","children":[{}]}}"#, list.join(","))
        })
        .collect();
    let joints: Vec<String> = joints.iter().map(|k| k.to_string()).collect();
    format!(
        r#"{{"asset":{{"version":"2.0"}},"nodes":[{}],"skins":[{{"joints":[{}]}}]}}"#,
        nodes.join(","),
        joints.join(",")
    )
    .into_bytes()
}

/// `Rig::from_gltf` on another thread, so that a hang fails the test instead of
/// stalling it (the deadline is only a hang detector; parsing takes microseconds).
fn rig_of(bytes: Vec<u8>) -> Result<Rig, RigError> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(Rig::from_gltf(&bytes));
    });
    match rx.recv_timeout(std::time::Duration::from_secs(20)) {
        Ok(rig) => rig,
        Err(std::sync::mpsc::RecvTimeoutError::Timeout) => panic!("Rig::from_gltf hangs"),
        Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => panic!("Rig::from_gltf panicked"),
    }
}

#[test]
fn a_rig_whose_nodes_form_a_cycle_is_refused() {
    // joints 1 → 2 → 3 → 1 below a root 0 (the depth loop)
    let error = rig_of(gltf_with(&[&[], &[2], &[3], &[1]], &[0, 1, 2, 3])).unwrap_err();
    assert!(matches!(error, RigError::Cycle { .. }), "{error:?}");
    // the root joint 0 under armature nodes 1 ⇄ 2 (the loop above the root)
    let error = rig_of(gltf_with(&[&[], &[0, 2], &[1]], &[0])).unwrap_err();
    assert!(matches!(error, RigError::Cycle { .. }), "{error:?}");
    // a node that is its own child
    let error = rig_of(gltf_with(&[&[], &[1]], &[0, 1])).unwrap_err();
    assert!(
        matches!(&error, RigError::Cycle { node } if node.index == 1 && node.name.as_deref() == Some("n1")),
        "{error:?}"
    );
    // the same tree without the cycle is a rig
    let rig = rig_of(gltf_with(&[&[1], &[2], &[3], &[]], &[0, 1, 2, 3])).unwrap();
    assert_eq!(rig.parents, vec![None, Some(0), Some(1), Some(2)]);
    assert_eq!(rig.parents_first(), &[0, 1, 2, 3]);
}

#[test]
fn a_rig_with_a_node_of_two_parents_or_a_child_out_of_range_is_refused() {
    // node 2 is a child of both 0 and 1
    let error = rig_of(gltf_with(&[&[2], &[2], &[]], &[0, 1, 2])).unwrap_err();
    assert!(
        matches!(&error, RigError::TwoParents { node, first, second }
            if (node.index, first.index, second.index) == (2, 0, 1)),
        "{error:?}"
    );
    // node 0 listing node 2 twice is also two parents for it
    let error = rig_of(gltf_with(&[&[2, 2], &[], &[]], &[0, 2])).unwrap_err();
    assert!(
        matches!(&error, RigError::TwoParents { node, first, second }
            if (node.index, first.index, second.index) == (2, 0, 0)),
        "{error:?}"
    );
    // indices out of range the `gltf` crate's validation refuses, naming where they are
    let invalid_at = |error: &RigError, at: &str| match error {
        RigError::Gltf(gltf::Error::Validation(errors)) => {
            errors.iter().any(|(path, _)| path.as_str() == at)
        }
        _ => false,
    };
    let error = rig_of(gltf_with(&[&[1], &[7]], &[0, 1])).unwrap_err();
    assert!(invalid_at(&error, "nodes[1].children[0]"), "{error:?}");
    let error = rig_of(gltf_with(&[&[1], &[]], &[0, 5])).unwrap_err();
    assert!(invalid_at(&error, "skins[0].joints[1]"), "{error:?}");
}
