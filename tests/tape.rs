//! `shapestudio tape` as a user at the bench runs it: a `.mst` and the calibration file it
//! names (`tests/data/tape`: a tape of 4 regions of 60 mm, each with the coefficients of
//! the vendor's test set, `docs/VENDOR.md` §2.3), frames of counts from a file, standard
//! input or a simulated tape, and what it prints.

use shapewrap::sim::SIM_SERIALS;
use shapewrap::vendor::calibration_file::CalibrationFile;
use shapewrap::vendor::maths::VendorTape;
use shapewrap::vendor::shape::TapeShaper;
use shapewrap::vendor::tape_settings::SettingsFile;
use shapewrap::BodyPart;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::shapestudio;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/tape");

/// The flat count of every sensor in `bench.cal`.
const FLAT: i32 = 10_000;

/// §2.3's test vectors: counts minus flat (top, bottom), and the SDK's bend and twist as
/// its table prints them.
const VECTORS: [(i32, i32, &str, &str); 8] = [
    (0, 0, "0", "0"),
    (100, -100, "0.0266667", "0"),
    (1000, -1000, "0.248", "0"),
    (-1000, 1000, "-0.294", "0"),
    (3000, 1000, "0.248", "0.44"),
    (-600, -4000, "0.388", "-0.414"),
    (6000, -6000, "1.3728", "0"),
    (-200, -220, "0.000266667", "-0.0378"),
];

/// The test data copied into a fresh folder (`bench.mst`, `bench.cal`), with `edit`
/// applied to the `.mst`'s text.
fn bench(edit: impl Fn(String) -> String) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    for name in ["bench.mst", "bench.cal"] {
        std::fs::copy(Path::new(DATA).join(name), dir.path().join(name)).unwrap();
    }
    let mst = dir.path().join("bench.mst");
    let text = std::fs::read_to_string(&mst).unwrap();
    std::fs::write(&mst, edit(text)).unwrap();
    (dir, mst)
}

/// `text` with the line that starts with `field` replaced by `line`.
fn set(text: String, field: &str, line: &str) -> String {
    let mut found = false;
    let out: Vec<&str> = text
        .lines()
        .map(|l| {
            if l.starts_with(field) {
                found = true;
                line
            } else {
                l
            }
        })
        .collect();
    assert!(found, "no {field} line");
    out.join("\n") + "\n"
}

/// The two frames of raw counts that carry the eight vectors, four regions each.
fn vector_frames() -> Vec<Vec<u16>> {
    VECTORS
        .chunks(4)
        .map(|four| {
            four.iter()
                .flat_map(|&(top, bottom, _, _)| [FLAT + top, FLAT + bottom])
                .map(|count| u16::try_from(count).unwrap())
                .collect()
        })
        .collect()
}

fn join(counts: &[u16], separator: &str) -> String {
    let words: Vec<String> = counts.iter().map(u16::to_string).collect();
    words.join(separator)
}

