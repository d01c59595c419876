//! The vendor's files as a studio has them: a `.mst` and the calibration file it names,
//! SDK-written (reverse field order, six decimals, CRLF) or edited by hand (LF, another
//! order, optional fields left out, an array wrapped onto a second line), a file of
//! several tapes' blocks; what is refused and how it is said; flat offsets saved back.

use shapewrap::vendor::calibration_file::{save_flat, CalibrationFile};
use shapewrap::vendor::coefficients::{TapeKind, VendorCalibration};
use shapewrap::vendor::container::{Document, VendorFileError, VendorWarning};
use shapewrap::vendor::maths::VendorTape;
use shapewrap::vendor::tape_settings::{BaudRate, SettingsFile, TapeSettings};
use shapewrap::BodyPart;
use std::path::{Path, PathBuf};

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/vendor/sdk");

fn crlf(text: &str) -> String {
    text.replace("\r\n", "\n").replace('\n', "\r\n")
}

/// The SDK fixture (a back tape, 8 sensors, 4 regions) copied into a fresh folder,
/// with CRLF line ends when `windows`.
fn sdk_suit(windows: bool) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    for name in ["back.mst", "5001.cal"] {
        let text = std::fs::read_to_string(Path::new(DATA).join(name)).unwrap();
        let text = if windows { crlf(&text) } else { text };
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    let mst = dir.path().join("back.mst");
    (dir, mst)
}

fn load(mst: &Path) -> (SettingsFile, CalibrationFile) {
    let settings = SettingsFile::read(mst).unwrap();
    let calibration = CalibrationFile::load_for(&settings.settings).unwrap();
    (settings, calibration)
}

/// A `.mst` for `sensors` and `regions` naming `calibration`, in `dir`.
fn write_mst(
    dir: &Path,
    sensors: usize,
    regions: usize,
    bend_only: bool,
    calibration: &str,
) -> TapeSettings {
    let text = format!(
        "[settings]\ncalibration file {calibration}\nserial number 5002\nnumber of sensors {sensors}\n\
         num regions {regions}\nbend only {}\nlength (mm) 480\ninterp interval 1\nbaud rate 115200\n",
        u8::from(bend_only)
    );
    let path = dir.join("tape.mst");
    std::fs::write(&path, text).unwrap();
    SettingsFile::read(&path).unwrap().settings
}

