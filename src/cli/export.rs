//! `shapestudio export`: joint data offline, without the suit: a raw take (recorded
//! with `live --take`) or a simulated motion solved into the files asked for.

use crate::cli::files::FileArgs;
use crate::cli::subject::load_subject;
use crate::cli::values::{Named, BODY_PART, MOTION, RATE, SECONDS};
use anyhow::{bail, Result};
use clap::Args;
use shapestudio::offline::{export_simulated, export_take, stop_flag, SimExport, TakeExport};
use shapewrap::reader::ReaderConfig;
use shapewrap::sim::{Motion, SimConfig};
use shapewrap::BodyPart;
use std::path::PathBuf;
use std::time::Duration;

/// A motion to export: any but `flat`, which the simulated suit lies in to calibrate.
const EXPORTED_MOTION: Named<Motion> = MOTION.except(
    "flat",
    "is the tapes lying on a table, not a performance to export",
);

#[derive(Args)]
pub struct ExportArgs {
    /// The take folder to export (recorded with `live --take`).
    #[arg(
        value_name = "TAKE",
        required_unless_present = "sim",
        conflicts_with = "sim"
    )]
    take: Option<PathBuf>,
    /// Instead of a take: a simulated motion.
    #[arg(long, value_parser = EXPORTED_MOTION)]
    sim: Option<Motion>,
    /// From a take: stop at this many seconds into it.
    #[arg(long, value_name = "SECONDS", value_parser = SECONDS, allow_negative_numbers = true, conflicts_with = "sim")]
    until: Option<f64>,
    /// With --sim: how long a take to make.
    // its default is no conflict: clap checks only the flags given
    #[arg(long, default_value_t = 10.0, value_parser = SECONDS, allow_negative_numbers = true, conflicts_with = "take")]
    seconds: f64,
    /// Samples per second.
    // as the suit is polled by default (`live --rate`)
    #[arg(long, default_value_t = ReaderConfig::default().poll_hz, value_parser = RATE, allow_negative_numbers = true)]
    rate: f64,
    /// Which tapes the suit has (default: all eight).
    #[arg(long = "part", value_parser = BODY_PART)]
    parts: Vec<BodyPart>,
    #[command(flatten)]
    files: FileArgs,
    /// The performer's subject file: ours (TOML) or ShapeRecorder's.
    #[arg(long, value_name = "FILE")]
    subject: Option<PathBuf>,
    /// Chooses the simulated suit's fit and calibration.
    #[arg(long, default_value_t = SimConfig::default().seed)]
    seed: u64,
    /// With --sim: also the simulator's true joints into this file, in the Global
    /// Position and Orientation layout, to compare the solve's with.
    #[arg(long, value_name = "FILE", conflicts_with = "take")]
    truth: Option<PathBuf>,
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
        truth: args.truth,
    };
    let samples = export_simulated(&job)?;
    for path in job.files.paths() {
        println!("{samples} samples of {} to {}", job.motion, path.display());
    }
    if let Some(path) = &job.truth {
        println!(
            "{samples} samples of {}'s truth to {}",
            job.motion,
            path.display()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::error::ErrorKind;
    use clap::{CommandFactory, Parser};

    #[derive(Parser)]
    struct Export {
        #[command(flatten)]
        args: ExportArgs,
    }

    fn refused(flags: &[&str]) -> Option<(ErrorKind, String)> {
        let args = std::iter::once("export").chain(flags.iter().copied());
        Export::try_parse_from(args)
            .err()
            .map(|e| (e.kind(), e.to_string()))
    }

    #[test]
    fn flat_is_refused_by_the_parser_and_listed_nowhere() {
        let (kind, said) = refused(&["--sim", "flat"]).unwrap();
        assert_eq!(kind, ErrorKind::ValueValidation);
        assert!(
            said.contains("`flat` is the tapes lying on a table, not a performance to export"),
            "{said}"
        );
        assert_eq!(refused(&["--sim", "homing"]), None);
        // unwrapped, so that the help ends on one line
        let help = Export::command().term_width(0).render_help().to_string();
        assert!(
            help.contains(
                "a simulated motion [possible values: homing, idle, arm-wave, walk, squat, reach, \
                 finger-curl, deep-flexion, arms-overhead, torso-twist, touch-floor, wrist-roll]"
            ),
            "{help}"
        );
    }

    #[test]
    fn a_flag_of_the_other_source_is_refused_not_ignored() {
        let (kind, said) = refused(&["--sim", "walk", "--until", "2"]).unwrap();
        assert_eq!(kind, ErrorKind::ArgumentConflict);
        assert!(said.contains("--until") && said.contains("--sim"), "{said}");
        let (kind, said) = refused(&["take", "--seconds", "2"]).unwrap();
        assert_eq!(kind, ErrorKind::ArgumentConflict);
        assert!(
            said.contains("--seconds") && said.contains("[TAKE]"),
            "{said}"
        );
        // each with its own source, and the default of --seconds no conflict
        assert_eq!(refused(&["take", "--until", "2"]), None);
        assert_eq!(refused(&["take"]), None);
        assert_eq!(refused(&["--sim", "walk", "--seconds", "2"]), None);
    }
}
