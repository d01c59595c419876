//! `shapestudio trigger`: capture live with triggered raw recording: each trigger (a
//! serial port's break, or the tapes' external-trigger input) starts a take, closed by
//! the stop rules given; joint data is written into each take's folder after it closes.
//! It runs the Output Settings' defaults with serial-port triggered recording on, each
//! flag given setting its field of the Triggered Output Properties.

use crate::cli::capture::CaptureArgs;
use crate::cli::serve::with_default;
use crate::cli::values::{Ranged, FORMAT};
use anyhow::{bail, Result};
use clap::{ArgGroup, Args};
use export::Format;
use shapestudio::settings::{self, OutputSettings};
use std::path::PathBuf;

#[derive(Args)]
// a trigger source or two: without one no take would ever start
#[command(group(
    ArgGroup::new("trigger_source")
        .args(["trigger_port", "tape_trigger"])
        .required(true)
        .multiple(true)
))]
pub struct TriggerArgs {
    /// Always headless; accepted, and hidden, for the scripts written when it was asked.
    #[arg(long, hide = true)]
    headless: bool,
    /// The serial port whose breaks (receive line low ≥ 10 bit times) are triggers.
    #[arg(long, value_name = "PATH")]
    trigger_port: Option<PathBuf>,
    /// The tapes' external-trigger input going high is a trigger too.
    #[arg(long)]
    tape_trigger: bool,
    /// Close each take after this many samples (or sooner, by another rule given).
    #[arg(long, value_name = "N", value_parser = samples)]
    stop_after_samples: Option<u64>,
    /// Close each take after this time limit (or sooner, by another rule given).
    #[arg(long, value_name = "SECONDS", value_parser = Ranged::of(settings::STOP_AFTER_SECONDS, "s"), allow_negative_numbers = true)]
    stop_after_seconds: Option<f64>,
    /// Close each take at the next trigger: the default when no rule is given; with
    /// the others, whichever comes first.
    #[arg(long)]
    stop_on_second_trigger: bool,
    /// Append every trigger's data to the take BASE instead of making BASE1, BASE2, …
    #[arg(long)]
    append: bool,
    #[arg(long, value_name = "BASE", help = with_default(
        "The takes' base name (a path): BASE1, BASE2, … or, appending, BASE.",
        OutputSettings::default().trigger.base.display(),
    ))]
    base: Option<PathBuf>,
    /// After each take closes, write its joint data in this format into its folder;
    /// repeat for more. --toes and --comma apply.
    #[arg(long = "export", value_name = "FORMAT", value_parser = FORMAT)]
    export: Vec<Format>,
    #[command(flatten)]
    capture: CaptureArgs,
}

/// `--stop-after-samples`: a count, refused below the settings file's least (0: a take
/// of no samples).
fn samples(text: &str) -> Result<u64, String> {
    match text.parse::<u64>() {
        Ok(n) if n < settings::MIN_STOP_AFTER_SAMPLES => Err(format!("{n} would record nothing")),
        Ok(samples) => Ok(samples),
        Err(e) => Err(e.to_string()),
    }
}

impl TriggerArgs {
    /// The Output Settings `trigger` runs with: the defaults with serial-port triggered
    /// recording on, and each flag given set in its field.
    fn output_settings(&self) -> OutputSettings {
        let mut s = OutputSettings {
            serial_port_triggered: true,
            ..OutputSettings::default()
        };
        // the files' `--toes` and `--comma` are the settings' boxes for every file
        s.bvh_toes |= self.capture.files.toes;
        s.comma_delimited |= self.capture.files.comma;
        let t = &mut s.trigger;
        t.port = self.trigger_port.clone().or(t.port.take());
        t.tape_trigger |= self.tape_trigger;
        // the stop rules are the ones given, as a set: every one applies, and none
        // given is the next trigger (not the dialog's default of the 2nd transition
        // beside the others)
        t.stop_after_samples = self.stop_after_samples;
        t.stop_after_seconds = self.stop_after_seconds;
        t.stop_on_second_transition = self.stop_on_second_trigger;
        t.append |= self.append;
        if let Some(base) = &self.base {
            t.base.clone_from(base);
        }
        t.export.extend(&self.export);
        s
    }
}

