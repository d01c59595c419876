//! A suit folder's tapes found on this machine's ports (issue 14, point 5), shared by
//! `shapestudio ports --suit` and the capture's `--suit`: the folder's `.mst` files read
//! (their warnings printed), the ports probed and each tape matched to its port by
//! serial number, `--port PART=PATH` overrides first.

use anyhow::{bail, Result};
use shapewrap::reader::PortConfig;
use std::path::{Path, PathBuf};

// the studio's Open suit folder finds them the same way
use shapestudio::studio::suit_folder::listing_note;
pub use shapestudio::studio::suit_folder::SuitOnPorts;

/// Reads the suit folder `dir` and finds its tapes on the system's ports and `probe`;
/// `overrides` (`--port PART=PATH`) are placed first and their ports not probed. A
/// folder without `.mst` files, or no port to probe, is an error.
pub fn find(dir: &Path, probe: &[PathBuf], overrides: &[PortConfig]) -> Result<SuitOnPorts> {
    let SuitOnPorts { folder, found } =
        shapestudio::studio::suit_folder::suit_on_ports(dir, probe, overrides)?;
    for file in &folder.tapes {
        for warning in &file.warnings {
            eprintln!("warning: {warning}");
        }
    }
    listing_failed(found.listing_error.as_deref(), probe)?;
    Ok(SuitOnPorts { folder, found })
}

/// Says why the system's ports are not listed; an error if nothing is left to probe.
pub fn listing_failed(error: Option<&str>, probe: &[PathBuf]) -> Result<()> {
    if let Some(note) = listing_note(error, probe)? {
        eprintln!("{note}");
    }
    Ok(())
}

/// A path's file name, for a line that names a file of the suit folder.
pub fn file_name(path: &Path) -> String {
    path.file_name()
        .unwrap_or(path.as_os_str())
        .to_string_lossy()
        .into_owned()
}

/// The capture's ports with `--suit DIR`: each tape found printed as a line, and each
/// problem as a warning; a tape of the suit on no port is left out and the others run.
/// No tape at all is an error.
pub fn capture_ports(
    dir: &Path,
    probe: &[PathBuf],
    overrides: &[PortConfig],
) -> Result<Vec<PortConfig>> {
    let SuitOnPorts { folder, found } = find(dir, probe, overrides)?;
    for error in &folder.unreadable {
        eprintln!("warning: {error}");
    }
    for problem in &found.matched.problems {
        eprintln!("warning: {problem}");
    }
    let placed = &found.matched.placed;
    if placed.is_empty() {
        bail!(
            "no tape of the suit in {} answers on a port (give ports with --port PART=PATH)",
            dir.display()
        );
    }
    for tape in placed {
        let from = match (tape.serial, &tape.mst) {
            (Some(serial), Some(mst)) => format!("tape {serial} (from {})", file_name(mst)),
            _ => "given with --port".to_string(),
        };
        println!(
            "{:>10}  {}  {from}",
            tape.port.part,
            tape.port.path.display()
        );
    }
    Ok(found.matched.port_configs())
}
