//! `shapestudio play`: a take played through the pipeline, with the VCR transport
//! typed on standard input.

use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct PlayArgs {
    /// The take folder.
    take: PathBuf,
    /// Start stopped on frame 0 instead of playing.
    #[arg(long)]
    paused: bool,
}

pub fn run(args: PlayArgs) -> Result<()> {
    shapestudio::playback::run_player(args.take, !args.paused)
}