/// Runs `shapestudio tape` with `args` and `stdin`: success, stdout, stderr.
fn tape(args: &[&str], stdin: &str) -> (bool, String, String) {
    let mut child = shapestudio()
        .arg("tape")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("running shapestudio");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    (
        out.status.success(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn path(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// The numbers of each output line.
fn numbers(stdout: &str) -> Vec<Vec<f64>> {
    stdout
        .lines()
        .map(|line| {
            line.split(' ')
                .map(|word| {
                    // 17 significant digits: at least the 9 asked for
                    let mantissa = word.split('e').next().unwrap();
                    assert_eq!(mantissa.replace(['-', '.'], "").len(), 17, "{word}");
                    word.parse().unwrap()
                })
                .collect()
        })
        .collect()
}

/// Whether `got` rounds to `printed` (to its decimals; "0" is 0 to 1e-12).
fn rounds_to(got: f64, printed: &str) -> bool {
    let want: f64 = printed.parse().unwrap();
    let tolerance = match printed.split_once('.') {
        Some((_, decimals)) => 0.5 * 10f64.powi(-(decimals.len() as i32)),
        None => 1e-12,
    };
    (got - want).abs() <= tolerance
}

/// What the library's maths and shape give for `frames`, printed as the tool prints.
fn library_output(mst: &Path, frames: &[Vec<u16>], shape: bool) -> String {
    let settings = SettingsFile::read(mst).unwrap().settings;
    let calibration = CalibrationFile::load_for(&settings).unwrap().calibration;
    let tape = VendorTape::new(&calibration, &settings.geometry()).unwrap();
    let shaper = TapeShaper::for_settings(&settings).unwrap();
    let mut out = String::new();
    for counts in frames {
        let angles = tape.bend_twist(counts).unwrap();
        let values: Vec<f64> = if shape {
            let ends = shaper.solve(&angles).unwrap().region_end_positions();
            ends.iter().flat_map(|p| p.to_array()).collect()
        } else {
            angles.iter().flat_map(|a| [a.bend, a.twist]).collect()
        };
        let words: Vec<String> = values.iter().map(|v| format!("{:.16e}", v + 0.0)).collect();
        out += &(words.join(" ") + "\n");
    }
    out
}

#[test]
fn a_file_of_counts_prints_the_vendors_bends_and_twists() {
    let (dir, mst) = bench(|text| text);
    let counts = dir.path().join("counts.txt");
    let lines: Vec<String> = vector_frames().iter().map(|f| join(f, " ")).collect();
    std::fs::write(&counts, lines.join("\n") + "\n").unwrap();

    let (ok, stdout, stderr) = tape(&["--mst", path(&mst), "--counts", path(&counts)], "");
    assert!(ok, "{stderr}");
    assert_eq!(stderr, "", "the files are whole: no warnings");
    let lines = numbers(&stdout);
    assert_eq!(lines.len(), 2, "{stdout}");
    for (frame, four) in lines.iter().zip(VECTORS.chunks(4)) {
        assert_eq!(frame.len(), 8, "b0 t0 … b3 t3");
        for (region, &(top, bottom, bend, twist)) in four.iter().enumerate() {
            let (got_bend, got_twist) = (frame[2 * region], frame[2 * region + 1]);
            assert!(
                rounds_to(got_bend, bend) && rounds_to(got_twist, twist),
                "({top}, {bottom}): {got_bend} {got_twist}, the SDK {bend} {twist}"
            );
        }
    }
    // exactly what the library's maths gives, to the last bit
    assert_eq!(stdout, library_output(&mst, &vector_frames(), false));
}

#[test]
fn the_raw_data_layout_commas_tabs_crlf_and_blank_lines_read_the_same() {
    let (dir, mst) = bench(|text| text);
    let frames = vector_frames();
    let plain = dir.path().join("plain.txt");
    let lines: Vec<String> = frames.iter().map(|f| join(f, " ")).collect();
    std::fs::write(&plain, lines.join("\n")).unwrap();
    let (ok, want, stderr) = tape(&["--mst", path(&mst), "--counts", path(&plain)], "");
    assert!(ok, "{stderr}");

    // the vendor's raw-data files: frame, time, then each count and a space
    let raw = dir.path().join("raw.txt");
    let text = format!(
        "0 0.000000 {} \r\n\r\n1 0.010000 {} \r\n",
        join(&frames[0], " "),
        join(&frames[1], " ")
    );
    std::fs::write(&raw, text).unwrap();
    let (ok, stdout, stderr) = tape(&["--mst", path(&mst), "--counts", path(&raw)], "");
    assert!(ok, "{stderr}");
    assert_eq!(stdout, want);

    let mixed = dir.path().join("mixed.txt");
    let text = format!(
        "\n{}\n   \n7,0.02,{}\n",
        join(&frames[0], "\t"),
        join(&frames[1], ", ")
    );
    std::fs::write(&mixed, text).unwrap();
    let (ok, stdout, stderr) = tape(&["--mst", path(&mst), "--counts", path(&mixed)], "");
    assert!(ok, "{stderr}");
    assert_eq!(stdout, want);
}

#[test]
fn counts_on_standard_input() {
    let (_dir, mst) = bench(|text| text);
    let frames = vector_frames();
    let input = format!("{}\n{}\n", join(&frames[0], " "), join(&frames[1], ","));
    let (ok, stdout, stderr) = tape(&["--mst", path(&mst), "--counts", "-"], &input);
    assert!(ok, "{stderr}");
    assert_eq!(stdout, library_output(&mst, &frames, false));
}

#[test]
fn shape_prints_where_each_region_ends_in_the_base_frame() {
    let input = join(&[FLAT as u16; 8], " ") + "\n";

    // a zero base pose: straight along U = +x, 60 mm a region
    let (_dir, mst) = bench(|text| text);
    let (ok, stdout, stderr) = tape(&["--mst", path(&mst), "--counts", "-", "--shape"], &input);
    assert!(ok, "{stderr}");
    assert_eq!(
        numbers(&stdout),
        [[60.0, 0.0, 0.0, 120.0, 0.0, 0.0, 180.0, 0.0, 0.0, 240.0, 0.0, 0.0]]
    );

    // moved and pitched by 90°: along the base's U, now +y
    let (_dir, moved) = bench(|text| {
        let text = set(text, "base x", "base x 10.000000");
        let text = set(text, "base y", "base y -20.000000");
        let text = set(text, "base z", "base z 5.500000");
        set(text, "pitch", "pitch 90.000000")
    });
    let (ok, stdout, stderr) = tape(&["--mst", path(&moved), "--counts", "-", "--shape"], &input);
    assert!(ok, "{stderr}");
    let points = &numbers(&stdout)[0];
    for (region, point) in points.chunks(3).enumerate() {
        let along = 60.0 * (region + 1) as f64;
        let want = [10.0, -20.0 + along, 5.5];
        for (got, want) in point.iter().zip(want) {
            // the vendor's π is 3.14159: a quarter turn is a hair short
            assert!((got - want).abs() < 1e-3, "{point:?} vs {want:?}");
        }
    }

    // bent frames give what the library's shape gives
    let (ok, stdout, stderr) = tape(&["--mst", path(&moved), "--counts", "-", "--shape"], &{
        let frames = vector_frames();
        format!("{}\n{}\n", join(&frames[0], " "), join(&frames[1], " "))
    });
    assert!(ok, "{stderr}");
    assert_eq!(stdout, library_output(&moved, &vector_frames(), true));
}

#[test]
fn calibration_overrides_the_file_the_mst_names() {
    let (dir, mst) = bench(|text| set(text, "calibration file", "calibration file gone.cal"));
    let input = join(&vector_frames()[0], " ") + "\n";
    let (ok, stdout, stderr) = tape(&["--mst", path(&mst), "--counts", "-"], &input);
    assert!(!ok && stdout.is_empty());
    assert!(
        stderr.contains("gone.cal does not exist") && stderr.contains("bench.mst"),
        "{stderr}"
    );
    assert!(!dir.path().join("gone.cal").exists(), "never created");

    let calibration = dir.path().join("bench.cal");
    let args = ["--mst", path(&mst), "--counts", "-", "--calibration"];
    let (ok, stdout, stderr) = tape(&[&args[..], &[path(&calibration)]].concat(), &input);
    assert!(ok, "{stderr}");
    assert_eq!(numbers(&stdout).len(), 1);

    // or the tape's [serial] block in a file of several
    let text = std::fs::read_to_string(&calibration).unwrap();
    let several = dir.path().join("studio.cal");
    std::fs::write(
        &several,
        text.replace("[calibration]", "[4000]\nflat 1\n[5001]"),
    )
    .unwrap();
    let (ok, block_stdout, stderr) = tape(&[&args[..], &[path(&several)]].concat(), &input);
    assert!(ok, "{stderr}");
    assert_eq!(block_stdout, stdout);
}

#[test]
fn a_bad_line_is_an_error_naming_it_after_the_frames_before_it() {
    let (_dir, mst) = bench(|text| text);
    let good = join(&vector_frames()[0], " ");
    let cases = [
        ("10000 10000 10000 10000 10000 10000 10000", "7 numbers"),
        (
            "10000 10000 x 10000 10000 10000 10000 10000",
            "number 3 (the count of sensor 2), \"x\", is not a number",
        ),
        (
            "10000 10000 10000 -5 10000 10000 10000 10000",
            "(the count of sensor 3), \"-5\", is negative",
        ),
        (
            "10000 10000 10000 10000 10000 10000 10000 70000",
            "\"70000\", is over 65535",
        ),
        (
            "1 0.01 10000 10000 10000 10000 10.5 10000 10000 10000",
            "number 7 (the count of sensor 4), \"10.5\", is not a whole number",
        ),
    ];
    for (bad, says) in cases {
        let input = format!("{good}\n\n{bad}\n{good}\n");
        let (ok, stdout, stderr) = tape(&["--mst", path(&mst), "--counts", "-"], &input);
        assert!(!ok, "{bad}");
        assert_eq!(numbers(&stdout).len(), 1, "the first frame is printed");
        assert!(
            stderr.contains("standard input line 3: ") && stderr.contains(says),
            "{bad}: {stderr}"
        );
    }
    let (ok, _, stderr) = tape(&["--mst", path(&mst), "--counts", "/nonexistent/c.txt"], "");
    assert!(!ok && stderr.contains("cannot open the counts file /nonexistent/c.txt"));
}

#[test]
fn polling_a_windows_com_port_needs_a_port_path() {
    let (_dir, mst) = bench(|text| text);
    let (ok, stdout, stderr) = tape(&["--mst", path(&mst)], "");
    assert!(!ok && stdout.is_empty());
    assert!(
        stderr.contains("names com port COM3, a Windows port name")
            && stderr.contains("--port PATH"),
        "{stderr}"
    );
    let (ok, _, stderr) = tape(&["--mst", path(&mst), "--port", "/nonexistent/tty"], "");
    assert!(
        !ok && stderr.contains("cannot open /nonexistent/tty"),
        "{stderr}"
    );
}

#[test]
fn a_playback_tape_reads_its_data_file() {
    let (dir, mst) = bench(|text| {
        set(text, "baud rate", "baud rate 0") + "[config]\ndata file raw\\take 1.txt\n"
    });
    std::fs::create_dir(dir.path().join("raw")).unwrap();
    let frames = vector_frames();
    let text = format!("0 0.000000 {} \n", join(&frames[0], " "));
    std::fs::write(dir.path().join("raw/take 1.txt"), text).unwrap();
    let (ok, stdout, stderr) = tape(&["--mst", path(&mst)], "");
    assert!(ok, "{stderr}");
    assert_eq!(stdout, library_output(&mst, &frames[..1], false));
    assert!(stderr.contains("playing back its data file"), "{stderr}");
    let (ok, _, stderr) = tape(&["--mst", path(&mst), "--port", "/dev/null"], "");
    assert!(
        !ok && stderr.contains("names no protocol to poll a port with"),
        "{stderr}"
    );
}

/// `shapestudio simulate` with one tape, stopped when dropped.
struct Simulated(Child);

impl Drop for Simulated {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The simulated back tape, lying flat, on a pty linked as `dir/back`.
fn simulated_back(dir: &Path) -> Simulated {
    let mut sim = shapestudio()
        .args([
            "simulate",
            "--part",
            "back",
            "--motion",
            "flat",
            "--no-pacing",
        ])
        .args(["--seconds", "120", "--link-dir"])
        .arg(dir)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let (tx, ready) = std::sync::mpsc::channel();
    let stdout = sim.stdout.take().unwrap();
    // read all it prints, so that it never blocks on (or loses) its standard output
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if line.starts_with("calibration ") {
                let _ = tx.send(());
            }
        }
    });
    let sim = Simulated(sim);
    ready
        .recv_timeout(Duration::from_secs(30))
        .expect("the simulated tape's port");
    sim
}

/// A `.mst` and calibration in `dir` for a tape of `serial` with `regions` pairs of
/// sensors, every region with the §2.3 coefficients, flat 0.
fn write_tape(dir: &Path, name: &str, serial: u16, regions: usize) -> PathBuf {
    let mst = std::fs::read_to_string(Path::new(DATA).join("bench.mst")).unwrap();
    let mst = set(mst, "serial number", &format!("serial number {serial}"));
    let mst = set(mst, "num regions", &format!("num regions {regions}"));
    let mst = set(
        mst,
        "number of sensors",
        &format!("number of sensors {}", 2 * regions),
    );
    let mst = set(mst, "length (mm)", &format!("length (mm) {}", 60 * regions));
    let mst = set(
        mst,
        "region length",
        &format!("region length {}", vec!["60"; regions].join(" ")),
    );
    let mst = set(
        mst,
        "calibration file",
        &format!("calibration file {name}.cal"),
    );
    let bench = std::fs::read_to_string(Path::new(DATA).join("bench.cal")).unwrap();
    let calibration: Vec<String> = bench
        .lines()
        .map(|line| {
            let words: Vec<&str> = line.split(' ').collect();
            let numbers = words.iter().filter(|w| w.parse::<f64>().is_ok()).count();
            let field = words[..words.len() - numbers].join(" ");
            match (field.as_str(), numbers) {
                (_, 0) => line.to_owned(),
                ("flat", _) => format!("flat{}", " 0".repeat(2 * regions)),
                (_, _) => format!(
                    "{field}{}",
                    format!(" {}", words.last().unwrap()).repeat(regions)
                ),
            }
        })
        .collect();
    std::fs::write(
        dir.join(format!("{name}.cal")),
        calibration.join("\n") + "\n",
    )
    .unwrap();
    let path = dir.join(format!("{name}.mst"));
    std::fs::write(&path, mst).unwrap();
    path
}

/// The first `n` lines `shapestudio tape` prints with `args` (at most 30 s), then it is
/// stopped; or, when it ends first, its failure and standard error.
fn first_lines(args: &[&str], n: usize) -> Result<Vec<String>, String> {
    let mut child = shapestudio()
        .arg("tape")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let (tx, lines) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let started = Instant::now();
    let mut got = Vec::new();
    while got.len() < n && started.elapsed() < Duration::from_secs(30) {
        match lines.recv_timeout(Duration::from_millis(100)) {
            Ok(line) => got.push(line),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
            // it ended
            Err(_) => break,
        }
    }
    let _ = child.kill();
    let out = child.wait_with_output().unwrap();
    if got.len() == n {
        Ok(got)
    } else {
        Err(format!(
            "{} lines, {}; {}",
            got.len(),
            out.status,
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

#[test]
fn a_tape_on_a_serial_port_is_polled_and_printed_live() {
    let dir = tempfile::tempdir().unwrap();
    let links = dir.path().join("ports");
    let _sim = simulated_back(&links);
    let port = links.join("back");
    let serial = SIM_SERIALS[BodyPart::Back.index()];
    // the simulated back tape: 24 sensors
    let regions = 12;

    let mst = write_tape(dir.path(), "back", serial, regions);
    let lines = first_lines(&["--mst", path(&mst), "--port", path(&port)], 5).unwrap();
    for line in &lines {
        assert_eq!(numbers(line)[0].len(), 2 * regions, "{line}");
        // a tape lying still, without noise: the same counts every frame
        assert_eq!(line, &lines[0]);
    }
    let lines = first_lines(&["--mst", path(&mst), "--port", path(&port), "--shape"], 2).unwrap();
    assert_eq!(numbers(&lines[0])[0].len(), 3 * regions);

    // the files of another tape, or of another size, are refused by its frames
    let other = write_tape(dir.path(), "other", 5001, regions);
    let error = first_lines(&["--mst", path(&other), "--port", path(&port)], 1).unwrap_err();
    assert!(
        error.contains(&format!("is serial {serial}, but")) && error.contains("for serial 5001"),
        "{error}"
    );
    let smaller = write_tape(dir.path(), "smaller", serial, 8);
    let error = first_lines(&["--mst", path(&smaller), "--port", path(&port)], 1).unwrap_err();
    assert!(
        error.contains(&format!("sends {} sensors", 2 * regions)) && error.contains("has 16"),
        "{error}"
    );
}
