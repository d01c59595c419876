//! `shapestudio serve`: the output server: each sample of the live capture (or of a
//! take played once, in real time) sent over UDP as a line of Global Position and
//! Orientation or MotionBuilder text, to the clients that ask; and VMC to a receiver.
//! It runs the Output Settings' defaults with the output server on, each flag given
//! setting its field (the one the studio's dialog sets); their help says those
//! defaults, taken from the settings themselves.

use crate::cli::capture::CaptureArgs;
use crate::cli::values::Ranged;
use anyhow::Result;
use clap::builder::RangedU64ValueParser;
use clap::Args;
use export::Format;
use shapestudio::outputs::StreamOptions;
use shapestudio::settings::{self, OutputSettings};
use std::fmt::Display;
use std::net::SocketAddr;
use std::path::PathBuf;
use stream::server::{DEFAULT_BYTES_PER_HOST, DEFAULT_CLIENTS_PER_HOST};

/// A flag's help, with the default of the field it sets as clap shows a default: after
/// the help with its full stop dropped, as clap drops a doc comment's (`serve`'s and
/// `trigger`'s flags have no clap default: one not given leaves the Output Settings'
/// own).
pub(super) fn with_default(help: &str, default: impl Display) -> String {
    let help = help.strip_suffix('.').unwrap_or(help);
    format!("{help} [default: {default}]")
}

#[derive(Args)]
pub struct ServeArgs {
    /// Always headless; accepted, and hidden, for the scripts written when it was asked.
    #[arg(long, hide = true)]
    headless: bool,
    #[arg(long, help = with_default(
        "The address and port the server binds (loopback unless told otherwise).",
        OutputSettings::default().server_address,
    ))]
    bind: Option<SocketAddr>,
    #[arg(long, value_parser = stream_format, help = with_default(
        &format!("The lines sent: {}.", Format::streamed_names_and_labels()),
        OutputSettings::default().streamed_format().name(),
    ))]
    format: Option<Format>,
    /// Each request is answered with the latest sample (otherwise one request starts a
    /// stream: see --client-timeout).
    #[arg(long)]
    per_sample: bool,
    /// Let a request name another host than the one it came from (legacy setups).
    #[arg(long)]
    allow_forwarding: bool,
    #[arg(
        long,
        value_parser = RangedU64ValueParser::<usize>::new().range(settings::MIN_CLIENTS as u64..),
        help = with_default("Continuous clients at most.", OutputSettings::default().max_clients)
    )]
    max_clients: Option<usize>,
    #[arg(
        long,
        value_name = "N",
        value_parser = RangedU64ValueParser::<usize>::new().range(settings::MIN_CLIENTS as u64..),
        help = format!(
            "Continuous clients one target IP address may have, at most (default: \
             {DEFAULT_CLIENTS_PER_HOST} bound off loopback, no cap on loopback)"
        )
    )]
    max_clients_per_host: Option<usize>,
    #[arg(
        long,
        value_name = "BYTES",
        value_parser = clap::value_parser!(u64).range(settings::MIN_BYTES_PER_HOST..),
        help = format!(
            "Bytes a second sent to one target IP address, at most; what goes past it is \
             not sent (default: {DEFAULT_BYTES_PER_HOST} bound off loopback, no cap on \
             loopback)"
        )
    )]
    max_bytes_per_host: Option<u64>,
    #[arg(
        long,
        value_name = "SECONDS",
        value_parser = Ranged::of(settings::CLIENT_TIMEOUT_SECONDS, "s"),
        allow_negative_numbers = true,
        help = with_default(
            "Bound off loopback, a continuous client is dropped unless it renews its \
             request within this (on loopback, or with --trusted-network, clients stay \
             until the server stops).",
            OutputSettings::default().client_timeout,
        )
    )]
    client_timeout: Option<f64>,
    #[arg(
        long,
        value_parser = Ranged::of(settings::REQUEST_RATE, "requests per second"),
        allow_negative_numbers = true,
        help = with_default(
            "Requests per second from one address, at most (on average; bursts of a fifth).",
            OutputSettings::default().max_request_rate,
        )
    )]
    max_request_rate: Option<f64>,
    /// The network is trusted (nobody on it forges requests): continuous clients stay
    /// until the server stops, as the manual has it, off loopback too.
    #[arg(long)]
    trusted_network: bool,
    /// `--vmc` alone: the usual receiver.
    #[arg(
        long,
        value_name = "HOST:PORT",
        num_args = 0..=1,
        help = format!(
            "Also send VMC (OSC over UDP) to this receiver (default {})",
            stream::vmc::DEFAULT_RECEIVER
        )
    )]
    vmc: Option<Option<SocketAddr>>,
    #[arg(
        long,
        value_name = "HZ",
        value_parser = Ranged::of(settings::VMC_RATE, "Hz"),
        allow_negative_numbers = true,
        help = with_default("VMC bundles per second.", OutputSettings::default().vmc_rate)
    )]
    vmc_rate: Option<f64>,
    /// Serve this take (played once, in real time) instead of live capture.
    #[arg(long, value_name = "TAKE")]
    play: Option<PathBuf>,
    #[command(flatten)]
    capture: CaptureArgs,
}

