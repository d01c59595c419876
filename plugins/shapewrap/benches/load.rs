//! Capture under load: the simulated suit (eight tapes, paced at 115200 baud, polled at
//! 100 Hz), its reader threads and a capture app (the suit pipeline updated as each
//! frame arrives, as the live capture runs it) while 0, 2, 4 and 8 busy processes
//! (`yes > /dev/null`) keep the cores full: the readers and the capture at normal
//! priority, as before `raise_thread_priority`, then raised, as they run now. The
//! simulator's threads stand in for the tapes' own processors, which never wait for the
//! host: they raise themselves in both cases alike, so that only the capture side
//! differs. Prints, per case, the poll rate each tape achieved
//! (mean and slowest), the frames dropped on the line or the queue, the polls missing
//! against 100 Hz and the longest wait between two frames of one tape.
//!
//! `cargo bench -p shapewrap --bench load`; `LOAD_BENCH_SECONDS` sets each case's length
//! (default 4 s), `LOAD_BENCH_BUSY` the loads (default `0,2,4,8`).

use bevy_app::App;
use shapewrap::reader::{raise_thread_priority, ReaderConfig, SuitReader};
use shapewrap::sim::{Motion, SimConfig, SimSuit};
use shapewrap::{BodyPart, CalibrationDir, ShapeWrapPlugin, SuitInput, TapeStatuses};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const POLL_HZ: f64 = 100.0;

/// Busy processes, killed when dropped.
struct Busy(Vec<Child>);

impl Busy {
    fn start(n: usize) -> Busy {
        Busy(
            (0..n)
                .map(|_| {
                    Command::new("yes")
                        .stdout(Stdio::null())
                        .spawn()
                        .expect("running yes")
                })
                .collect(),
        )
    }
}

