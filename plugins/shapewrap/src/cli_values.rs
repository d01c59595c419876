//! [`BodyPart`], [`Joint`] and [`Motion`] as command-line values (clap's [`ValueEnum`],
//! with the `clap` feature), by the names the files and the notices use: `left-arm`,
//! `LeftWrist`, `arm-wave`. Joint names are taken in any case on the command line:
//! give the argument `ignore_case = true`.

use crate::sim::Motion;
use crate::skeleton::{BodyPart, Joint};
use clap::builder::PossibleValue;
use clap::ValueEnum;

impl ValueEnum for BodyPart {
    fn value_variants<'a>() -> &'a [Self] {
        &BodyPart::ALL
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.name()))
    }
}

impl ValueEnum for Joint {
    fn value_variants<'a>() -> &'a [Self] {
        Joint::ALL
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.name()))
    }
}

impl ValueEnum for Motion {
    fn value_variants<'a>() -> &'a [Self] {
        &Motion::ALL
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.name()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every value comes back from its own name, and from no other.
    fn round_trips<T: ValueEnum + PartialEq + std::fmt::Debug>(name: impl Fn(&T) -> &str) {
        for value in T::value_variants() {
            assert_eq!(T::from_str(name(value), false).as_ref(), Ok(value));
        }
        assert!(T::from_str("no-such-value", false).is_err());
    }

    #[test]
    fn every_value_round_trips_by_its_name() {
        round_trips::<BodyPart>(|p| p.name());
        round_trips::<Joint>(|j| j.name());
        round_trips::<Motion>(|m| m.name());
        assert_eq!(BodyPart::value_variants().len(), BodyPart::ALL.len());
        assert_eq!(Joint::value_variants().len(), Joint::ALL.len());
        assert_eq!(Motion::value_variants().len(), Motion::ALL.len());
    }

    #[test]
    fn names_are_those_the_command_line_takes() {
        assert_eq!(BodyPart::from_str("left-arm", false), Ok(BodyPart::LeftArm));
        assert_eq!(Motion::from_str("arm-wave", false), Ok(Motion::ArmWave));
        assert_eq!(Joint::from_str("LeftWrist", false), Ok(Joint::LeftWrist));
        // joints in any case, as `--joint leftwrist` has always been taken
        for joint in Joint::ALL {
            let lower = joint.name().to_lowercase();
            assert_eq!(Joint::from_str(&lower, true).as_ref(), Ok(joint));
        }
        assert!(BodyPart::from_str("Left-Arm", false).is_err());
    }
}
