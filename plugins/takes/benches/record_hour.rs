//! Recording an hour of raw data (simulated, as fast as the disk takes it): 360,000
//! ticks of all eight tapes at 100 Hz through the recorder the studio uses. Prints the
//! peak resident memory's growth (goal < 50 MB) and the rate; the take is deleted after.
//! `cargo bench -p shapestudio-takes --bench record_hour [-- SECONDS]`

use shapewrap::protocol::{DecodeStats, TapeFrame};
use shapewrap::reader::ReceivedFrame;
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyModel, BodyPart, Calibrations, HomingCounts, Subject, TapeReadings};
use std::time::{Duration, Instant};
use takes::recorder::RawRecorder;

/// Peak resident set size so far, in kB (Linux).
fn peak_rss_kb() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

fn main() {
    let seconds: u64 = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(3600);
    let performer = SimPerformer::new(Subject::default(), 1);
    // a second of walk, repeated: the recorder's cost does not depend on the counts
    let second: Vec<Vec<Vec<u16>>> = (0..100)
        .map(|k| performer.all_counts(Motion::Walk, k as f32 / 100.0))
        .collect();
    let calibrations = Calibrations(std::array::from_fn(|i| {
        Some(performer.calibration(BodyPart::ALL[i]).clone())
    }));
    let dir = std::env::temp_dir().join(format!("record-hour-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let model = BodyModel::new(Subject::default(), 5);
    let base = Instant::now();
    let before = peak_rss_kb();
    let mut recorder = RawRecorder::start(
        &dir,
        100.0,
        &model,
        &HomingCounts::default(),
        &calibrations,
        &TapeReadings::default(),
    )
    .expect("a new take");
    let started = Instant::now();
    let mut frames = Vec::with_capacity(8);
    for tick in 0..seconds * 100 {
        frames.clear();
        let counts = &second[(tick % 100) as usize];
        for part in BodyPart::ALL {
            let serial = calibrations.0[part.index()].as_ref().unwrap().serial;
            frames.push(ReceivedFrame {
                part,
                frame: TapeFrame::new(serial, &counts[part.index()]),
                received: base + Duration::from_millis(tick * 10),
                decode: DecodeStats::default(),
            });
        }
        let problems = recorder.record(&frames);
        assert!(problems.is_empty(), "{problems:?}");
    }
    let elapsed = started.elapsed();
    let recorded = recorder.frames();
    assert!(recorder.finish().is_empty());
    let growth_kb = peak_rss_kb().saturating_sub(before);
    let bytes: u64 = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.metadata().map_or(0, |m| m.len()))
        .sum();
    println!(
        "recorded {seconds} s of 8 tapes: {recorded} frames, {:.0} MB, in {:.1} s ({:.0}× real time); peak RSS growth {:.1} MB",
        bytes as f64 / 1e6,
        elapsed.as_secs_f64(),
        seconds as f64 / elapsed.as_secs_f64(),
        growth_kb as f64 / 1024.0
    );
    let _ = std::fs::remove_dir_all(&dir);
}
