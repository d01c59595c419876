//! The Output Settings made runtime configurations: the one path from an
//! [`OutputSettings`] to the output server's [`StreamOptions`], the serial-port
//! trigger's [`TriggerOptions`] and the joint data written of takes ([`AutoExport`]).
//! The studio's settings and the command line's `serve` and `trigger` (an
//! `OutputSettings` with their flags set) all go through it; [`Outputs`] says whether a
//! live capture has them fixed or follows them as they change.

use crate::joint_files::AutoExport;
use anyhow::{Context, Result};
use bevy::prelude::*;
use export::{Delimiter, Format};
use settings::OutputSettings;
use shapewrap::{BodyModel, BodyPart};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;
use stream::{OutputServer, OutputStream, ServerConfig, VmcOutput};
use takes::trigger::{StopRules, TriggerError, TriggerLine, TriggerSettings, TriggeredTakes};
use takes::SerialTrigger;

/// A live capture's output server and serial-port trigger.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Outputs {
    /// Neither (`shapestudio live`).
    #[default]
    None,
    /// These settings' server and trigger, set up once as the capture is built, which
    /// fails if either cannot start (`serve` and `trigger`: their flags set fields of
    /// [`OutputSettings::default`]).
    Fixed(OutputSettings),
    /// The studio's settings, followed as they change (its Output Settings dialog): the
    /// server and the trigger are started, restarted or stopped, a failure told and the
    /// capture kept going (the `follow_settings` plugin).
    FollowSettings(OutputSettings),
}

/// The output server's settings and the lines it sends.
#[derive(Clone, Debug, PartialEq)]
pub struct StreamOptions {
    pub server: ServerConfig,
    /// A format the server can send ([`export::Format::streams`]).
    pub format: Format,
    pub delimiter: Delimiter,
    /// VMC bundles to this receiver, this many times a second.
    pub vmc: Option<(SocketAddr, f64)>,
}

/// Serial-port triggered recording: where triggers come from and the Triggered Output
/// Properties.
#[derive(Clone, Debug, PartialEq)]
pub struct TriggerOptions {
    pub port: Option<PathBuf>,
    pub settings: TriggerSettings,
}

/// The output server's options, when "Implement output server" is on.
pub fn stream_options(settings: &OutputSettings) -> Option<StreamOptions> {
    settings
        .output_server
        .then(|| StreamOptions::from_settings(settings))
}

/// The serial-port trigger's options, when "Serial Port Triggered" is on.
pub fn trigger_options(settings: &OutputSettings) -> Option<TriggerOptions> {
    settings
        .serial_port_triggered
        .then(|| TriggerOptions::from_settings(settings))
}

impl StreamOptions {
    /// The server the settings describe, whether or not it is on (`serve --play`
    /// serves a take with it).
    pub fn from_settings(settings: &OutputSettings) -> Self {
        let request_rate = in_range(
            settings.max_request_rate,
            &settings::REQUEST_RATE,
            OutputSettings::default().max_request_rate,
        );
        StreamOptions {
            server: ServerConfig {
                bind: settings.server_address,
                per_sample: settings.request_per_sample,
                allow_forwarding: settings.allow_forwarding,
                max_clients: settings.max_clients,
                max_clients_per_host: settings.max_clients_per_host,
                max_bytes_per_host: settings.max_bytes_per_host,
                client_timeout: client_timeout(settings.client_timeout),
                trusted_network: settings.trusted_network,
                requests_per_second: request_rate,
                request_burst: (request_rate / 5.0).max(10.0),
            },
            format: settings.streamed_format(),
            delimiter: settings.delimiter(),
            vmc: settings.vmc.map(|target| {
                let rate = in_range(
                    settings.vmc_rate,
                    &settings::VMC_RATE,
                    OutputSettings::default().vmc_rate,
                );
                (target, rate)
            }),
        }
    }

    /// Starts the server, for lines of a suit of `parts` solved by `model`, at
    /// `rate_hz` samples a second.
    pub fn start(
        &self,
        model: &BodyModel,
        parts: &[BodyPart],
        rate_hz: f64,
    ) -> Result<OutputStream> {
        let server = OutputServer::start(self.server.clone())
            .with_context(|| format!("cannot start the output server on {}", self.server.bind))?;
        let stream = OutputStream::new(server, self.format, parts, model, self.delimiter, rate_hz)?;
        println!(
            "output server on {} ({}, {}){}",
            stream.server.address(),
            self.format.label(),
            if self.server.per_sample {
                "a request per sample"
            } else {
                "continuous"
            },
            if self.server.allow_forwarding {
                "; requests may name other hosts"
            } else {
                ""
            }
        );
        Ok(stream)
    }

