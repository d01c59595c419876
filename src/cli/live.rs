//! `shapestudio live` (and `shapestudio` with no subcommand): capture live from the
//! suit's tapes, or the simulated suit, in the studio window or headless with a status
//! line each second: [`LiveArgs`] is the capture's arguments beside the window's.

use crate::cli::capture::CaptureArgs;
use crate::cli::window::WindowArgs;
use anyhow::Result;
use clap::Parser;
use shapestudio::app;
use shapestudio::settings::OutputSettings;
use shapestudio::studio::StudioOptions;

/// A parser of its own too, so that `shapestudio` alone gets clap's defaults.
#[derive(Parser)]
pub struct LiveArgs {
    /// Run without a window: the capture alone, with a status line each second.
    #[arg(long)]
    pub headless: bool,
    #[command(flatten)]
    pub capture: CaptureArgs,
    /// The studio window (unless --headless).
    #[command(flatten)]
    pub window: WindowArgs,
}

pub fn run(args: LiveArgs) -> Result<()> {
    if args.headless {
        return app::run_headless(args.capture.options()?);
    }
    let window = &args.window;
    let screenshots = window.screenshots()?;
    shapestudio::studio::run_studio(StudioOptions {
        live: args.capture.options()?,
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
    use shapestudio::app::Source;
    use shapewrap::sim::Motion;
    use std::path::PathBuf;

    #[test]
    fn no_subcommand_is_live_alone_with_its_defaults() {
        let alone = LiveArgs::parse_from(["shapestudio"]);
        let Some(Command::Live(live)) = Cli::parse_from(["shapestudio", "live"]).command else {
            panic!("`shapestudio live` is live");
        };
        assert!(Cli::parse_from(["shapestudio"]).command.is_none());
        let options = alone.capture.options().unwrap();
        let live_options = live.capture.options().unwrap();
        assert_eq!(format!("{options:?}"), format!("{live_options:?}"));
        // the defaults the help promises
        assert!(matches!(
            options.source,
            Source::Simulated {
                motion: Motion::Walk
            }
        ));
        assert_eq!((options.poll_hz, options.interval), (100.0, None));
        assert_eq!(options.takes_dir, PathBuf::from("takes"));
        assert!(!alone.headless && alone.window.screenshots().unwrap().is_none());
        assert_eq!(alone.window.screenshot_at, [2.0, 4.0]);
        assert_eq!(alone.window.window_size, (1280, 800));
    }
}
