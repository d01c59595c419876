//! Raw takes as a user makes and uses them: `live --take`, `export TAKE`, `check TAKE`.

use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};
use takes::{RsdReader, Take};

mod common;
use common::{run, scratch, shapestudio, text};

/// A take of `seconds` of the simulated suit.
fn record_take(take: &Path, seconds: &str) {
    let (ok, _, stderr) = run(&[
        "live",
        "--headless",
        "--seconds",
        seconds,
        "--take",
        &text(take),
    ]);
    assert!(ok, "{stderr}");
}

#[test]
fn a_take_replays_into_the_same_joint_data_as_the_live_session() {
    let dir = scratch("roundtrip");
    let take = dir.join("walk-01");
    let live = |ext: &str| text(&dir.join(format!("live.{ext}")));
    let replay = |ext: &str| text(&dir.join(format!("replay.{ext}")));
    // 4 s: the first second (`--until 1` below) must stay under half of what is left
    // after calibration, which takes about a second of the run
    let (ok, stdout, stderr) = run(&[
        "live",
        "--headless",
        "--seconds",
        "4",
        "--take",
        &text(&take),
        "--gpo",
        &live("txt"),
        "--bvh",
        &live("bvh"),
        "--c3d",
        &live("c3d"),
        "--mobu",
        &live("mobu"),
    ]);
    assert!(ok, "{stdout}\n{stderr}");
    assert!(stdout.contains("recording raw data to"), "{stdout}");

    let (ok, stdout, stderr) = run(&[
        "export",
        &text(&take),
        "--gpo",
        &replay("txt"),
        "--bvh",
        &replay("bvh"),
        "--c3d",
        &replay("c3d"),
        "--mobu",
        &replay("mobu"),
    ]);
    assert!(ok, "{stdout}\n{stderr}");
    assert!(stdout.contains("opened take walk-01"), "{stdout}");
    for ext in ["txt", "bvh", "c3d", "mobu"] {
        let (a, b) = (
            std::fs::read(live(ext)).unwrap(),
            std::fs::read(replay(ext)).unwrap(),
        );
        assert!(a.len() > 1000, "{ext}: {} bytes", a.len());
        assert!(a == b, "{ext}: the replay differs from the live session");
    }
    let lines = std::fs::read_to_string(live("txt"))
        .unwrap()
        .lines()
        .count();
    // (fewer on a loaded machine, where calibration takes longer)
    assert!(
        lines > 50,
        "{lines} samples in 4 s at 100 Hz after calibration"
    );

    // the take's files: one per tape, intact
    let (ok, stdout, _) = run(&["check", &text(&take)]);
    assert!(ok, "{stdout}");
    assert_eq!(stdout.matches("0 damaged").count(), 8, "{stdout}");

    // --until stops early, with complete files
    let (ok, stdout, stderr) = run(&[
        "export",
        &text(&take),
        "--until",
        "1",
        "--bvh",
        &text(&dir.join("first.bvh")),
    ]);
    assert!(ok, "{stdout}\n{stderr}");
    let first = std::fs::read_to_string(dir.join("first.bvh")).unwrap();
    let whole = std::fs::read_to_string(replay("bvh")).unwrap();
    let frames = |bvh: &str| -> usize {
        bvh.lines()
            .find_map(|l| l.strip_prefix("Frames: "))
            .unwrap()
            .trim()
            .parse()
            .unwrap()
    };
    let motion = |bvh: &str| -> Vec<String> {
        bvh.lines()
            .skip_while(|l| !l.starts_with("Frame Time"))
            .skip(1)
            .map(str::to_string)
            .collect()
    };
    // the first second of the take: a complete file, the start of the whole one
    assert!(
        frames(&first) > 20 && frames(&first) < frames(&whole) / 2,
        "{}",
        frames(&first)
    );
    assert_eq!(motion(&first).len(), frames(&first));
    assert_eq!(motion(&first), motion(&whole)[..frames(&first)]);

    // a take is never overwritten
    let (ok, _, stderr) = run(&[
        "live",
        "--headless",
        "--seconds",
        "1",
        "--take",
        &text(&take),
    ]);
    assert!(!ok && stderr.contains("already exists"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_take_killed_mid_recording_keeps_every_frame_written() {
    let dir = scratch("sigkill");
    let take = dir.join("killed");
    let mut child = shapestudio()
        .args(["live", "--headless", "--take", &text(&take)])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let arm = take.join("left-arm.rsd");
    let started = Instant::now();
    // wait until a second or so of frames is on disk, then kill without warning
    let mut seen = 0;
    while seen < 64 + 150 * 92 {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "no take appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
        seen = std::fs::metadata(&arm).map(|m| m.len()).unwrap_or(0);
    }
    let before: Vec<u64> = shapewrap::BodyPart::ALL
        .iter()
        .map(|p| std::fs::metadata(takes::take::rsd_path(&take, *p)).map_or(0, |m| m.len()))
        .collect();
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();

    let opened = Take::open(&take).unwrap();
    assert_eq!(opened.tapes.len(), 8);
    for (mut tape, seen) in opened.tapes.into_iter().zip(before) {
        let record_len = tape.header().record_len() as u64;
        let on_disk_before = (seen.saturating_sub(64)) / record_len;
        let scan = tape.scan();
        assert!(scan.damaged.is_empty(), "{:?}", scan.damaged);
        assert!(
            scan.trailing_bytes < record_len,
            "at most the record being written is lost"
        );
        assert!(
            scan.intact >= on_disk_before && scan.intact > 0,
            "{}: {} records, {on_disk_before} were on disk before the kill",
            tape.path().display(),
            scan.intact
        );
        // numbered without gaps
        let last = tape.read(scan.intact - 1).unwrap();
        assert_eq!(u64::from(last.index), scan.intact - 1);
    }
    // and the killed take still makes joint data
    let gpo = dir.join("killed.txt");
    let (ok, stdout, stderr) = run(&["export", &text(&take), "--gpo", &text(&gpo)]);
    assert!(ok, "{stdout}\n{stderr}");
    assert!(std::fs::read_to_string(&gpo).unwrap().lines().count() > 50);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_names_the_damaged_record() {
    let dir = scratch("check");
    let take = dir.join("short");
    record_take(&take, "2");
    let head = take.join("head.rsd");
    let record_len = RsdReader::open(&head).unwrap().header().record_len();
    let mut bytes = std::fs::read(&head).unwrap();
    bytes[64 + 5 * record_len + 30] ^= 0x10; // one bit of record 5's counts
    std::fs::write(&head, bytes).unwrap();
    let (ok, stdout, stderr) = run(&["check", &text(&take)]);
    assert!(!ok, "{stdout}");
    assert!(
        stdout.contains("head.rsd: record 5 (byte ") && stdout.contains("checksum mismatch"),
        "{stdout}"
    );
    assert!(stderr.contains("1 damaged records"), "{stderr}");
    // the take still plays, without the damaged record
    let (ok, stdout, stderr) = run(&["export", &text(&take), "--gpo", &text(&dir.join("a.txt"))]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("1 damaged records skipped"), "{stdout}");
    // bad input: not a take
    let (ok, _, stderr) = run(&["export", &text(&dir), "--gpo", &text(&dir.join("b.txt"))]);
    assert!(!ok && stderr.contains("take.toml"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn play_takes_the_vcr_transport_on_standard_input() {
    use std::io::Write;
    let dir = scratch("play");
    let take = dir.join("short");
    record_take(&take, "2");
    let mut child = shapestudio()
        .args(["play", &text(&take), "--paused"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    stdin
        .write_all(b"seek 10\nfwd\nfwd\nback\nbogus\nrew\nseek 99999\nplay\n")
        .unwrap();
    drop(stdin); // end of input: the player stops once the take has played out
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    let frames: Vec<&str> = stdout
        .lines()
        .filter_map(|l| l.strip_prefix("frame "))
        .map(|l| l.split('/').next().unwrap())
        .collect();
    let total: usize = stdout
        .lines()
        .find_map(|l| l.split("): ").nth(1)?.split(" frames").next()?.parse().ok())
        .unwrap();
    let last = (total - 1).to_string();
    assert_eq!(
        frames,
        ["0", "10", "11", "12", "11", "0", last.as_str()],
        "{stdout}"
    );
    assert!(stdout.contains("`bogus`: the commands are"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_takes_frames_and_times_are_its_joint_datas_samples_in_check_and_play() {
    use std::io::Write;
    let dir = scratch("frames");
    let take = dir.join("walk");
    let gpo = dir.join("live.txt");
    // recorded live as a user does: the capture updates as each tape's frame arrives,
    // several updates to a sample
    let (ok, stdout, stderr) = run(&[
        "live",
        "--headless",
        "--seconds",
        "3",
        "--take",
        &text(&take),
        "--gpo",
        &text(&gpo),
    ]);
    assert!(ok, "{stdout}\n{stderr}");
    let stamps: Vec<f64> = std::fs::read_to_string(&gpo)
        .unwrap()
        .lines()
        .map(|l| l.split_whitespace().last().unwrap().parse().unwrap())
        .collect();
    let samples = stamps.len();
    assert!(samples > 50, "{samples} samples");
    let last_ms = *stamps.last().unwrap();

    // `check`: frame 0, then one per sample (and at most one after the last), over the
    // GPO's last time stamp (within one period)
    let (ok, stdout, _) = run(&["check", &text(&take)]);
    assert!(ok, "{stdout}");
    let (frames, seconds): (usize, f64) = stdout
        .lines()
        .find_map(|l| {
            let (frames, rest) = l.split_once(" frames, ")?;
            Some((frames.parse().ok()?, rest.split(" s").next()?.parse().ok()?))
        })
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(
        frames == samples + 1 || frames == samples + 2,
        "{frames} frames, {samples} samples"
    );
    assert!(
        seconds * 1000.0 >= last_ms - 0.5 && seconds * 1000.0 < last_ms + 10.0,
        "{seconds} s, the last sample at {last_ms} ms"
    );

    // `play`: the same count; a frame's time is its sample's time stamp; Step moves one
    let mut child = shapestudio()
        .args(["play", &text(&take), "--paused"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    write!(stdin, "seek 10\nfwd\nseek {samples}\n").unwrap();
    drop(stdin);
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    let landed: Vec<(usize, usize, f64)> = stdout
        .lines()
        .filter_map(|l| {
            let rest = l.strip_prefix("frame ")?;
            let (frame, rest) = rest.split_once('/')?;
            let mut words = rest.split_whitespace();
            let of = words.next()?.parse().ok()?;
            Some((frame.parse().ok()?, of, words.next()?.parse().ok()?))
        })
        .collect();
    let shown: Vec<usize> = landed.iter().map(|l| l.0).collect();
    assert_eq!(shown, [0, 10, 11, samples], "{stdout}");
    for (frame, of, seconds) in landed.into_iter().skip(1) {
        assert_eq!(of, frames, "{stdout}");
        let stamp = stamps[frame - 1];
        assert!(
            (seconds * 1000.0 - stamp).abs() <= 0.5 + 1e-6,
            "frame {frame} at {seconds} s, its sample's time stamp {stamp} ms"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