pub fn run(args: TriggerArgs) -> Result<()> {
    let settings = args.output_settings();
    if settings.trigger.base.file_name().is_none() {
        bail!(
            "--base {} has no name to number",
            settings.trigger.base.display()
        );
    }
    args.capture.run_headless_with(settings)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{CommandFactory, Parser};
    use shapestudio::outputs::{after_trigger_export, TriggerOptions};
    use std::time::Duration;
    use takes::trigger::StopRules;

    #[derive(Parser)]
    struct Trigger {
        #[command(flatten)]
        args: TriggerArgs,
    }

    fn settings(flags: &[&str]) -> OutputSettings {
        let args = std::iter::once("trigger").chain(flags.iter().copied());
        Trigger::try_parse_from(args)
            .unwrap()
            .args
            .output_settings()
    }

    #[test]
    fn the_stop_rules_are_the_ones_given() {
        let stop = |flags: &[&str]| {
            TriggerOptions::from_settings(&settings(flags))
                .settings
                .stop
        };
        // none: the next trigger
        assert_eq!(stop(&["--tape-trigger"]), StopRules::SECOND_PULSE);
        // one: that one alone, not the next trigger beside it
        assert_eq!(
            stop(&["--tape-trigger", "--stop-after-samples", "10"]),
            StopRules {
                samples: Some(10),
                time: None,
                second_pulse: false,
            }
        );
        // several: whichever comes first
        assert_eq!(
            stop(&[
                "--tape-trigger",
                "--stop-after-seconds",
                "2.5",
                "--stop-on-second-trigger"
            ]),
            StopRules {
                samples: None,
                time: Some(Duration::from_millis(2500)),
                second_pulse: true,
            }
        );
    }

    #[test]
    fn each_flag_given_sets_its_field() {
        let s = settings(&[
            "--trigger-port",
            "/dev/ttyS1",
            "--tape-trigger",
            "--append",
            "--base",
            "shots/shot",
            "--export",
            "pbt",
            "--export",
            "gpo",
            "--toes",
            "--comma",
        ]);
        assert!(s.serial_port_triggered && s.bvh_toes && s.comma_delimited);
        let t = &s.trigger;
        assert_eq!(t.port, Some(PathBuf::from("/dev/ttyS1")));
        assert!(t.tape_trigger && t.append);
        assert_eq!(t.base, PathBuf::from("shots/shot"));
        let trigger = TriggerOptions::from_settings(&s);
        assert!(trigger.settings.from_tapes, "the port and the tapes");
        let export = after_trigger_export(&s);
        assert_eq!(export.formats, [Format::Gpo, Format::Pbt]);
        assert!(export.toes);
        assert_eq!(export.delimiter, export::Delimiter::Comma);
        // no flag: the default base, and nothing written after a take
        let plain = settings(&["--tape-trigger"]);
        assert_eq!(plain.trigger.base, OutputSettings::default().trigger.base);
        assert!(after_trigger_export(&plain).formats.is_empty());
        assert!(
            !TriggerOptions::from_settings(&settings(&["--trigger-port", "/dev/x"]))
                .settings
                .from_tapes
        );
    }

    #[test]
    fn the_help_says_the_settings_default_base_as_before() {
        // unwrapped, so that the help ends on one line
        let help = Trigger::command().term_width(0).render_help().to_string();
        assert!(
            help.contains("appending, BASE [default: takes/take]"),
            "{help}"
        );
    }

    /// The settings file and the flags take the same stop rules: their least and their
    /// ranges are the settings crate's.
    #[test]
    fn the_file_and_the_flags_refuse_the_same_stop_rules() {
        for (key, flag, refused, taken) in [
            ("stop_after_samples", "--stop-after-samples", "0", "1"),
            (
                "stop_after_seconds",
                "--stop-after-seconds",
                "0.001",
                "0.01",
            ),
            ("stop_after_seconds", "--stop-after-seconds", "1e7", "1e6"),
        ] {
            for (value, ok) in [(refused, false), (taken, true)] {
                let file = OutputSettings::default().with(&format!("trigger.{key}={value}"));
                let parsed = Trigger::try_parse_from(["trigger", "--tape-trigger", flag, value]);
                assert_eq!(file.is_ok(), ok, "trigger.{key} = {value}");
                assert_eq!(parsed.is_ok(), ok, "{flag} {value}");
            }
        }
    }

    #[test]
    fn the_parser_refuses_a_trigger_that_could_record_nothing() {
        use clap::error::ErrorKind;
        let refused = |flags: &[&str]| {
            let args = std::iter::once("trigger").chain(flags.iter().copied());
            Trigger::try_parse_from(args)
                .err()
                .map(|e| (e.kind(), e.to_string()))
        };
        // no source
        let (kind, said) = refused(&["--stop-after-samples", "10"]).unwrap();
        assert_eq!(kind, ErrorKind::MissingRequiredArgument);
        assert!(
            said.contains("--trigger-port <PATH>|--tape-trigger"),
            "{said}"
        );
        // either source alone, or both
        assert_eq!(refused(&["--tape-trigger"]), None);
        assert_eq!(refused(&["--trigger-port", "/dev/x"]), None);
        assert_eq!(
            refused(&["--trigger-port", "/dev/x", "--tape-trigger"]),
            None
        );
        // no samples
        let (kind, said) = refused(&["--tape-trigger", "--stop-after-samples", "0"]).unwrap();
        assert_eq!(kind, ErrorKind::ValueValidation);
        assert!(
            said.contains("'--stop-after-samples <N>': 0 would record nothing"),
            "{said}"
        );
        // a format by name, as the other names are refused
        let (kind, said) = refused(&["--tape-trigger", "--export", "fbx"]).unwrap();
        assert_eq!(kind, ErrorKind::ValueValidation);
        assert!(
            said.contains("`fbx` is not a joint-data format (one of bvh, c3d, gpo, mobu, pbt)"),
            "{said}"
        );
        // the window's options are not the trigger's
        let (kind, _) = refused(&["--tape-trigger", "--mirror"]).unwrap();
        assert_eq!(kind, ErrorKind::UnknownArgument);
        assert!(
            refused(&["--tape-trigger", "--headless"]).is_none(),
            "still taken"
        );
    }
}
