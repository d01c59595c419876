//! [`OutputSettings`] and its [`TriggeredOutput`]: every option of the manual's Output
//! Settings dialog, and the few the command line adds (`serve`'s and `trigger`'s flags
//! set these same fields), with their defaults.

use crate::validate;
use bevy_ecs::prelude::Resource;
use export::{Delimiter, Format};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::net::SocketAddr;
use std::path::PathBuf;
use stream::ServerConfig;

/// The Output Settings. Every field has a default (`#[serde(default)]`), so that a file
/// from an older version, without the newer fields, still loads.
///
/// Their file is written and read in `crate::file_keys`: the fields by their names, and
/// each format box by its [`Format::settings_key`] (`bvh = true`). The derive here
/// reads the fields only (`remote = "Self"` makes it an inherent function for
/// `file_keys` to wrap): deserialise through the [`Deserialize`] trait.
#[derive(Resource, Clone, Debug, PartialEq, Deserialize)]
#[serde(remote = "Self", default)]
pub struct OutputSettings {
    /// "Implement output server".
    pub output_server: bool,
    /// The server's IP address and port.
    pub server_address: SocketAddr,
    /// "Client must request each sample".
    pub request_per_sample: bool,
    /// A request may name another host than the one it came from (legacy setups;
    /// `serve --allow-forwarding`).
    pub allow_forwarding: bool,
    /// Continuous clients at most (`serve --max-clients`).
    #[serde(deserialize_with = "validate::max_clients")]
    pub max_clients: usize,
    /// Continuous clients one target IP address may have; none: 4 bound off loopback,
    /// no cap on loopback.
    #[serde(deserialize_with = "validate::clients_per_host")]
    pub max_clients_per_host: Option<usize>,
    /// Bytes a second sent to one target IP address; none: 2,000,000 bound off
    /// loopback, no cap on loopback.
    #[serde(deserialize_with = "validate::bytes_per_host")]
    pub max_bytes_per_host: Option<u64>,
    /// Seconds a continuous client is kept without renewing its request, bound off
    /// loopback (on loopback, or on a trusted network, clients stay until the server
    /// stops).
    #[serde(deserialize_with = "validate::client_timeout")]
    pub client_timeout: f64,
    /// Requests a second from one source address, at most, on average; bursts of a
    /// fifth of it (`serve --max-request-rate`).
    #[serde(deserialize_with = "validate::request_rate")]
    pub max_request_rate: f64,
    /// "Trusted network": nobody on it forges requests, so continuous clients stay
    /// until the server stops, off loopback too.
    pub trusted_network: bool,
    /// The lines the output server sends (`serve --format`); none: as the manual has
    /// it, MotionBuilder lines when that box is checked, GPO otherwise
    /// ([`OutputSettings::streamed_format`]).
    #[serde(deserialize_with = "validate::streamed_format")]
    pub stream_format: Option<Format>,
    /// VMC (OSC over UDP) to this receiver too, while the output server runs
    /// (`serve --vmc`).
    pub vmc: Option<SocketAddr>,
    /// VMC bundles a second.
    #[serde(deserialize_with = "validate::vmc_rate")]
    pub vmc_rate: f64,
    /// The joint-data formats whose boxes are checked (in the file, each box is its
    /// [`Format::settings_key`]: `bvh = true`).
    #[serde(skip)]
    pub formats: BTreeSet<Format>,
    /// BVH with toe joints.
    pub bvh_toes: bool,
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
    /// The tapes' external-trigger input triggers too (`trigger --tape-trigger`); with
    /// no trigger port it is the only trigger, checked or not.
    pub tape_trigger: bool,
    /// "Stop collecting data after N samples" (at least
    /// [`MIN_STOP_AFTER_SAMPLES`](crate::MIN_STOP_AFTER_SAMPLES)).
    #[serde(deserialize_with = "validate::stop_after_samples")]
    pub stop_after_samples: Option<u64>,
    /// "Stop collecting data after time limit" (seconds, in
    /// [`STOP_AFTER_SECONDS`](crate::STOP_AFTER_SECONDS)).
    #[serde(deserialize_with = "validate::stop_after_seconds")]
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
    /// These formats' joint data too, after each file closes, whatever the boxes say
    /// (`trigger --export FORMAT`).
    #[serde(with = "validate::formats")]
    pub export: Vec<Format>,
}

impl Default for TriggeredOutput {
    fn default() -> Self {
        TriggeredOutput {
            port: None,
            tape_trigger: false,
            stop_after_samples: None,
            stop_after_seconds: None,
            stop_on_second_transition: true,
            append: false,
            base: PathBuf::from("takes/take"),
            save_cartesian: false,
            save_joint_data: false,
            export: Vec::new(),
        }
    }
}

impl Default for OutputSettings {
    /// The output server's defaults are the server's own ([`ServerConfig::default`]).
    fn default() -> Self {
        let server = ServerConfig::default();
        OutputSettings {
            output_server: false,
            server_address: server.bind,
            request_per_sample: server.per_sample,
            allow_forwarding: server.allow_forwarding,
            max_clients: server.max_clients,
            max_clients_per_host: server.max_clients_per_host,
            max_bytes_per_host: server.max_bytes_per_host,
            client_timeout: server.client_timeout.as_secs_f64(),
            max_request_rate: server.requests_per_second,
            trusted_network: server.trusted_network,
            stream_format: None,
            vmc: None,
            vmc_rate: 60.0,
            formats: BTreeSet::from([Format::Gpo, Format::Bvh]),
            bvh_toes: false,
            comma_delimited: false,
            serial_port_triggered: false,
            trigger: TriggeredOutput::default(),
            remote_trigger_from: None,
        }
    }
}

impl OutputSettings {
    /// Whether `format`'s box is checked.
    pub fn checked(&self, format: Format) -> bool {
        self.formats.contains(&format)
    }

    /// Checks or unchecks `format`'s box.
    pub fn set_checked(&mut self, format: Format, checked: bool) {
        if checked {
            self.formats.insert(format);
        } else {
            self.formats.remove(&format);
        }
    }

    pub fn delimiter(&self) -> Delimiter {
        if self.comma_delimited {
            Delimiter::Comma
        } else {
            Delimiter::Space
        }
    }

    /// The lines the output server sends: [`stream_format`](Self::stream_format) if
    /// chosen, else MotionBuilder's if its box is checked, else GPO's.
    pub fn streamed_format(&self) -> Format {
        self.stream_format.unwrap_or(if self.checked(Format::Mobu) {
            Format::Mobu
        } else {
            Format::Gpo
        })
    }
}
