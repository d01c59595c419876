//! [`CaptureArgs`]: what the capture is asked for on the command line (the suit's
//! tapes, given by port or found by probing, or the simulated suit, the subject, rates, takes, the remote trigger and the
//! joint-data files), window aside: all of `serve`'s and `trigger`'s capture, and
//! `live`'s beside its window.

use crate::cli::files::FileArgs;
use crate::cli::subject::load_subject;
use crate::cli::suit;
use crate::cli::values::{self, Ranged, MOTION, RATE, SECONDS};
use anyhow::{bail, Result};
use clap::Args;
use shapestudio::app::{self, LiveOptions, Source};
use shapestudio::outputs::Outputs;
use shapestudio::settings::OutputSettings;
use shapewrap::reader::{PortConfig, ReaderConfig};
use shapewrap::sim::Motion;
use std::path::PathBuf;
use std::time::Duration;
use takes::remote::AllowedSources;

#[derive(Args)]
pub struct CaptureArgs {
    /// A tape's port, as PART=PATH (left-arm, right-arm, left-leg, right-leg, back, head,
    /// left-hand, right-hand); repeat for each tape. None: the simulated suit.
    #[arg(long = "port", value_name = "PART=PATH", value_parser = values::port)]
    pub ports: Vec<PortConfig>,
    /// The suit folder: the tapes' settings (.mst) and the calibration files they name.
    #[arg(long, value_name = "DIR")]
    pub calibration_dir: Option<PathBuf>,
    /// The suit folder, its tapes found on their ports: each serial port is polled and
    /// matched to its .mst by the serial number in its frames (a --port first, not
    /// polled). It is the calibration folder too.
    #[arg(long, value_name = "DIR", conflicts_with = "calibration_dir")]
    pub suit: Option<PathBuf>,
    /// With --suit: also probe this port (repeatable), one the system does not list,
    /// such as the pseudo-terminals of `shapestudio simulate`.
    #[arg(long = "probe", value_name = "PATH", requires = "suit")]
    pub probe: Vec<PathBuf>,
    /// The performer's subject file: ours (TOML) or ShapeRecorder's; default: a 1.75 m
    /// adult.
    #[arg(long, value_name = "FILE")]
    pub subject: Option<PathBuf>,
    /// Polls per second per tape.
    #[arg(long, default_value_t = ReaderConfig::default().poll_hz, value_parser = RATE, allow_negative_numbers = true)]
    pub rate: f64,
    /// Interpolation sub-steps per region, for every tape [default: each tape's
    /// `interp interval`, from its `.mst`].
    #[arg(long, value_name = "N", value_parser = values::interval())]
    pub interval: Option<u32>,
    /// With hardware: capture homing this many seconds after start (stand in the pose).
    #[arg(long, value_name = "SECONDS", default_value_t = 5.0, value_parser = Ranged::new(0.0, 3600.0, "s"), allow_negative_numbers = true)]
    pub home_after: f64,
    /// On the simulated suit: the motion to play after calibration.
    #[arg(long, default_value = "walk", value_parser = MOTION)]
    pub motion: Motion,
    /// Stop after this many seconds (default: run until interrupted).
    #[arg(long, value_parser = SECONDS, allow_negative_numbers = true)]
    pub seconds: Option<f64>,
    /// Record raw data from homing on into this new take folder (one .rsd per tape).
    #[arg(long, value_name = "DIR")]
    pub take: Option<PathBuf>,
    /// Start and stop takes with an optical system's UDP CaptureStart/CaptureStop
    /// packets received on this address (e.g. 0.0.0.0:30000).
    #[arg(long, value_name = "ADDR:PORT")]
    pub remote_trigger: Option<std::net::SocketAddr>,
    /// Take the remote trigger's packets only from this host or subnet (e.g.
    /// 192.168.1.0/24); others are refused and counted. Default: this host's addresses
    /// and its interfaces' subnets (each with its real netmask): bound to every address
    /// (0.0.0.0, ::), every interface's; bound to one, its interface's and loopback.
    #[arg(long, value_name = "ADDR[/PREFIX]", requires = "remote_trigger")]
    pub remote_trigger_from: Option<AllowedSources>,
    /// Where remotely triggered takes go (each in a folder named by the packet).
    #[arg(long, value_name = "DIR", default_value = "takes")]
    pub takes_dir: PathBuf,
    /// Record joint data to these files from homing on.
    #[command(flatten)]
    pub files: FileArgs,
}

impl CaptureArgs {
    /// What the capture is asked for, with no outputs. The numbers are in range: their
    /// value parsers refuse the rest.
    pub fn options(&self) -> Result<LiveOptions> {
        let mut seen = std::collections::BTreeSet::new();
        for port in &self.ports {
            if !seen.insert(port.part) {
                bail!("{} is given two ports", port.part);
            }
        }
        let ports = match &self.suit {
            Some(dir) => suit::capture_ports(dir, &self.probe, &self.ports)?,
            None => self.ports.clone(),
        };
        let source = if ports.is_empty() {
            Source::Simulated {
                motion: self.motion,
            }
        } else {
            Source::Ports {
                ports,
                home_after: Duration::from_secs_f64(self.home_after),
            }
        };
        Ok(LiveOptions {
            source,
            subject: load_subject(self.subject.as_deref())?,
            calibration_dir: self.suit.clone().or_else(|| self.calibration_dir.clone()),
            poll_hz: self.rate,
            interval: self.interval,
            run_for: self.seconds.map(Duration::from_secs_f64),
            record: self.files.files(),
            take: self.take.clone(),
            remote_trigger: self.remote_trigger,
            remote_trigger_from: self.remote_trigger_from,
            takes_dir: self.takes_dir.clone(),
            outputs: Outputs::None,
        })
    }

    /// The capture run headless with these Output Settings, fixed for the run (`serve`
    /// and `trigger`: no window, so no dialog to change them).
    pub fn run_headless_with(&self, settings: OutputSettings) -> Result<()> {
        let mut options = self.options()?;
        options.outputs = Outputs::Fixed(settings);
        app::run_headless(options)
    }
}
