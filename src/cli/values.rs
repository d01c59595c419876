//! The value parsers the subcommands share, so that a bad value is refused by the
//! parser, with a message that says what is allowed: a number in a range of a unit
//! ([`Ranged`]), a name of a [`ValueEnum`] type ([`Named`]), a tape's `PART=PATH`
//! port and a window's `WIDTHxHEIGHT` size.

use clap::builder::{PossibleValue, TypedValueParser};
use clap::ValueEnum;
use export::Format;
use shapewrap::reader::PortConfig;
use shapewrap::sim::Motion;
use shapewrap::{BodyPart, Joint};
use std::ffi::OsStr;
use std::marker::PhantomData;
use std::ops::RangeInclusive;

/// The longest time any option takes (seconds, about 11.5 days): long enough for any
/// session, short enough that every time on the command line is a valid `Duration` and
/// `Instant` arithmetic cannot overflow.
const MAX_SECONDS: f64 = 1.0e6;

/// A duration in seconds: `--seconds`, `--until`.
pub const SECONDS: Ranged = Ranged::new(0.0, MAX_SECONDS, "s");

/// A poll or sample rate: `--rate`, `listen --per-sample`; the rates a take may be
/// recorded at, which its file is checked against when it is opened.
pub const RATE: Ranged = Ranged::of(takes::take::RATE_HZ, "Hz");

/// Interpolation sub-steps per region: `--interval`, as a take's file may have them.
pub fn interval() -> clap::builder::RangedI64ValueParser<u32> {
    let range = takes::take::INTERVAL;
    clap::value_parser!(u32).range(i64::from(*range.start())..=i64::from(*range.end()))
}

/// A number refused unless it is finite and within `min..=max` (of `unit`); the
/// message names the range. Finite and in range, it converts to a `Duration` (in
/// seconds) or a period (a rate's inverse) without a panic.
#[derive(Clone, Copy, Debug)]
pub struct Ranged {
    min: f64,
    max: f64,
    unit: &'static str,
}

impl Ranged {
    pub const fn new(min: f64, max: f64, unit: &'static str) -> Ranged {
        Ranged { min, max, unit }
    }

    /// The range the Output Settings file takes for the same option.
    pub const fn of(range: RangeInclusive<f64>, unit: &'static str) -> Ranged {
        Ranged::new(*range.start(), *range.end(), unit)
    }

    fn check(self, text: &str) -> Result<f64, String> {
        let Ranged { min, max, unit } = self;
        let value: f64 = text
            .trim()
            .parse()
            .map_err(|_| format!("`{text}` is not a number ({min} to {max} {unit})"))?;
        if value.is_finite() && (min..=max).contains(&value) {
            Ok(value)
        } else {
            Err(format!("{text} is out of range ({min} to {max} {unit})"))
        }
    }
}

impl TypedValueParser for Ranged {
    type Value = f64;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &OsStr,
    ) -> Result<f64, clap::Error> {
        // clap's own framing of a function's message: "invalid value '…' for '--flag'"
        let range = *self;
        (move |text: &str| range.check(text)).parse_ref(cmd, arg, value)
    }
}

/// A tape: `--part`, and a port's `PART`.
pub const BODY_PART: Named<BodyPart> = Named::new("body part", false);

/// A simulated motion: `--motion`, `--sim`.
pub const MOTION: Named<Motion> = Named::new("motion", false);

/// A joint, in any case (`leftwrist` too): `--screenshot-click`. Named by examples:
/// the hands' joints make the whole list too long to read.
pub const JOINT: Named<Joint> = Named::new("joint", true).by_examples("LeftWrist, Head, RightKnee");

/// A joint-data file's format: `trigger --export`.
pub const FORMAT: Named<Format> = Named::new("joint-data format", false);

/// A value of `T` by its [`ValueEnum`] name; the help lists the names, and a name that
/// is none of them is refused with "`x` is not a {what} (one of …)", or, given
/// examples, "(e.g. …)" and no list in the help. One name may be refused though a
/// `T` ([`Named::except`]).
pub struct Named<T> {
    what: &'static str,
    ignore_case: bool,
    examples: Option<&'static str>,
    /// A name refused, and why.
    except: Option<(&'static str, &'static str)>,
    values: PhantomData<fn() -> T>,
}

// by hand: derived, they would ask `T` for the same
impl<T> Clone for Named<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for Named<T> {}

impl<T: ValueEnum> Named<T> {
    pub const fn new(what: &'static str, ignore_case: bool) -> Named<T> {
        Named {
            what,
            ignore_case,
            examples: None,
            except: None,
            values: PhantomData,
        }
    }

    pub const fn by_examples(self, examples: &'static str) -> Named<T> {
        Named {
            examples: Some(examples),
            ..self
        }
    }

    /// `name`, though a `T`, refused with "`name` {why}"; the help and the list of
    /// names leave it out.
    pub const fn except(self, name: &'static str, why: &'static str) -> Named<T> {
        Named {
            except: Some((name, why)),
            ..self
        }
    }

    /// The names taken, as the help lists them.
    fn taken(self) -> Vec<PossibleValue> {
        T::value_variants()
            .iter()
            .filter_map(ValueEnum::to_possible_value)
            .filter(|value| !self.refuses(value))
            .collect()
    }

    fn refuses(self, value: &PossibleValue) -> bool {
        matches!(self.except, Some((name, _)) if value.get_name() == name)
    }

