//! `shapestudio trigger` as a user runs it: breaks on a trigger pty make numbered takes
//! of N samples each, and each take's joint data is written into its folder once it
//! closes.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

fn wait_for(lines: &mpsc::Receiver<String>, seen: &mut Vec<String>, what: &str) {
    let started = Instant::now();
    while !seen.iter().any(|l| l.contains(what)) {
        let left = Duration::from_secs(60).saturating_sub(started.elapsed());
        match lines.recv_timeout(left) {
            Ok(line) => seen.push(line),
            Err(_) => panic!("never saw `{what}`:\n{}", seen.join("\n")),
        }
    }
}

#[test]
fn triggers_make_numbered_takes_with_their_joint_data() {
    let dir = std::env::temp_dir().join(format!("shapestudio-trigger-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut line = shapewrap::sim::SimTriggerLine::start(&dir.join("trigger")).unwrap();
    let base = dir.join("shot");
    let mut child = Command::new(env!("CARGO_BIN_EXE_shapestudio"))
        .args(["trigger", "--trigger-port"])
        .arg(line.path())
        .args([
            "--stop-after-samples",
            "60",
            "--export",
            "gpo",
            "--export",
            "bvh",
            "--base",
        ])
        .arg(&base)
        .args(["--headless", "--seconds", "30"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let (tx, lines) = mpsc::channel();
    let stdout = child.stdout.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let mut seen = Vec::new();
    wait_for(&lines, &mut seen, "trigger armed");
    for n in 1..=2 {
        line.pulse().unwrap();
        wait_for(
            &lines,
            &mut seen,
            &format!("joint data of {}{n}:", base.display()),
        );
    }
    child.kill().unwrap();
    child.wait().unwrap();

    for n in 1..=2 {
        let take = dir.join(format!("shot{n}"));
        let gpo = std::fs::read_to_string(take.join(format!("shot{n}.txt"))).unwrap();
        let samples = gpo.lines().count();
        // joint data is sampled at 100 Hz of the take's own time, at most once a frame
        // (a loaded machine polls slower)
        let player = takes::TakePlayer::new(takes::Take::open(&take).unwrap());
        let span = player.frame_time(player.len() - 1) - player.frame_time(1);
        let on_the_grid = (span.as_secs_f64() * 100.0) as usize + 1;
        assert!(
            samples + 3 >= on_the_grid.min(60) && samples <= on_the_grid.max(61) + 3,
            "shot{n}: {samples} samples over {span:?}"
        );
        let bvh = std::fs::read_to_string(take.join(format!("shot{n}.bvh"))).unwrap();
        let parsed = bvh_anim::from_str(&bvh).unwrap();
        assert_eq!(parsed.frames().len(), samples);
        // 60 samples of each tape after frame 0
        let opened = takes::Take::open(&take).unwrap();
        assert_eq!(opened.tapes.len(), 8);
        assert!(opened.tapes.iter().all(|t| t.len() <= 61));
        assert!(opened.tapes.iter().any(|t| t.len() == 61));
    }
    assert!(!dir.join("shot3").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
