//! What the command-line tests share: running `shapestudio` as a user does.
#![allow(dead_code)]

pub mod sim;

use std::io::{BufRead, BufReader, Lines};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdout, Command, Stdio};
use std::time::{Duration, Instant};

pub fn shapestudio() -> Command {
    Command::new(env!("CARGO_BIN_EXE_shapestudio"))
}

/// Runs to the end: success, stdout, stderr.
pub fn run(args: &[&str]) -> (bool, String, String) {
    let out = shapestudio()
        .args(args)
        .output()
        .expect("running shapestudio");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A fresh, empty folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shapestudio-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn text(path: &Path) -> String {
    path.to_str().unwrap().to_string()
}

/// Starts `shapestudio` with `args` and reads its output until a line contains
/// `marker` (at most 30 s); returns it running, and the rest of its output.
pub fn spawn_until(args: &[&str], marker: &str) -> (Child, Lines<BufReader<ChildStdout>>) {
    let mut child = shapestudio()
        .args(args)
        .stdout(Stdio::piped())
        .spawn()
        .expect("running shapestudio");
    let started = Instant::now();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    for line in lines.by_ref() {
        if line.unwrap().contains(marker) {
            break;
        }
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "never saw `{marker}`"
        );
    }
    (child, lines)
}

/// A loopback UDP port free a moment ago.
pub fn free_port() -> u16 {
    std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Rewrites the link file `link` with its last bone's tape length 0 (the line's other
/// items and the file's other lines as they were): a valid file, with one bone fewer
/// than the vendor's tape of its type has.
pub fn drop_last_bone(link: &Path) {
    let text = std::fs::read_to_string(link).unwrap();
    let text: String = text
        .split_inclusive('\n')
        .map(|line| {
            if !line.starts_with("tape_bonelength_mm") {
                return line.to_owned();
            }
            let mut tokens: Vec<&str> = line.split_whitespace().collect();
            let last = tokens
                .iter()
                .rposition(|t| t.parse::<f64>().is_ok_and(|v| v > 0.0))
                .expect("a bone with tape");
            tokens[last] = "0.000000";
            tokens.join(" ") + "\r\n"
        })
        .collect();
    std::fs::write(link, text).unwrap();
}
