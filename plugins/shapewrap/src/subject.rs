//! The performer: link lengths (mm) and hand geometry, one TOML file per performer.
//! Every field has a default (a 1.75 m adult), so a subject file names only what differs:
//!
//! ```toml
//! name = "Ana"
//! upper_arm = 310.0
//! thigh = 450.0
//! ```

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Subject {
    pub name: String,
    /// Hip centre to hip centre.
    pub hip_width: f32,
    /// Shoulder to shoulder (each collarbone is half of it).
    pub shoulder_width: f32,
    /// Hips centre to the thoracic joint.
    pub lumbar: f32,
    /// Thoracic joint to the base of the neck.
    pub thoracic: f32,
    /// Base of the neck to the centre of the head.
    pub neck: f32,
    /// Centre of the head to its top.
    pub head: f32,
    pub upper_arm: f32,
    pub forearm: f32,
    /// Wrist to the hand knuckle (middle-finger knuckle).
    pub hand: f32,
    /// Hand knuckle to the finger tip.
    pub finger: f32,
    pub thigh: f32,
    pub shin: f32,
    /// Ankle to the foot knuckle (ball of the foot).
    pub foot: f32,
    /// Foot knuckle to the toe tip.
    pub toe: f32,
    /// Height of the ankle above the sole when the foot is flat.
    pub ankle_height: f32,
    /// The arm tape lying on the back, from the small of the back to the shoulder, for
    /// placing an arm tape's bones by the vendor's rules when it has no link file (a
    /// ShapeRecorder subject's `armtapeonback`); default: lumbar + thoracic.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub arm_tape_on_back: Option<f32>,
    /// Thigh tape over thigh length (`thighfactor`), for the same rules on a leg tape;
    /// default: 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub thigh_factor: Option<f32>,
    /// Hand geometry for ShapeHand gloves.
    pub hand_geometry: HandGeometry,
}

/// The ShapeHand side of a performer's hand, thumb first. Positions are mm in the hand
/// bone's frame, where +X runs from the wrist toward the knuckles and +Y toward the thumb.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HandGeometry {
    /// Per digit: distance along the hand from the wrist, and sideways toward the thumb.
    pub bases: [[f32; 2]; 5],
    /// Per digit: the lengths of its three bones.
    pub bones: [[f32; 3]; 5],
    /// Per digit: how far it fans out from the hand's axis toward the thumb (degrees).
    pub splay_degrees: [f32; 5],
}

impl Default for HandGeometry {
    fn default() -> Self {
        HandGeometry {
            bases: [
                [25.0, 25.0],
                [90.0, 22.0],
                [92.0, 2.0],
                [88.0, -17.0],
                [80.0, -33.0],
            ],
            bones: [
                [45.0, 32.0, 28.0],
                [45.0, 25.0, 20.0],
                [48.0, 29.0, 21.0],
                [45.0, 28.0, 21.0],
                [36.0, 20.0, 19.0],
            ],
            splay_degrees: [45.0, 6.0, 0.0, -6.0, -12.0],
        }
    }
}

