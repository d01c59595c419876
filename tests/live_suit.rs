//! `shapestudio live --suit DIR` as a studio uses it: the simulated suit's tapes on
//! pseudo-terminals in any order, each found by the serial number in its frames and
//! captured with its own vendor files; a tape whose `.mst` does not match its frames is
//! reported and the others run.

mod common;

use common::shapestudio;
use common::sim::{shuffled, simulate};
use shapewrap::sim::SIM_SERIALS;
use shapewrap::BodyPart;
use std::path::{Path, PathBuf};
use std::process::Output;

fn serial(part: BodyPart) -> u16 {
    SIM_SERIALS[part.index()]
}

/// `shapestudio live --headless --suit SUIT --probe P…` and `more`.
fn live(suit: &Path, probe: &[PathBuf], more: &[&str]) -> Output {
    let mut command = shapestudio();
    command.args(["live", "--headless", "--suit"]).arg(suit);
    for path in probe {
        command.arg("--probe").arg(path);
    }
    command
        .args(more)
        .output()
        .expect("running shapestudio live")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Whether `live` said that this tape was found on this port, from its own `.mst`.
fn found_on(stdout: &str, part: BodyPart, pty: &Path) -> bool {
    let said = [
        part.name().to_string(),
        pty.display().to_string(),
        "tape".into(),
        serial(part).to_string(),
        "(from".into(),
        format!("tape-{}.mst)", serial(part)),
    ];
    stdout
        .lines()
        .any(|l| l.split_whitespace().eq(said.iter().map(String::as_str)))
}

/// The last status line.
fn last_status(stdout: &str) -> &str {
    stdout
        .lines()
        .rfind(|l| l.contains(" Hz "))
        .unwrap_or_else(|| panic!("no status line: {stdout}"))
}

#[test]
fn live_finds_the_suits_tapes_on_ports_in_any_order_and_captures() {
    let dir = tempfile::tempdir().unwrap();
    let parts = [
        BodyPart::LeftArm,
        BodyPart::Back,
        BodyPart::Head,
        BodyPart::LeftHand,
    ];
    let sim = simulate(&parts, &dir.path().join("ports"));
    // the simulator's own vendor files: a .mst and calibration file a tape (a glove's
    // part in its `[shapestudio] part` line, the SDK having no tapetype for it)
    let suit = &sim.calibration;
    let mut probe = shuffled(sim.tapes.iter().map(|(_, p)| p.clone()).collect());
    probe.push(sim.silent.clone());
    let probe = shuffled(probe);
    let gpo = dir.path().join("live.txt");
    let out = live(
        suit,
        &probe,
        &[
            "--home-after",
            "1",
            "--seconds",
            "3",
            "--gpo",
            gpo.to_str().unwrap(),
        ],
    );
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert!(out.status.success(), "{probe:?}: {stdout}{stderr}");
    for (part, pty) in &sim.tapes {
        assert!(found_on(&stdout, *part, pty), "{part} on {pty:?}: {stdout}");
    }
    assert!(!stderr.contains("warning"), "{stderr}");
    assert!(
        stdout.contains("homing captured for left-arm, back, head, left-hand"),
        "{stdout}"
    );
    let last = last_status(&stdout);
    assert!(last.contains("tapes 4/4"), "{last}");
    let samples = std::fs::read_to_string(&gpo).unwrap().lines().count();
    assert!(samples > 0, "{stdout}");
}

#[test]
fn a_tape_whose_mst_has_another_serial_is_reported_and_the_others_run() {
    let dir = tempfile::tempdir().unwrap();
    let sim = simulate(
        &[BodyPart::LeftArm, BodyPart::Back],
        &dir.path().join("ports"),
    );
    let suit = dir.path().join("suit");
    std::fs::create_dir(&suit).unwrap();
    for entry in std::fs::read_dir(&sim.calibration).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, suit.join(path.file_name().unwrap())).unwrap();
    }
    // the back's .mst names a tape that is not plugged in
    let (back, wrong) = (serial(BodyPart::Back), 999);
    let back_mst = suit.join(format!("tape-{back}.mst"));
    let settings = std::fs::read_to_string(&back_mst).unwrap();
    let changed = settings.replace(
        &format!("serial number {back}"),
        &format!("serial number {wrong}"),
    );
    assert_ne!(settings, changed);
    std::fs::write(&back_mst, changed).unwrap();
    let pty = |part: BodyPart| {
        sim.tapes
            .iter()
            .find(|(p, _)| *p == part)
            .unwrap()
            .1
            .clone()
    };
    let probe = shuffled(vec![pty(BodyPart::LeftArm), pty(BodyPart::Back)]);

    let out = live(&suit, &probe, &["--home-after", "0", "--seconds", "2"]);
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert!(out.status.success(), "{stdout}{stderr}");
    let not_found = format!(
        "warning: back tape {wrong} ({}) answers on no port",
        back_mst.display()
    );
    let unknown = format!(
        "warning: {}: tape {back} answers, and no .mst of the suit has that serial number",
        pty(BodyPart::Back).display()
    );
    for said in [not_found, unknown] {
        assert!(stderr.lines().any(|l| l == said), "{said}: {stderr}");
    }
    assert!(
        found_on(&stdout, BodyPart::LeftArm, &pty(BodyPart::LeftArm)),
        "{stdout}"
    );
    assert!(last_status(&stdout).contains("tapes 1/1"), "{stdout}");

    // no tape of the suit on any port: nothing to capture
    std::fs::remove_file(suit.join(format!("tape-{}.mst", serial(BodyPart::LeftArm)))).unwrap();
    let out = live(&suit, &probe, &["--seconds", "1"]);
    let stderr = text(&out.stderr);
    assert!(!out.status.success(), "{}", text(&out.stdout));
    assert!(
        stderr.contains(&format!(
            "no tape of the suit in {} answers on a port",
            suit.display()
        )),
        "{stderr}"
    );
}