impl Drop for Busy {
    fn drop(&mut self) {
        for child in &mut self.0 {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

struct Outcome {
    rate_mean: f64,
    rate_min: f64,
    dropped: u64,
    missing: u64,
    longest_gap: Duration,
    updates_per_s: f64,
    priority: String,
}

/// One case: a fresh suit, readers and capture app for `seconds`, measured after a
/// second to connect.
fn run_case(raised: bool, seconds: f64) -> Outcome {
    let cal = tempfile::tempdir().unwrap();
    let sim = SimSuit::start(SimConfig {
        motion: Motion::Walk,
        ..SimConfig::default()
    })
    .unwrap();
    sim.write_calibrations(cal.path()).unwrap();
    let ports = sim.port_configs();
    let cal_dir = cal.path().to_path_buf();
    // the capture on a thread of its own, as the studio runs it, so that its priority
    // is this case's alone
    std::thread::spawn(move || {
        let capture_priority = if raised {
            raise_thread_priority()
        } else {
            Err("normal priority: not asked for".into())
        };
        let reader = SuitReader::start(
            ports,
            ReaderConfig {
                poll_hz: POLL_HZ,
                raise_priority: raised,
                ..ReaderConfig::default()
            },
        );
        let events = reader.events().clone();
        let mut app = App::new();
        app.add_plugins(ShapeWrapPlugin)
            .insert_resource(SuitInput(reader))
            .insert_resource(CalibrationDir(Some(cal_dir)));
        let update = |app: &mut App| {
            // as the live capture: update as soon as a frame is there, or every 5 ms
            let mut select = crossbeam_channel::Select::new();
            select.recv(&events);
            let _ = select.ready_timeout(Duration::from_millis(5));
            app.update();
        };
        let connect = Instant::now() + Duration::from_secs(1);
        while Instant::now() < connect {
            update(&mut app);
        }
        let frames = |app: &App| -> Vec<(u64, u64)> {
            let statuses = app.world().resource::<TapeStatuses>();
            BodyPart::ALL
                .iter()
                .map(|p| (statuses.get(*p).frames, statuses.get(*p).dropped))
                .collect()
        };
        let queue_before = app.world().resource::<SuitInput>().0.queue_drops();
        let before = frames(&app);
        let mut last_frame = [Instant::now(); 8];
        let mut seen = before.iter().map(|f| f.0).collect::<Vec<_>>();
        let mut longest_gap = Duration::ZERO;
        let mut updates = 0u64;
        let started = Instant::now();
        let until = started
            + Duration::try_from_secs_f64(seconds)
                .expect("LOAD_BENCH_SECONDS: a number of seconds");
        while Instant::now() < until {
            update(&mut app);
            updates += 1;
            let now = Instant::now();
            for (i, (count, _)) in frames(&app).into_iter().enumerate() {
                if count != seen[i] {
                    seen[i] = count;
                    longest_gap = longest_gap.max(now - last_frame[i]);
                    last_frame[i] = now;
                }
            }
        }
        let elapsed = started.elapsed().as_secs_f64();
        let after = frames(&app);
        let rates: Vec<f64> = before
            .iter()
            .zip(&after)
            .map(|(b, a)| (a.0 - b.0) as f64 / elapsed)
            .collect();
        let dropped = before
            .iter()
            .zip(&after)
            .map(|(b, a)| a.1 - b.1)
            .sum::<u64>()
            + (app.world().resource::<SuitInput>().0.queue_drops() - queue_before);
        let expected = (POLL_HZ * elapsed) as u64 * 8;
        let got: u64 = before.iter().zip(&after).map(|(b, a)| a.0 - b.0).sum();
        let input = &app.world().resource::<SuitInput>().0;
        let readers_raised = BodyPart::ALL
            .iter()
            .filter(|p| matches!(input.priority(**p), Some(Ok(_))))
            .count();
        let priority = match (&capture_priority, readers_raised) {
            (Ok(how), 8) => format!("raised: {how:?}"),
            (Err(_), _) if !raised => "normal (as before)".to_string(),
            (capture, n) => format!("readers raised {n}/8, capture {capture:?}"),
        };
        Outcome {
            rate_mean: rates.iter().sum::<f64>() / rates.len() as f64,
            rate_min: rates.iter().cloned().fold(f64::INFINITY, f64::min),
            dropped,
            missing: expected.saturating_sub(got),
            longest_gap,
            updates_per_s: updates as f64 / elapsed,
            priority,
        }
    })
    .join()
    .unwrap()
}

fn main() {
    // `cargo bench` passes --bench; `cargo test --benches` runs it once, briefly
    let quick = !std::env::args().any(|a| a == "--bench");
    let seconds: f64 = std::env::var("LOAD_BENCH_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(if quick { 1.0 } else { 4.0 });
    let loads: Vec<usize> = std::env::var("LOAD_BENCH_BUSY")
        .ok()
        .map(|s| s.split(',').filter_map(|n| n.trim().parse().ok()).collect())
        .unwrap_or_else(|| if quick { vec![0] } else { vec![0, 2, 4, 8] });
    println!(
        "capture under load: 8 tapes polled at {POLL_HZ} Hz, {seconds} s a case, {} cores",
        std::thread::available_parallelism().map_or(0, |n| n.get())
    );
    println!(
        "{:>5}  {:<24} {:>9} {:>9} {:>8} {:>8} {:>9} {:>10}",
        "busy", "priority", "mean Hz", "min Hz", "dropped", "missing", "gap ms", "updates/s"
    );
    for busy in loads {
        for raised in [false, true] {
            let _load = Busy::start(busy);
            let o = run_case(raised, seconds);
            println!(
                "{busy:>5}  {:<24} {:>9.1} {:>9.1} {:>8} {:>8} {:>9.1} {:>10.0}",
                o.priority,
                o.rate_mean,
                o.rate_min,
                o.dropped,
                o.missing,
                o.longest_gap.as_secs_f64() * 1000.0,
                o.updates_per_s
            );
        }
    }
}
