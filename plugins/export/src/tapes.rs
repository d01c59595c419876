//! Which tape measures a joint: what the writers go by to tell the columns or points of
//! a tape the suit does not have.

use shapewrap::skeleton::{Digit, Joint, Side};
use shapewrap::BodyPart;

/// The tape (or glove) that measures a joint's bone, `None` for the hips, which no tape
/// measures. An end joint (a tip, the top of the head) carries its parent's bone. The
/// writers use it to tell the columns or points of a tape that is not there.
pub fn tape_of(joint: Joint) -> Option<BodyPart> {
    let joint = if joint.is_end() {
        joint.parent()?
    } else {
        joint
    };
    match joint {
        Joint::Hips => return None,
        Joint::Spine | Joint::Thoracic => return Some(BodyPart::Back),
        Joint::Neck | Joint::Head => return Some(BodyPart::Head),
        _ => {}
    }
    for (side, arm, leg, hand) in [
        (
            Side::Left,
            BodyPart::LeftArm,
            BodyPart::LeftLeg,
            BodyPart::LeftHand,
        ),
        (
            Side::Right,
            BodyPart::RightArm,
            BodyPart::RightLeg,
            BodyPart::RightHand,
        ),
    ] {
        if Joint::arm(side).contains(&joint) {
            return Some(arm);
        }
        if Joint::leg(side).contains(&joint) {
            return Some(leg);
        }
        if Digit::ALL
            .iter()
            .any(|d| Joint::digit(side, *d).contains(&joint))
        {
            return Some(hand);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use shapewrap::body::TapeLayout;
    use shapewrap::Subject;

    #[test]
    fn every_joint_but_the_hips_belongs_to_the_tape_that_measures_it() {
        let subject = Subject::default();
        let mut measured = vec![None; Joint::ALL.len()];
        for part in BodyPart::ALL {
            for joint in TapeLayout::standard(part, &subject, 5).measured_joints() {
                measured[joint.index()] = Some(part);
            }
        }
        for joint in Joint::ALL {
            let want = if joint.is_end() {
                measured[joint.parent().unwrap().index()]
            } else {
                measured[joint.index()]
            };
            assert_eq!(tape_of(*joint), want, "{joint}");
            assert_eq!(want.is_none(), *joint == Joint::Hips, "{joint}");
        }
    }
}
