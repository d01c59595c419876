//! Retargeting onto characters made by the same program with Mixamo and Unity humanoid
//! (VRM) bone names, in A-poses and at other sizes: every mapped bone points as the
//! performer's does, within 0.1°; the mannequin's joints land where the pose's are,
//! within 1 mm.

use avatar::mannequin::{gltf_point, Character};
use avatar::retarget::{BoneMap, Retarget, Rig};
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
    assert!(error.contains("`Tail` is not a joint"), "{error}");
    std::fs::write(&path, "not toml [").unwrap();
    assert!(BoneMap::load(&path).unwrap_err().contains("character.toml"));
    let _ = std::fs::remove_dir_all(&dir);
}
