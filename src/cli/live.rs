//! `shapestudio live` (and `shapestudio` with no subcommand): capture live from the
//! suit's tapes, or the simulated suit, in the studio window or headless with a status
//! line each second. [`LiveArgs`] is also the capture part of `serve` and `trigger`.

use crate::cli::files::FileArgs;
use crate::cli::subject::load_subject;
use crate::cli::values::{self, Ranged, MOTION, RATE, SECONDS};
use crate::cli::window::WindowArgs;
use anyhow::{bail, Result};
use clap::Parser;
use shapestudio::app::{self, LiveOptions, Source};
use shapestudio::outputs::Outputs;
use shapestudio::settings::OutputSettings;
use shapestudio::studio::StudioOptions;
use shapewrap::reader::PortConfig;
use shapewrap::sim::Motion;
use std::path::PathBuf;
use std::time::Duration;
use takes::remote::AllowedSources;

/// A parser of its own too, so that `shapestudio` alone gets clap's defaults.
#[derive(Parser)]
pub struct LiveArgs {
    /// Run without a window: the capture alone, with a status line each second.
    #[arg(long)]
    pub headless: bool,
    /// A tape's port, as PART=PATH (left-arm, right-arm, left-leg, right-leg, back, head,
    /// left-hand, right-hand); repeat for each tape. None: the simulated suit.
    #[arg(long = "port", value_name = "PART=PATH", value_parser = values::port)]
    pub ports: Vec<PortConfig>,
    /// Where the tapes' calibration files (tape-<serial>.toml) are.
    #[arg(long, value_name = "DIR")]
    pub calibration_dir: Option<PathBuf>,
    /// The performer's subject file (TOML); default: a 1.75 m adult.
    #[arg(long, value_name = "FILE")]
    pub subject: Option<PathBuf>,
    /// Polls per second per tape.
    #[arg(long, default_value_t = 100.0, value_parser = RATE, allow_negative_numbers = true)]
    pub rate: f64,
    /// Interpolation sub-steps per region.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=64))]
    pub interval: u32,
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
    /// The studio window (unless --headless).
    #[command(flatten)]
    pub window: WindowArgs,
}

impl LiveArgs {
    /// What the capture is asked for (the window aside). The numbers are in range:
    /// their value parsers refuse the rest.
    pub fn options(&self) -> Result<LiveOptions> {
        let mut seen = std::collections::BTreeSet::new();
        for port in &self.ports {
            if !seen.insert(port.part) {
                bail!("{} is given two ports", port.part);
            }
        }
        let source = if self.ports.is_empty() {
            Source::Simulated {
                motion: self.motion,
            }
        } else {
            Source::Ports {
                ports: self.ports.clone(),
                home_after: Duration::from_secs_f64(self.home_after),
            }
        };
        Ok(LiveOptions {
            source,
            subject: load_subject(self.subject.as_deref())?,
            calibration_dir: self.calibration_dir.clone(),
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
}

pub fn run(args: LiveArgs) -> Result<()> {
    if args.headless {
        return app::run_headless(args.options()?);
    }
    let window = &args.window;
    let screenshots = window.screenshots()?;
    shapestudio::studio::run_studio(StudioOptions {
        live: args.options()?,
        avatar: window.avatar.clone(),
        bone_map: window.bone_map.clone(),
        mirror: window.mirror,
        settings_path: window
            .settings
            .clone()
            .unwrap_or_else(OutputSettings::default_path),
        screenshots,
        window_size: window.window_size,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::{Cli, Command};

    #[test]
    fn no_subcommand_is_live_alone_with_its_defaults() {
        let alone = LiveArgs::parse_from(["shapestudio"]);
        let Some(Command::Live(live)) = Cli::parse_from(["shapestudio", "live"]).command else {
            panic!("`shapestudio live` is live");
        };
        assert!(Cli::parse_from(["shapestudio"]).command.is_none());
        let (options, live_options) = (alone.options().unwrap(), live.options().unwrap());
        assert_eq!(format!("{options:?}"), format!("{live_options:?}"));
        // the defaults the help promises
        assert!(matches!(
            options.source,
            Source::Simulated {
                motion: Motion::Walk
            }
        ));
        assert_eq!((options.poll_hz, options.interval), (100.0, 5));
        assert_eq!(options.takes_dir, PathBuf::from("takes"));
        assert!(!alone.headless && alone.window.screenshots().unwrap().is_none());
        assert_eq!(alone.window.screenshot_at, [2.0, 4.0]);
        assert_eq!(alone.window.window_size, (1280, 800));
    }
}
