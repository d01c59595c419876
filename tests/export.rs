//! `shapestudio export` as a user runs it, read back against the simulator's truth.

use export::gpo::{GpoItem, GpoLayout};
use shapewrap::conventions::from_roll_pitch_yaw;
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
    // quantised counts, homing from counts: the closed loop's figures; the vendor's maths
    // is steeper than linear in places (up to 4 times at the knee of the zero-crossing
    // edges and the tail-off of tiny bends, 1.4 times between the high-bend thresholds),
    // so one count turns a joint more there than with a linear calibration
    println!("GPO export against the truth: {worst_mm:.3} mm, {worst_deg:.4}°");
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
    assert!(
        !ok && said.contains(
            "nothing to write: give --bvh, --c3d, --gpo, --mobu and/or --pbt with a file"
        ),
        "{said}"
    );
    let (ok, said) = shapestudio(&["export", "--sim", "moonwalk", "--gpo", "a.txt"]);
    assert!(!ok && said.contains("`moonwalk` is not a motion"), "{said}");
    let (ok, said) = shapestudio(&["export", "--sim", "walk", "--rate", "0", "--gpo", "a.txt"]);
    // (refused by the parser, item 11 of issue 12)
    assert!(
        !ok && said.contains("--rate") && said.contains("0 is out of range"),
        "{said}"
    );
}

#[test]
fn what_export_cannot_do_is_a_usage_error() {
    // refused by the parser (issue 13): clap's usage error (2), nothing written
    for (args, said) in [
        (
            &["export", "--sim", "flat", "--gpo", "a.txt"][..],
            "invalid value 'flat' for '--sim <SIM>': `flat` is the tapes lying on a table, not a performance to export",
        ),
        // a flag of the other source is refused, not ignored
        (
            &["export", "--sim", "walk", "--until", "2", "--gpo", "a.txt"],
            "the argument '--sim <SIM>' cannot be used with '--until <SECONDS>'",
        ),
        (
            &["export", "take", "--seconds", "2", "--gpo", "a.txt"],
            "the argument '[TAKE]' cannot be used with '--seconds <SECONDS>'",
        ),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_shapestudio"))
            .args(args)
            .output()
            .expect("running shapestudio");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(said), "{args:?}: {stderr}");
    }
    assert!(!std::path::Path::new("a.txt").exists());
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
    let base = base_pose(&performer.homed_model());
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
    // the simulated arm tape: 24 regions, the first its lead before the clamp
    assert!(text.lines().all(|l| l.split(',').count() == 5 * 23 + 1));
    let _ = std::fs::remove_file(path);
}

/// The numbers of one text line, split on `delimiter`.
fn numbers(line: &str, delimiter: char) -> Vec<f64> {
    line.split(delimiter)
        .map(|v| v.parse().unwrap_or_else(|_| panic!("`{v}` in {line}")))
        .collect()
}

#[test]
fn comma_delimited_is_for_gpo_and_pbt_and_motionbuilder_stays_spaced() {
    let (gpo, mobu, pbt) = (temp("c.gpo.txt"), temp("c.mobu.txt"), temp("c.pbt.txt"));
    let (ok, said) = shapestudio(&[
        "export",
        "--sim",
        "walk",
        "--seconds",
        "0.2",
        "--comma",
        "--gpo",
        gpo.to_str().unwrap(),
        "--mobu",
        mobu.to_str().unwrap(),
        "--pbt",
        pbt.to_str().unwrap(),
    ]);
    assert!(ok, "{said}");
    let read = |path: &std::path::Path| std::fs::read_to_string(path).unwrap();
    let gpo_columns = GpoLayout::full_suit().column_count();
    // the simulated suit's tapes, as the export fitted them
    let performer = shapewrap::sim::SimPerformer::new(Subject::default(), 1);
    let pbt_columns = export::PbtLayout::new(performer.model(), &BodyPart::ALL).column_count();
    for line in read(&gpo).lines() {
        assert!(!line.contains(' '));
        assert_eq!(numbers(line, ',').len(), gpo_columns);
    }
    for line in read(&pbt).lines() {
        assert!(!line.contains(' '));
        assert_eq!(numbers(line, ',').len(), pbt_columns);
    }
    let mobu_text = read(&mobu);
    assert_eq!(mobu_text.lines().count(), 20);
    for line in mobu_text.lines() {
        assert!(!line.contains(','), "{line}");
        assert_eq!(numbers(line, ' ').len(), 256);
    }
    for path in [gpo, mobu, pbt] {
        let _ = std::fs::remove_file(path);
    }
}

