//! A tape's layout from its vendor files: its regions, their lengths and its sub-steps
//! from the `.mst`, and where its bones lie along it from the link file it names or,
//! with none, from the subject's lengths by the vendor's rules (`docs/VENDOR.md`
//! §7.1–7.6).
//!
//! The vendor's body parts read fixed bones of the link file (the arm's upper arm is
//! bones 2–4, its forearm bone 5, …), so a link file must have the bones the vendor's
//! tape of that type has; here they are grouped into the segments the body model
//! solves, one per bone of the skeleton:
//!
//! | tape | bones (after the lead) | segments |
//! |---|---|---|
//! | arm | back, back, upper arm ×3, forearm, hand ×2, finger | collar, shoulder, elbow, wrist, knuckle |
//! | leg | thigh ×4, above the knee, shin, foot, toe | hip, knee, ankle, foot knuckle |
//! | back | lumbar ×2, thoracic ×2, neck, head | spine, thoracic, then the neck over which it runs |
//! | head | lumbar ×4, thoracic ×4, back, neck, head ×2 | the spine over which it runs, neck, head |
//!
//! A chain starts at its first bone's start (the lead before it measures nothing: the
//! clamp holds the tape there). A head tape whose spine bones have no tape starts at the
//! neck, clamped at the base of the neck; one that runs up the spine is clamped at the
//! small of the back. Left as the vendor's software has them, and not used: the link
//! file's anatomical lengths (the skeleton's come from the subject), its fixed bend and
//! twist offsets (homing's per-bone mounts take their place) and the `.mst` base pose
//! (the clamp places the tape on the body).

use super::layout::{clamp, ChainLayout, Segment, TapeLayout, GLOVE_REGIONS};
use super::model::BodyModel;
use crate::calibration::TapeCalibration;
use crate::skeleton::{BodyPart, Joint, Side};
use crate::subject::Subject;
use crate::vendor::link_file::{BoneLayout, LayoutError, LinkFile, TapeSpan};
use crate::vendor::subject_file::placement::layout_for;
use crate::vendor::subject_file::LinkLengths;
use crate::vendor::tape_settings::TapeSettings;
use std::path::PathBuf;

/// Why a tape's files give no layout the body can use.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error("the {part} tape's bones cannot be placed from its link file {}: {source}", path.display())]
    LinkFile {
        part: BodyPart,
        path: PathBuf,
        source: LayoutError,
    },
    #[error(
        "the {part} tape has no link file, and its bones cannot be placed from the subject's \
         lengths by the vendor's rules: {source}"
    )]
    SubjectRules { part: BodyPart, source: LayoutError },
    #[error(
        "the {part} tape's {placed_by} places {found} bones; the vendor's {part} tape has \
         {expected} ({names}); a .mst without its linfile line has its bones placed from \
         the subject's lengths by the vendor's rules"
    )]
    BoneCount {
        part: BodyPart,
        /// "link file PATH", or the vendor's rules.
        placed_by: String,
        found: usize,
        expected: usize,
        names: &'static str,
    },
    #[error("the {part} tape's bones give the {joint}'s bone no tape")]
    EmptyBone { part: BodyPart, joint: Joint },
    #[error(
        "the {part} glove has {regions} regions; a glove's layout needs {GLOVE_REGIONS} (three per \
         digit)"
    )]
    GloveTooShort { part: BodyPart, regions: usize },
}