    /// The VMC sender, if asked for.
    pub fn start_vmc(&self, model: &BodyModel) -> Result<Option<VmcOutput>> {
        let Some((target, rate)) = self.vmc else {
            return Ok(None);
        };
        let vmc = VmcOutput::new(target, rate, model)
            .with_context(|| format!("cannot send VMC to {target}"))?;
        println!("VMC to {target}, {rate} Hz");
        Ok(Some(vmc))
    }

    /// The output server and the VMC sender, if asked for.
    pub fn start_all(
        &self,
        model: &BodyModel,
        parts: &[BodyPart],
        rate_hz: f64,
    ) -> Result<(OutputStream, Option<VmcOutput>)> {
        let stream = self.start(model, parts, rate_hz)?;
        Ok((stream, self.start_vmc(model)?))
    }

    /// The output server (and VMC) started into `world`, whose `StreamPlugin` (one of
    /// the capture's plugins) sends each pose.
    pub fn start_in(
        &self,
        world: &mut World,
        model: &BodyModel,
        parts: &[BodyPart],
        rate_hz: f64,
    ) -> Result<()> {
        let (stream, vmc) = self.start_all(model, parts, rate_hz)?;
        world.insert_resource(stream);
        if let Some(vmc) = vmc {
            world.insert_resource(vmc);
        }
        Ok(())
    }
}

impl TriggerOptions {
    /// The Triggered Output Properties as the trigger's state machine takes them. Every
    /// stop rule given applies, and the first to come closes the take (N samples, the
    /// time limit, the 2nd transition); none given: the next trigger closes it. The
    /// tapes' external-trigger input triggers when asked to, and always when there is
    /// no trigger port.
    pub fn from_settings(settings: &OutputSettings) -> Self {
        let t = &settings.trigger;
        let stop = StopRules {
            samples: t.stop_after_samples.filter(|n| *n > 0),
            // in the file's range only: the resource can be made in code, and
            // Duration::from_secs_f64(1e300) panics
            time: t
                .stop_after_seconds
                .filter(|s| *s > 0.0 && *s <= *settings::STOP_AFTER_SECONDS.end())
                .map(Duration::from_secs_f64),
            second_pulse: t.stop_on_second_transition,
        }
        .effective();
        TriggerOptions {
            port: t.port.clone(),
            settings: TriggerSettings {
                stop,
                append: t.append,
                base: t.base.clone(),
                from_tapes: t.tape_trigger || t.port.is_none(),
            },
        }
    }

    /// The trigger, ready to be armed once homing is captured: its state machine, and
    /// its port's reader thread.
    pub fn start(&self) -> Result<SerialTrigger, TriggerError> {
        let machine = TriggeredTakes::new(self.settings.clone())?;
        Ok(SerialTrigger {
            line: self.port.clone().map(TriggerLine::start),
            machine,
            // armed by the session once homing is captured
            armed: false,
        })
    }
}

/// The client timeout: in range when read from the file or the dialog, and kept there
/// all the same (a settings resource can be made in code), since a Duration cannot hold
/// every f64.
fn client_timeout(seconds: f64) -> Duration {
    Duration::from_secs_f64(in_range(
        seconds,
        &settings::CLIENT_TIMEOUT_SECONDS,
        OutputSettings::default().client_timeout,
    ))
}

/// `value` clamped into `range`; NaN is `default`.
fn in_range(value: f64, range: &std::ops::RangeInclusive<f64>, default: f64) -> f64 {
    if value.is_nan() {
        default
    } else {
        value.clamp(*range.start(), *range.end())
    }
}

/// What exporting a take writes: the formats checked, with their toes and delimiter.
pub fn take_export(settings: &OutputSettings) -> AutoExport {
    formats_where(settings, |format| settings.checked(format))
}

/// What is written after each triggered take closes: Cartesian data (GPO) if "Save
/// Cartesian data" is checked, the checked BVH / C3D formats if "Save joint data" is,
/// and the formats the command line's `--export` named.
pub fn after_trigger_export(settings: &OutputSettings) -> AutoExport {
    let t = &settings.trigger;
    formats_where(settings, |format| {
        t.export.contains(&format)
            || match format {
                Format::Gpo => t.save_cartesian,
                Format::Bvh | Format::C3d => t.save_joint_data && settings.checked(format),
                Format::Mobu | Format::Pbt => false,
            }
    })
}