/// `--format`: a [`Format`]'s name (through its `ValueEnum`), refused unless the
/// output server can send it.
fn stream_format(text: &str) -> Result<Format, String> {
    let format = <Format as clap::ValueEnum>::from_str(text, false).map_err(|_| {
        format!(
            "`{text}` is not a stream format ({})",
            Format::streamed_names()
        )
    })?;
    stream::streamed(format).map_err(|e| e.to_string())
}

impl ServeArgs {
    /// The Output Settings `serve` runs with: the defaults with the output server on,
    /// and each flag given set in its field.
    fn output_settings(&self) -> OutputSettings {
        let mut s = OutputSettings {
            output_server: true,
            ..OutputSettings::default()
        };
        s.server_address = self.bind.unwrap_or(s.server_address);
        s.stream_format = self.format.or(s.stream_format);
        s.request_per_sample |= self.per_sample;
        s.allow_forwarding |= self.allow_forwarding;
        s.max_clients = self.max_clients.unwrap_or(s.max_clients);
        s.max_clients_per_host = self.max_clients_per_host.or(s.max_clients_per_host);
        s.max_bytes_per_host = self.max_bytes_per_host.or(s.max_bytes_per_host);
        s.client_timeout = self.client_timeout.unwrap_or(s.client_timeout);
        s.max_request_rate = self.max_request_rate.unwrap_or(s.max_request_rate);
        s.trusted_network |= self.trusted_network;
        s.vmc = self
            .vmc
            .map(|receiver| receiver.unwrap_or(stream::vmc::DEFAULT_RECEIVER))
            .or(s.vmc);
        s.vmc_rate = self.vmc_rate.unwrap_or(s.vmc_rate);
        // the files' `--comma` is the settings' one box for GPO lines and files alike
        s.comma_delimited |= self.capture.files.comma;
        s
    }
}

