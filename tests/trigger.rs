//! `shapestudio trigger` as a user runs it: breaks on a trigger pty make numbered takes
//! of N samples each, and each take's joint data is written into its folder once it
//! closes, by one export thread for them all; stop rules given together close a take
//! at whichever comes first.

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc, Mutex};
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
        // joint data is sampled at 100 Hz of the take's own time, at most once an update
        // of the recording: on a loaded machine, which polls slower and takes in several
        // frames of a tape at once, fewer than the grid holds. The take's frames are its
        // joint data's samples (frame 0 the state before; the last one may be the
        // updates after the last sample)
        let player = takes::TakePlayer::new(takes::Take::open(&take).unwrap());
        let span = player.frame_time(player.len() - 1) - player.frame_time(1);
        let on_the_grid = (span.as_secs_f64() * 100.0) as usize + 1;
        assert!(
            samples <= on_the_grid.max(61) + 3,
            "shot{n}: {samples} samples over {span:?}"
        );
        assert!(
            samples + 2 == player.len() || samples + 1 == player.len(),
            "shot{n}: {samples} samples, {} frames in the take",
            player.len()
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

/// `shapestudio trigger` on a fresh trigger pty, its output lines coming in.
struct Session {
    child: Child,
    line: shapewrap::sim::SimTriggerLine,
    lines: mpsc::Receiver<String>,
    seen: Vec<String>,
    dir: PathBuf,
    /// Lines seen when the last break was written.
    pulsed_at_line: Option<usize>,
}

impl Session {
    fn start(name: &str, args: &[&str]) -> Session {
        let dir = std::env::temp_dir().join(format!("shapestudio-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let line = shapewrap::sim::SimTriggerLine::start(&dir.join("trigger")).unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_shapestudio"))
            .args(["trigger", "--trigger-port"])
            .arg(line.path())
            .args(args)
            .arg("--base")
            .arg(dir.join("shot"))
            .args(["--headless", "--seconds", "60"])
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
        let mut session = Session {
            child,
            line,
            lines,
            seen: Vec::new(),
            dir,
            pulsed_at_line: None,
        };
        session.wait_for("trigger armed");
        session
    }

    fn wait_for(&mut self, what: &str) {
        wait_for(&self.lines, &mut self.seen, what);
    }

    /// A break, well past the debounce gap after the last one. The gap is timed from
    /// when the studio's reader read the last break, so the caller first waits for what
    /// that trigger did (a take started or closed: checked here), and the next break
    /// comes three gaps after that, however late the reader was on a loaded machine.
    fn pulse(&mut self) {
        if let Some(at) = self.pulsed_at_line {
            let taken = self.seen[at..]
                .iter()
                .any(|l| l.contains("recording raw data to") || l.contains(" raw frames"));
            assert!(
                taken,
                "the last trigger was not seen taken before the next:\n{}",
                self.seen.join("\n")
            );
            std::thread::sleep(3 * takes::trigger::DEBOUNCE);
        }
        self.line.pulse().unwrap();
        self.pulsed_at_line = Some(self.seen.len());
    }

    fn take(&self, n: u32) -> PathBuf {
        self.dir.join(format!("shot{n}"))
    }

    /// The take's notice once it closed ("take DIR: N raw frames").
    fn closed(&mut self, n: u32) -> String {
        let what = format!("take {}:", self.take(n).display());
        self.wait_for(&what);
        self.seen
            .iter()
            .find(|l| l.contains(&what))
            .unwrap()
            .clone()
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// The ids of a process's threads named `name`, sampled every millisecond until stopped.
fn watch_threads(pid: u32, name: &'static str) -> (Arc<AtomicBool>, Arc<Mutex<BTreeSet<u64>>>) {
    let stop = Arc::new(AtomicBool::new(false));
    let seen = Arc::new(Mutex::new(BTreeSet::new()));
    let (stop_, seen_) = (stop.clone(), seen.clone());
    std::thread::spawn(move || {
        let tasks = PathBuf::from(format!("/proc/{pid}/task"));
        while !stop_.load(Ordering::Relaxed) {
            for task in std::fs::read_dir(&tasks).into_iter().flatten().flatten() {
                let comm = std::fs::read_to_string(task.path().join("comm")).unwrap_or_default();
                if comm.trim_end() == name {
                    let tid = task.file_name().to_string_lossy().parse().unwrap_or(0);
                    seen_.lock().unwrap().insert(tid);
                }
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    });
    (stop, seen)
}

fn records(take: &Path) -> Vec<u64> {
    let opened = takes::Take::open(take).unwrap();
    opened.tapes.iter().map(|t| t.len()).collect()
}

#[test]
fn closed_takes_are_exported_by_one_worker_thread() {
    // samples and a time limit together: the samples come first
    let args = ["--stop-after-samples", "10", "--stop-after-seconds", "3600"];
    let mut session = Session::start("trigger-queue", &[&args[..], &["--export", "gpo"]].concat());
    let (stop, workers) = watch_threads(session.child.id(), "take export");
    let takes = 4;
    for n in 1..=takes {
        session.pulse();
        session.closed(n);
    }
    for n in 1..=takes {
        let what = format!("joint data of {}:", session.take(n).display());
        session.wait_for(&what);
    }
    // the worker waits for more, so it is still there to be seen
    std::thread::sleep(Duration::from_millis(50));
    stop.store(true, Ordering::Relaxed);
    let workers = workers.lock().unwrap().clone();
    assert_eq!(workers.len(), 1, "export threads: {workers:?}");
    for n in 1..=takes {
        let take = session.take(n);
        let gpo = take.join(format!("shot{n}.txt"));
        let gpo = std::fs::read_to_string(&gpo).unwrap_or_else(|e| panic!("{gpo:?}: {e}"));
        assert!(gpo.lines().count() > 0, "shot{n}");
        // 10 samples of a tape after frame 0, long before the hour
        assert!(
            records(&take).iter().all(|n| *n <= 11),
            "{:?}",
            records(&take)
        );
        assert!(records(&take).contains(&11));
    }
}

#[test]
fn the_second_trigger_closes_a_take_before_its_samples() {
    let args = ["--stop-after-samples", "100000", "--stop-on-second-trigger"];
    let mut session = Session::start("trigger-either", &args);
    session.pulse();
    session.wait_for("recording raw data to");
    session.pulse();
    let closed = session.closed(1);
    let frames = records(&session.take(1));
    assert!(frames.iter().all(|n| *n < 100_001), "{closed}: {frames:?}");
    // line noise is no trigger: 64 NULs start no take
    session.line.noise(&[0; 64]).unwrap();
    session.pulse();
    session.wait_for(&format!(
        "recording raw data to {}",
        session.take(2).display()
    ));
    assert!(!session.take(3).exists());
    // the status line counts what the line carried
    session
        .wait_for("trigger port 3 triggers (0 debounced), 64 data bytes, 0 framing/parity errors");
}

#[test]
fn a_bad_remote_trigger_source_is_refused_by_name() {
    let out = Command::new(env!("CARGO_BIN_EXE_shapestudio"))
        .args(["live", "--headless", "--remote-trigger", "127.0.0.1:0"])
        .args(["--remote-trigger-from", "10.0.0.1/33"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--remote-trigger-from")
            && stderr.contains("/33 is longer than the 32 bits"),
        "{stderr}"
    );
}

#[test]
fn no_take_number_left_is_a_clear_error() {
    let dir = std::env::temp_dir().join(format!("shapestudio-last-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("take4294967295")).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_shapestudio"))
        .args(["trigger", "--tape-trigger", "--base"])
        .arg(dir.join("take"))
        .args(["--headless", "--seconds", "5"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("take: the highest take number there is 4294967295"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_trigger_that_could_record_nothing_is_a_usage_error() {
    // refused by the parser: clap's usage error (2), before anything starts
    for (args, said) in [
        (
            &["trigger", "--seconds", "5"][..],
            "the following required arguments were not provided:\n  <--trigger-port <PATH>|--tape-trigger>",
        ),
        (
            &["trigger", "--tape-trigger", "--stop-after-samples", "0"],
            "invalid value '0' for '--stop-after-samples <N>': 0 would record nothing",
        ),
        (
            &["trigger", "--tape-trigger", "--export", "fbx"],
            "invalid value 'fbx' for '--export <FORMAT>': `fbx` is not a joint-data format (one of bvh, c3d, gpo, mobu, pbt)",
        ),
        // the window's options are not the trigger's (it runs headless)
        (
            &["trigger", "--tape-trigger", "--window-size", "800x600"],
            "unexpected argument '--window-size' found",
        ),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_shapestudio"))
            .args(args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(said), "{args:?}: {stderr}");
    }
}
