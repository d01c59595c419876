//! `shapestudio convert-calibration DIR`: the project's former calibration files
//! (`tape-<serial>.toml`) in a folder turned once into the vendor's format, a `.mst` and
//! a calibration file per tape beside them (`shapewrap::vendor::convert`), so that the
//! folder is a suit folder. Existing files are never overwritten.

use anyhow::{bail, Context, Result};
use clap::Args;
use shapewrap::vendor::convert::{convert_file, former_files, NOMINAL_REGION_MM};
use std::path::PathBuf;

#[derive(Args)]
pub struct ConvertCalibrationArgs {
    /// The folder holding the `tape-<serial>.toml` files; the new files go beside them.
    dir: PathBuf,
}

pub fn run(args: ConvertCalibrationArgs) -> Result<()> {
    let files = former_files(&args.dir)
        .with_context(|| format!("cannot read the folder {}", args.dir.display()))?;
    if files.is_empty() {
        bail!(
            "{} holds no tape-<serial>.toml files to convert",
            args.dir.display()
        );
    }
    let mut failed = 0;
    for file in &files {
        match convert_file(file, &args.dir) {
            Ok(done) => println!(
                "tape {}: {} -> {} and {}",
                done.serial,
                done.from.display(),
                done.settings.display(),
                done.calibration.display()
            ),
            Err(error) => {
                failed += 1;
                eprintln!("{}: {error}", file.display());
            }
        }
    }
    println!(
        "the former files hold no zero-crossing edges and no high-bend gains: the new \
         calibration files have no edges (y bend ... 0) and hibend_up/down 1.0, so that the \
         high-bend correction is neutral; the region lengths are not in the former files \
         either: each is {NOMINAL_REGION_MM} mm (edit region length and length (mm) in the \
         .mst to the tape's); the vendor's maths chooses quadrants as the vendor does, which \
         can differ from the former maths near zero bend or twist"
    );
    if failed > 0 {
        bail!("{failed} of {} files not converted", files.len());
    }
    Ok(())
}