#[test]
fn an_sdk_written_pair_of_files_with_crlf_reads_whole() {
    let (_dir, mst) = sdk_suit(true);
    assert!(std::fs::read(&mst)
        .unwrap()
        .windows(2)
        .any(|w| w == b"\r\n"));
    let (settings, calibration) = load(&mst);
    assert_eq!(settings.warnings, []);
    assert_eq!(calibration.warnings, []);
    let s = &settings.settings;
    assert_eq!((s.serial, s.sensors, s.num_regions), (5001, 8, 4));
    assert_eq!(
        (s.baud, s.body_part, s.kind()),
        (BaudRate::New115200, Some(BodyPart::Back), TapeKind::Paired)
    );
    assert_eq!(s.region_lengths, [60.0, 120.0, 140.0, 160.0]);
    assert_eq!(s.base_orientation_deg.pitch, 90.0);
    assert_eq!(
        s.limbtransform,
        Some([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0])
    );
    assert_eq!(calibration.path, mst.with_file_name("5001.cal"));
    // the back's captured spine shape stays in the document for homing
    let spine = settings
        .document
        .doubles("[back]", "spinepose", 4)
        .found()
        .unwrap();
    assert_eq!(spine.values, [0.01, 0.02, 0.03, 0.04]);

    let VendorCalibration { flat, regions } = &calibration.calibration;
    assert_eq!(flat, &[2010, 2020, 2030, 2040, 2050, 2060, 2070, 2080]);
    assert_eq!(regions.len(), 4);
    let r0 = &regions[0];
    assert_eq!(r0.bend_top, [0.00012, 0.00012, 0.0001, 0.0001]);
    assert_eq!(r0.bend_bottom, [-0.00012, -0.00012, -0.0001, -0.0001]);
    assert_eq!(r0.twist_top, [0.00009, 0.00011, 0.00009, 0.00011]);
    assert_eq!(r0.twist_bottom, r0.twist_top);
    assert_eq!(
        (
            r0.y_bend_up_top,
            r0.y_bend_down_top,
            r0.y_bend_up_bottom,
            r0.y_bend_down_bottom
        ),
        (200, -200, -200, 200)
    );
    assert_eq!(
        (r0.hibend_up, r0.hibend_down, r0.twist_offset),
        (1.1, 0.9, 0.0)
    );
    assert_eq!(
        regions[3].bend_top[0], 0.000124,
        "six decimals, as the SDK stores them"
    );
    let extras = &calibration.extras;
    assert_eq!(
        (
            extras.tiny_bend_radius_mm,
            extras.small_bend_radius_mm,
            extras.large_bend_radius_mm
        ),
        (60.0, 112.5, 297.5)
    );
    assert_eq!(extras.y_twist_ccw_top, [150, 151, 152, 153]);
    assert_eq!(extras.ratio_bottom[2], [0.77; 4]);
    assert_eq!(extras.helical_pose.as_deref(), Some(&[0; 8][..]));
    assert_eq!(extras.tempfactor, None);

    // LF reads the same
    let (_lf_dir, lf_mst) = sdk_suit(false);
    let (_, lf_calibration) = load(&lf_mst);
    assert_eq!(lf_calibration.calibration, calibration.calibration);
    assert_eq!(lf_calibration.extras, calibration.extras);
}

#[test]
fn the_files_drive_the_vendor_maths() {
    // region 0 holds the §2.3 test set over 60 mm: top +1000, bottom −1000 is 0.248 rad
    let (_dir, mst) = sdk_suit(true);
    let (settings, calibration) = load(&mst);
    let tape = VendorTape::new(&calibration.calibration, &settings.settings.geometry()).unwrap();
    let flat = &calibration.calibration.flat;
    let mut counts: Vec<u16> = flat.iter().map(|&f| f as u16).collect();
    counts[0] += 1000;
    counts[1] -= 1000;
    let angles = tape.bend_twist(&counts).unwrap();
    assert!((angles[0].bend - 0.248).abs() < 1e-6, "{:?}", angles[0]);
    assert!(angles[0].twist.abs() < 1e-12);
    assert!(angles[1..].iter().all(|a| a.bend == 0.0 && a.twist == 0.0));
}

#[test]
fn a_hand_edited_lf_file_with_its_own_order_and_fields_left_out_reads_with_warnings() {
    let dir = tempfile::tempdir().unwrap();
    let settings = write_mst(dir.path(), 8, 4, false, "edited.cal");
    // coefficients first, flat wrapped onto a second line, a comment, no hibend, no
    // y-intercepts, no radii, no ratios
    let mut text = String::from("; touched up by hand after the factory\n[calibration]\nflat 2010 2020 2030 2040\n  2050 2060 2070 2080\n");
    for measure in ["twist", "bend"] {
        for side in ["bottom", "top"] {
            for quadrant in ["pp", "nn", "pn", "np"] {
                text += &format!("{measure} {side} {quadrant} 1e-4 2E-4 .0003 4.0e-4\n");
            }
        }
    }
    std::fs::write(dir.path().join("edited.cal"), &text).unwrap();
    let calibration = CalibrationFile::load_for(&settings).unwrap();
    assert_eq!(
        calibration.calibration.flat,
        [2010, 2020, 2030, 2040, 2050, 2060, 2070, 2080]
    );
    let r2 = &calibration.calibration.regions[2];
    assert_eq!((r2.bend_top[1], r2.twist_bottom[3]), (0.0003, 0.0003));
    assert_eq!(
        (r2.hibend_up, r2.hibend_down),
        (1.0, 1.0),
        "no high-bend correction"
    );
    assert_eq!(r2.y_bend_up_top, 0);
    let defaulted: Vec<&str> = calibration
        .warnings
        .iter()
        .map(|w| match w {
            VendorWarning::Defaulted { at, .. } => at.field.as_str(),
            other => panic!("{other}"),
        })
        .collect();
    assert_eq!(
        defaulted,
        [
            "y bend up top",
            "y bend down top",
            "y bend up bottom",
            "y bend down bottom",
            "hibend_up",
            "hibend_down"
        ]
    );
    let said = calibration.warnings[4].to_string();
    assert!(
        said.contains("edited.cal: [calibration] \"hibend_up\" is missing; using 1"),
        "{said}"
    );
    assert_eq!(calibration.extras.small_bend_radius_mm, 112.5);
    assert_eq!(
        calibration.extras.large_twist_angle_deg, 360.0,
        "a tape of 480 mm"
    );
    assert_eq!(calibration.extras.ratio_top, vec![[0.0; 4]; 4]);
}

