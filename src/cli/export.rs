//! `shapestudio export`: joint data offline, without the suit: a raw take (recorded
//! with `live --take`) or a simulated motion solved into the files asked for.

use crate::cli::files::FileArgs;
use crate::cli::subject::load_subject;
use crate::cli::values::{BODY_PART, MOTION, RATE, SECONDS};
use anyhow::{bail, Result};
use clap::Args;
use shapestudio::offline::{export_simulated, export_take, stop_flag, SimExport, TakeExport};
use shapewrap::sim::Motion;
use shapewrap::BodyPart;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Args)]
pub struct ExportArgs {
    /// The take folder to export (recorded with `live --take`).
    #[arg(
        value_name = "TAKE",
        required_unless_present = "sim",
        conflicts_with = "sim"
    )]
    take: Option<PathBuf>,
    /// Instead of a take: a simulated motion (homing, idle, arm-wave, walk, squat, reach).
    // the names listed by hand: `flat` is a motion, but not one to export
    #[arg(long, value_parser = MOTION, hide_possible_values = true)]
    sim: Option<Motion>,
    /// From a take: stop at this many seconds into it.
    #[arg(long, value_name = "SECONDS", value_parser = SECONDS, allow_negative_numbers = true)]
    until: Option<f64>,
    /// With --sim: how long a take to make.
    #[arg(long, default_value_t = 10.0, value_parser = SECONDS, allow_negative_numbers = true)]
    seconds: f64,
    /// Samples per second.
    #[arg(long, default_value_t = 100.0, value_parser = RATE, allow_negative_numbers = true)]
    rate: f64,
    /// Which tapes the suit has (default: all eight).
    #[arg(long = "part", value_parser = BODY_PART)]
    parts: Vec<BodyPart>,
    #[command(flatten)]
    files: FileArgs,
    /// The performer's subject file (TOML).
    #[arg(long, value_name = "FILE")]
    subject: Option<PathBuf>,
    /// Chooses the simulated suit's fit and calibration.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

pub fn run(args: ExportArgs) -> Result<()> {
    let files = args.files.files();
    if files.is_empty() {
        bail!("nothing to write: give {} with a file", FileArgs::flags());
    }
    let Some(motion) = args.sim else {
        let take = args.take.expect("clap requires a take without --sim");
        let job = TakeExport {
            take: take.clone(),
            files,
            // in range: its value parser refuses the rest
            until: args.until.map(Duration::from_secs_f64),
            quiet: false,
        };
        let samples = export_take(&job, &stop_flag())?;
        for path in job.files.paths() {
            println!(
                "{samples} samples of {} to {}",
                take.display(),
                path.display()
            );
        }
        return Ok(());
    };
    if motion == Motion::Flat {
        bail!("`flat` is the tapes lying on a table, not a performance to export");
    }
    let job = SimExport {
        motion,
        seconds: args.seconds,
        rate_hz: args.rate,
        parts: if args.parts.is_empty() {
            BodyPart::ALL.to_vec()
        } else {
            args.parts
        },
        subject: load_subject(args.subject.as_deref())?,
        seed: args.seed,
        files,
    };
    let samples = export_simulated(&job)?;
    for path in job.files.paths() {
        println!("{samples} samples of {} to {}", job.motion, path.display());
    }
    Ok(())
}
