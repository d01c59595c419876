//! The command line as a user runs it.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{run, shapestudio, spawn_until};

/// The status lines' rate column.
fn rates(stdout: &str) -> Vec<f32> {
    stdout
        .lines()
        .filter(|l| l.contains(" Hz "))
        .filter_map(|l| {
            l.split(" Hz")
                .next()?
                .split_whitespace()
                .last()?
                .parse()
                .ok()
        })
        .collect()
}

#[test]
fn live_headless_runs_on_the_simulated_suit() {
    let (ok, stdout, stderr) = run(&["live", "--headless", "--seconds", "4"]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("flat offsets captured"), "{stdout}");
    assert!(
        stdout.contains("homing captured for left-arm, right-arm"),
        "{stdout}"
    );
    let last = stdout
        .lines()
        .rfind(|l| l.contains(" Hz "))
        .expect("status lines");
    assert!(
        last.contains("tapes 8/8") && last.contains("dropped 0") && last.contains(" homed"),
        "{last}"
    );
    assert!(
        last.contains("| Hips ") && last.contains("| LeftWrist "),
        "{last}"
    );
    let rate = *rates(&stdout).last().unwrap();
    assert!((80.0..=120.0).contains(&rate), "{rate} Hz");
}

#[test]
fn live_reads_tapes_that_simulate_puts_on_serial_ports() {
    let dir = std::env::temp_dir().join(format!("cli-sim-{}", std::process::id()));
    let mut sim = shapestudio()
        .args([
            "simulate", "--part", "left-arm", "--part", "back", "--motion", "homing",
        ])
        .args(["--seconds", "30", "--link-dir"])
        .arg(&dir)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(sim.stdout.take().unwrap()).lines();
    let mut ports = Vec::new();
    let mut calibration = None;
    for line in lines.by_ref() {
        let line = line.unwrap();
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            [part, path, _] if path.starts_with('/') => ports.push(format!("{part}={path}")),
            ["calibration", dir] => {
                calibration = Some(dir.to_string());
                break;
            }
            _ => {}
        }
    }
    assert_eq!(ports.len(), 2, "{ports:?}");
    let mut args = vec!["live".to_string(), "--headless".into()];
    for port in &ports {
        args.extend(["--port".into(), port.clone()]);
    }
    args.extend(["--calibration-dir".into(), calibration.unwrap()]);
    args.extend([
        "--home-after".into(),
        "1".into(),
        "--seconds".into(),
        "3.5".into(),
    ]);
    let out = shapestudio().args(&args).output().unwrap();
    let _ = sim.kill();
    let _ = sim.wait();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("homing in 1"), "{stdout}");
    assert!(
        stdout.contains("homing captured for left-arm, back"),
        "{stdout}"
    );
    let last = stdout.lines().rfind(|l| l.contains(" Hz ")).unwrap();
    assert!(
        last.contains("tapes 2/2") && last.contains("dropped 0"),
        "{last}"
    );
    // paced at 115200 baud like real tapes, 100 polls a second still fit
    let rate = *rates(&stdout).last().unwrap();
    assert!((80.0..=120.0).contains(&rate), "{rate} Hz");
}

#[test]
fn a_missing_port_is_reported_not_fatal() {
    let cal = std::env::temp_dir();
    let started = Instant::now();
    let (ok, stdout, stderr) = run(&[
        "live",
        "--headless",
        "--port",
        "left-leg=/dev/does-not-exist",
        "--calibration-dir",
        cal.to_str().unwrap(),
        "--home-after",
        "0",
        "--seconds",
        "2",
    ]);
    assert!(ok, "{stderr}");
    assert!(started.elapsed() < Duration::from_secs(30));
    let last = stdout.lines().rfind(|l| l.contains(" Hz ")).unwrap();
    assert!(
        last.contains("tapes 0/1") && last.contains("problems 1"),
        "{last}"
    );
}

#[test]
fn the_studio_without_a_display_says_so() {
    let out = shapestudio()
        .args(["live", "--seconds", "5"])
        .env_remove("DISPLAY")
        .env(
            "XDG_CONFIG_HOME",
            std::env::temp_dir().join("no-display-config"),
        )
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("no X display") && stderr.contains("--headless"),
        "{stderr}"
    );
}