#[test]
fn saving_flat_changes_only_the_flat_line() {
    let (_dir, mst) = sdk_suit(true);
    let (_, mut calibration) = load(&mst);
    let cal = calibration.path.clone();
    let before = std::fs::read(&cal).unwrap();
    let new_flat = [1, 2, 3, 4, 5, 6, 7, 65535];
    calibration.save_flat(&new_flat).unwrap();
    let after = std::fs::read(&cal).unwrap();
    let lines = |bytes: &[u8]| -> Vec<Vec<u8>> {
        bytes
            .split_inclusive(|&b| b == b'\n')
            .map(<[u8]>::to_vec)
            .collect()
    };
    let (old, new) = (lines(&before), lines(&after));
    assert_eq!(old.len(), new.len());
    for (o, n) in old.iter().zip(&new) {
        if o.starts_with(b"flat") {
            assert_eq!(n, b"flat 1 2 3 4 5 6 7 65535\r\n");
        } else {
            assert_eq!(o, n, "a line other than flat changed");
        }
    }
    assert_eq!(calibration.calibration.flat, new_flat);
    let (_, reread) = load(&mst);
    assert_eq!(reread.calibration.flat, new_flat);
    assert_eq!(reread.calibration.regions, calibration.calibration.regions);
    // the free function does the same on a [calibration] file
    save_flat(&cal, &[9; 8]).unwrap();
    assert_eq!(load(&mst).1.calibration.flat, [9; 8]);
    // refused: a count a sensor cannot give, the wrong number, a file that is not there
    assert!(matches!(
        save_flat(&cal, &[-1; 8]),
        Err(VendorFileError::Invalid { .. })
    ));
    assert!(matches!(
        calibration.save_flat(&[1; 4]),
        Err(VendorFileError::Invalid { .. })
    ));
    let gone = cal.with_file_name("gone.cal");
    assert!(matches!(
        save_flat(&gone, &[1; 8]),
        Err(VendorFileError::NotFound { .. })
    ));
    assert!(!gone.exists());
    assert_eq!(load(&mst).1.calibration.flat, [9; 8]);
}

#[test]
fn a_missing_calibration_file_is_an_error_naming_both_and_is_not_created() {
    let dir = tempfile::tempdir().unwrap();
    let settings = write_mst(dir.path(), 8, 4, false, "cal\\missing.cal");
    let error = CalibrationFile::load_for(&settings).unwrap_err();
    let VendorFileError::CalibrationFileMissing {
        settings: mst,
        calibration,
        written,
    } = &error
    else {
        panic!("{error}");
    };
    assert_eq!(mst, &dir.path().join("tape.mst"));
    assert_eq!(calibration, &dir.path().join("cal/missing.cal"));
    assert_eq!(written, "cal\\missing.cal");
    let said = error.to_string();
    assert!(
        said.contains("tape.mst names it (\"calibration file cal\\missing.cal\")"),
        "{said}"
    );
    assert!(!dir.path().join("cal").exists(), "nothing was created");
    // a settings file that is not there
    let error = SettingsFile::read(&dir.path().join("right-arm.mst")).unwrap_err();
    assert!(matches!(error, VendorFileError::NotFound { .. }));
    assert!(!dir.path().join("right-arm.mst").exists());
}

