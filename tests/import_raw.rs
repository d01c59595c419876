//! `shapestudio import-raw`: the vendor's raw-data text files of two tapes (one with
//! spaces and CRLF and its times in seconds, one with commas and its times in ms), made
//! from the simulated performer's counts, into a take that checks, plays and exports.

use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyPart, Subject};
use std::path::{Path, PathBuf};
use std::process::Stdio;

mod common;
use common::{run, scratch, shapestudio, text};

const FRAMES: usize = 120;

/// The suit folder of the performer's back and right-arm tapes.
fn suit(dir: &Path, performer: &SimPerformer) -> PathBuf {
    suit_of(dir, performer, &[BodyPart::Back, BodyPart::RightArm])
}

fn suit_of(dir: &Path, performer: &SimPerformer, parts: &[BodyPart]) -> PathBuf {
    let suit = dir.join("suit");
    std::fs::create_dir_all(&suit).unwrap();
    for part in parts {
        performer.tape(*part).write_into(&suit).unwrap();
    }
    suit
}

/// A tape's frames in the vendor's layout: homing first, then a walk at 100 Hz; the
/// time column in `time_scale` units a second.
fn raw_text(
    performer: &SimPerformer,
    part: BodyPart,
    separator: &str,
    line_end: &str,
    time_scale: f64,
) -> String {
    let mut text = String::new();
    for k in 0..FRAMES {
        let counts = if k == 0 {
            performer.counts(part, Motion::Homing, 0.0)
        } else {
            performer.counts(part, Motion::Walk, k as f32 / 100.0)
        };
        let mut fields = vec![
            (k + 7).to_string(),
            format!("{:.6}", k as f64 / 100.0 * time_scale),
        ];
        fields.extend(counts.iter().map(u16::to_string));
        text.push_str(&fields.join(separator));
        text.push_str(line_end);
    }
    text
}