#[test]
fn bad_options_get_clear_errors() {
    let (ok, _, stderr) = run(&["live", "--port", "elbow=/dev/ttyS0"]);
    assert!(!ok);
    assert!(stderr.contains("`elbow` is not a body part"), "{stderr}");
    let (ok, _, stderr) = run(&["live", "--port", "back"]);
    assert!(!ok && stderr.contains("is not PART=PATH"), "{stderr}");
    let (ok, _, stderr) = run(&["live", "--port", "back=/a", "--port", "back=/b"]);
    assert!(
        !ok && stderr.contains("back is given two ports"),
        "{stderr}"
    );
    let (ok, _, stderr) = run(&["live", "--port", "back=/dev/ttyS0"]);
    assert!(!ok && stderr.contains("--calibration-dir"), "{stderr}");
    let (ok, _, stderr) = run(&["simulate", "--motion", "dance"]);
    assert!(
        !ok && stderr.contains("`dance` is not a motion"),
        "{stderr}"
    );
    let (ok, _, stderr) = run(&["live", "--subject", "/nonexistent/ana.toml"]);
    assert!(
        !ok && stderr.contains("cannot read subject file /nonexistent/ana.toml"),
        "{stderr}"
    );
}

#[test]
fn serve_refuses_no_clients_and_the_windows_options_as_usage_errors() {
    for (args, said) in [
        (
            &["serve", "--max-clients", "0"][..],
            "invalid value '0' for '--max-clients <MAX_CLIENTS>'",
        ),
        // it runs headless (`--headless` is still taken): the window's options are
        // not its own
        (
            &["serve", "--avatar", "a.glb"],
            "unexpected argument '--avatar' found",
        ),
    ] {
        let out = shapestudio().args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(said), "{args:?}: {stderr}");
    }
}

#[test]
fn ports_lists_without_failing() {
    let (ok, stdout, stderr) = run(&["ports"]);
    assert!(ok, "{stderr}");
    assert!(!stdout.is_empty());
}