impl Default for Subject {
    fn default() -> Self {
        Subject {
            name: "default".into(),
            hip_width: 350.0,
            shoulder_width: 400.0,
            lumbar: 250.0,
            thoracic: 260.0,
            neck: 110.0,
            head: 130.0,
            upper_arm: 300.0,
            forearm: 260.0,
            hand: 90.0,
            finger: 90.0,
            thigh: 440.0,
            shin: 420.0,
            foot: 140.0,
            toe: 60.0,
            ankle_height: 80.0,
            arm_tape_on_back: None,
            thigh_factor: None,
            hand_geometry: HandGeometry::default(),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum SubjectError {
    #[error("cannot read subject file {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot write subject file {path}: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("subject file {path} is not valid: {reason}")]
    Invalid { path: PathBuf, reason: String },
}

impl Subject {
    /// Standing height of the hips centre above the floor.
    pub fn standing_hip_height(&self) -> f32 {
        self.ankle_height + self.shin + self.thigh
    }

    pub fn from_toml(text: &str, path: &Path) -> Result<Self, SubjectError> {
        let subject: Subject = toml::from_str(text).map_err(|e| SubjectError::Invalid {
            path: path.to_owned(),
            reason: e.message().to_owned(),
        })?;
        match subject.problem() {
            Some(reason) => Err(SubjectError::Invalid {
                path: path.to_owned(),
                reason,
            }),
            None => Ok(subject),
        }
    }

    /// What makes this subject unusable (a length out of range, a glove geometry that
    /// is not a number), if anything: the check a subject file gets, for subjects that
    /// come from elsewhere (a take's `take.toml`).
    pub fn problem(&self) -> Option<String> {
        let subject = self;
        let lengths = [
            ("hip_width", subject.hip_width),
            ("shoulder_width", subject.shoulder_width),
            ("lumbar", subject.lumbar),
            ("thoracic", subject.thoracic),
            ("neck", subject.neck),
            ("head", subject.head),
            ("upper_arm", subject.upper_arm),
            ("forearm", subject.forearm),
            ("hand", subject.hand),
            ("finger", subject.finger),
            ("thigh", subject.thigh),
            ("shin", subject.shin),
            ("foot", subject.foot),
            ("toe", subject.toe),
            ("ankle_height", subject.ankle_height),
        ];
        let bones = subject.hand_geometry.bones.iter().flatten();
        let tape = subject.arm_tape_on_back.map(|v| ("arm_tape_on_back", v));
        if let Some((field, value)) = lengths
            .iter()
            .copied()
            .chain(tape)
            .chain(bones.map(|b| ("hand_geometry.bones", *b)))
            .find(|(_, v)| !(v.is_finite() && *v > 0.0 && *v < 3000.0))
        {
            return Some(format!(
                "{field} is {value} mm (a length is above 0 and below 3000)"
            ));
        }
        if let Some(factor) = subject
            .thigh_factor
            .filter(|f| !(f.is_finite() && *f > 0.0 && *f <= 5.0))
        {
            return Some(format!(
                "thigh_factor is {factor} (a ratio above 0, at most 5)"
            ));
        }
        // the glove's digit bases (mm) and splay angles (degrees): a NaN or a huge value
        // would reach every finger joint
        let hand = &subject.hand_geometry;
        let angles = hand.splay_degrees.iter().map(|v| ("splay_degrees", *v));
        let bases = hand.bases.iter().flatten().map(|v| ("bases", *v));
        if let Some((field, value)) = angles
            .chain(bases)
            .find(|(_, v)| !(v.is_finite() && v.abs() <= 1000.0))
        {
            return Some(format!(
                "hand_geometry.{field} has {value} (finite, within ±1000)"
            ));
        }
        None
    }

    pub fn load(path: &Path) -> Result<Self, SubjectError> {
        let text = std::fs::read_to_string(path).map_err(|source| SubjectError::Read {
            path: path.to_owned(),
            source,
        })?;
        Self::from_toml(&text, path)
    }

    pub fn save(&self, path: &Path) -> Result<(), SubjectError> {
        let text = toml::to_string(self).expect("a subject always serialises");
        std::fs::write(path, text).map_err(|source| SubjectError::Write {
            path: path.to_owned(),
            source,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reason an invalid subject file at `path` gives: text for people, naming the
    /// field.
    fn invalid_reason(error: SubjectError, path: &Path) -> String {
        match error {
            SubjectError::Invalid {
                path: named,
                reason,
            } if named == path => reason,
            other => panic!("{other}"),
        }
    }

    #[test]
    fn a_hand_geometry_that_is_not_a_number_is_refused_naming_the_field() {
        let path = Path::new("performer.toml");
        let text = "[hand_geometry]\nsplay_degrees = [45.0, nan, 0.0, -6.0, -12.0]\n";
        let e = Subject::from_toml(text, path).unwrap_err();
        assert_eq!(
            e.to_string(),
            "subject file performer.toml is not valid: hand_geometry.splay_degrees has NaN \
             (finite, within ±1000)"
        );
        let text = "[hand_geometry]\nbases = [[0.0, 0.0], [1e9, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]\n";
        let reason = invalid_reason(Subject::from_toml(text, path).unwrap_err(), path);
        assert!(
            reason.starts_with("hand_geometry.bases has 1000000000"),
            "{reason}"
        );
    }

    #[test]
    fn a_file_names_only_what_differs() {
        let s =
            Subject::from_toml("name = \"Ana\"\nthigh = 450.0\n", Path::new("ana.toml")).unwrap();
        assert_eq!(s.name, "Ana");
        assert_eq!(s.thigh, 450.0);
        assert_eq!(s.shin, Subject::default().shin);
    }

    #[test]
    fn round_trips_through_a_file() {
        let path = std::env::temp_dir().join(format!("subject-{}.toml", std::process::id()));
        let s = Subject {
            forearm: 271.5,
            ..Subject::default()
        };
        s.save(&path).unwrap();
        assert_eq!(Subject::load(&path).unwrap(), s);
        std::fs::remove_file(path).unwrap();
    }

    #[test]
    fn bad_values_and_fields_are_named() {
        let p = Path::new("s.toml");
        let reason = invalid_reason(Subject::from_toml("shin = -4.0", p).unwrap_err(), p);
        assert_eq!(reason, "shin is -4 mm (a length is above 0 and below 3000)");
        // the parser's own words, which name the field
        let reason = invalid_reason(Subject::from_toml("shinn = 400.0", p).unwrap_err(), p);
        assert!(reason.contains("shinn"), "{reason}");
    }
}