pub fn run(args: ServeArgs) -> Result<()> {
    let settings = args.output_settings();
    if let Some(take) = args.play {
        return shapestudio::playback::serve_take(take, &StreamOptions::from_settings(&settings));
    }
    args.capture.run_headless_with(settings)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{CommandFactory, Parser};

    #[derive(Parser)]
    struct Serve {
        #[command(flatten)]
        args: ServeArgs,
    }

    fn settings(flags: &[&str]) -> OutputSettings {
        let args = std::iter::once("serve").chain(flags.iter().copied());
        Serve::try_parse_from(args).unwrap().args.output_settings()
    }

    #[test]
    fn no_flag_runs_the_default_settings_with_the_server_on() {
        let settings = settings(&[]);
        assert_eq!(
            settings,
            OutputSettings {
                output_server: true,
                ..OutputSettings::default()
            }
        );
        // the server today's defaults made: bind, format, caps, rates
        let stream = StreamOptions::from_settings(&settings);
        assert_eq!(stream.server, stream::ServerConfig::default());
        assert_eq!(stream.format, Format::Gpo);
        assert_eq!(stream.vmc, None);
    }

    #[test]
    fn each_flag_given_sets_its_field() {
        let set = settings(&[
            "--bind",
            "0.0.0.0:7100",
            "--format",
            "mobu",
            "--per-sample",
            "--allow-forwarding",
            "--max-clients",
            "9",
            "--max-clients-per-host",
            "2",
            "--max-bytes-per-host",
            "5000",
            "--client-timeout",
            "3",
            "--max-request-rate",
            "50",
            "--trusted-network",
            "--vmc",
            "--vmc-rate",
            "30",
            "--comma",
        ]);
        let want = OutputSettings {
            output_server: true,
            server_address: "0.0.0.0:7100".parse().unwrap(),
            stream_format: Some(Format::Mobu),
            request_per_sample: true,
            allow_forwarding: true,
            max_clients: 9,
            max_clients_per_host: Some(2),
            max_bytes_per_host: Some(5000),
            client_timeout: 3.0,
            max_request_rate: 50.0,
            trusted_network: true,
            vmc: Some("127.0.0.1:39539".parse().unwrap()),
            vmc_rate: 30.0,
            comma_delimited: true,
            ..OutputSettings::default()
        };
        assert_eq!(set, want);
        // a receiver given is that one
        let elsewhere = settings(&["--vmc", "10.0.0.2:40000"]).vmc;
        assert_eq!(elsewhere, Some("10.0.0.2:40000".parse().unwrap()));
    }

    #[test]
    fn no_count_of_clients_is_zero() {
        for flag in ["--max-clients", "--max-clients-per-host"] {
            let refused = Serve::try_parse_from(["serve", flag, "0"]).err().unwrap();
            assert_eq!(refused.kind(), clap::error::ErrorKind::ValueValidation);
            assert!(refused.to_string().contains(flag), "{refused}");
            assert!(settings(&[flag, "1"]) != settings(&[]), "{flag} 1 is set");
        }
    }

    /// The settings file and the flags take the same numbers: their least and their
    /// ranges are the settings crate's.
    #[test]
    fn the_file_and_the_flags_refuse_the_same_numbers() {
        for (key, flag, refused, taken) in [
            ("max_clients", "--max-clients", "0", "1"),
            ("max_clients_per_host", "--max-clients-per-host", "0", "1"),
            ("max_bytes_per_host", "--max-bytes-per-host", "999", "1000"),
            ("client_timeout", "--client-timeout", "0.09", "0.1"),
            ("client_timeout", "--client-timeout", "86401", "86400"),
            ("max_request_rate", "--max-request-rate", "0.5", "1"),
            ("vmc_rate", "--vmc-rate", "1001", "1000"),
        ] {
            for (value, ok) in [(refused, false), (taken, true)] {
                let file = OutputSettings::default().with(&format!("{key}={value}"));
                let parsed = Serve::try_parse_from(["serve", flag, value]);
                assert_eq!(file.is_ok(), ok, "{key} = {value}");
                assert_eq!(parsed.is_ok(), ok, "{flag} {value}");
            }
        }
    }

    #[test]
    fn serve_takes_the_capture_and_no_window() {
        for window in ["--mirror", "--avatar=a.glb", "--window-size=640x480"] {
            let refused = Serve::try_parse_from(["serve", window]).err().unwrap();
            assert_eq!(
                refused.kind(),
                clap::error::ErrorKind::UnknownArgument,
                "{window}"
            );
        }
        assert!(Serve::try_parse_from(["serve", "--seconds", "3", "--gpo", "a.txt"]).is_ok());
        // always headless, and still taking the flag scripts give it
        assert!(Serve::try_parse_from(["serve", "--headless"]).is_ok());
    }

    #[test]
    fn the_help_says_the_settings_defaults_as_before() {
        // unwrapped, so that each help ends on one line
        let help = Serve::command().term_width(0).render_help().to_string();
        // each as clap gives its own, without a full stop before the default
        for default in [
            "(loopback unless told otherwise) [default: 127.0.0.1:7000]",
            "or mobu (MotionBuilder) [default: gpo]",
            "Continuous clients at most [default: 256]",
            "until the server stops) [default: 10]",
            "(on average; bursts of a fifth) [default: 1000]",
            "VMC bundles per second [default: 60]",
            "(default: 4 bound off loopback, no cap on loopback)",
            "(default: 2000000 bound off loopback, no cap on loopback)",
            "to this receiver (default 127.0.0.1:39539)",
        ] {
            assert!(help.contains(default), "{default}: {help}");
        }
    }
}
