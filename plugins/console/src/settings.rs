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
    /// Continuous clients one target IP address may have; none: 4 bound off loopback,
    /// no cap on loopback.
    #[serde(deserialize_with = "clients_per_host_in_range")]
    pub max_clients_per_host: Option<usize>,
    /// Bytes a second sent to one target IP address; none: 2,000,000 bound off
    /// loopback, no cap on loopback.
    #[serde(deserialize_with = "bytes_per_host_in_range")]
    pub max_bytes_per_host: Option<u64>,
    /// Seconds a continuous client is kept without renewing its request, bound off
    /// loopback (on loopback, or on a trusted network, clients stay until the server
    /// stops).
    #[serde(deserialize_with = "client_timeout_in_range")]
    pub client_timeout: f64,
    /// "Trusted network": nobody on it forges requests, so continuous clients stay
    /// until the server stops, off loopback too.
    pub trusted_network: bool,
    /// The joint-data formats: Global Position and Orientation, C3D, BVH (with toes),
    /// MotionBuilder. The output server sends MotionBuilder lines when that box is
    /// checked and GPO otherwise, as the manual allows those two.
    pub global_position_and_orientation: bool,
    pub c3d: bool,
    pub bvh: bool,
    pub bvh_toes: bool,
    pub motionbuilder: bool,
    /// "Position / Bend / Twist": each tape's regions as the solve read them.
    pub position_bend_twist: bool,
    /// "Comma delimited".
    pub comma_delimited: bool,
    /// "Serial Port Triggered" and its Triggered Output Properties.
    pub serial_port_triggered: bool,
    pub trigger: TriggeredOutput,
    /// The remote trigger (`--remote-trigger`) takes capture packets only from these
    /// sources (`ADDR[/PREFIX]`); none: this host's addresses and interface subnets (see
    /// `takes::remote::SourceFilter::default_for`). `--remote-trigger-from` overrides it.
    pub remote_trigger_from: Option<takes::remote::AllowedSources>,
}

/// The Triggered Output Properties.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TriggeredOutput {
    pub port: Option<PathBuf>,
    /// "Stop collecting data after N samples".
    pub stop_after_samples: Option<u64>,
    /// "Stop collecting data after time limit" (seconds, in [`STOP_AFTER_SECONDS`]).
    #[serde(deserialize_with = "stop_after_seconds_in_range")]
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

/// The triggered take's time limit, as the CLI's `--stop-after-seconds` takes it: a
/// take of no time records nothing, and a `Duration` cannot hold every f64 (1e300 in
/// the file once crashed the capture at every launch).
pub const STOP_AFTER_SECONDS: std::ops::RangeInclusive<f64> = 0.01..=1.0e6;

fn stop_after_seconds_in_range<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Option<f64>, D::Error> {
    match Option::<f64>::deserialize(d)? {
        Some(seconds) if !STOP_AFTER_SECONDS.contains(&seconds) => {
            Err(serde::de::Error::custom(format!(
                "stop_after_seconds = {seconds:?}: not from {} to {} seconds",
                STOP_AFTER_SECONDS.start(),
                STOP_AFTER_SECONDS.end()
            )))
        }
        seconds => Ok(seconds),
    }
}

/// The output server's client timeout, as the CLI's `--client-timeout` takes it.
pub const CLIENT_TIMEOUT_SECONDS: std::ops::RangeInclusive<f64> = 0.1..=86_400.0;

fn client_timeout_in_range<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let seconds = f64::deserialize(d)?;
    if !CLIENT_TIMEOUT_SECONDS.contains(&seconds) {
        return Err(serde::de::Error::custom(format!(
            "client_timeout = {seconds:?}: not from {} to {} seconds",
            CLIENT_TIMEOUT_SECONDS.start(),
            CLIENT_TIMEOUT_SECONDS.end()
        )));
    }
    Ok(seconds)
}

/// The least a byte cap per host may be, as the CLI's `--max-bytes-per-host` takes it.
pub const MIN_BYTES_PER_HOST: u64 = 1_000;

fn clients_per_host_in_range<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Option<usize>, D::Error> {
    match Option::<usize>::deserialize(d)? {
        Some(0) => Err(serde::de::Error::custom(
            "max_clients_per_host = 0 would refuse every client (at least 1)",
        )),
        n => Ok(n),
    }
}

fn bytes_per_host_in_range<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Option<u64>, D::Error> {
    match Option::<u64>::deserialize(d)? {
        Some(n) if n < MIN_BYTES_PER_HOST => Err(serde::de::Error::custom(format!(
            "max_bytes_per_host = {n}: at least {MIN_BYTES_PER_HOST} bytes a second"
        ))),
        n => Ok(n),
    }
}

impl Default for OutputSettings {
    fn default() -> Self {
        OutputSettings {
            output_server: false,
            server_address: SocketAddr::from(([127, 0, 0, 1], stream::server::DEFAULT_PORT)),
            request_per_sample: false,
            max_clients_per_host: None,
            max_bytes_per_host: None,
            client_timeout: 10.0,
            trusted_network: false,
            global_position_and_orientation: true,
            c3d: false,
            bvh: true,
            bvh_toes: false,
            motionbuilder: false,
            position_bend_twist: false,
            comma_delimited: false,
            serial_port_triggered: false,
            trigger: TriggeredOutput::default(),
            remote_trigger_from: None,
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
            Ok(text) => {
                let settings: Self =
                    toml::from_str(&text).with_context(|| format!("{}", path.display()))?;
                // TOML reads an integer up to u64::MAX but holds one only up to i64::MAX:
                // such a number would make every later change (`with`) fail
                toml::Table::try_from(&settings).map_err(|e| {
                    anyhow::anyhow!(
                        "{}: a number is too large for the file (at most {}): {e}",
                        path.display(),
                        i64::MAX
                    )
                })?;
                Ok(settings)
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Self::default()),
            Err(e) => Err(e).with_context(|| format!("cannot read {}", path.display())),
        }
    }

    /// Saves through a temporary file forced to disk before it is renamed (and the
    /// folder after), so that a crash or power cut never leaves half a file.
    pub fn save(&self, path: &Path) -> Result<()> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
        }
        let text = toml::to_string(self).expect("settings always serialise");
        shapewrap::durable::replace_file(path, text.as_bytes())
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
        all.trigger.stop_after_seconds = Some(*STOP_AFTER_SECONDS.start());
        all.remote_trigger_from = Some(takes::remote::AllowedSources::loopback());
        all.max_clients_per_host = Some(1);
        all.max_bytes_per_host = Some(MIN_BYTES_PER_HOST);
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

#[cfg(test)]
mod remote_trigger_tests {
    use super::*;

    #[test]
    fn remote_trigger_sources_are_set_by_name_and_checked() {
        let settings = OutputSettings::default()
            .with("remote_trigger_from=192.168.7.9/24")
            .unwrap();
        let allowed = settings.remote_trigger_from.unwrap();
        assert_eq!(allowed.to_string(), "192.168.7.0/24");
        let text = toml::to_string(&settings).unwrap();
        assert!(
            text.contains("remote_trigger_from = \"192.168.7.0/24\""),
            "{text}"
        );
        assert_eq!(toml::from_str::<OutputSettings>(&text).unwrap(), settings);
        let error = OutputSettings::default()
            .with("remote_trigger_from=192.168.7.9/40")
            .unwrap_err();
        assert!(format!("{error:#}").contains("/40"), "{error:#}");
    }
}