    fn check(self, text: &str) -> Result<T, String> {
        let value = T::from_str(text, self.ignore_case).map_err(|_| {
            let what = self.what;
            if let Some(examples) = self.examples {
                return format!("`{text}` is not a {what} (e.g. {examples})");
            }
            let taken = self.taken();
            let names: Vec<&str> = taken.iter().map(PossibleValue::get_name).collect();
            format!("`{text}` is not a {what} (one of {})", names.join(", "))
        })?;
        match self.except {
            Some((_, why)) if value.to_possible_value().is_some_and(|v| self.refuses(&v)) => {
                Err(format!("`{text}` {why}"))
            }
            _ => Ok(value),
        }
    }
}

impl<T: ValueEnum + Send + Sync + 'static> TypedValueParser for Named<T> {
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &OsStr,
    ) -> Result<T, clap::Error> {
        let named = *self;
        (move |text: &str| named.check(text)).parse_ref(cmd, arg, value)
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        if self.examples.is_some() {
            return None;
        }
        Some(Box::new(self.taken().into_iter()))
    }
}

/// `--port PART=PATH`.
pub fn port(text: &str) -> Result<PortConfig, String> {
    let (part, path) = text
        .split_once('=')
        .ok_or_else(|| format!("`{text}` is not PART=PATH"))?;
    let part = BODY_PART.check(part)?;
    if path.is_empty() {
        return Err(format!("no path for {part}"));
    }
    Ok(PortConfig::new(part, path))
}

/// `--window-size WIDTHxHEIGHT`, each 64 to 16384 pixels.
pub fn window_size(text: &str) -> Result<(u32, u32), String> {
    let (w, h) = text
        .split_once('x')
        .ok_or_else(|| format!("`{text}` is not WIDTHxHEIGHT"))?;
    match (w.parse::<u32>(), h.parse::<u32>()) {
        (Ok(w), Ok(h)) if (64..=16384).contains(&w) && (64..=16384).contains(&h) => Ok((w, h)),
        _ => Err(format!("`{text}` is not WIDTHxHEIGHT (64 to 16384 each)")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_range_takes_its_edges_and_refuses_the_rest_naming_itself() {
        let range = Ranged::new(0.01, 3600.0, "s");
        assert_eq!(range.check("0.01"), Ok(0.01));
        assert_eq!(range.check(" 3600 "), Ok(3600.0));
        assert_eq!(
            range.check("0"),
            Err("0 is out of range (0.01 to 3600 s)".to_owned())
        );
        for text in ["inf", "NaN", "1e300", "-1"] {
            assert!(range.check(text).unwrap_err().contains("out of range"));
        }
        assert_eq!(
            SECONDS.check("soon"),
            Err("`soon` is not a number (0 to 1000000 s)".to_owned())
        );
    }

    #[test]
    fn a_name_is_taken_as_its_value_enum_has_it() {
        assert_eq!(MOTION.check("arm-wave"), Ok(Motion::ArmWave));
        assert_eq!(JOINT.check("leftwrist"), Ok(Joint::LeftWrist));
        assert!(BODY_PART.check("Left-Arm").is_err());
        assert_eq!(
            JOINT.check("Tail"),
            Err("`Tail` is not a joint (e.g. LeftWrist, Head, RightKnee)".to_owned())
        );
        assert_eq!(
            MOTION.check("dance"),
            Err(
                "`dance` is not a motion (one of flat, homing, idle, arm-wave, walk, squat, reach, \
                 finger-curl, deep-flexion, arms-overhead, torso-twist, touch-floor, wrist-roll)"
                    .to_owned()
            )
        );
        assert_eq!(
            FORMAT.check("fbx"),
            Err("`fbx` is not a joint-data format (one of bvh, c3d, gpo, mobu, pbt)".to_owned())
        );
    }

    #[test]
    fn a_name_excepted_is_refused_with_its_reason_and_listed_nowhere() {
        let played = MOTION.except("flat", "is not played");
        assert_eq!(played.check("squat"), Ok(Motion::Squat));
        assert_eq!(played.check("flat"), Err("`flat` is not played".to_owned()));
        assert_eq!(
            played.check("dance"),
            Err(
                "`dance` is not a motion (one of homing, idle, arm-wave, walk, squat, reach, \
                 finger-curl, deep-flexion, arms-overhead, torso-twist, touch-floor, wrist-roll)"
                    .to_owned()
            )
        );
        let listed: Vec<String> = TypedValueParser::possible_values(&played)
            .unwrap()
            .map(|value| value.get_name().to_owned())
            .collect();
        let library: Vec<&str> = Motion::LIBRARY.iter().map(|m| m.name()).collect();
        assert_eq!(listed, library);
    }

    #[test]
    fn ports_and_sizes_are_checked() {
        let port = port("back=/dev/ttyUSB0").unwrap();
        assert_eq!(
            (port.part, port.path.to_str()),
            (BodyPart::Back, Some("/dev/ttyUSB0"))
        );
        assert!(super::port("back")
            .unwrap_err()
            .contains("is not PART=PATH"));
        assert!(super::port("elbow=/a")
            .unwrap_err()
            .contains("`elbow` is not a body part"));
        assert_eq!(super::port("back="), Err("no path for back".to_owned()));
        assert_eq!(window_size("1280x800"), Ok((1280, 800)));
        assert!(window_size("10x10").unwrap_err().contains("64 to 16384"));
        assert!(window_size("wide")
            .unwrap_err()
            .contains("is not WIDTHxHEIGHT"));
    }
}
