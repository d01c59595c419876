//! A studio's link files (`.lin`) and ShapeRecorder subject file as the vendor's software
//! leaves them (CRLF, six decimals, short arrays), beside the `.mst`s that name them:
//! read, placed on their tapes, matched by the vendor's rules for placing bones from the
//! subject; the subject's lengths in the project's subject; captured shapes saved back
//! keeping every other line.
//!
//! The fixtures in `tests/data/vendor/link/`: a right arm (16 regions of 80 mm, interval
//! 5) and a right leg (16 regions of 75 mm), whose `.lin` bones are what `Arm.cpp` and
//! `Leg.cpp` make from `ana.sub`; `ana.sub` has a `[subject]` category the vendor's code
//! does not read, which must survive a save.

use shapewrap::vendor::container::{Document, VendorFileError};
use shapewrap::vendor::link_file::{LinkFile, TapeSpan, MAX_BONES};
use shapewrap::vendor::subject_file::captures::{
    save_mst_shoulder, save_mst_spine, save_subject_shoulder, save_subject_spine, HomingData,
    SpineTape,
};
use shapewrap::vendor::subject_file::placement::{arm_layout, layout_for, leg_layout};
use shapewrap::vendor::subject_file::{
    ShoulderShape, Side, SpineShape, VendorSubject, CAPTURE_REGIONS,
};
use shapewrap::vendor::tape_settings::SettingsFile;
use shapewrap::BodyPart;
use std::path::{Path, PathBuf};

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/vendor/link");
const FILES: [&str; 5] = [
    "right-arm.mst",
    "right-arm.lin",
    "right-leg.mst",
    "right-leg.lin",
    "ana.sub",
];

/// The fixtures copied into a fresh folder, as LF files unless `windows`.
fn studio(windows: bool) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    for name in FILES {
        let bytes = std::fs::read(Path::new(DATA).join(name)).unwrap();
        assert!(
            bytes.windows(2).any(|w| w == b"\r\n"),
            "{name} is stored with CRLF"
        );
        let text = String::from_utf8(bytes).unwrap();
        let text = if windows {
            text
        } else {
            text.replace("\r\n", "\n")
        };
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    let path = dir.path().to_path_buf();
    (dir, path)
}

fn close(actual: &[f64], expected: &[f64]) {
    assert_eq!(actual.len(), expected.len());
    for (a, e) in actual.iter().zip(expected) {
        // the files hold six decimals
        assert!((a - e).abs() < 1e-6, "{actual:?} vs {expected:?}");
    }
}

#[test]
fn an_arm_tapes_link_file_is_read_and_placed_on_its_tape_with_crlf_or_lf() {
    for windows in [true, false] {
        let (_dir, folder) = studio(windows);
        let mst = SettingsFile::read(&folder.join("right-arm.mst")).unwrap();
        assert_eq!(mst.settings.body_part, Some(BodyPart::RightArm));
        let link = LinkFile::load_for(&mst.settings).unwrap().unwrap();
        assert_eq!(link.warnings, []);
        assert_eq!(link.bone_names().len(), 10);
        assert_eq!(link.bone_names()[6], "forearm");
        assert_eq!(link.lead_mm, 80.0);
        close(
            &link.tape_bone_lengths_mm[..link.bone_count()],
            &[300.9, 53.1, 99.0, 49.5, 181.5, 286.0, 57.5, 57.5, 115.0],
        );
        assert_eq!(link.tape_bone_lengths_mm[9..], [0.0; MAX_BONES - 9]);
        assert_eq!(
            link.anat_bone_lengths_mm,
            Some([350.0, 195.0, 260.0, 115.0, 115.0, 0.0, 0.0, 0.0])
        );
        let majors: Vec<usize> = (0..MAX_BONES).filter(|&i| link.major_joints[i]).collect();
        // the elbow is the third joint reported (m_jointpos[2]): the forearm's start
        assert_eq!(majors, [0, 2, 5, 6, 8]);
        assert_eq!(link.homing_bone(), Some(5));
        let placed = link.place(&TapeSpan::of(&mst.settings)).unwrap();
        let starts: Vec<usize> = placed.bones.iter().map(|b| b.start).collect();
        assert_eq!(starts, [5, 24, 27, 33, 36, 48, 66, 69, 73]);
        assert_eq!((placed.last_vertex, placed.overrun_mm), (80, 0.0));
    }
}

