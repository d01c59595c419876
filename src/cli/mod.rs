//! The command line: [`Cli`] and its subcommands, one file each (its clap `Args` and
//! its `run`); the argument groups they share ([`capture::CaptureArgs`], with
//! [`files::FileArgs`], is the capture of `live`, `serve` and `trigger`;
//! [`window::WindowArgs`] is `live`'s alone), and the value parsers that check every
//! value ([`values`]).

mod capture;
mod check;
mod convert_calibration;
mod export;
mod files;
mod import_raw;
mod listen;
mod live;
mod play;
mod ports;
mod serve;
mod settings;
mod simulate;
mod subject;
mod suit;
mod tape;
mod trigger;
mod values;
mod window;

use anyhow::Result;
use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "shapestudio",
    version,
    about = "Motion capture with Measurand's ShapeWrap II suit"
)]
pub struct Cli {
    // none: `live` with its defaults (the studio window)
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Capture live: the suit's pose, one status line per second.
    Live(live::LiveArgs),
    /// Run the simulated suit on pseudo-terminals and print their paths.
    Simulate(simulate::SimulateArgs),
    /// Record joint data offline: a raw take (or a simulated motion) into joint-data files.
    Export(export::ExportArgs),
    /// Check a take's raw files: frames per tape, damaged records.
    Check(check::CheckArgs),
    /// Play a take through the pipeline, with the VCR transport typed on standard input.
    Play(play::PlayArgs),
    /// Capture live (or play a take) and serve each sample over UDP (the output server).
    Serve(serve::ServeArgs),
    /// Ask an output server for data and print or save the lines that arrive.
    Listen(listen::ListenArgs),
    /// Show or change the Output Settings (the file the studio keeps them in).
    Settings(settings::SettingsArgs),
    /// Capture live with serial-port triggered raw recording (and joint data after each take).
    Trigger(trigger::TriggerArgs),
    /// List this machine's serial ports.
    Ports(ports::PortsArgs),
    /// One tape on the bench: raw counts (a file, standard input or the tape) through its
    /// vendor files into each region's bend and twist, or its shape.
    Tape(tape::TapeArgs),
    /// Turn the former `tape-<serial>.toml` calibration files of a folder into the
    /// vendor's `.mst` and calibration files, once.
    ConvertCalibration(convert_calibration::ConvertCalibrationArgs),
    /// Make a take of old recordings: the vendor's raw-data text files, one a tape.
    ImportRaw(import_raw::ImportRawArgs),
}

impl Cli {
    pub fn run(self) -> Result<()> {
        match self.command {
            // the defaults are clap's, as if `live` had been given alone
            None => live::run(live::LiveArgs::parse_from(["shapestudio live"])),
            Some(Command::Live(args)) => live::run(args),
            Some(Command::Simulate(args)) => simulate::run(args),
            Some(Command::Export(args)) => export::run(args),
            Some(Command::Check(args)) => check::run(args),
            Some(Command::Play(args)) => play::run(args),
            Some(Command::Serve(args)) => serve::run(args),
            Some(Command::Listen(args)) => listen::run(args),
            Some(Command::Settings(args)) => settings::run(args),
            Some(Command::Trigger(args)) => trigger::run(args),
            Some(Command::Ports(args)) => ports::run(args),
            Some(Command::Tape(args)) => tape::run(args),
            Some(Command::ConvertCalibration(args)) => convert_calibration::run(args),
            Some(Command::ImportRaw(args)) => import_raw::run(args),
        }
    }
}
