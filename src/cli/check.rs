//! `shapestudio check`: a take's raw files checked: frames per tape, damaged records
//! (the first five of each tape's shown), and the take's frames and time as the
//! studio, `play` and the joint data count them. Damaged records fail the command.

use anyhow::{bail, Result};
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct CheckArgs {
    /// The take folder.
    take: PathBuf,
}

/// Damaged records listed one by one, per tape; the rest are counted.
const LISTED: u64 = 5;

pub fn run(args: CheckArgs) -> Result<()> {
    let mut take = takes::Take::open(&args.take)?;
    println!(
        "take {}: {} tapes at {} Hz",
        take.meta.name,
        take.tapes.len(),
        take.meta.rate_hz
    );
    let mut damaged = 0;
    for tape in &mut take.tapes {
        let (part, serial) = (tape.header().part, tape.header().serial);
        let scan = tape.scan();
        println!(
            "{part:>10}  tape {serial}: {} intact records, {} damaged{}",
            scan.intact,
            scan.damaged.count(),
            if scan.trailing_bytes > 0 {
                format!(", the last cut short ({} bytes)", scan.trailing_bytes)
            } else {
                String::new()
            }
        );
        for error in scan.damaged.kept().iter().take(LISTED as usize) {
            println!("            {error}");
        }
        if scan.damaged.count() > LISTED {
            println!("            and {} more", scan.damaged.count() - LISTED);
        }
        damaged += scan.damaged.count();
    }
    // the take's frames and time, as the studio, `play` and the joint data count them
    let player = takes::TakePlayer::new(take);
    println!(
        "{} frames, {:.3} s (frame 0, then one per sample at {} Hz)",
        player.len(),
        player.duration().as_secs_f64(),
        player.take().meta.rate_hz
    );
    if damaged > 0 {
        bail!("{damaged} damaged records");
    }
    Ok(())
}