#[test]
fn a_name_in_another_case_is_found_as_windows_would() {
    let (dir, mst) = sdk_suit(false);
    std::fs::rename(dir.path().join("5001.cal"), dir.path().join("5001.CAL")).unwrap();
    let (_, calibration) = load(&mst);
    assert_eq!(calibration.path, dir.path().join("5001.CAL"));
    assert!(matches!(
        calibration.warnings[..],
        [VendorWarning::NameCase { .. }]
    ));
}

#[test]
fn values_out_of_range_and_short_lines_are_refused() {
    let (dir, mst) = sdk_suit(false);
    let cal = dir.path().join("5001.cal");
    let original = std::fs::read_to_string(&cal).unwrap();
    let edit = |from: &str, to: &str| {
        assert!(original.contains(from));
        std::fs::write(&cal, original.replace(from, to)).unwrap();
        CalibrationFile::load_for(&SettingsFile::read(&mst).unwrap().settings)
    };
    let error = edit("flat 2010 ", "flat 70000 ").unwrap_err();
    assert_eq!(
        error.to_string(),
        format!(
            "{}: [calibration] \"flat\" is 70000 for sensor 0: a sensor's count is 0 to 65535",
            cal.display()
        )
    );
    // flat with fewer counts than sensors: the SDK would fill in zeros
    let error = edit("2070 2080", "2070").unwrap_err();
    assert!(
        matches!(
            error,
            VendorFileError::TooFewValues {
                found: 7,
                expected: 8,
                ..
            }
        ),
        "{error}"
    );
    // more counts than sensors: a warning
    let file = edit("2070 2080", "2070 2080 2090").unwrap();
    assert!(
        matches!(&file.warnings[..], [VendorWarning::MoreValues { at, expected: 8 }] if at.field == "flat")
    );
    // a coefficient line that is short, a required one that is missing
    let error = edit(
        "bend top pp 0.000100 0.000101 0.000102 0.000103",
        "bend top pp 0.000100",
    )
    .unwrap_err();
    assert!(
        matches!(
            error,
            VendorFileError::TooFewValues {
                found: 1,
                expected: 4,
                ..
            }
        ),
        "{error}"
    );
    // fields are case-sensitive (and substrings: "twist top np_" would still hold it)
    let error = edit("twist top np", "twist top NP").unwrap_err();
    assert!(
        matches!(&error, VendorFileError::MissingField(at) if at.field == "twist top np"),
        "{error}"
    );
    let error = edit("[calibration]", "[calibrated]").unwrap_err();
    assert!(
        matches!(error, VendorFileError::MissingCategory { .. }),
        "{error}"
    );
    // out of range in the .mst
    std::fs::write(
        &mst,
        std::fs::read_to_string(Path::new(DATA).join("back.mst"))
            .unwrap()
            .replace("number of sensors 8", "number of sensors 50"),
    )
    .unwrap();
    let error = SettingsFile::read(&mst).unwrap_err();
    assert!(
        error
            .to_string()
            .ends_with("[settings] \"number of sensors\" is 50: it must be 1 to 48"),
        "{error}"
    );
}

