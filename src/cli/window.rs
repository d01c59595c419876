//! [`WindowArgs`]: the studio window's options of `live` (unless `--headless`): the
//! character shown beside the mannequin, mirror mode, the Output Settings file,
//! scripted screenshots and the window's size.

use crate::cli::values::{self, Ranged, JOINT};
use anyhow::{Context, Result};
use clap::Args;
use shapestudio::studio::screenshots::ScreenshotScript;
use shapewrap::Joint;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Args)]
pub struct WindowArgs {
    /// A glTF character (.glb or .gltf) to retarget the performer onto, shown beside the
    /// mannequin.
    #[arg(long, value_name = "FILE")]
    pub avatar: Option<PathBuf>,
    /// The character's bone map (TOML: bone name = ShapeWrap joint); default: guessed
    /// from its bone names (our mannequin's, Mixamo's or VRM's).
    #[arg(long, value_name = "FILE")]
    pub bone_map: Option<PathBuf>,
    /// Mirror mode: left and right swapped, as the performer sees themselves.
    #[arg(long)]
    pub mirror: bool,
    /// The Output Settings file (default: $XDG_CONFIG_HOME/shapestudio/output-settings.toml).
    #[arg(long, value_name = "FILE")]
    pub settings: Option<PathBuf>,
    /// Save screenshots (shot-1.png, shot-2.png, …) into DIR at the --screenshot-at
    /// times, then close.
    #[arg(long, value_name = "DIR")]
    pub screenshot: Option<PathBuf>,
    /// Seconds after homing at which the screenshots are taken.
    #[arg(
        long,
        value_name = "SECONDS",
        value_delimiter = ',',
        default_value = "2,4",
        value_parser = Ranged::new(0.0, 3600.0, "s"),
        allow_negative_numbers = true
    )]
    pub screenshot_at: Vec<f64>,
    /// First click this joint (e.g. LeftWrist) to inspect it in the screenshots.
    #[arg(long, value_name = "JOINT", value_parser = JOINT)]
    pub screenshot_click: Option<Joint>,
    /// The window's size, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", default_value = "1280x800", value_parser = values::window_size)]
    pub window_size: (u32, u32),
}

impl WindowArgs {
    /// The screenshot script asked for, its folder made.
    pub fn screenshots(&self) -> Result<Option<ScreenshotScript>> {
        let Some(dir) = &self.screenshot else {
            return Ok(None);
        };
        // in range: their value parser refuses the rest
        let at = self
            .screenshot_at
            .iter()
            .map(|seconds| Duration::from_secs_f64(*seconds))
            .collect();
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        Ok(Some(ScreenshotScript::new(
            dir.clone(),
            at,
            self.screenshot_click,
        )))
    }
}
