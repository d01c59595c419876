//! `shapestudio ports` as a studio uses it: the simulated suit's tapes on
//! pseudo-terminals in any order, each found by the serial number in its frames and
//! matched to its `.mst`.

mod common;

use common::shapestudio;
use common::sim::{shuffled, simulate};
use shapewrap::sim::SIM_SERIALS;
use shapewrap::vendor::tape_settings::tapetype_of;
use shapewrap::BodyPart;
use std::path::{Path, PathBuf};
use std::process::Output;

/// A `.mst` for a 115200-baud tape of this serial, sensors and body part, named after
/// its serial (the part comes from its tapetype alone).
fn write_mst(dir: &Path, part: BodyPart, serial: u16, sensors: usize) -> String {
    let regions = sensors / 2;
    let name = format!("tape-{serial}.mst");
    let text = format!(
        "[settings]\r\ncalibration file tape-{serial}.cal\r\ncom port COM{}\r\n\
         serial number {serial}\r\ndirect read 1\r\ninterp interval 2\r\n\
         num regions {regions}\r\nbend only 0\r\nlength (mm) {}\r\n\
         number of sensors {sensors}\r\nbaud rate 115200\r\nregion length{}\r\n\
         tapetype {}\r\n",
        part.index() + 3,
        60 * regions,
        " 60".repeat(regions),
        tapetype_of(part).expect("a body part with a tapetype"),
    );
    std::fs::write(dir.join(&name), text).unwrap();
    name
}

fn ports(args: &[&Path]) -> Output {
    let mut command = shapestudio();
    command.arg("ports");
    for arg in args {
        command.arg(arg);
    }
    command.output().expect("running shapestudio ports")
}

/// `--probe P` for each path.
fn probing<'a>(paths: impl IntoIterator<Item = &'a PathBuf>) -> Vec<&'a Path> {
    let flag = Path::new("--probe");
    paths
        .into_iter()
        .flat_map(|p| [flag, p.as_path()])
        .collect()
}

/// The line `ports` printed for this port.
fn line_of<'a>(stdout: &'a str, port: &Path) -> &'a str {
    let start = format!("{}  ", port.display());
    stdout
        .lines()
        .find(|l| l.starts_with(&start))
        .unwrap_or_else(|| panic!("no line for {}: {stdout}", port.display()))
}