/// The layout of the `part` tape described by `settings`, its bones placed by `link`
/// (the link file the settings name, read) or, without one, by the vendor's rules from
/// `subject`'s lengths; in the settings' `interp interval` sub-steps, or `interval`'s.
pub fn fit_tape(
    part: BodyPart,
    settings: &TapeSettings,
    link: Option<&LinkFile>,
    subject: &Subject,
    interval: Option<u32>,
) -> Result<TapeLayout, FitError> {
    let interval = interval.unwrap_or(settings.interp_interval as u32).max(1);
    let lengths: Vec<f32> = settings.region_lengths.iter().map(|l| *l as f32).collect();
    if part.is_hand() {
        if lengths.len() < GLOVE_REGIONS {
            return Err(FitError::GloveTooShort {
                part,
                regions: lengths.len(),
            });
        }
        return Ok(TapeLayout::glove(part, subject, interval, lengths));
    }
    let span = TapeSpan {
        interp_interval: interval as usize,
        ..TapeSpan::of(settings)
    };
    let (bones, placed_by) = match link {
        Some(link) => (
            link.place(&span).map_err(|source| FitError::LinkFile {
                part,
                path: link.path.clone(),
                source,
            })?,
            format!("link file {}", link.path.display()),
        ),
        None => (
            layout_for(part, &link_lengths(subject), &span)
                .expect("every body part but the gloves has its rules")
                .and_then(|layout| layout.place(&span))
                .map_err(|source| FitError::SubjectRules { part, source })?,
            "placement by the vendor's rules".to_owned(),
        ),
    };
    let (expected, names) = vendor_bones(part);
    if bones.bones.len() != expected {
        return Err(FitError::BoneCount {
            part,
            placed_by,
            found: bones.bones.len(),
            expected,
            names,
        });
    }
    from_bones(part, &bones, subject, interval, lengths)
}

/// [`fit_tape`] on a tape's files as loaded: its settings and the link file they name.
pub fn fit_calibration(
    part: BodyPart,
    calibration: &TapeCalibration,
    subject: &Subject,
    interval: Option<u32>,
) -> Result<TapeLayout, FitError> {
    fit_tape(
        part,
        &calibration.settings.settings,
        calibration.link.as_ref(),
        subject,
        interval,
    )
}

impl BodyModel {
    /// Fits `part`'s layout from its tape's files ([`fit_calibration`], in the model's
    /// interval override if it has one), as a studio does when the tape is found.
    pub fn fit_files(
        &mut self,
        part: BodyPart,
        calibration: &TapeCalibration,
    ) -> Result<(), FitError> {
        let layout = fit_calibration(part, calibration, self.subject(), self.interval_override())?;
        self.fit(part, calibration.serial, layout);
        Ok(())
    }
}

/// The bones the vendor's tape of a type has, and their names.
fn vendor_bones(part: BodyPart) -> (usize, &'static str) {
    match part {
        BodyPart::LeftArm | BodyPart::RightArm => {
            (9, "back, back, upper arm ×3, forearm, hand ×2, finger")
        }
        BodyPart::LeftLeg | BodyPart::RightLeg => (8, "thigh ×4, above the knee, shin, foot, toe"),
        BodyPart::Back => (6, "lumbar ×2, thoracic ×2, neck, head"),
        BodyPart::Head => (12, "lumbar ×4, thoracic ×4, back, neck, head ×2"),
        BodyPart::LeftHand | BodyPart::RightHand => (0, "none: a glove has no link file"),
    }
}

/// The segments of a body part's tape from its placed bones (see the module doc).
fn from_bones(
    part: BodyPart,
    placed: &BoneLayout,
    subject: &Subject,
    interval: u32,
    region_lengths: Vec<f32>,
) -> Result<TapeLayout, FitError> {
    let bones = &placed.bones;
    let end = |b: usize| bones[b].end;
    let side = |left: bool| if left { Side::Left } else { Side::Right };
    let mut head_from_hips = false;
    let (start, segments): (usize, Vec<(Option<Joint>, usize)>) = match part {
        BodyPart::LeftArm | BodyPart::RightArm => {
            let [collar, shoulder, elbow, wrist, knuckle, _] =
                Joint::arm(side(part == BodyPart::LeftArm));
            (
                bones[0].start,
                vec![
                    (Some(collar), end(1)),
                    (Some(shoulder), end(4)),
                    (Some(elbow), end(5)),
                    (Some(wrist), end(7)),
                    (Some(knuckle), end(8)),
                ],
            )
        }
        BodyPart::LeftLeg | BodyPart::RightLeg => {
            let [hip, knee, ankle, foot_knuckle, _] = Joint::leg(side(part == BodyPart::LeftLeg));
            (
                bones[0].start,
                vec![
                    (Some(hip), end(4)),
                    (Some(knee), end(5)),
                    (Some(ankle), end(6)),
                    (Some(foot_knuckle), end(7)),
                ],
            )
        }
        BodyPart::Back => (
            bones[0].start,
            vec![
                (Some(Joint::Spine), end(1)),
                (Some(Joint::Thoracic), end(3)),
                (None, end(5)),
            ],
        ),
        _ => {
            head_from_hips = end(8) > bones[0].start;
            let neck_and_head = [(Some(Joint::Neck), end(9)), (Some(Joint::Head), end(11))];
            if head_from_hips {
                let mut segments = vec![(None, end(8))];
                segments.extend(neck_and_head);
                (bones[0].start, segments)
            } else {
                (bones[9].start, neck_and_head.to_vec())
            }
        }
    };
    let mut from = start;
    for &(joint, to) in &segments {
        if let Some(joint) = joint.filter(|_| to <= from) {
            return Err(FitError::EmptyBone { part, joint });
        }
        from = to;
    }
    let (parent, base_rotation, base_offset) = clamp(part, subject, head_from_hips);
    Ok(TapeLayout {
        part,
        interval,
        region_lengths,
        chains: vec![ChainLayout {
            parent,
            base_rotation,
            base_offset,
            start,
            segments: segments
                .into_iter()
                .filter(|(joint, to)| joint.is_some() || *to > start)
                .map(|(joint, end)| Segment { joint, end })
                .collect(),
        }],
    })
}

