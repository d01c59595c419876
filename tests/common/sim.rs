//! A running `shapestudio simulate` for the tests that find its tapes on their ports:
//! its ptys, and an order of them of each run's own.

use super::shapestudio;
use shapewrap::BodyPart;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};

/// A running `shapestudio simulate`: each tape's pty, and a pty with no tape behind it.
pub struct Simulated {
    pub child: Child,
    /// `(part, pty)`, the pty as its link leads to it (a name that says nothing of the
    /// part).
    pub tapes: Vec<(BodyPart, PathBuf)>,
    pub links: Vec<(BodyPart, PathBuf)>,
    /// The trigger line: a pty that answers no poll.
    pub silent: PathBuf,
    /// Where it wrote its tapes' `.mst` and calibration files.
    pub calibration: PathBuf,
}

impl Drop for Simulated {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

pub fn simulate(parts: &[BodyPart], links: &Path) -> Simulated {
    let mut command = shapestudio();
    command.args(["simulate", "--motion", "homing", "--no-pacing"]);
    for part in parts {
        command.args(["--part", part.name()]);
    }
    // a trigger line that never pulses in the test's time
    command.args(["--trigger-every", "3600", "--seconds", "120", "--link-dir"]);
    let mut child = command
        .arg(links)
        .stdout(Stdio::piped())
        .spawn()
        .expect("running shapestudio simulate");
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let (mut tapes, mut link_paths, mut silent) = (Vec::new(), Vec::new(), None);
    let mut calibration = None;
    for line in lines.by_ref() {
        let line = line.unwrap();
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["calibration", dir] => calibration = Some(PathBuf::from(dir)),
            ["trigger", link, ..] => {
                silent = Some(PathBuf::from(link));
                break;
            }
            [part, link, target] if link.starts_with('/') => {
                let part = BodyPart::from_name(part).expect("a part's name");
                let pty = target.trim_start_matches('(').trim_end_matches(')');
                tapes.push((part, PathBuf::from(pty)));
                link_paths.push((part, PathBuf::from(link)));
            }
            _ => {}
        }
    }
    // read all it prints, so that it never blocks on its standard output
    std::thread::spawn(move || lines.for_each(drop));
    assert_eq!(tapes.len(), parts.len(), "{tapes:?}");
    Simulated {
        child,
        tapes,
        links: link_paths,
        silent: silent.expect("the trigger line's path"),
        calibration: calibration.expect("the calibration folder"),
    }
}

/// The ptys in an order of their own each run (no two runs of a test need agree).
pub fn shuffled(mut paths: Vec<PathBuf>) -> Vec<PathBuf> {
    let mut state = u64::from(std::process::id()) | 1;
    for i in (1..paths.len()).rev() {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        paths.swap(i, (state >> 33) as usize % (i + 1));
    }
    paths
}