#[test]
fn the_vendors_rules_from_the_subject_make_the_studios_link_files() {
    let (_dir, folder) = studio(true);
    let subject = VendorSubject::read(&folder.join("ana.sub")).unwrap();
    for (mst, part) in [
        ("right-arm.mst", BodyPart::RightArm),
        ("right-leg.mst", BodyPart::RightLeg),
    ] {
        let settings = SettingsFile::read(&folder.join(mst)).unwrap().settings;
        let tape = TapeSpan::of(&settings);
        let link = LinkFile::load_for(&settings).unwrap().unwrap();
        let layout = layout_for(part, &subject.lengths, &tape).unwrap().unwrap();
        assert!((layout.lead_mm - link.lead_mm).abs() < 1e-6, "{mst}");
        close(
            &layout.tape_bone_lengths_mm,
            &link.tape_bone_lengths_mm[..link.bone_count()],
        );
        let anat = link.anat_bone_lengths_mm.unwrap();
        close(
            &layout.anat_bone_lengths_mm,
            &anat[..layout.anat_bone_lengths_mm.len()],
        );
        for &(bone, degrees) in &layout.bend_offsets_deg {
            assert_eq!(link.b_offset_deg[bone], degrees, "{mst}");
        }
        assert_eq!(
            layout.place(&tape).unwrap(),
            link.place(&tape).unwrap(),
            "{mst}"
        );
    }
    let arm = arm_layout(&subject.lengths, &TapeSpan::uniform(1280.0, 16, 5)).unwrap();
    assert_eq!((arm.clamp_region, arm.shoulder_height_mm), (1, Some(416.0)));
    let leg = leg_layout(
        &subject.lengths,
        &TapeSpan::uniform(1200.0, 16, 5),
        Side::Right,
    )
    .unwrap();
    assert_eq!(leg.clamp_region, 1);
}

#[test]
fn the_subject_file_reads_whole_and_gives_the_project_subject() {
    let (_dir, folder) = studio(true);
    let file = VendorSubject::read(&folder.join("ana.sub")).unwrap();
    assert_eq!(file.warnings, []);
    assert_eq!(file.lengths.thigh_factor, Some(1.0));
    assert_eq!(file.lengths.arm_tape_on_back_mm(), Some(350.0));
    let right = file.shoulder(Side::Right).unwrap();
    assert_eq!(right.twist[15], 0.15);
    assert_eq!(right.bend[16..], [0.0; 8]);
    assert_eq!(file.shoulder(Side::Left), None);
    assert_eq!(file.spine.as_ref().unwrap().bend[0], 0.12);
    let subject = file.to_subject();
    assert_eq!(subject.name, "ana");
    assert_eq!(
        (
            subject.upper_arm,
            subject.forearm,
            subject.thigh,
            subject.shin,
            subject.foot,
            subject.toe,
            subject.shoulder_width
        ),
        (300.0, 260.0, 440.0, 420.0, 172.5, 57.5, 380.0)
    );
    assert_eq!(subject.problem(), None);
}

