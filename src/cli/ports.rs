//! `shapestudio ports`: this machine's serial ports (and any given with `--probe`), each
//! opened and polled, with the tape that answers on it; with `--suit DIR`, each tape
//! matched to its `.mst` by serial number, and the suit's tapes that answer nowhere.

use crate::cli::suit::{self, file_name, listing_failed, SuitOnPorts};
use anyhow::{bail, Result};
use clap::Args;
use shapewrap::reader::probe::{ports_to_probe, probe_ports, Answer, Matched, ProbeConfig, Probed};
use std::path::PathBuf;

const LAYOUT: &str = "\
Each port probed prints one line:
  PATH  serial S, N sensors, 115200 baud[, PART (from FILE.mst)]
  PATH  serial S, N sensors, 57600 baud, PART (from FILE.mst)
  PATH  N sensors, 57600 baud (no serial number in its frames: tape S or T)
  PATH  no answer
  PATH  not a tape (K bytes of garbage)
  PATH  cannot open: WHY
  PATH  failed: WHY
PART is the body part of the suit's .mst with that serial number (its tapetype). An old
57600-baud tape is looked for only with --suit, as each size of the suit's old tapes, and
is matched only where it is the suit's one old tape of its size. After the ports, with
--suit, one line for each problem: a tape of the suit on no port, a serial number no
.mst has or that answers on two ports, a .mst without a usable tapetype.

Exit status: 0 when every tape of the suit answers on a port (or without --suit), 1
otherwise.";

#[derive(Args)]
#[command(after_help = LAYOUT)]
pub struct PortsArgs {
    /// A suit folder: the .mst files whose tapes to look for, matched by serial number.
    #[arg(long, value_name = "DIR")]
    suit: Option<PathBuf>,
    /// Also probe this port (repeatable): one the system does not list, such as the
    /// pseudo-terminals of `shapestudio simulate`.
    #[arg(long = "probe", value_name = "PATH")]
    probe: Vec<PathBuf>,
}

pub fn run(args: PortsArgs) -> Result<()> {
    let config = ProbeConfig::default();
    let Some(dir) = &args.suit else {
        let ports = ports_to_probe(&args.probe, &[]);
        listing_failed(ports.listing_error.as_deref(), &args.probe)?;
        let probed = probe_ports(&ports.paths, &[], &config);
        print_ports(&probed, &Matched::default());
        return Ok(());
    };
    let SuitOnPorts { folder, found } = suit::find(dir, &args.probe, &[])?;
    print_ports(&found.probed, &found.matched);
    for error in &folder.unreadable {
        println!("{error}");
    }
    for problem in &found.matched.problems {
        println!("{problem}");
    }
    if !folder.unreadable.is_empty() || !found.matched.complete() {
        bail!(
            "not every tape of the suit in {} answers on a port",
            dir.display()
        );
    }
    Ok(())
}

fn print_ports(probed: &[Probed], matched: &Matched) {
    if probed.is_empty() {
        println!("no serial ports found");
    }
    for port in probed {
        println!("{}  {}", port.path.display(), describe(port, matched));
    }
}

/// What answered on a port, and which tape of the suit it is.
fn describe(port: &Probed, matched: &Matched) -> String {
    let placed = matched.on_port(&port.path);
    let from = |text: String| match placed.and_then(|p| Some((p.port.part, p.mst.as_ref()?))) {
        Some((part, mst)) => format!("{text}, {part} (from {})", file_name(mst)),
        None => text,
    };
    match &port.answer {
        Answer::Tape {
            serial,
            sensors,
            protocol,
        } => from(format!(
            "serial {serial}, {sensors} sensors, {} baud",
            protocol.baud()
        )),
        Answer::OldTape {
            sensors,
            candidates,
        } => match placed.and_then(|p| p.serial) {
            Some(serial) => from(format!("serial {serial}, {sensors} sensors, 57600 baud")),
            None => {
                let serials: Vec<String> = candidates.iter().map(u16::to_string).collect();
                format!(
                    "{sensors} sensors, 57600 baud (no serial number in its frames: tape {})",
                    serials.join(" or ")
                )
            }
        },
        Answer::Nothing => "no answer".into(),
        Answer::Garbage { bytes } => format!("not a tape ({bytes} bytes of garbage)"),
        Answer::CannotOpen { error } => format!("cannot open: {error}"),
        Answer::Failed { error } => format!("failed: {error}"),
    }
}