#[test]
fn a_partial_suit_still_writes_all_256_motionbuilder_columns() {
    use export::mobu::{MobuItem, MobuLayout};
    use shapewrap::Joint;
    let path = temp("legs.mobu.txt");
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
        "--part",
        "back",
        "--mobu",
        path.to_str().unwrap(),
    ]);
    assert!(ok, "{said}");
    let layout = MobuLayout::full_suit();
    let column = |item: MobuItem| {
        let i = layout.items().iter().position(|x| *x == item).unwrap();
        layout.items()[..i]
            .iter()
            .map(|x| match x {
                MobuItem::Position(_) => 3,
                MobuItem::Rotation(_) => 4,
            })
            .sum::<usize>()
    };
    let subject = Subject::default();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.lines().count(), 50);
    let mut knee_turns = 0.0f64;
    for line in text.lines() {
        let v = numbers(line, ' ');
        assert_eq!(v.len(), 256, "fixed columns for the plug-ins");
        // the arms, the head and the gloves are not there: the base pose
        for joint in [
            Joint::LeftCollar,
            Joint::LeftShoulder,
            Joint::LeftElbow,
            Joint::RightWrist,
            Joint::RightKnuckle,
            Joint::Head,
            Joint::LeftIndexPip,
            Joint::RightThumbIp,
        ] {
            let at = column(MobuItem::Rotation(joint));
            assert_eq!(&v[at..at + 4], &[1.0, 0.0, 0.0, 0.0], "{joint}");
        }
        // arms hanging at the sides: each wrist straight below its shoulder
        for (shoulder, wrist) in [
            (Joint::LeftShoulder, Joint::LeftWrist),
            (Joint::RightShoulder, Joint::RightWrist),
        ] {
            let (s, w) = (
                column(MobuItem::Position(shoulder)),
                column(MobuItem::Position(wrist)),
            );
            let reach = (subject.upper_arm + subject.forearm) as f64;
            assert!((v[s] - v[w]).abs() < 0.002 && (v[s + 2] - v[w + 2]).abs() < 0.002);
            assert!((v[s + 1] - v[w + 1] - reach).abs() < 0.003, "{line}");
        }
        // the legs are measured: the squat bends the knees
        let knee = column(MobuItem::Rotation(Joint::LeftKnee));
        knee_turns = knee_turns.max(2.0 * v[knee].min(1.0).acos().to_degrees());
    }
    assert!(knee_turns > 5.0, "the knees turned {knee_turns}°");
    let _ = std::fs::remove_file(path);
}

#[test]
fn c3d_points_of_tapes_not_in_the_suit_are_invalid() {
    use shapewrap::Joint;
    let path = temp("partial.c3d");
    let (ok, said) = shapestudio(&[
        "export",
        "--sim",
        "walk",
        "--seconds",
        "0.3",
        "--part",
        "left-leg",
        "--part",
        "right-leg",
        "--part",
        "back",
        "--part",
        "left-arm",
        "--c3d",
        path.to_str().unwrap(),
    ]);
    assert!(ok, "{said}");
    let c3d = c3dio::C3d::from_bytes(&std::fs::read(&path).unwrap()).expect("c3dio reads it");
    assert_eq!(c3d.points.rows(), 30);
    let residual = |frame: usize, joint: Joint, k: usize| {
        c3d.points
            .get(frame, 3 * joint.index() + k)
            .unwrap()
            .residual
    };
    for frame in 0..30 {
        for k in 0..3 {
            for joint in [
                Joint::Hips,
                Joint::Spine,
                Joint::LeftWrist,
                Joint::RightKnee,
            ] {
                assert_eq!(residual(frame, joint, k), 0.0, "{joint}");
            }
            for joint in [
                Joint::Head,
                Joint::RightShoulder,
                Joint::RightFingerTip,
                Joint::LeftThumbCmc,
            ] {
                assert!(residual(frame, joint, k) < 0.0, "{joint}: invalid");
            }
        }
    }
    let _ = std::fs::remove_file(path);
}