#[test]
fn captured_shapes_are_saved_under_the_vendors_names_keeping_every_other_line() {
    for windows in [true, false] {
        let (_dir, folder) = studio(windows);
        let ending = if windows { "\r\n" } else { "\n" };
        // exact in six decimals: a division is the nearest double, as the parse is
        let bend: Vec<f64> = (0..16).map(|i| f64::from(i) / 100.0).collect();
        let twist: Vec<f64> = (0..16).map(|i| -f64::from(i) / 500.0).collect();
        let shape = ShoulderShape::from_regions(&bend, &twist).unwrap();

        // into the arm's .mst: [arm] shoulderpose and shouldertwistpose, after [arm]
        let mst = folder.join("right-arm.mst");
        let before = std::fs::read_to_string(&mst).unwrap();
        save_mst_shoulder(&mst, &shape).unwrap();
        let after = std::fs::read_to_string(&mst).unwrap();
        let pose = |field: &str, values: &[f64]| {
            let mut line = field.to_owned();
            for v in values
                .iter()
                .chain(std::iter::repeat(&0.0))
                .take(CAPTURE_REGIONS)
            {
                line += &format!(" {v:.6}");
            }
            line
        };
        let expected = before.replace(
            &format!("[arm]{ending}"),
            &format!(
                "[arm]{ending}{}{ending}{}{ending}",
                pose("shouldertwistpose", &shape.twist),
                pose("shoulderpose", &shape.bend)
            ),
        );
        assert_eq!(after, expected);
        assert!(after.contains(&format!("; homed 2026-11-02 by the studio{ending}")));
        // read back as the vendor reads it
        let file = SettingsFile::read(&mst).unwrap();
        let (homing, warnings) = HomingData::read(&file).unwrap();
        assert_eq!(warnings, []);
        assert_eq!(homing.shoulder, Some(shape.clone()));
        assert_eq!(
            (homing.shoulder_width, homing.shoulder_height),
            (Some(380.0), Some(416.0))
        );
        // saving again replaces the lines in place
        save_mst_shoulder(&mst, &shape).unwrap();
        assert_eq!(std::fs::read_to_string(&mst).unwrap(), expected);

        // a spine into a .mst that has no [back]: the category is appended
        let leg = folder.join("right-leg.mst");
        let spine = SpineShape::from_regions(&[0.1, -0.05]).unwrap();
        let before = std::fs::read_to_string(&leg).unwrap();
        save_mst_spine(&leg, SpineTape::Back, &spine).unwrap();
        let after = std::fs::read_to_string(&leg).unwrap();
        assert_eq!(
            after,
            format!(
                "{before}[back]{ending}{}{ending}",
                pose("spinepose", &[0.1, -0.05])
            )
        );
        let file = SettingsFile::read(&leg).unwrap();
        let (homing, _) = HomingData::read(&file).unwrap();
        assert_eq!(homing.back_spine, Some(spine.clone()));
        assert_eq!(homing.hip_offsets, Some([0.0; 3]));
        assert_eq!(homing.leg_separation, Some(180.0));
        assert_eq!((homing.head_spine, homing.head_include_back), (None, false));

        // into the subject file: the left arm's capture replaces its zero lines
        let sub = folder.join("ana.sub");
        let before = std::fs::read_to_string(&sub).unwrap();
        save_subject_shoulder(&sub, Side::Left, &shape).unwrap();
        save_subject_spine(&sub, &spine).unwrap();
        let after = std::fs::read_to_string(&sub).unwrap();
        let changed = |text: &str| -> Vec<String> {
            text.split(ending)
                .filter(|l| {
                    !(l.starts_with("leftarm")
                        || l.starts_with("latwist")
                        || l.starts_with("spine "))
                })
                .map(str::to_owned)
                .collect()
        };
        assert_eq!(
            changed(&after),
            changed(&before),
            "every other line is kept"
        );
        assert!(after.starts_with(&format!("[subject]{ending}name Ana Lopes{ending}")));
        assert!(after.contains(&pose("leftarm", &shape.bend)));
        // -0 is written as 0
        assert!(after.contains(&pose("latwist", &shape.twist)));
        assert!(after.contains("latwist 0.000000 -0.002000"));
        let file = VendorSubject::read(&sub).unwrap();
        assert_eq!(file.shoulder(Side::Left), Some(&shape));
        assert_eq!(file.spine, Some(spine));
        assert!(file.shoulder(Side::Right).is_some());
        let names: Vec<_> = std::fs::read_dir(&folder).unwrap().collect();
        assert_eq!(names.len(), FILES.len(), "no temporary file left");
    }
}

