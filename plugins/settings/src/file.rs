//! The settings file: where it is, loading it (every value checked), saving it whole or
//! not at all, and changing one option by name (`shapestudio settings KEY=VALUE`).

use crate::model::OutputSettings;
use crate::validate::{
    MIN_BYTES_PER_HOST, MIN_CLIENTS, MIN_STOP_AFTER_SAMPLES, STOP_AFTER_SECONDS,
};
use anyhow::{bail, Context, Result};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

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
    pub(crate) fn every_field() -> Self {
        let mut all = Self::default();
        all.trigger.port = Some(PathBuf::new());
        all.trigger.stop_after_samples = Some(MIN_STOP_AFTER_SAMPLES);
        all.trigger.stop_after_seconds = Some(*STOP_AFTER_SECONDS.start());
        all.remote_trigger_from = Some(takes::remote::AllowedSources::loopback());
        all.max_clients_per_host = Some(MIN_CLIENTS);
        all.max_bytes_per_host = Some(MIN_BYTES_PER_HOST);
        all.stream_format = Some(export::Format::Gpo);
        all.vmc = Some(SocketAddr::from((
            [127, 0, 0, 1],
            stream::vmc::DEFAULT_PORT,
        )));
        all
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use export::Format;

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

    #[test]
    fn a_file_without_the_newer_fields_loads_with_their_defaults() {
        // as an older version saved it: none of the command line's fields
        let old = "output_server = true\nserver_address = \"127.0.0.1:7001\"\n\
                   motionbuilder = true\n\n[trigger]\nbase = \"shots/shot\"\n";
        let settings: OutputSettings = toml::from_str(old).unwrap();
        let default = OutputSettings::default();
        assert!(settings.output_server);
        assert_eq!(settings.max_clients, default.max_clients);
        assert_eq!(settings.max_request_rate, default.max_request_rate);
        assert_eq!(settings.vmc_rate, default.vmc_rate);
        assert_eq!(settings.stream_format, None);
        assert_eq!(settings.streamed_format(), Format::Mobu, "the box decides");
        assert_eq!(settings.trigger.base, PathBuf::from("shots/shot"));
        assert!(settings.trigger.export.is_empty());
        assert!(!settings.trigger.tape_trigger);
    }

    #[test]
    fn the_defaults_are_the_servers_and_the_command_lines() {
        let settings = OutputSettings::default();
        let server = stream::ServerConfig::default();
        assert_eq!(settings.server_address.to_string(), "127.0.0.1:7000");
        assert_eq!(settings.max_clients, 256);
        assert_eq!(settings.client_timeout, 10.0);
        assert_eq!(settings.max_request_rate, 1000.0);
        assert_eq!(settings.max_request_rate, server.requests_per_second);
        assert_eq!(settings.vmc_rate, 60.0);
        assert_eq!(settings.vmc, None);
        assert_eq!(settings.streamed_format(), Format::Gpo);
        assert_eq!(settings.trigger.base, PathBuf::from("takes/take"));
    }

    #[test]
    fn formats_go_by_name_and_only_a_streamed_one_is_the_servers() {
        let settings = OutputSettings::default()
            .with("stream_format=mobu")
            .unwrap()
            .with("trigger.export=[\"gpo\", \"pbt\"]")
            .unwrap();
        assert_eq!(settings.stream_format, Some(Format::Mobu));
        assert_eq!(settings.trigger.export, [Format::Gpo, Format::Pbt]);
        let text = toml::to_string(&settings).unwrap();
        assert!(text.contains("stream_format = \"mobu\""), "{text}");
        assert!(text.contains("export = [\"gpo\", \"pbt\"]"), "{text}");
        assert_eq!(toml::from_str::<OutputSettings>(&text).unwrap(), settings);
        let refused = OutputSettings::default()
            .with("stream_format=bvh")
            .unwrap_err();
        assert!(
            format!("{refused:#}").contains("BVH cannot be streamed"),
            "{refused:#}"
        );
        let unknown = OutputSettings::default()
            .with("trigger.export=[\"fbx\"]")
            .unwrap_err();
        assert!(
            format!("{unknown:#}").contains("`fbx` is not a format"),
            "{unknown:#}"
        );
    }

    #[test]
    fn rates_out_of_range_are_refused() {
        for (assignment, says) in [
            (
                "max_request_rate=0.5",
                "max_request_rate = 0.5: not from 1 to 1000000",
            ),
            ("vmc_rate=1e300", "vmc_rate = 1e300: not from 1 to 1000 Hz"),
            (
                "client_timeout=0.01",
                "client_timeout = 0.01: not from 0.1 to 86400",
            ),
            (
                "trigger.stop_after_seconds=1e300",
                "stop_after_seconds = 1e300: not from 0.01 to 1000000 seconds",
            ),
        ] {
            let error = OutputSettings::default().with(assignment).unwrap_err();
            assert!(
                format!("{error:#}").contains(says),
                "{assignment}: {error:#}"
            );
        }
        let vmc = OutputSettings::default()
            .with("vmc=\"127.0.0.1:39539\"")
            .unwrap();
        assert_eq!(vmc.vmc, Some("127.0.0.1:39539".parse().unwrap()));
    }

    /// The counts the command line refuses (`serve --max-clients 0`,
    /// `trigger --stop-after-samples 0`) the file refuses too, naming the key.
    #[test]
    fn counts_below_their_least_are_refused() {
        for (text, says) in [
            (
                "max_clients = 0\n",
                "max_clients = 0 would refuse every client (at least 1)",
            ),
            (
                "max_clients_per_host = 0\n",
                "max_clients_per_host = 0 would refuse every client (at least 1)",
            ),
            (
                "[trigger]\nstop_after_samples = 0\n",
                "stop_after_samples = 0 would record nothing (at least 1)",
            ),
        ] {
            let error = toml::from_str::<OutputSettings>(text).unwrap_err();
            assert!(error.to_string().contains(says), "{text}: {error}");
        }
        for (assignment, says) in [
            ("max_clients=0", "max_clients = 0"),
            ("trigger.stop_after_samples=0", "stop_after_samples = 0"),
        ] {
            let error = OutputSettings::default().with(assignment).unwrap_err();
            assert!(
                format!("{error:#}").contains(says),
                "{assignment}: {error:#}"
            );
        }
        // the least is taken
        let least = OutputSettings::default()
            .with("max_clients=1")
            .unwrap()
            .with("trigger.stop_after_samples=1")
            .unwrap();
        assert_eq!(least.max_clients, MIN_CLIENTS);
        assert_eq!(
            least.trigger.stop_after_samples,
            Some(MIN_STOP_AFTER_SAMPLES)
        );
    }
}
