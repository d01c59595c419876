//! `shapestudio simulate`: the simulated suit on pseudo-terminals, one a tape, their
//! paths printed (for `live --port`), its tapes' calibration files written; optionally
//! a trigger line that sends a break on a timer, and a walk through the motion library.

use crate::cli::subject::load_subject;
use crate::cli::values::{Ranged, BODY_PART, MOTION, SECONDS};
use anyhow::{Context, Result};
use clap::builder::TypedValueParser;
use clap::Args;
use shapewrap::sim::{Motion, SimConfig, SimSuit, SimTriggerLine};
use shapewrap::BodyPart;
use std::path::PathBuf;
use std::time::{Duration, Instant};

#[derive(Args)]
pub struct SimulateArgs {
    /// The motion to play.
    #[arg(long, default_value = "walk", value_parser = MOTION)]
    motion: Motion,
    /// Step through the whole motion library, this many seconds each.
    #[arg(long, value_name = "SECONDS", value_parser = Ranged::new(0.1, 3600.0, "s"), allow_negative_numbers = true)]
    cycle: Option<f64>,
    /// Which tapes to simulate (default: all eight).
    #[arg(long = "part", value_parser = BODY_PART)]
    parts: Vec<BodyPart>,
    /// Gaussian noise on every count (standard deviation, counts).
    // a count is about 1e-4 rad
    #[arg(long, default_value_t = SimConfig::default().noise_counts, value_parser = Ranged::new(0.0, 1000.0, "counts").map(|v| v as f32), allow_negative_numbers = true)]
    noise: f32,
    /// Probability that a response carries a burst of garbage bytes.
    #[arg(long, default_value_t = SimConfig::default().garbage, value_parser = Ranged::new(0.0, 1.0, "as a probability"), allow_negative_numbers = true)]
    garbage: f64,
    /// Answer as fast as possible instead of at 115200 baud.
    #[arg(long)]
    no_pacing: bool,
    /// Also a trigger line (a pty linked as LINK_DIR/trigger) that sends a break this often.
    #[arg(long, value_name = "SECONDS", value_parser = Ranged::new(0.01, 3600.0, "s"), allow_negative_numbers = true)]
    trigger_every: Option<f64>,
    /// Where to put the port links (default: a fresh folder under the temp dir).
    #[arg(long, value_name = "DIR")]
    link_dir: Option<PathBuf>,
    /// Where to write the simulated tapes' calibration files (default: LINK_DIR/calibration).
    #[arg(long, value_name = "DIR")]
    calibration_dir: Option<PathBuf>,
    /// The performer's subject file: ours (TOML) or ShapeRecorder's.
    #[arg(long, value_name = "FILE")]
    subject: Option<PathBuf>,
    /// Chooses the simulated suit's fit and calibration.
    #[arg(long, default_value_t = SimConfig::default().seed)]
    seed: u64,
    /// Stop after this many seconds (default: run until interrupted).
    #[arg(long, value_parser = SECONDS, allow_negative_numbers = true)]
    seconds: Option<f64>,
}

/// A break on the trigger line every `every` (`--trigger-every`).
struct TriggerTimer {
    line: SimTriggerLine,
    every: Duration,
    last: Instant,
}

pub fn run(args: SimulateArgs) -> Result<()> {
    let defaults = SimConfig::default();
    let mut config = SimConfig {
        subject: load_subject(args.subject.as_deref())?,
        seed: args.seed,
        motion: args.motion,
        noise_counts: args.noise,
        garbage: args.garbage,
        // a real tape's serial line, unless `--no-pacing`
        pace_baud: defaults.pace_baud.filter(|_| !args.no_pacing),
        ..defaults
    };
    if !args.parts.is_empty() {
        config.parts = args.parts;
    }
    config.link_dir = args.link_dir;
    let sim = SimSuit::start(config)?;
    let calibration_dir = args
        .calibration_dir
        .unwrap_or_else(|| sim.link_dir().join("calibration"));
    sim.write_calibrations(&calibration_dir)
        .context("writing the simulated tapes' calibration files")?;
    println!(
        "simulated ShapeWrap suit, {} tapes, playing {}",
        sim.parts().len(),
        sim.motion()
    );
    for (part, path) in sim.ports() {
        let target = std::fs::read_link(&path).unwrap_or_default();
        println!("{part:>10}  {}  ({})", path.display(), target.display());
    }
    println!("calibration {}", calibration_dir.display());
    let mut trigger = match args.trigger_every {
        Some(every) => {
            let line =
                SimTriggerLine::start(&sim.port_path(BodyPart::Back).with_file_name("trigger"))
                    .context("making the trigger pty")?;
            println!(
                "   trigger  {}  (a break every {every} s)",
                line.path().display()
            );
            Some(TriggerTimer {
                line,
                // in range: its value parser refuses the rest
                every: Duration::from_secs_f64(every),
                last: Instant::now(),
            })
        }
        None => None,
    };
    // in range: their value parsers refuse the rest
    let cycle = args.cycle.map(Duration::from_secs_f64);
    let run_for = args.seconds.map(Duration::from_secs_f64);
    let started = Instant::now();
    let mut next_motion = Instant::now();
    let mut library = Motion::LIBRARY.iter().cycle();
    loop {
        if let Some(timer) = &mut trigger {
            if timer.last.elapsed() >= timer.every {
                timer.last += timer.every;
                timer.line.pulse().context("pulsing the trigger pty")?;
                println!("trigger");
            }
        }
        if let Some(cycle) = cycle {
            if Instant::now() >= next_motion {
                let motion = *library.next().expect("the library cycles");
                sim.set_motion(motion);
                println!("playing {motion}");
                next_motion += cycle;
            }
        }
        if run_for.is_some_and(|limit| started.elapsed() >= limit) {
            println!("{} polls answered", sim.polls_answered());
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}
