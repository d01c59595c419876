//! ShapeRecorder's Output Settings: every option of the manual's dialog, kept in a TOML
//! file that the studio and the `settings` command share.

use anyhow::{bail, Context, Result};
use bevy_ecs::prelude::Resource;
use serde::{Deserialize, Serialize};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

pub use export::Delimiter;

#[derive(Resource, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct OutputSettings {
    /// "Implement output server".
    pub output_server: bool,
    /// The server's IP address and port.
    pub server_address: SocketAddr,
    /// "Client must request each sample".
    pub request_per_sample: bool,
    /// The joint-data formats: Global Position and Orientation, C3D, BVH (with toes),
    /// MotionBuilder. The output server sends MotionBuilder lines when that box is
    /// checked and GPO otherwise, as the manual allows those two.
    pub global_position_and_orientation: bool,
    pub c3d: bool,
    pub bvh: bool,
    pub bvh_toes: bool,
    pub motionbuilder: bool,
    /// "Comma delimited".
    pub comma_delimited: bool,
    /// "Serial Port Triggered" and its Triggered Output Properties.
    pub serial_port_triggered: bool,
    pub trigger: TriggeredOutput,
}

/// The Triggered Output Properties.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TriggeredOutput {
    pub port: Option<PathBuf>,
    /// "Stop collecting data after N samples".
    pub stop_after_samples: Option<u64>,
    /// "Stop collecting data after time limit" (seconds).
    pub stop_after_seconds: Option<f64>,
    /// "Stop collecting data after 2nd high to low transition on RX line".
    pub stop_on_second_transition: bool,
    /// "Append data to current file".
    pub append: bool,
    /// The base file name.
    pub base: PathBuf,
    /// Save Cartesian (Global Position and Orientation) data after each file closes.
    pub save_cartesian: bool,
    /// Save joint data (the checked BVH / C3D formats) after each file closes.
    pub save_joint_data: bool,
}

impl Default for TriggeredOutput {
    fn default() -> Self {
        TriggeredOutput {
            port: None,
            stop_after_samples: None,
            stop_after_seconds: None,
            stop_on_second_transition: true,
            append: false,
            base: PathBuf::from("takes/take"),
            save_cartesian: false,
            save_joint_data: false,
        }
    }
}

impl Default for OutputSettings {
    fn default() -> Self {
        OutputSettings {
            output_server: false,
            server_address: SocketAddr::from(([127, 0, 0, 1], stream::server::DEFAULT_PORT)),
            request_per_sample: false,
            global_position_and_orientation: true,
            c3d: false,
            bvh: true,
            bvh_toes: false,
            motionbuilder: false,
            comma_delimited: false,
            serial_port_triggered: false,
            trigger: TriggeredOutput::default(),
        }
    }
}

impl OutputSettings {
    /// The settings file: `$XDG_CONFIG_HOME/shapestudio/output-settings.toml`, or under
    /// `~/.config`.
    pub fn default_path() -> PathBuf {
        let config = std::env::var_os("XDG_CONFIG_HOME")
            .map(PathBuf::from)
            .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))
            .unwrap_or_else(|| PathBuf::from("."));
        config.join("shapestudio").join("output-settings.toml")
    }

    /// The saved settings, or the defaults if there is no file yet.
    pub fn load(path: &Path) -> Result<Self> {
        match std::fs::read_to_string(path) {
            Ok(text) => toml::from_str(&text).with_context(|| format!("{}", path.display())),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Self::default()),
            Err(e) => Err(e).with_context(|| format!("cannot read {}", path.display())),
        }
    }

    /// Saves through a temporary file, so that a crash never leaves half a file.
    pub fn save(&self, path: &Path) -> Result<()> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
        }
        let text = toml::to_string(self).expect("settings always serialise");
        let temporary = path.with_extension("toml.new");
        std::fs::write(&temporary, text)
            .and_then(|_| std::fs::rename(&temporary, path))
            .with_context(|| format!("cannot save {}", path.display()))
    }

    /// The settings with one option changed: `KEY=VALUE`, where KEY is a field (or
    /// `trigger.FIELD`) and VALUE is read as TOML (true, 7000, "text"), or as text.
    pub fn with(&self, assignment: &str) -> Result<Self> {
        let (key, value) = assignment
            .split_once('=')
            .with_context(|| format!("`{assignment}` is not KEY=VALUE"))?;
        let mut table = toml::Table::try_from(self).expect("settings always serialise");
        let value = value.trim();
        let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
            .ok()
            .and_then(|t| t.get("v").cloned())
            .unwrap_or_else(|| toml::Value::String(value.to_string()));
        let (section, field) = match key.trim().split_once('.') {
            Some((section, field)) => (Some(section), field),
            None => (None, key.trim()),
        };
        let target = match section {
            None => &mut table,
            Some(section) => table
                .get_mut(section)
                .and_then(toml::Value::as_table_mut)
                .with_context(|| format!("no settings section `{section}`"))?,
        };
        // optional options unset are absent from the table: any field of the struct is known
        let known = toml::Table::try_from(Self::every_field()).expect("serialises");
        let known = match section {
            None => known,
            Some(section) => known[section].as_table().cloned().unwrap_or_default(),
        };
        if !known.contains_key(field) {
            bail!("no setting `{}`", key.trim());
        }
        target.insert(field.to_string(), value);
        toml::Value::Table(table)
            .try_into()
            .with_context(|| format!("`{assignment}` does not fit the setting"))
    }

    /// Settings with every optional field present, to name them all.
    fn every_field() -> Self {
        let mut all = Self::default();
        all.trigger.port = Some(PathBuf::new());
        all.trigger.stop_after_samples = Some(0);
        all.trigger.stop_after_seconds = Some(0.0);
        all
    }

    pub fn delimiter(&self) -> Delimiter {
        if self.comma_delimited {
            Delimiter::Comma
        } else {
            Delimiter::Space
        }
    }
}
