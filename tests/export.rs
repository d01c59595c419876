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
                    let a = from_roll_pitch_yaw(v).angle_between(truth.rotation(*j));
                    worst_deg = worst_deg.max(a.to_degrees());
                }
            }
        }
    }
    // quantised counts, homing from counts: the closed loop's figures
    assert!(worst_mm < 1.0, "{worst_mm} mm");
    assert!(worst_deg < 0.1, "{worst_deg}°");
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
    assert!(!ok && said.contains("nothing to write"), "{said}");
    let (ok, said) = shapestudio(&["export", "--sim", "moonwalk", "--gpo", "a.txt"]);
    assert!(!ok && said.contains("`moonwalk` is not a motion"), "{said}");
    let (ok, said) = shapestudio(&["export", "--sim", "walk", "--rate", "0", "--gpo", "a.txt"]);
    assert!(!ok && said.contains("not a sample rate"), "{said}");
}