#[test]
fn vendor_raw_data_files_become_a_take_that_checks_plays_and_exports() {
    let dir = scratch("import-raw");
    let performer = SimPerformer::new(Subject::default(), 1);
    let suit = suit(&dir, &performer);
    let back = dir.join("back.txt");
    let arm = dir.join("arm.txt");
    std::fs::write(
        &back,
        raw_text(&performer, BodyPart::Back, " ", "\r\n", 1.0),
    )
    .unwrap();
    std::fs::write(
        &arm,
        raw_text(&performer, BodyPart::RightArm, ",", "\n", 1000.0),
    )
    .unwrap();
    let back_sensors = performer.counts(BodyPart::Back, Motion::Idle, 0.0).len();
    let arm_sensors = performer
        .counts(BodyPart::RightArm, Motion::Idle, 0.0)
        .len();
    let take = dir.join("take");
    let mut args = vec![
        "import-raw".to_string(),
        "--suit".into(),
        text(&suit),
        text(&back),
        "--out".into(),
        text(&take),
    ];
    if back_sensors == arm_sensors {
        // the same count: sensor counts cannot tell them apart
        let (ok, _, stderr) = run(&[
            "import-raw",
            "--suit",
            &text(&suit),
            &text(&back),
            "--out",
            &text(&take),
        ]);
        assert!(!ok && stderr.contains("--part PART="), "{stderr}");
        assert!(!take.exists());
        args[3] = format!("--part=back={}", text(&back));
        args.push(format!("--part=right-arm={}", text(&arm)));
    } else {
        args.push(text(&arm));
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (ok, stdout, stderr) = run(&args);
    assert!(ok, "{stdout}\n{stderr}");
    assert!(stdout.contains("time column read as seconds"), "{stdout}");
    assert!(
        stdout.contains("time column read as milliseconds"),
        "{stdout}"
    );
    assert!(
        stdout.contains("homing: each tape's first frame"),
        "{stdout}"
    );
    for name in ["take.toml", "back.rsd", "right-arm.rsd"] {
        assert!(take.join(name).is_file(), "{name}");
    }

    // `check`: every frame of each tape, intact
    let (ok, stdout, stderr) = run(&["check", &text(&take)]);
    assert!(ok, "{stdout}\n{stderr}");
    assert_eq!(
        stdout
            .matches(&format!("{FRAMES} intact records, 0 damaged"))
            .count(),
        2,
        "{stdout}"
    );
    assert!(stdout.contains(&format!("{FRAMES} frames, ")), "{stdout}");

    // `export`: one GPO sample a poll after the first frame (homing), 10 ms apart
    let gpo = dir.join("take.gpo.txt");
    let bvh = dir.join("take.bvh");
    let (ok, stdout, stderr) = run(&[
        "export",
        &text(&take),
        "--gpo",
        &text(&gpo),
        "--bvh",
        &text(&bvh),
    ]);
    assert!(ok, "{stdout}\n{stderr}");
    let stamps: Vec<f64> = std::fs::read_to_string(&gpo)
        .unwrap()
        .lines()
        .map(|l| l.split_whitespace().last().unwrap().parse().unwrap())
        .collect();
    assert_eq!(stamps.len(), FRAMES - 1, "{stdout}");
    for pair in stamps.windows(2) {
        assert!((pair[1] - pair[0] - 10.0).abs() < 1e-6, "{pair:?}");
    }
    assert!(std::fs::read_to_string(&bvh)
        .unwrap()
        .starts_with("HIERARCHY"));
    // and the joints the two tapes measure are where the performer's were from the
    // hips, sample by sample (line j is raw frame j + 1, the walk at (j + 1) / 100 s;
    // without leg tapes the solve's body stands on feet that do not walk)
    let layout = export::gpo::GpoLayout::new(&[BodyPart::RightArm, BodyPart::Back]);
    let column = |joint| {
        layout
            .items()
            .iter()
            .position(|item| *item == export::gpo::GpoItem::Position(joint))
            .unwrap()
    };
    for (j, line) in std::fs::read_to_string(&gpo).unwrap().lines().enumerate() {
        let v: Vec<f32> = line.split(' ').map(|x| x.parse().unwrap()).collect();
        let truth = performer.truth(Motion::Walk, (j + 1) as f32 / 100.0);
        let at = |joint| {
            let i = column(joint);
            glam::Vec3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2])
        };
        let hips = at(shapewrap::Joint::Hips);
        for joint in [
            shapewrap::Joint::Thoracic,
            shapewrap::Joint::RightElbow,
            shapewrap::Joint::RightWrist,
        ] {
            let want = truth.position(joint) - truth.position(shapewrap::Joint::Hips);
            let off = (at(joint) - hips - want).length();
            assert!(off < 1.5, "line {j}: {joint} {off} mm off");
        }
    }

    // `play`: to the end of the take
    let out = shapestudio()
        .args(["play", &text(&take)])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // an existing take is never overwritten
    let (ok, _, stderr) = run(&args);
    assert!(!ok && stderr.contains("never overwritten"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_file_no_tape_matches_or_with_a_bad_line_is_refused_naming_it() {
    let dir = scratch("import-raw-bad");
    let performer = SimPerformer::new(Subject::default(), 1);
    let suit = suit(&dir, &performer);
    let take = dir.join("take");
    // 8 counts: no tape of this suit has 8 sensors
    let eight = dir.join("eight.txt");
    std::fs::write(
        &eight,
        "0 0.00 1 2 3 4 5 6 7 8\r\n1 0.01 1 2 3 4 5 6 7 8\r\n",
    )
    .unwrap();
    let (ok, _, stderr) = run(&[
        "import-raw",
        "--suit",
        &text(&suit),
        &text(&eight),
        "--out",
        &text(&take),
    ]);
    assert!(!ok, "{stderr}");
    assert!(
        stderr.contains("8 sensors a frame") && stderr.contains("--part PART="),
        "{stderr}"
    );
    // and given as the back tape's: the back tape has other sensors
    let (ok, _, stderr) = run(&[
        "import-raw",
        "--suit",
        &text(&suit),
        "--part",
        &format!("back={}", text(&eight)),
        "--out",
        &text(&take),
    ]);
    assert!(
        !ok && stderr.contains("8 sensors a frame, but the back tape"),
        "{stderr}"
    );
    // a line that is not a frame: the file and line named
    let mut bad = raw_text(&performer, BodyPart::Back, " ", "\r\n", 1.0);
    bad.push_str("99 0.99 x\r\n");
    let bad_path = dir.join("bad.txt");
    std::fs::write(&bad_path, bad).unwrap();
    let (ok, _, stderr) = run(&[
        "import-raw",
        "--suit",
        &text(&suit),
        &text(&bad_path),
        "--out",
        &text(&take),
    ]);
    assert!(!ok, "{stderr}");
    assert!(
        stderr.contains(&format!("{} line {}:", bad_path.display(), FRAMES + 1)),
        "{stderr}"
    );
    assert!(!take.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn opening_the_vendors_text_as_a_take_file_points_to_import_raw() {
    let dir = scratch("import-raw-foreign");
    let performer = SimPerformer::new(Subject::default(), 1);
    // one tape in the suit: the file matched to it by its sensor count
    let suit = suit_of(&dir, &performer, &[BodyPart::Back]);
    // a take folder whose back.rsd is the vendor's text: what an old recording copied
    // into a take looks like
    let take = dir.join("take");
    std::fs::create_dir_all(&take).unwrap();
    let sim_take = dir.join("made");
    let back = dir.join("back.txt");
    std::fs::write(
        &back,
        raw_text(&performer, BodyPart::Back, " ", "\r\n", 1.0),
    )
    .unwrap();
    let (ok, stdout, stderr) = run(&[
        "import-raw",
        "--suit",
        &text(&suit),
        &text(&back),
        "--out",
        &text(&sim_take),
    ]);
    assert!(ok, "{stdout}\n{stderr}");
    assert!(stdout.contains("by sensor count"), "{stdout}");
    for entry in std::fs::read_dir(&sim_take).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, take.join(path.file_name().unwrap())).unwrap();
    }
    std::fs::copy(&back, take.join("back.rsd")).unwrap();
    let (ok, _, stderr) = run(&["check", &text(&take)]);
    assert!(!ok, "{stderr}");
    assert!(
        stderr.contains("vendor's raw-data text") && stderr.contains("shapestudio import-raw"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