#[test]
fn a_file_of_several_tapes_gives_each_its_own_block() {
    let dir = tempfile::tempdir().unwrap();
    let settings = write_mst(dir.path(), 8, 4, true, "unused.cal");
    let block = |serial: u16, flat: i32| {
        format!(
            "[{serial}]\r\nflat {}\r\nbend top nn 1 1 1 1\r\nbend bottom nn 2 2 2 2\r\n\
             bend top pn 3 3 3 3\r\nbend bottom pn {serial} 4 4 4\r\nhibend_up 1 1 1 1\r\n\
             hibend_down 1 1 1 1\r\ny bend up top 0 0 0 0\r\ny bend down top 0 0 0 0\r\n\
             y bend up bottom 0 0 0 0\r\ny bend down bottom 0 0 0 0\r\n",
            vec![flat.to_string(); 8].join(" ")
        )
    };
    let server = dir.path().join("server.txt");
    let text = format!(
        "{}{}{}",
        block(5001, 100),
        block(5002, 200),
        block(5003, 300)
    );
    std::fs::write(&server, &text).unwrap();
    // a bend-only paired tape needs only the nn and pn bend sets
    let mine = CalibrationFile::read_serial_block(&server, &settings).unwrap();
    assert_eq!(mine.category, "[5002]");
    assert_eq!(mine.warnings, []);
    assert_eq!(mine.calibration.flat, [200; 8]);
    assert_eq!(
        mine.calibration.regions[0].bend_bottom,
        [2.0, 0.0, 5002.0, 0.0]
    );
    assert_eq!(mine.calibration.regions[0].twist_top, [0.0; 4]);
    // saving the block's flat leaves the other blocks alone
    let mut mine = mine;
    mine.save_flat(&[7; 8]).unwrap();
    let saved = std::fs::read_to_string(&server).unwrap();
    let flat_line = |serial: u16, flat: i32| {
        format!(
            "[{serial}]\r\nflat {}\r\n",
            vec![flat.to_string(); 8].join(" ")
        )
    };
    assert!(saved.contains(&flat_line(5001, 100)) && saved.contains(&flat_line(5003, 300)));
    assert!(saved.contains(&flat_line(5002, 7)));
    assert_eq!(saved.len(), text.len() - 8 * 2);
    // a serial with no block
    let other = write_mst(&dir.path().join("."), 8, 4, true, "x");
    let other = TapeSettings {
        serial: 4000,
        ..other
    };
    let error = CalibrationFile::read_serial_block(&server, &other).unwrap_err();
    assert_eq!(
        error.to_string(),
        format!("{} has no [4000] category", server.display())
    );
}

#[test]
fn a_one_sensor_per_region_tape_reads_all_its_regions() {
    let dir = tempfile::tempdir().unwrap();
    let settings = write_mst(dir.path(), 8, 8, false, "single.cal");
    assert_eq!(settings.kind(), TapeKind::OneSensorPerRegion);
    let text = "[calibration]\nbend top nn 1 2 3 4 5 6 7 8\nbend top pn -1 -2 -3 -4 -5 -6 -7 -8\n\
                hibend_up 1 1 1 1 1 1 1 1\nhibend_down 1 1 1 1 1 1 1 1\nflat 0 0 0 0 0 0 0 0\n";
    std::fs::write(dir.path().join("single.cal"), text).unwrap();
    let file = CalibrationFile::load_for(&settings).unwrap();
    assert_eq!(
        file.warnings,
        [],
        "edges are not used by one-sensor regions"
    );
    let regions = &file.calibration.regions;
    assert_eq!(regions.len(), 8);
    // the SDK would stop at region N/2 − 1 = 3
    assert_eq!(
        (regions[7].bend_top[0], regions[7].bend_top[2]),
        (8.0, -8.0)
    );
    let tape = VendorTape::new(&file.calibration, &settings.geometry()).unwrap();
    assert_eq!(tape.region_count(), 8);
}

#[test]
fn an_empty_or_foreign_file_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let settings = write_mst(dir.path(), 8, 4, false, "empty.cal");
    std::fs::write(dir.path().join("empty.cal"), "").unwrap();
    let error = CalibrationFile::load_for(&settings).unwrap_err();
    assert!(
        matches!(error, VendorFileError::MissingCategory { .. }),
        "{error}"
    );
    let document = Document::read(&dir.path().join("empty.cal")).unwrap();
    assert_eq!(document.as_bytes(), b"");
}