#[test]
fn the_suit_is_the_calibration_folder_and_probe_needs_it() {
    let out = shapestudio()
        .args([
            "live",
            "--headless",
            "--suit",
            "a",
            "--calibration-dir",
            "b",
        ])
        .output()
        .unwrap();
    let stderr = text(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("cannot be used with"),
        "{stderr}"
    );
    let out = shapestudio()
        .args(["serve", "--probe", "/dev/null"])
        .output()
        .unwrap();
    let stderr = text(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("--suit"),
        "{stderr}"
    );
}

/// A tape whose link file does not give it the vendor's bones is named with what is
/// wrong, on standard error (the status line only counts problems); the others run.
#[test]
fn a_tape_whose_link_file_does_not_fit_is_named_and_the_others_run() {
    let dir = tempfile::tempdir().unwrap();
    let parts = [BodyPart::LeftArm, BodyPart::Back];
    let sim = simulate(&parts, &dir.path().join("ports"));
    // a copy of the simulator's suit folder, the back's link file without its last bone
    // (its sixth)
    let suit = dir.path().join("suit");
    std::fs::create_dir(&suit).unwrap();
    for entry in std::fs::read_dir(&sim.calibration).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, suit.join(path.file_name().unwrap())).unwrap();
    }
    let link = suit.join(format!("tape-{}.lin", serial(BodyPart::Back)));
    common::drop_last_bone(&link);
    let probe: Vec<PathBuf> = sim.tapes.iter().map(|(_, p)| p.clone()).collect();
    let out = live(&suit, &probe, &["--home-after", "1", "--seconds", "3"]);
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert!(out.status.success(), "{stdout}{stderr}");
    assert!(
        stderr.lines().any(|l| l.starts_with("back: ")
            && l.contains(&link.display().to_string())
            && l.contains("places 5 bones")),
        "{stdout}{stderr}"
    );
    assert!(stdout.contains("homing captured for left-arm"), "{stdout}");
    let last = last_status(&stdout);
    assert!(last.contains("problems 1"), "{last}");
}