#[cfg(target_os = "linux")]
#[test]
fn a_failing_file_does_not_stop_the_others() {
    let dir = temp("failing-export");
    std::fs::create_dir_all(&dir).unwrap();
    let (gpo, c3d) = (dir.join("walk.txt"), dir.join("walk.c3d"));
    // /dev/full refuses every write with "no space left"; the folder does not exist
    let (ok, said) = shapestudio(&[
        "export",
        "--sim",
        "walk",
        "--seconds",
        "2",
        "--bvh",
        "/dev/full",
        "--gpo",
        gpo.to_str().unwrap(),
        "--mobu",
        "/nonexistent/dir/walk.mobu.txt",
        "--c3d",
        c3d.to_str().unwrap(),
    ]);
    assert!(!ok, "{said}");
    assert!(
        said.contains("/dev/full") && said.contains("No space left on device"),
        "{said}"
    );
    assert!(
        said.contains("cannot create /nonexistent/dir/walk.mobu.txt"),
        "{said}"
    );
    assert!(
        said.contains(&format!(
            "completed all the same: {}, {}",
            c3d.display(),
            gpo.display()
        )),
        "{said}"
    );
    // the others are whole
    let text = std::fs::read_to_string(&gpo).unwrap();
    assert_eq!(text.lines().count(), 200);
    let parsed = c3dio::C3d::from_bytes(&std::fs::read(&c3d).unwrap()).expect("c3dio reads it");
    assert_eq!(parsed.points.rows(), 200);
    let _ = std::fs::remove_dir_all(dir);
}

/// A copy of `take` with the data clock stopped for `pause_ms` from its middle on: what
/// a dropped stretch, or the pause between two appended segments, leaves in a take.
fn take_with_a_pause(take: &std::path::Path, copy: &std::path::Path, pause_ms: u64) {
    use takes::{RsdReader, RsdWriter};
    std::fs::create_dir_all(copy).unwrap();
    let mut mid = None;
    for entry in std::fs::read_dir(take).unwrap() {
        let path = entry.unwrap().path();
        let to = copy.join(path.file_name().unwrap());
        if path.extension().is_none_or(|e| e != "rsd") {
            std::fs::copy(&path, &to).unwrap();
            continue;
        }
        let mut reader = RsdReader::open(&path).unwrap();
        let records = reader.len();
        let last = reader.read(records - 1).unwrap().tick;
        let mid = *mid.get_or_insert(last / 2);
        let mut writer = RsdWriter::create(&to, *reader.header()).unwrap();
        for index in 0..records {
            let record = reader.read(index).unwrap();
            let shift = if record.tick >= mid {
                pause_ms * 1_000_000
            } else {
                0
            };
            writer
                .append(record.tick, record.host_ns + shift, &record.frame)
                .unwrap();
        }
    }
}

/// The time stamps (the last column) of a text file.
fn time_stamps(path: &std::path::Path) -> Vec<f64> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.rsplit(' ').next().unwrap().parse().unwrap())
        .collect()
}

