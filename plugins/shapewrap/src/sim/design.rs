//! How each simulated tape is built: its kind, sensors, regions and their (uneven)
//! lengths, its sub-steps, and the link file that puts its bones on whole regions, from
//! the performer's subject. The suit mixes what real suits have: 48-sensor arm tapes,
//! 32-sensor legs, a 24-sensor back, an 8-sensor head, a one-sensor-per-region glove
//! and a bend-only paired one.
//!
//! Each bone's regions are whole, at least three for every bone the simulator turns in
//! three axes (two for the head's, which [`super::synthesis`] solves for), so that the
//! simulator can make any rotation over them exactly.

use super::factory::SimTapeSpec;
use crate::skeleton::BodyPart;
use crate::subject::Subject;
use crate::vendor::coefficients::TapeKind;
use crate::vendor::link_file::ITEMS;
use crate::vendor::suit::link_file_name;
use std::fmt::Write as _;

/// A stretch of tape on whole regions of one length: the lead or one of the vendor's
/// bones.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Stretch {
    regions: usize,
    region_mm: f64,
}

fn stretch(regions: usize, length_mm: f64) -> Stretch {
    Stretch {
        regions,
        region_mm: if regions == 0 {
            0.0
        } else {
            length_mm / regions as f64
        },
    }
}

/// One simulated tape: its factory spec and its link file's text (none for a glove).
#[derive(Clone, Debug, PartialEq)]
pub struct TapeDesign {
    pub spec: SimTapeSpec,
    pub link_text: Option<String>,
}

/// The design of the `part` tape of serial `serial` for `subject`.
pub fn design(part: BodyPart, serial: u16, subject: &Subject) -> TapeDesign {
    let s = |v: f32| f64::from(v);
    let spec = |kind, region_lengths_mm, interp_interval, linfile| SimTapeSpec {
        part,
        serial,
        kind,
        region_lengths_mm,
        interp_interval,
        linfile,
        base_rpy_deg: [0.0; 3],
    };
    if part.is_hand() {
        // one region per digit bone, and a spare
        let mut lengths: Vec<f64> = subject
            .hand_geometry
            .bones
            .iter()
            .flatten()
            .map(|l| s(*l))
            .collect();
        lengths.push(20.0);
        let kind = if part == BodyPart::LeftHand {
            TapeKind::OneSensorPerRegion
        } else {
            TapeKind::BendOnlyPaired
        };
        return TapeDesign {
            spec: spec(kind, lengths, 2, None),
            link_text: None,
        };
    }
    let back = s(subject.lumbar + subject.thoracic);
    // (interval, lead, the vendor's bones in order; see `body::fit`)
    let (interval, lead, bones) = match part {
        BodyPart::LeftArm | BodyPart::RightArm => (
            5,
            stretch(1, 80.0),
            vec![
                stretch(5, back * 5.0 / 6.0),
                stretch(1, back / 6.0),
                stretch(2, s(subject.upper_arm) / 3.0),
                stretch(1, s(subject.upper_arm) / 6.0),
                stretch(3, s(subject.upper_arm) / 2.0),
                stretch(5, s(subject.forearm)),
                stretch(2, s(subject.hand) * 2.0 / 3.0),
                stretch(1, s(subject.hand) / 3.0),
                stretch(3, s(subject.finger)),
            ],
        ),
        BodyPart::LeftLeg | BodyPart::RightLeg => {
            let thigh = s(subject.thigh) / 5.0;
            (
                4,
                stretch(1, 60.0),
                vec![
                    stretch(1, thigh),
                    stretch(1, thigh),
                    stretch(1, thigh),
                    stretch(1, thigh),
                    stretch(1, thigh),
                    stretch(4, s(subject.shin)),
                    stretch(3, s(subject.foot)),
                    stretch(3, s(subject.toe)),
                ],
            )
        }
        BodyPart::Back => (
            5,
            stretch(0, 0.0),
            vec![
                stretch(4, s(subject.lumbar) * 0.8),
                stretch(1, s(subject.lumbar) * 0.2),
                stretch(2, s(subject.thoracic) * 0.4),
                stretch(3, s(subject.thoracic) * 0.6),
                stretch(1, 100.0),
                stretch(1, 50.0),
            ],
        ),
        _ => {
            // the head: a short tape from the base of the neck, no spine bones
            let mut bones = vec![stretch(0, 0.0); 9];
            bones.extend([
                stretch(2, s(subject.neck)),
                stretch(1, s(subject.head) / 2.0),
                stretch(1, s(subject.head) / 2.0),
            ]);
            (3, stretch(0, 0.0), bones)
        }
    };
    let mut lengths = Vec::new();
    for stretch in std::iter::once(&lead).chain(&bones) {
        lengths.extend(std::iter::repeat_n(stretch.region_mm, stretch.regions));
    }
    TapeDesign {
        spec: spec(
            TapeKind::Paired,
            lengths,
            interval,
            Some(link_file_name(serial)),
        ),
        link_text: Some(link_text(part, &lead, &bones)),
    }
}

/// A link file for these stretches, in the vendor's layout (`docs/VENDOR.md` §7.1).
fn link_text(part: BodyPart, lead: &Stretch, bones: &[Stretch]) -> String {
    let length = |s: &Stretch| s.regions as f64 * s.region_mm;
    let mut items = vec![length(lead)];
    items.extend(bones.iter().map(length));
    items.resize(ITEMS, 0.0);
    let mut text = format!("bonelabel_string null {}\r\n", bone_labels(part));
    text.push_str("jointlabel_string simulated\r\n");
    let _ = writeln!(
        text,
        "major_joint_mark{}\r",
        " 1".repeat(bones.len() + 1) + &" 0".repeat(ITEMS - bones.len() - 1)
    );
    let _ = write!(text, "tape_bonelength_mm");
    for item in &items {
        let _ = write!(text, " {item:.6}");
    }
    text.push_str("\r\norient_bonenum 2\r\n");
    let zeros = " 0".repeat(ITEMS);
    let _ = write!(text, "b_offset_deg{zeros}\r\nt_offset_deg{zeros}\r\n");
    text
}

fn bone_labels(part: BodyPart) -> &'static str {
    match part {
        BodyPart::LeftArm | BodyPart::RightArm => {
            "back back upperarm upperarm upperarm forearm hand hand finger"
        }
        BodyPart::LeftLeg | BodyPart::RightLeg => "thigh thigh thigh thigh knee shin foot toe",
        BodyPart::Back => "lumbar lumbar thoracic thoracic neck head",
        _ => "lumbar lumbar lumbar lumbar thoracic thoracic thoracic thoracic back neck head head",
    }
}