/// The formats `wanted` picks, with the settings' toes and delimiter.
fn formats_where(settings: &OutputSettings, wanted: impl Fn(Format) -> bool) -> AutoExport {
    AutoExport {
        formats: Format::ALL.into_iter().filter(|f| wanted(*f)).collect(),
        toes: settings.bvh_toes,
        delimiter: settings.delimiter(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stop(settings: &OutputSettings) -> StopRules {
        TriggerOptions::from_settings(settings).settings.stop
    }

    #[test]
    fn every_checked_stop_rule_applies() {
        let mut settings = OutputSettings::default();
        assert_eq!(stop(&settings), StopRules::SECOND_PULSE);
        let t = &mut settings.trigger;
        t.stop_after_samples = Some(500);
        t.stop_after_seconds = Some(2.5);
        t.stop_on_second_transition = true;
        assert_eq!(
            stop(&settings),
            StopRules {
                samples: Some(500),
                time: Some(Duration::from_millis(2500)),
                second_pulse: true,
            }
        );
        settings.trigger.stop_on_second_transition = false;
        settings.trigger.stop_after_seconds = None;
        assert_eq!(
            stop(&settings),
            StopRules {
                samples: Some(500),
                time: None,
                second_pulse: false,
            }
        );
        // none checked: the second trigger, or a take would never close
        settings.trigger.stop_after_samples = None;
        assert_eq!(stop(&settings), StopRules::SECOND_PULSE);
    }

    #[test]
    fn a_time_limit_no_duration_holds_does_not_crash_the_capture() {
        // the file refuses these; a resource made in code must not panic either
        for seconds in [1e300, f64::INFINITY, f64::NAN, -1.0] {
            let mut settings = OutputSettings::default();
            settings.trigger.stop_after_seconds = Some(seconds);
            assert_eq!(stop(&settings).time, None, "{seconds}");
        }
    }

    #[test]
    fn the_tapes_trigger_when_asked_and_when_there_is_no_port() {
        let mut settings = OutputSettings::default();
        let from_tapes = |s: &OutputSettings| TriggerOptions::from_settings(s).settings.from_tapes;
        assert!(from_tapes(&settings), "no port: the tapes alone");
        settings.trigger.port = Some("/dev/ttyS0".into());
        assert!(!from_tapes(&settings));
        settings.trigger.tape_trigger = true;
        assert!(from_tapes(&settings), "the port and the tapes");
        assert_eq!(
            TriggerOptions::from_settings(&settings).port,
            Some(PathBuf::from("/dev/ttyS0"))
        );
    }

    #[test]
    fn the_default_server_is_the_servers_default() {
        let settings = OutputSettings {
            output_server: true,
            ..OutputSettings::default()
        };
        let options = stream_options(&settings).expect("on");
        assert_eq!(options.server, ServerConfig::default());
        assert_eq!(options.format, Format::Gpo);
        assert_eq!(options.vmc, None);
        assert_eq!(stream_options(&OutputSettings::default()), None, "off");
    }

    #[test]
    fn the_command_lines_fields_reach_the_server() {
        let settings = OutputSettings {
            allow_forwarding: true,
            max_clients: 9,
            max_request_rate: 20.0,
            stream_format: Some(Format::Mobu),
            vmc: Some("127.0.0.1:39539".parse().unwrap()),
            vmc_rate: 30.0,
            comma_delimited: true,
            ..OutputSettings::default()
        };
        let options = StreamOptions::from_settings(&settings);
        assert!(options.server.allow_forwarding);
        assert_eq!(options.server.max_clients, 9);
        assert_eq!(options.server.requests_per_second, 20.0);
        assert_eq!(options.server.request_burst, 10.0, "a fifth, at least 10");
        assert_eq!(options.format, Format::Mobu);
        assert_eq!(options.delimiter, Delimiter::Comma);
        assert_eq!(
            options.vmc,
            Some(("127.0.0.1:39539".parse().unwrap(), 30.0))
        );
        // the box decides only when no format is chosen
        let mut boxed = OutputSettings::default();
        boxed.set_checked(Format::Mobu, true);
        assert_eq!(StreamOptions::from_settings(&boxed).format, Format::Mobu);
    }

    #[test]
    fn a_triggered_take_gets_the_boxes_and_the_named_formats() {
        let mut settings = OutputSettings::default();
        assert!(after_trigger_export(&settings).formats.is_empty());
        settings.trigger.export = vec![Format::Pbt, Format::Gpo];
        assert_eq!(
            after_trigger_export(&settings).formats,
            [Format::Gpo, Format::Pbt]
        );
        settings.trigger.save_joint_data = true;
        settings.bvh_toes = true;
        let export = after_trigger_export(&settings);
        assert_eq!(export.formats, [Format::Bvh, Format::Gpo, Format::Pbt]);
        assert!(export.toes);
    }
}
