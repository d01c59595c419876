//! `shapestudio serve` and `shapestudio listen` as a user runs them.

mod common;
use common::{free_port, shapestudio, spawn_until};

/// Starts `serve` with `extra`, waits until it serves, and returns it.
fn serve(port: u16, extra: &[&str]) -> std::process::Child {
    let bind = format!("127.0.0.1:{port}");
    let mut args = vec!["serve", "--headless", "--seconds", "20", "--bind", &bind];
    args.extend(extra);
    // serving once the suit is homed
    let (child, lines) = spawn_until(&args, "homing captured");
    std::thread::spawn(move || lines.for_each(drop));
    child
}

fn listen(port: u16, extra: &[&str]) -> Vec<Vec<f64>> {
    let out = std::env::temp_dir().join(format!("listen-{port}.txt"));
    let status = shapestudio()
        .args(["listen", "--server"])
        .arg(format!("127.0.0.1:{port}"))
        .args(["--seconds", "15", "--out"])
        .arg(&out)
        .args(extra)
        .status()
        .unwrap();
    assert!(status.success());
    let text = std::fs::read_to_string(&out).unwrap();
    let _ = std::fs::remove_file(out);
    text.lines()
        .map(|l| l.split(' ').map(|v| v.parse().unwrap()).collect())
        .collect()
}

#[test]
fn listen_receives_the_served_lines() {
    let port = free_port();
    let mut server = serve(port, &[]);
    let lines = listen(port, &["--count", "100"]);
    assert_eq!(lines.len(), 100);
    for line in &lines {
        assert_eq!(line.len(), 223, "the full suit's GPO columns");
    }
    // at the poll rate: the time stamps 10 ms apart
    let times: Vec<f64> = lines.iter().map(|l| *l.last().unwrap()).collect();
    let steps = times
        .windows(2)
        .filter(|w| (w[1] - w[0] - 10.0).abs() < 6.0)
        .count();
    assert!(steps > 80, "{times:?}");
    server.kill().unwrap();
    server.wait().unwrap();
}

#[test]
fn per_sample_mode_and_motionbuilder_lines() {
    let port = free_port();
    let mut server = serve(port, &["--per-sample", "--format", "mobu"]);
    let lines = listen(port, &["--per-sample", "50", "--count", "20"]);
    assert_eq!(lines.len(), 20);
    for line in &lines {
        assert_eq!(line.len(), 256, "the MotionBuilder columns");
    }
    server.kill().unwrap();
    server.wait().unwrap();
}

/// The lines `listen ARGS` saves, into a file of its own (`name`).
fn lines_from(port: u16, name: &str, args: &[&str]) -> Vec<String> {
    let out = std::env::temp_dir().join(format!("listen-{port}-{name}.txt"));
    let status = shapestudio()
        .args(["listen", "--server"])
        .arg(format!("127.0.0.1:{port}"))
        .arg("--out")
        .arg(&out)
        .args(args)
        .status()
        .unwrap();
    assert!(status.success());
    let text = std::fs::read_to_string(&out).unwrap();
    let _ = std::fs::remove_file(out);
    text.lines().map(str::to_owned).collect()
}

#[test]
fn serve_caps_clients_per_host_and_says_so_on_the_status_line() {
    // numbers the server cannot use are refused before it starts
    for (flag, value) in [
        ("--max-clients-per-host", "0"),
        ("--max-bytes-per-host", "10"),
    ] {
        let (ok, _, stderr) = common::run(&["serve", flag, value]);
        assert!(
            !ok && stderr.contains(flag) && stderr.contains(value),
            "{stderr}"
        );
    }
    let port = free_port();
    let bind = format!("127.0.0.1:{port}");
    let (mut server, lines) = spawn_until(
        &[
            "serve",
            "--headless",
            "--seconds",
            "20",
            "--bind",
            &bind,
            "--max-clients-per-host",
            "1",
            "--client-timeout",
            "0.5",
        ],
        "homing captured",
    );
    let (tx, status) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in lines.map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    // the first client stays (on loopback none expires, whatever the timeout): it
    // renews only every 10 s, and gets lines all along
    let first = std::thread::spawn(move || {
        lines_from(
            port,
            "first",
            &["--count", "300", "--renew", "10", "--seconds", "15"],
        )
    });
    std::thread::sleep(std::time::Duration::from_secs(1));
    let second = lines_from(port, "second", &["--seconds", "2"]);
    assert!(second.is_empty(), "a second client of this host got lines");
    assert_eq!(first.join().unwrap().len(), 300);
    let refused = status
        .iter()
        .find(|l| l.contains("host full"))
        .expect("a status line naming the refusals");
    assert!(
        refused.contains("(") && refused.contains("host full"),
        "{refused}"
    );
    server.kill().unwrap();
    server.wait().unwrap();
}
