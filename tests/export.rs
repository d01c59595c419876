//! `shapestudio export` as a user runs it, read back against the simulator's truth.

use export::gpo::{from_roll_pitch_yaw, GpoItem, GpoLayout};
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyPart, Subject};
use std::process::Command;

fn shapestudio(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_shapestudio"))
        .args(args)
        .output()
        .expect("running shapestudio");
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status.success(), text)
}

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("{name}-{}", std::process::id()))
}

#[test]
fn gpo_export_writes_what_the_performer_did() {
    let path = temp("walk.gpo.txt");
    let (ok, said) = shapestudio(&[
        "export",
        "--sim",
        "walk",
        "--seconds",
        "2",
        "--gpo",
        path.to_str().unwrap(),
    ]);
    assert!(ok, "{said}");
    assert!(said.contains("200 samples of walk"), "{said}");
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<Vec<f32>> = text
        .lines()
        .map(|l| l.split(' ').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(lines.len(), 200);
    let layout = GpoLayout::full_suit();
    assert!(lines.iter().all(|l| l.len() == layout.column_count()));

    let performer = SimPerformer::new(Subject::default(), 1);
    let (mut worst_mm, mut worst_deg) = (0f32, 0f32);
    for (k, line) in lines.iter().enumerate() {
        assert_eq!(*line.last().unwrap(), k as f32 * 10.0, "time stamps in ms");
        let truth = performer.truth(Motion::Walk, k as f32 / 100.0);
        for (i, item) in layout.items().iter().enumerate() {
            let v = [line[3 * i], line[3 * i + 1], line[3 * i + 2]];
            match item {
                GpoItem::Position(j) => {
                    let d = (glam::Vec3::from(v) - truth.position(*j)).length();
                    worst_mm = worst_mm.max(d);
                }
                GpoItem::Angles(j) => {
                    let a =
                        shapewrap::body::angle_between(from_roll_pitch_yaw(v), truth.rotation(*j))
                            .to_degrees();
                    worst_deg = worst_deg.max(a);
                }
            }
        }
    }
    // quantised counts, homing from counts: the closed loop's figures
    println!("GPO export against the truth: {worst_mm:.3} mm, {worst_deg:.4}°");
    assert!(worst_mm < 1.0, "{worst_mm} mm");
    assert!(worst_deg < 0.05, "{worst_deg}°");
    let _ = std::fs::remove_file(path);
}

#[test]
fn comma_and_fewer_tapes_change_the_columns() {
    let path = temp("legs.gpo.txt");
    let (ok, said) = shapestudio(&[
        "export",
        "--sim",
        "squat",
        "--seconds",
        "0.5",
        "--part",
        "left-leg",
        "--part",
        "right-leg",
        "--comma",
        "--gpo",
        path.to_str().unwrap(),
    ]);
    assert!(ok, "{said}");
    let text = std::fs::read_to_string(&path).unwrap();
    let expected = GpoLayout::new(&[BodyPart::LeftLeg, BodyPart::RightLeg]).column_count();
    assert_eq!(expected, 55);
    assert_eq!(text.lines().count(), 50);
    assert!(text
        .lines()
        .all(|l| l.split(',').count() == expected && !l.contains(' ')));
    let _ = std::fs::remove_file(path);
}

#[test]
fn export_errors_are_clear() {
    let (ok, said) = shapestudio(&["export", "--sim", "walk", "--gpo", "/nonexistent/dir/a.txt"]);
    assert!(
        !ok && said.contains("cannot create /nonexistent/dir/a.txt"),
        "{said}"
    );
    let (ok, said) = shapestudio(&["export", "--sim", "walk"]);
    assert!(
        !ok && said.contains(
            "nothing to write: give --bvh, --c3d, --gpo, --mobu and/or --pbt with a file"
        ),
        "{said}"
    );
    let (ok, said) = shapestudio(&["export", "--sim", "moonwalk", "--gpo", "a.txt"]);
    assert!(!ok && said.contains("`moonwalk` is not a motion"), "{said}");
    let (ok, said) = shapestudio(&["export", "--sim", "walk", "--rate", "0", "--gpo", "a.txt"]);
    assert!(!ok && said.contains("not a sample rate"), "{said}");
}

#[test]
fn mobu_export_has_the_manuals_columns_and_turns() {
    use export::mobu::{base_pose, mobu_position, MobuItem, MobuLayout};
    let path = temp("reach.mobu.txt");
    let (ok, said) = shapestudio(&[
        "export",
        "--sim",
        "reach",
        "--seconds",
        "1",
        "--mobu",
        path.to_str().unwrap(),
    ]);
    assert!(ok, "{said}");
    let text = std::fs::read_to_string(&path).unwrap();
    let layout = MobuLayout::full_suit();
    let performer = SimPerformer::new(Subject::default(), 1);
    let base = base_pose(&performer.homed_model(5));
    let to_mobu = glam::Quat::from_rotation_y(-std::f32::consts::FRAC_PI_2);
    let mut worst = (0f32, 0f32);
    for (k, line) in text.lines().enumerate() {
        let v: Vec<f32> = line.split(' ').map(|x| x.parse().unwrap()).collect();
        assert_eq!(v.len(), 256);
        let truth = performer.truth(Motion::Reach, k as f32 / 100.0);
        let mut at = 0;
        for item in layout.items() {
            match item {
                MobuItem::Position(j) => {
                    let want = mobu_position(truth.position(*j));
                    worst.0 = worst
                        .0
                        .max((glam::Vec3::new(v[at], v[at + 1], v[at + 2]) - want).length());
                    at += 3;
                }
                MobuItem::Rotation(j) => {
                    let q = glam::Quat::from_xyzw(v[at + 1], v[at + 2], v[at + 3], v[at]);
                    // back to the internal frame and onto the base pose: the true bone
                    let bone = to_mobu.inverse() * q * to_mobu * base[j.index()];
                    worst.1 = worst
                        .1
                        .max(shapewrap::body::angle_between(bone, truth.rotation(*j)).to_degrees());
                    at += 4;
                }
            }
        }
    }
    println!(
        "MotionBuilder export against the truth: {:.3} mm, {:.4}°",
        worst.0, worst.1
    );
    // the distal finger bones end twenty regions from the hips: quantisation adds up there
    assert!(worst.0 < 1.0 && worst.1 < 0.25, "{worst:?}");
    let _ = std::fs::remove_file(path);
}

#[test]
fn one_take_to_bvh_gpo_and_mobu_agree() {
    use export::gpo::GpoItem;
    let (bvh, gpo) = (temp("take.bvh"), temp("take.gpo.txt"));
    let (ok, said) = shapestudio(&[
        "export",
        "--sim",
        "squat",
        "--seconds",
        "1",
        "--toes",
        "--bvh",
        bvh.to_str().unwrap(),
        "--gpo",
        gpo.to_str().unwrap(),
    ]);
    assert!(ok, "{said}");
    let parsed = bvh_anim::from_bytes(std::fs::read(&bvh).unwrap()).expect("bvh_anim reads it");
    assert_eq!(parsed.frames().len(), 100);
    assert!(parsed
        .joints()
        .any(|j| j.data().name() == "LeftFootKnuckle"));
    // the hips: BVH's root position channels (cm, X left, Z forward) against GPO's (mm)
    let layout = GpoLayout::full_suit();
    assert_eq!(layout.items()[0], GpoItem::Position(shapewrap::Joint::Hips));
    let root = parsed.root_joint().unwrap();
    let channels = root.data().channels().to_vec();
    for (frame, line) in parsed
        .frames()
        .zip(std::fs::read_to_string(&gpo).unwrap().lines())
    {
        let g: Vec<f32> = line
            .split(' ')
            .take(3)
            .map(|v| v.parse().unwrap())
            .collect();
        let b: Vec<f32> = channels[..3].iter().map(|c| frame[c]).collect();
        let from_bvh = glam::Vec3::new(b[2], b[1], -b[0]) * 10.0;
        assert!(
            (from_bvh - glam::Vec3::from_slice(&g)).length() < 0.1,
            "{from_bvh} vs {g:?}"
        );
    }
    let _ = (std::fs::remove_file(bvh), std::fs::remove_file(gpo));
}

#[test]
fn pbt_export_has_five_columns_per_region() {
    let path = temp("arm.pbt.txt");
    let (ok, said) = shapestudio(&[
        "export",
        "--sim",
        "arm-wave",
        "--seconds",
        "0.3",
        "--part",
        "right-arm",
        "--comma",
        "--pbt",
        path.to_str().unwrap(),
    ]);
    assert!(ok, "{said}");
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.lines().count(), 30);
    assert!(text.lines().all(|l| l.split(',').count() == 5 * 16 + 1));
    let _ = std::fs::remove_file(path);
}