#[test]
fn time_stamps_keep_the_gaps_of_the_data_clock() {
    let dir = temp("gap");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (take, paused) = (dir.join("take"), dir.join("paused"));
    let (ok, said) = shapestudio(&[
        "live",
        "--headless",
        "--seconds",
        "3",
        "--take",
        take.to_str().unwrap(),
    ]);
    assert!(ok, "{said}");
    take_with_a_pause(&take, &paused, 2000);
    let file = |name: &str| dir.join(name);
    for (source, gpo, mobu) in [
        (&take, "take.txt", "take.mobu"),
        (&paused, "paused.txt", "paused.mobu"),
    ] {
        let (ok, said) = shapestudio(&[
            "export",
            source.to_str().unwrap(),
            "--gpo",
            file(gpo).to_str().unwrap(),
            "--mobu",
            file(mobu).to_str().unwrap(),
        ]);
        assert!(ok, "{said}");
    }
    let steps = |times: &[f64]| -> Vec<f64> { times.windows(2).map(|w| w[1] - w[0]).collect() };
    let long =
        |times: &[f64]| -> Vec<f64> { steps(times).into_iter().filter(|s| *s >= 1000.0).collect() };
    let times = time_stamps(&file("take.txt"));
    assert!(times.len() > 50, "{} samples", times.len());
    assert_eq!(times[0], 0.0, "from the first sample");
    assert!(steps(&times).iter().all(|s| *s > 0.0), "{times:?}");
    assert!(long(&times).is_empty(), "{times:?}");
    // with the pause: one step of the pause (and the frame's own spacing)
    let paused_times = time_stamps(&file("paused.txt"));
    let jumps = long(&paused_times);
    assert_eq!(jumps.len(), 1, "{paused_times:?}");
    assert!(
        jumps[0] >= 2000.0 && jumps[0] < 2100.0,
        "the time stamps jump by the pause: {} ms",
        jumps[0]
    );
    let (end, paused_end) = (times.last().unwrap(), paused_times.last().unwrap());
    assert!(
        (paused_end - end - 2000.0).abs() < 25.0,
        "{paused_end} ms against {end} ms"
    );
    // the MotionBuilder file (its column 256) says the same
    assert_eq!(time_stamps(&file("paused.mobu")), paused_times);
    // and a file that fails leaves the others of a take's export whole
    #[cfg(target_os = "linux")]
    {
        let (ok, said) = shapestudio(&[
            "export",
            paused.to_str().unwrap(),
            "--c3d",
            "/dev/full",
            "--gpo",
            file("again.txt").to_str().unwrap(),
        ]);
        assert!(!ok && said.contains("/dev/full"), "{said}");
        assert_eq!(
            std::fs::read(file("again.txt")).unwrap(),
            std::fs::read(file("paused.txt")).unwrap()
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// `--subject` takes a ShapeRecorder subject file as the vendor's software leaves it
/// (CRLF, `[linklengths]`): the skeleton has its lengths (its shoulders 380 mm apart,
/// the default's 400).
#[test]
fn a_shaperecorder_subject_file_gives_the_skeleton_its_lengths() {
    let subject = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/plugins/shapewrap/tests/data/vendor/link/ana.sub"
    );
    let path = temp("ana.gpo.txt");
    let (ok, said) = shapestudio(&[
        "export",
        "--sim",
        "homing",
        "--seconds",
        "0.1",
        "--subject",
        subject,
        "--gpo",
        path.to_str().unwrap(),
    ]);
    assert!(ok, "{said}");
    let text = std::fs::read_to_string(&path).unwrap();
    let line: Vec<f32> = text
        .lines()
        .next()
        .unwrap()
        .split(' ')
        .map(|v| v.parse().unwrap())
        .collect();
    let at = |joint: shapewrap::Joint| {
        let i = GpoLayout::full_suit()
            .items()
            .iter()
            .position(|item| *item == GpoItem::Position(joint))
            .unwrap();
        glam::Vec3::new(line[3 * i], line[3 * i + 1], line[3 * i + 2])
    };
    use shapewrap::Joint::{LeftShoulder, RightShoulder};
    let apart = (at(LeftShoulder) - at(RightShoulder)).length();
    assert!((apart - 380.0).abs() < 1.0, "{apart} mm");
    let _ = std::fs::remove_file(path);
}

/// `export --sim … --truth FILE` writes the simulator's true joints in the layout of the
/// Global Position and Orientation file, line for line with the solve's.
#[test]
fn a_simulated_export_writes_the_truth_beside_the_solve() {
    let (solved, truth) = (temp("walk.solved.txt"), temp("walk.truth.txt"));
    let (ok, said) = shapestudio(&[
        "export",
        "--sim",
        "walk",
        "--seconds",
        "0.5",
        "--gpo",
        solved.to_str().unwrap(),
        "--truth",
        truth.to_str().unwrap(),
    ]);
    assert!(ok, "{said}");
    assert!(said.contains("50 samples of walk's truth to"), "{said}");
    let read = |path: &std::path::Path| -> Vec<Vec<f32>> {
        std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .map(|l| l.split(' ').map(|v| v.parse().unwrap()).collect())
            .collect()
    };
    let (solved_lines, truth_lines) = (read(&solved), read(&truth));
    assert_eq!(solved_lines.len(), 50);
    assert_eq!(truth_lines.len(), 50);
    let layout = GpoLayout::full_suit();
    let performer = SimPerformer::new(Subject::default(), 1);
    for (k, (s, t)) in solved_lines.iter().zip(&truth_lines).enumerate() {
        assert_eq!(s.len(), t.len());
        assert_eq!(s.last(), t.last(), "the same time stamps");
        let true_pose = performer.truth(Motion::Walk, k as f32 / 100.0);
        for (i, item) in layout.items().iter().enumerate() {
            if let GpoItem::Position(j) = item {
                let at =
                    |line: &[f32]| glam::Vec3::new(line[3 * i], line[3 * i + 1], line[3 * i + 2]);
                // the truth is the simulator's, to the file's micrometres
                assert!((at(t) - true_pose.position(*j)).length() < 0.01, "{j}");
                // and the solve is within the closed loop's millimetre of it
                assert!((at(s) - at(t)).length() < 1.0, "{j} at {k}");
            }
        }
    }
    // the truth is the simulator's: without --sim there is none
    let (ok, said) = shapestudio(&["export", "/no/take", "--gpo", "x.txt", "--truth", "t.txt"]);
    assert!(
        !ok && said.contains("--truth") && said.contains("[TAKE]"),
        "{said}"
    );
    let _ = (std::fs::remove_file(solved), std::fs::remove_file(truth));
}