#[test]
fn files_that_are_not_there_are_errors_and_never_created() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("left-arm.lin");
    assert!(matches!(
        LinkFile::read(&missing).unwrap_err(),
        VendorFileError::NotFound { .. }
    ));
    let spine = SpineShape::from_regions(&[0.1]).unwrap();
    assert!(matches!(
        save_mst_spine(&dir.path().join("back.mst"), SpineTape::Head, &spine).unwrap_err(),
        VendorFileError::NotFound { .. }
    ));
    assert!(matches!(
        VendorSubject::read(&dir.path().join("ana.sub")).unwrap_err(),
        VendorFileError::NotFound { .. }
    ));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    // a .mst handed in as a link file says what it is not
    let mst = Document::read(&Path::new(DATA).join("right-arm.mst")).unwrap();
    assert!(matches!(
        LinkFile::from_document(Path::new("right-arm.mst"), mst).unwrap_err(),
        VendorFileError::Invalid { .. }
    ));
}

/// The body model's layout of a studio's tape: its bones where its link file puts them
/// (vertices inside regions included), the same as the vendor's rules put them from the
/// subject when there is no link file; and each bone's frame is the tape's own at the
/// vertex where the bone ends.
#[test]
fn a_studios_tapes_place_the_body_models_bones_where_their_link_files_do() {
    use glam::DQuat;
    use shapewrap::body::{angle_between, fit_tape, BodyModel, BodyPose, Segment, TapeAngles};
    use shapewrap::calibration::RegionAngles;
    use shapewrap::Joint;
    let (_dir, folder) = studio(true);
    let subject = VendorSubject::read(&folder.join("ana.sub"))
        .unwrap()
        .to_subject();
    for (mst, part, start, ends) in [
        (
            "right-arm.mst",
            BodyPart::RightArm,
            5,
            vec![
                (Joint::RightCollar, 27),
                (Joint::RightShoulder, 48),
                (Joint::RightElbow, 66),
                (Joint::RightWrist, 73),
                (Joint::RightKnuckle, 80),
            ],
        ),
        ("right-leg.mst", BodyPart::RightLeg, 5, vec![]),
    ] {
        let settings = SettingsFile::read(&folder.join(mst)).unwrap().settings;
        let link = LinkFile::load_for(&settings).unwrap().unwrap();
        let from_link = fit_tape(part, &settings, Some(&link), &subject, None).unwrap();
        let from_rules = fit_tape(part, &settings, None, &subject, None).unwrap();
        assert_eq!(from_link, from_rules, "{mst}");
        let chain = &from_link.chains[0];
        assert_eq!(chain.start, start, "{mst}: the lead measures nothing");
        if ends.is_empty() {
            continue;
        }
        let segments: Vec<Segment> = ends
            .iter()
            .map(|&(joint, end)| Segment {
                joint: Some(joint),
                end,
            })
            .collect();
        assert_eq!(chain.segments, segments);

        // bones ending inside a region (27 = region 5, sub-step 2 of 5) take the tape's
        // frame there: the SDK's iteration written out, in f64
        let mut model = BodyModel::new(subject.clone(), 5);
        model.fit(part, settings.serial, from_link.clone());
        let angles: Vec<RegionAngles> = (0..from_link.regions())
            .map(|r| RegionAngles {
                bend: 0.3 * (r as f32 * 0.7).sin(),
                twist: 0.4 * (r as f32 * 1.3).cos(),
            })
            .collect();
        let mut input: TapeAngles = Default::default();
        input[part.index()] = Some(&angles);
        let mut pose = BodyPose::homing(&model);
        model.solve(&input, &mut pose);
        let n = from_link.interval as usize;
        let hips = model.homing_rotations()[Joint::Hips.index()].as_dquat();
        let mut frame = hips * chain.base_rotation.as_dquat();
        let mut vertex = start;
        for (joint, end) in ends {
            while vertex < end {
                let a = angles[vertex / n];
                let step = DQuat::from_rotation_x(f64::from(a.twist) / n as f64)
                    * DQuat::from_rotation_z(f64::from(a.bend) / n as f64);
                frame *= step;
                vertex += 1;
            }
            let off = angle_between(pose.rotation(joint), frame.as_quat());
            assert!(off < 1e-5, "{joint} at vertex {end}: {off} rad");
        }
    }
}
