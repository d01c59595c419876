//! `shapestudio ports`: this machine's serial ports, each with its kind.

use anyhow::{Context, Result};
use shapewrap::reader::list_ports;

pub fn run() -> Result<()> {
    let ports = list_ports().context("listing serial ports")?;
    if ports.is_empty() {
        println!("no serial ports found");
    }
    for (name, kind) in ports {
        println!("{name}  {kind}");
    }
    Ok(())
}