/// The vendor's subject lengths (`[linklengths]`) of a project subject, for the vendor's
/// rules: the back from the hips to the base of the neck, the foot from the ankle to the
/// toe tip; the arm tape on the back and the thigh factor as the subject gives them (a
/// ShapeRecorder subject's), or the back and 1.
pub fn link_lengths(subject: &Subject) -> LinkLengths {
    let mm = |v: f32| Some(f64::from(v));
    let back = subject.lumbar + subject.thoracic;
    LinkLengths {
        back: mm(back),
        arm_tape_on_back: mm(subject.arm_tape_on_back.unwrap_or(back)),
        hand: mm(subject.hand),
        finger: mm(subject.finger),
        backpack_height: None,
        clamp: None,
        upper_arm: mm(subject.upper_arm),
        forearm: mm(subject.forearm),
        shoulder_separation: mm(subject.shoulder_width),
        shin: mm(subject.shin),
        thigh: mm(subject.thigh),
        thigh_factor: Some(f64::from(subject.thigh_factor.unwrap_or(1.0))),
        foot: mm(subject.foot + subject.toe),
        leg_separation: mm(subject.hip_width),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vendor::container::Document;
    use crate::vendor::tape_settings::{tapetype_of, SettingsFile};
    use std::path::Path;

    /// The settings of a `part` tape of `regions` even regions of `region_mm`.
    fn settings(part: BodyPart, regions: usize, region_mm: f64) -> TapeSettings {
        let mut text = format!(
            "[settings]\ncalibration file t.cal\ncom port COM1\nserial number 5001\n\
             direct read 1\ninterp interval 5\nnum regions {regions}\nbend only 0\n\
             length (mm) {}\nnumber of sensors {}\nbaud rate 115200\nregion length",
            regions as f64 * region_mm,
            2 * regions
        );
        for _ in 0..regions {
            text += &format!(" {region_mm}");
        }
        if let Some(tapetype) = tapetype_of(part) {
            text += &format!("\ntapetype {tapetype}");
        }
        text.push('\n');
        SettingsFile::from_document(Path::new("suit/t.mst"), Document::parse(text.as_bytes()))
            .unwrap()
            .settings
    }

    fn link(lead: f64, bones: &[f64]) -> LinkFile {
        let mut items = vec![lead];
        items.extend(bones);
        items.resize(15, 0.0);
        let lengths: Vec<String> = items.iter().map(|v| format!("{v:.6}")).collect();
        let text = format!(
            "bonelabel_string null\r\ntape_bonelength_mm {}\r\norient_bonenum 2\r\n",
            lengths.join(" ")
        );
        LinkFile::from_document(Path::new("suit/t.lin"), Document::parse(text.as_bytes())).unwrap()
    }

    #[test]
    fn a_head_tape_placed_by_the_vendors_rules_runs_up_the_spine_from_the_hips() {
        // 24 regions of 40 mm: the back (510 mm) and 300 mm of head, rounded up to
        // whole regions, and a lead
        let subject = Subject::default();
        let layout = fit_tape(
            BodyPart::Head,
            &settings(BodyPart::Head, 24, 40.0),
            None,
            &subject,
            None,
        )
        .unwrap();
        let chain = &layout.chains[0];
        assert_eq!(
            chain.parent,
            Joint::Hips,
            "clamped at the small of the back"
        );
        let joints: Vec<Option<Joint>> = chain.segments.iter().map(|s| s.joint).collect();
        assert_eq!(joints, [None, Some(Joint::Neck), Some(Joint::Head)]);
        // the lead: 24 − 13 (back) − 8 (head) regions, measured by nothing
        assert_eq!(chain.start, 3 * 5);
        assert_eq!(chain.end(), 24 * 5);
        assert!(chain.segments[0].end > chain.start && chain.segments[1].end < chain.end());

        // a head tape whose link file gives the spine no tape starts at the neck
        let mut bones = vec![0.0; 9];
        bones.extend([100.0, 60.0, 60.0]);
        let short = fit_tape(
            BodyPart::Head,
            &settings(BodyPart::Head, 4, 55.0),
            Some(&link(0.0, &bones)),
            &subject,
            None,
        )
        .unwrap();
        assert_eq!(short.chains[0].parent, Joint::Thoracic);
        assert_eq!(short.chains[0].start, 0);
    }

    #[test]
    fn files_that_give_no_layout_are_refused_saying_why() {
        let subject = Subject::default();
        let arm = settings(BodyPart::LeftArm, 24, 60.0);
        // a bone of no tape where the skeleton needs one: the forearm
        let mut bones = [200.0, 50.0, 100.0, 50.0, 150.0, 0.0, 50.0, 50.0, 100.0];
        let error = fit_tape(
            BodyPart::LeftArm,
            &arm,
            Some(&link(60.0, &bones)),
            &subject,
            None,
        );
        assert_eq!(
            error,
            Err(FitError::EmptyBone {
                part: BodyPart::LeftArm,
                joint: Joint::LeftElbow
            })
        );
        // bones longer than the tape
        bones[5] = 2000.0;
        let error = fit_tape(
            BodyPart::LeftArm,
            &arm,
            Some(&link(0.0, &bones)),
            &subject,
            None,
        );
        assert!(
            matches!(
                &error,
                Err(FitError::LinkFile {
                    part: BodyPart::LeftArm,
                    source: LayoutError::BonesLongerThanTape { .. },
                    ..
                })
            ),
            "{error:?}"
        );
        // a tape too short for the vendor's rules from the subject
        let short = settings(BodyPart::LeftArm, 8, 40.0);
        let error = fit_tape(BodyPart::LeftArm, &short, None, &subject, None);
        assert!(
            matches!(
                &error,
                Err(FitError::SubjectRules {
                    part: BodyPart::LeftArm,
                    source: LayoutError::NotEnoughTape { .. }
                })
            ),
            "{error:?}"
        );
        // a glove of too few regions
        let glove = settings(BodyPart::LeftHand, 12, 30.0);
        assert_eq!(
            fit_tape(BodyPart::LeftHand, &glove, None, &subject, None),
            Err(FitError::GloveTooShort {
                part: BodyPart::LeftHand,
                regions: 12
            })
        );
        // the messages say what is wrong and where
        let fits = [200.0, 50.0, 100.0, 50.0, 150.0, 250.0, 50.0, 50.0];
        let message = fit_tape(
            BodyPart::LeftArm,
            &arm,
            Some(&link(0.0, &fits)),
            &subject,
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(
            message.contains("suit/t.lin") && message.contains("places 8 bones"),
            "{message}"
        );
    }

    #[test]
    fn an_interval_given_replaces_the_settings_and_moves_the_vertices() {
        let subject = Subject::default();
        let arm = settings(BodyPart::LeftArm, 24, 60.0);
        let bones = [200.0, 50.0, 100.0, 50.0, 150.0, 250.0, 50.0, 50.0, 100.0];
        let at5 = fit_tape(
            BodyPart::LeftArm,
            &arm,
            Some(&link(60.0, &bones)),
            &subject,
            None,
        )
        .unwrap();
        let at2 = fit_tape(
            BodyPart::LeftArm,
            &arm,
            Some(&link(60.0, &bones)),
            &subject,
            Some(2),
        )
        .unwrap();
        assert_eq!((at5.interval, at2.interval), (5, 2));
        // the clamp one region in: vertex 5 at interval 5, 2 at interval 2
        assert_eq!((at5.chains[0].start, at2.chains[0].start), (5, 2));
    }
}