/// The sensor count a line says.
fn sensors_in(line: &str) -> usize {
    let words: Vec<&str> = line.split_whitespace().collect();
    let at = words.iter().position(|w| w.starts_with("sensors")).unwrap();
    words[at - 1].parse().unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn each_tape_is_matched_to_its_port_by_serial_in_any_order() {
    let dir = tempfile::tempdir().unwrap();
    let parts = [
        BodyPart::LeftArm,
        BodyPart::RightLeg,
        BodyPart::Back,
        BodyPart::Head,
    ];
    let sim = simulate(&parts, &dir.path().join("ports"));
    let serial = |part: BodyPart| SIM_SERIALS[part.index()];

    // without a suit: each pty's tape, by what its frames say
    let mut probe: Vec<PathBuf> = shuffled(sim.tapes.iter().map(|(_, p)| p.clone()).collect());
    probe.push(sim.silent.clone());
    let out = ports(&probing(&probe));
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", text(&out.stderr));
    let mut sensors = Vec::new();
    for (part, pty) in &sim.tapes {
        let line = line_of(&stdout, pty);
        let said = format!("serial {}, ", serial(*part));
        assert!(
            line.contains(&said) && line.ends_with(", 115200 baud"),
            "{line}"
        );
        sensors.push((*part, sensors_in(line)));
    }
    assert_eq!(
        line_of(&stdout, &sim.silent),
        format!("{}  no answer", sim.silent.display())
    );

    // the suit: each tape's .mst, named for its serial, its part in its tapetype
    let suit = dir.path().join("suit");
    std::fs::create_dir(&suit).unwrap();
    let mut files = Vec::new();
    for (part, n) in &sensors {
        files.push((*part, write_mst(&suit, *part, serial(*part), *n)));
    }
    let mut probe = shuffled(probe);
    // a tape's link as well as its pty: one device, probed once
    probe.push(sim.links[0].1.clone());
    let mut args = vec![Path::new("--suit"), suit.as_path()];
    args.extend(probing(&probe));
    let out = ports(&args);
    let stdout = text(&out.stdout);
    assert!(
        out.status.success(),
        "{probe:?}: {stdout}{}",
        text(&out.stderr)
    );
    for ((part, pty), (_, file)) in sim.tapes.iter().zip(&files) {
        let line = line_of(&stdout, pty);
        let said = format!("serial {}, ", serial(*part));
        let placed = format!(", 115200 baud, {part} (from {file})");
        assert!(
            line.contains(&said) && line.ends_with(&placed),
            "{probe:?}: {line}"
        );
    }
    assert!(line_of(&stdout, &sim.silent).ends_with("  no answer"));
    let link = format!("{}  ", sim.links[0].1.display());
    assert!(!stdout.lines().any(|l| l.starts_with(&link)), "{stdout}");

    // a tape of the suit that is not plugged in: named, and the status says so
    let missing = BodyPart::RightArm;
    let file = write_mst(&suit, missing, serial(missing), 32);
    let out = ports(&args);
    let stdout = text(&out.stdout);
    assert!(!out.status.success(), "{stdout}");
    let said = format!(
        "right-arm tape {} ({}) answers on no port",
        serial(missing),
        suit.join(&file).display()
    );
    assert!(stdout.lines().any(|l| l == said), "{said}: {stdout}");
    for (part, pty) in &sim.tapes {
        assert!(
            line_of(&stdout, pty).contains(&format!(", {part} (from ")),
            "{stdout}"
        );
    }
    assert!(
        text(&out.stderr).contains("not every tape of the suit"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn a_serial_no_mst_has_is_reported_and_a_folder_without_tapes_refused() {
    let dir = tempfile::tempdir().unwrap();
    let sim = simulate(&[BodyPart::Back, BodyPart::Head], &dir.path().join("ports"));
    let suit = dir.path().join("suit");
    std::fs::create_dir(&suit).unwrap();
    let out = ports(&[Path::new("--suit"), &suit]);
    assert!(!out.status.success());
    assert!(
        text(&out.stderr).contains("holds no .mst files"),
        "{}",
        text(&out.stderr)
    );

    // only the back's .mst: the head's serial is of no tape of the suit, which is whole
    let back = SIM_SERIALS[BodyPart::Back.index()];
    let (_, back_pty) = sim
        .tapes
        .iter()
        .find(|(p, _)| *p == BodyPart::Back)
        .unwrap();
    let (_, head_pty) = sim
        .tapes
        .iter()
        .find(|(p, _)| *p == BodyPart::Head)
        .unwrap();
    let probe = [head_pty.clone(), back_pty.clone()];
    let first = ports(&probing(&probe));
    let sensors = sensors_in(line_of(&text(&first.stdout), back_pty));
    let file = write_mst(&suit, BodyPart::Back, back, sensors);
    let mut args = vec![Path::new("--suit"), suit.as_path()];
    args.extend(probing(&probe));
    let out = ports(&args);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", text(&out.stderr));
    assert!(
        line_of(&stdout, back_pty).ends_with(&format!("back (from {file})")),
        "{stdout}"
    );
    let head = SIM_SERIALS[BodyPart::Head.index()];
    let said = format!(
        "{}: tape {head} answers, and no .mst of the suit has that serial number",
        head_pty.display()
    );
    assert!(stdout.lines().any(|l| l == said), "{said}: {stdout}");
    assert!(
        line_of(&stdout, head_pty).ends_with(" 115200 baud"),
        "{stdout}"
    );
}