#[test]
fn live_records_joint_data_from_homing_on() {
    let dir = std::env::temp_dir();
    let (gpo, bvh) = (
        dir.join(format!("live-{}.txt", std::process::id())),
        dir.join(format!("live-{}.bvh", std::process::id())),
    );
    let (ok, stdout, stderr) = run(&[
        "live",
        "--headless",
        "--seconds",
        "3",
        "--gpo",
        gpo.to_str().unwrap(),
        "--bvh",
        bvh.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("recording joint data"), "{stdout}");
    let lines = std::fs::read_to_string(&gpo).unwrap().lines().count();
    let parsed = bvh_anim::from_bytes(std::fs::read(&bvh).unwrap()).expect("bvh_anim reads it");
    assert_eq!(parsed.frames().len(), lines, "one sample in each file");
    // 100 samples a second from homing (about a second in) to the end
    assert!((100..300).contains(&lines), "{lines} samples");
    assert!(stdout.contains(&format!("recorded {lines} samples to {}", bvh.display())));
    let _ = (std::fs::remove_file(gpo), std::fs::remove_file(bvh));
}

#[test]
fn ctrl_c_completes_the_joint_data_files() {
    let bvh = std::env::temp_dir().join(format!("interrupted-{}.bvh", std::process::id()));
    // once it records, a second more
    let (mut child, lines) = spawn_until(
        &["live", "--headless", "--bvh", bvh.to_str().unwrap()],
        "recording joint data",
    );
    std::thread::sleep(Duration::from_secs(1));
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let rest: Vec<String> = lines.map_while(Result::ok).collect();
    assert!(child.wait().unwrap().success());
    assert!(rest.iter().any(|l| l.starts_with("recorded ")), "{rest:?}");
    let parsed = bvh_anim::from_bytes(std::fs::read(&bvh).unwrap()).expect("a complete BVH");
    // about a second of samples (fewer on a loaded machine)
    assert!(
        parsed.frames().len() > 10,
        "{} frames",
        parsed.frames().len()
    );
    let _ = std::fs::remove_file(bvh);
}

#[test]
fn out_of_range_numbers_are_refused_by_the_parser_with_the_range() {
    let out = std::env::temp_dir().join(format!("cli-range-{}.txt", std::process::id()));
    let out = out.to_str().unwrap();
    let shots = std::env::temp_dir().join(format!("cli-range-shots-{}", std::process::id()));
    let shots = shots.to_str().unwrap();
    // each would otherwise run (for a few seconds at most), panic or hang
    let cases: &[(&[&str], &str)] = &[
        (&["live", "--headless", "--seconds", "-1"], "--seconds"),
        (&["live", "--headless", "--seconds", "1e300"], "--seconds"),
        (
            &[
                "live",
                "--headless",
                "--seconds",
                "3",
                "--home-after",
                "inf",
            ],
            "--home-after",
        ),
        (
            &["live", "--headless", "--seconds", "3", "--rate", "1e-300"],
            "--rate",
        ),
        (
            &["live", "--screenshot", shots, "--screenshot-at", "2,inf"],
            "--screenshot-at",
        ),
        (
            &["serve", "--seconds", "3", "--client-timeout", "1e300"],
            "--client-timeout",
        ),
        (
            &["serve", "--seconds", "3", "--max-request-rate", "1e-300"],
            "--max-request-rate",
        ),
        (
            &["serve", "--seconds", "3", "--vmc-rate", "nan"],
            "--vmc-rate",
        ),
        (
            &["export", "/nonexistent", "--until", "1e300", "--gpo", out],
            "--until",
        ),
        (
            &["export", "--sim", "walk", "--seconds", "-5", "--gpo", out],
            "--seconds",
        ),
        (
            &["export", "--sim", "walk", "--rate", "1e-300", "--gpo", out],
            "--rate",
        ),
        (&["listen", "--count", "0", "--renew", "inf"], "--renew"),
        (
            &["listen", "--count", "0", "--per-sample", "1e-300"],
            "--per-sample",
        ),
        (&["listen", "--count", "0", "--seconds", "inf"], "--seconds"),
        (
            &[
                "trigger",
                "--tape-trigger",
                "--seconds",
                "3",
                "--stop-after-seconds",
                "1e300",
            ],
            "--stop-after-seconds",
        ),
        (
            &["simulate", "--seconds", "1", "--trigger-every", "0"],
            "--trigger-every",
        ),
        (&["simulate", "--seconds", "1", "--noise", "-3"], "--noise"),
        (
            &["simulate", "--seconds", "1", "--garbage", "2"],
            "--garbage",
        ),
        (
            &["simulate", "--seconds", "1", "--cycle", "1e300"],
            "--cycle",
        ),
        (&["simulate", "--seconds", "-1"], "--seconds"),
    ];
    for (args, flag) in cases {
        let (ok, stdout, stderr) = run(args);
        assert!(!ok, "{args:?} was taken: {stdout}");
        assert!(
            stderr.contains(flag) && stderr.contains("out of range ("),
            "{args:?}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    // the edges of a range are in it
    let (ok, _, stderr) = run(&[
        "simulate",
        "--seconds",
        "0",
        "--garbage",
        "1",
        "--noise",
        "0",
    ]);
    assert!(ok, "{stderr}");
}

#[test]
fn a_settings_time_limit_out_of_range_is_refused_naming_the_file_and_key() {
    let dir = common::scratch("settings-range");
    let file = dir.join("output-settings.toml");
    let path = common::text(&file);
    let (ok, _, stderr) = run(&[
        "settings",
        "--file",
        &path,
        "trigger.stop_after_seconds=1e300",
    ]);
    assert!(!ok, "1e300 s was taken");
    assert!(
        stderr.contains("stop_after_seconds") && stderr.contains("not from 0.01 to 1000000"),
        "{stderr}"
    );
    assert!(!file.exists(), "nothing is saved");
    std::fs::write(&file, "[trigger]\nstop_after_seconds = 1e300\n").unwrap();
    let (ok, _, stderr) = run(&["settings", "--file", &path]);
    assert!(!ok, "the file was taken");
    assert!(
        stderr.contains(&file.display().to_string())
            && stderr.contains("stop_after_seconds = 1e300"),
        "{stderr}"
    );
    // printed as written, not as 301 digits
    assert!(!stderr.contains("0000000000"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    std::fs::remove_file(&file).unwrap();
    let (ok, stdout, stderr) = run(&["settings", "--file", &path, "trigger.stop_after_seconds=30"]);
    assert!(ok && stdout.contains("stop_after_seconds = 30"), "{stderr}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_take_whose_tape_files_give_no_layout_is_refused_naming_the_file() {
    let dir = common::scratch("short-calibration");
    let take = dir.join("take");
    let take_path = common::text(&take);
    let (ok, stdout, stderr) = run(&["live", "--headless", "--seconds", "4", "--take", &take_path]);
    assert!(ok && take.exists(), "{stdout}{stderr}");
    // one tape's link file with its last bone taken off: valid on its own, but not the
    // vendor's bones for that tape
    let mut links: Vec<_> = std::fs::read_dir(&take)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "lin"))
        .collect();
    links.sort();
    let link = links
        .first()
        .expect("a tape's link file in the take")
        .clone();
    let bones = shapewrap::vendor::link_file::LinkFile::read(&link)
        .unwrap()
        .bone_count();
    common::drop_last_bone(&link);
    let gpo = common::text(&dir.join("out.txt"));
    for args in [
        vec!["export", take_path.as_str(), "--gpo", gpo.as_str()],
        vec!["play", take_path.as_str()],
        vec!["check", take_path.as_str()],
    ] {
        let out = shapestudio().args(&args).output().unwrap();
        // `play` says why on its transport's output, then fails
        let said = String::from_utf8_lossy(&out.stdout) + String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {said}");
        assert!(
            said.contains(&link.display().to_string())
                && said.contains(&format!("places {} bones", bones - 1)),
            "{args:?}: {said}"
        );
        assert!(!said.contains("panicked"), "{args:?}: {said}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_capture_that_cannot_raise_its_priority_says_so_on_the_status_line() {
    let bin = env!("CARGO_BIN_EXE_shapestudio");
    let root = Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false);
    // without CAP_SYS_NICE and with no real-time or nice allowance, as a user may run it
    let mut command = Command::new("prlimit");
    command.args(["--rtprio=0", "--nice=0", "--"]);
    if root {
        command.args(["setpriv", "--bounding-set=-sys_nice", "--"]);
    }
    let out = command
        .arg(bin)
        .args(["live", "--headless", "--seconds", "3"])
        .output()
        .expect("prlimit and setpriv (util-linux) run the capture");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("capture thread: normal priority")
            && stdout.contains("reader threads of left-arm")
            && stdout.contains("not permitted"),
        "{stdout}"
    );
    let last = stdout.lines().rfind(|l| l.contains(" Hz ")).unwrap();
    assert!(last.contains("normal priority"), "{last}");
}

#[test]
fn a_take_whose_tape_calibration_has_a_huge_coefficient_is_refused_naming_the_file() {
    let dir = common::scratch("huge-coefficient");
    let take = dir.join("take");
    let take_path = common::text(&take);
    let (ok, stdout, stderr) = run(&["live", "--headless", "--seconds", "4", "--take", &take_path]);
    assert!(ok && take.exists(), "{stdout}{stderr}");
    let file = std::fs::read_dir(&take)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "cal"))
        .expect("a tape's calibration in the take");
    // a hand edit: finite, so it passed the old check, and every limb of it came out zero
    let text = std::fs::read_to_string(&file).unwrap();
    let line = text.lines().find(|l| l.starts_with("bend top pp")).unwrap();
    let mut values: Vec<&str> = line.split(' ').collect();
    values[5] = "1e38"; // region 2, after `bend top pp`
    std::fs::write(&file, text.replace(line, &values.join(" "))).unwrap();
    let gpo = common::text(&dir.join("out.txt"));
    for args in [
        vec!["check", take_path.as_str()],
        vec!["export", take_path.as_str(), "--gpo", gpo.as_str()],
    ] {
        let out = shapestudio().args(&args).output().unwrap();
        let said = String::from_utf8_lossy(&out.stdout) + String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?}: {said}");
        assert!(
            said.contains(&file.display().to_string())
                && said.contains("region 2 (counting from 0): bend top pp is 1e38"),
            "{args:?}: {said}"
        );
        assert!(!said.contains("panicked"), "{args:?}: {said}");
    }
    // and a take whose poll rate is out of range says so as written, not in 300 digits
    let meta = take.join("take.toml");
    let text = std::fs::read_to_string(&meta).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("rate_hz = "))
        .expect("the take's rate")
        .to_string();
    std::fs::write(&meta, text.replace(&line, "rate_hz = 1e-300")).unwrap();
    let out = shapestudio().args(["check", &take_path]).output().unwrap();
    let said = String::from_utf8_lossy(&out.stdout) + String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{said}");
    assert!(
        said.contains("rate_hz is 1e-300") && !said.contains("0000000000"),
        "{said}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// The thread each system ran on, by schedule.
#[derive(bevy::prelude::Resource, Default)]
struct Threads(Vec<(&'static str, std::thread::ThreadId)>);

#[test]
fn the_capture_apps_systems_run_on_the_thread_that_updates_it() {
    use bevy::prelude::*;
    use shapestudio::app::{headless_app, LiveOptions, Source};
    // built here with the root crate's features, `multi_threaded` among them, as the
    // studio's capture thread and `shapestudio live` build it
    let mut app = headless_app(LiveOptions {
        source: Source::Simulated {
            motion: shapewrap::sim::Motion::Walk,
        },
        subject: Default::default(),
        calibration_dir: None,
        poll_hz: 100.0,
        interval: None,
        run_for: None,
        record: Default::default(),
        take: None,
        remote_trigger: None,
        remote_trigger_from: None,
        takes_dir: "takes".into(),
        outputs: Default::default(),
    })
    .unwrap();
    fn record(name: &'static str) -> impl FnMut(ResMut<Threads>) {
        move |mut threads: ResMut<Threads>| {
            threads.0.push((name, std::thread::current().id()));
        }
    }
    app.init_resource::<Threads>()
        .add_systems(First, record("First"))
        .add_systems(PreUpdate, (record("PreUpdate"), record("PreUpdate 2")))
        .add_systems(Update, (record("Update"), record("Update 2")))
        .add_systems(PostUpdate, (record("PostUpdate"), record("PostUpdate 2")))
        .add_systems(Last, (record("Last"), record("Last 2")));
    let here = std::thread::current().id();
    for _ in 0..50 {
        app.update();
    }
    let threads = &app.world().resource::<Threads>().0;
    assert_eq!(threads.len(), 50 * 9);
    let elsewhere: Vec<_> = threads.iter().filter(|(_, t)| *t != here).collect();
    assert!(elsewhere.is_empty(), "on other threads: {elsewhere:?}");
}

#[test]
fn convert_calibration_turns_former_files_into_a_suit_folder_once() {
    use shapewrap::calibration::former::{FormerCalibration, RegionCalibration};
    let dir = common::scratch("convert-calibration");
    let former = FormerCalibration {
        serial: 5001,
        bend_only: false,
        flat_offsets: vec![32_768.0; 32],
        regions: vec![RegionCalibration::uniform([1e-4, -1e-4, 1e-4, 1e-4]); 16],
    };
    former.save(&dir).unwrap();
    let folder = common::text(&dir);
    // the live path meeting the former files names the command
    let suit = shapewrap::vendor::suit::Suit::read(&dir).unwrap_err();
    assert!(
        suit.to_string().contains("shapestudio convert-calibration"),
        "{suit}"
    );
    let (ok, stdout, stderr) = run(&["convert-calibration", &folder]);
    assert!(ok, "{stdout}{stderr}");
    assert!(
        stdout.contains("tape 5001:") && stdout.contains("hibend_up/down 1.0"),
        "{stdout}"
    );
    let calibration = shapewrap::TapeCalibration::load_for(&dir, 5001).unwrap();
    assert_eq!(calibration.region_count(), 16);
    // never over what is there
    let (ok, stdout, stderr) = run(&["convert-calibration", &folder]);
    assert!(!ok && stderr.contains("exists already"), "{stdout}{stderr}");
    let _ = std::fs::remove_dir_all(dir);
}
