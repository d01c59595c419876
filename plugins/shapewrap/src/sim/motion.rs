//! The simulator's motion library: the true skeleton as a function of time.
//!
//! A motion gives each bone a local rotation `Δ` in its own frame (X along the bone,
//! Z its hinge), on top of the homing pose: `R_j = R_parent · (H_parent⁻¹ · H_j) · Δ_j`.
//! The hips never turn: the suit measures the body relative to them.

use crate::skeleton::{Digit, Joint, Side, JOINT_COUNT};
use glam::{EulerRot, Quat};
use std::f32::consts::{FRAC_PI_2, PI, TAU};
use std::fmt;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Motion {
    /// The tapes lie flat and straight on a table (for flat-offset capture).
    Flat,
    /// The homing pose, held.
    Homing,
    /// Standing, arms at the sides, breathing.
    Idle,
    /// The right arm raised and waving.
    ArmWave,
    /// Walking on the spot.
    Walk,
    /// Squatting down and up.
    Squat,
    /// Reaching forward and up with the right arm, fingers curling and opening.
    Reach,
    /// Both hands curling into fists and opening, arms at the sides.
    FingerCurl,
    /// Elbows bending as far as they go, and each heel in turn drawn up behind.
    DeepFlexion,
    /// Both arms swung forward and up over the head, and down.
    ArmsOverhead,
    /// The torso twisting left and right over the hips, arms following.
    TorsoTwist,
    /// Bending forward to touch the floor, knees a little bent, and up.
    TouchFloor,
    /// The forearms rolling palm down to palm up (pronation), elbows bent.
    WristRoll,
}

impl Motion {
    pub const ALL: [Motion; 13] = [
        Motion::Flat,
        Motion::Homing,
        Motion::Idle,
        Motion::ArmWave,
        Motion::Walk,
        Motion::Squat,
        Motion::Reach,
        Motion::FingerCurl,
        Motion::DeepFlexion,
        Motion::ArmsOverhead,
        Motion::TorsoTwist,
        Motion::TouchFloor,
        Motion::WristRoll,
    ];

    /// The motions a performer makes (all but lying flat).
    pub const LIBRARY: [Motion; 12] = [
        Motion::Homing,
        Motion::Idle,
        Motion::ArmWave,
        Motion::Walk,
        Motion::Squat,
        Motion::Reach,
        Motion::FingerCurl,
        Motion::DeepFlexion,
        Motion::ArmsOverhead,
        Motion::TorsoTwist,
        Motion::TouchFloor,
        Motion::WristRoll,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Motion::Flat => "flat",
            Motion::Homing => "homing",
            Motion::Idle => "idle",
            Motion::ArmWave => "arm-wave",
            Motion::Walk => "walk",
            Motion::Squat => "squat",
            Motion::Reach => "reach",
            Motion::FingerCurl => "finger-curl",
            Motion::DeepFlexion => "deep-flexion",
            Motion::ArmsOverhead => "arms-overhead",
            Motion::TorsoTwist => "torso-twist",
            Motion::TouchFloor => "touch-floor",
            Motion::WristRoll => "wrist-roll",
        }
    }

    pub fn from_name(name: &str) -> Option<Motion> {
        Motion::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Each bone's local rotation at time `t` (seconds).
    pub fn local_rotations(self, t: f32) -> [Quat; JOINT_COUNT] {
        let mut pose = Pose([Quat::IDENTITY; JOINT_COUNT]);
        match self {
            Motion::Flat | Motion::Homing => {}
            Motion::Idle => idle(&mut pose, t),
            Motion::ArmWave => arm_wave(&mut pose, t),
            Motion::Walk => walk(&mut pose, t),
            Motion::Squat => squat(&mut pose, t),
            Motion::Reach => reach(&mut pose, t),
            Motion::FingerCurl => finger_curl(&mut pose, t),
            Motion::DeepFlexion => deep_flexion(&mut pose, t),
            Motion::ArmsOverhead => arms_overhead(&mut pose, t),
            Motion::TorsoTwist => torso_twist(&mut pose, t),
            Motion::TouchFloor => touch_floor(&mut pose, t),
            Motion::WristRoll => wrist_roll(&mut pose, t),
        }
        pose.0
    }
}

impl fmt::Display for Motion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

struct Pose([Quat; JOINT_COUNT]);

impl Pose {
    fn set(&mut self, joint: Joint, q: Quat) {
        self.0[joint.index()] = q;
    }
}

/// +1 on the left, -1 on the right: the bone frames of the two sides are mirrored.
fn sign(side: Side) -> f32 {
    if side == Side::Left {
        1.0
    } else {
        -1.0
    }
}

/// Turn about the bone's hinge (Z), then swing (Y), then twist along it (X).
fn local(hinge: f32, swing: f32, twist: f32) -> Quat {
    Quat::from_euler(EulerRot::ZYX, hinge, swing, twist)
}

/// The upper arm hanging at the side, swung forward by `forward` radians.
fn arm_down(side: Side, forward: f32) -> Quat {
    let s = sign(side);
    Quat::from_rotation_y(s * (forward - FRAC_PI_2)) * Quat::from_rotation_x(s * FRAC_PI_2)
}

/// Every digit of a hand curled by `curl` (0 open, 1 a loose fist).
fn curl_hand(pose: &mut Pose, side: Side, curl: f32) {
    for digit in Digit::ALL {
        let joints = Joint::digit(side, digit);
        let flex = if digit == Digit::Thumb {
            [0.3, 0.5, 0.7]
        } else {
            [1.2, 1.5, 0.9]
        };
        for b in 0..3 {
            pose.set(joints[b], Quat::from_rotation_z(curl * flex[b]));
        }
    }
}

fn idle(pose: &mut Pose, t: f32) {
    let breath = (TAU * 0.25 * t).sin();
    pose.set(Joint::Spine, local(0.02 * breath, 0.0, 0.0));
    pose.set(Joint::Thoracic, local(0.03 * breath, 0.0, 0.0));
    pose.set(
        Joint::Neck,
        local(-0.03 * breath, 0.0, 0.04 * (0.3 * t).sin()),
    );
    pose.set(Joint::Head, local(0.05, 0.05 * (0.2 * t).sin(), 0.0));
    for side in [Side::Left, Side::Right] {
        let s = sign(side);
        let [collar, shoulder, elbow, wrist, _, _] = Joint::arm(side);
        pose.set(collar, local(0.0, 0.02 * s * breath, 0.0));
        pose.set(shoulder, arm_down(side, 0.05));
        pose.set(elbow, local(0.2 * s, 0.0, 0.0));
        pose.set(wrist, local(0.05 * s, 0.0, 0.0));
        curl_hand(pose, side, 0.2 + 0.05 * breath);
    }
}

fn arm_wave(pose: &mut Pose, t: f32) {
    idle(pose, t);
    let wave = (TAU * 1.2 * t).sin();
    pose.set(Joint::RightCollar, local(0.0, -0.15, 0.0));
    // the right arm raised sideways and a little forward, hand up, waving at the elbow
    pose.set(Joint::RightShoulder, local(-1.3, -0.4, -0.6));
    pose.set(Joint::RightElbow, local(-1.3 - 0.35 * wave, 0.0, 0.2));
    pose.set(Joint::RightWrist, local(0.25 * wave, 0.1, 0.0));
    curl_hand(pose, Side::Right, 0.05);
    pose.set(Joint::Thoracic, local(0.0, 0.08, 0.05 * wave));
}

fn walk(pose: &mut Pose, t: f32) {
    let phase = TAU * t / 1.1;
    for side in [Side::Left, Side::Right] {
        let s = sign(side);
        let p = if side == Side::Left {
            phase
        } else {
            phase + PI
        };
        let [hip, knee, ankle, foot_knuckle, _] = Joint::leg(side);
        let thigh = 0.4 * p.sin();
        let lift = (p + 1.2).sin().max(0.0);
        let shin = -0.1 - 0.9 * lift;
        pose.set(hip, local(thigh, 0.03 * s, 0.05 * s * p.sin()));
        pose.set(knee, local(shin, 0.0, 0.0));
        // the foot stays level (a leg's hinges share one axis), toes off a little
        let toe_off = 0.2 * (p - 0.5).sin().max(0.0);
        pose.set(ankle, local(-(thigh + shin) - toe_off, 0.0, 0.0));
        pose.set(foot_knuckle, local(toe_off, 0.0, 0.0));
        let [collar, shoulder, elbow, _, _, _] = Joint::arm(side);
        pose.set(collar, local(0.0, 0.03 * s * p.cos(), 0.0));
        pose.set(shoulder, arm_down(side, -0.35 * p.sin()));
        pose.set(elbow, local(s * (0.3 + 0.15 * p.sin()), 0.0, 0.0));
        curl_hand(pose, side, 0.25);
    }
    pose.set(Joint::Spine, local(0.03, 0.0, 0.08 * phase.sin()));
    pose.set(Joint::Thoracic, local(0.02, 0.0, -0.06 * phase.sin()));
    pose.set(Joint::Neck, local(0.0, 0.0, -0.03 * phase.sin()));
}

fn squat(pose: &mut Pose, t: f32) {
    let depth = (1.0 - (TAU * t / 3.0).cos()) / 2.0;
    for side in [Side::Left, Side::Right] {
        let s = sign(side);
        let [hip, knee, ankle, _, _] = Joint::leg(side);
        pose.set(hip, local(1.4 * depth, 0.1 * s * depth, 0.15 * s * depth));
        pose.set(knee, local(-2.2 * depth, 0.0, 0.0));
        pose.set(ankle, local(0.8 * depth, 0.0, 0.0));
        let [_, shoulder, elbow, _, _, _] = Joint::arm(side);
        pose.set(shoulder, local(0.0, 0.2 * s * depth, 0.0));
        pose.set(elbow, local(0.3 * s * depth, 0.0, 0.0));
        curl_hand(pose, side, 0.1);
    }
    pose.set(Joint::Spine, local(-0.5 * depth, 0.0, 0.0));
    pose.set(Joint::Thoracic, local(-0.2 * depth, 0.0, 0.0));
    pose.set(Joint::Neck, local(0.5 * depth, 0.0, 0.0));
}

fn reach(pose: &mut Pose, t: f32) {
    idle(pose, t);
    let reach = (1.0 - (TAU * t / 2.5).cos()) / 2.0;
    pose.set(Joint::Spine, local(-0.2 * reach, 0.0, 0.1 * reach));
    pose.set(Joint::RightCollar, local(0.0, 0.0, 0.1 * reach));
    pose.set(Joint::RightShoulder, local(0.0, -0.9 * reach, 0.5 * reach));
    pose.set(Joint::RightElbow, local(-0.6 * (1.0 - reach), 0.0, 0.0));
    pose.set(Joint::RightWrist, local(0.2 * reach, 0.0, -0.4 * reach));
    curl_hand(pose, Side::Right, reach);
    curl_hand(pose, Side::Left, 1.0 - reach);
}

/// 0 → 1 → 0 over `period` seconds, smoothly.
fn cycle(t: f32, period: f32) -> f32 {
    (1.0 - (TAU * t / period).cos()) / 2.0
}

fn finger_curl(pose: &mut Pose, t: f32) {
    idle(pose, t);
    let curl = cycle(t, 2.0);
    curl_hand(pose, Side::Left, curl);
    curl_hand(pose, Side::Right, 1.0 - curl);
}

fn deep_flexion(pose: &mut Pose, t: f32) {
    idle(pose, t);
    let bend = cycle(t, 2.4);
    for side in [Side::Left, Side::Right] {
        let s = sign(side);
        let [_, shoulder, elbow, wrist, _, _] = Joint::arm(side);
        pose.set(shoulder, arm_down(side, 0.6));
        pose.set(elbow, local(2.5 * s * bend, 0.0, 0.0));
        pose.set(wrist, local(0.4 * s * bend, 0.0, 0.0));
        // each heel in turn drawn up behind, the other leg standing
        let lifted = if side == Side::Left {
            cycle(t, 4.8).powi(2)
        } else {
            cycle(t + 2.4, 4.8).powi(2)
        };
        let [hip, knee, ankle, _, _] = Joint::leg(side);
        pose.set(hip, local(0.3 * lifted, 0.0, 0.0));
        pose.set(knee, local(-2.4 * lifted, 0.0, 0.0));
        pose.set(ankle, local(0.5 * lifted, 0.0, 0.0));
    }
}

fn arms_overhead(pose: &mut Pose, t: f32) {
    idle(pose, t);
    let raise = cycle(t, 3.0);
    for side in [Side::Left, Side::Right] {
        let s = sign(side);
        let [collar, shoulder, elbow, wrist, _, _] = Joint::arm(side);
        pose.set(collar, local(0.0, -0.2 * s * raise, 0.0));
        // forward and up: straight down to just past straight up
        pose.set(shoulder, arm_down(side, 3.0 * raise));
        pose.set(elbow, local(0.1 * s, 0.0, 0.0));
        pose.set(wrist, local(0.0, 0.0, 0.6 * s * raise));
    }
    pose.set(Joint::Thoracic, local(0.15 * raise, 0.0, 0.0));
    pose.set(Joint::Neck, local(0.2 * raise, 0.0, 0.0));
}

fn torso_twist(pose: &mut Pose, t: f32) {
    idle(pose, t);
    let twist = (TAU * t / 2.8).sin();
    pose.set(Joint::Spine, local(0.0, 0.0, 0.35 * twist));
    pose.set(Joint::Thoracic, local(0.05, 0.0, 0.45 * twist));
    pose.set(Joint::Neck, local(0.0, 0.0, -0.3 * twist));
    for side in [Side::Left, Side::Right] {
        let s = sign(side);
        let [_, shoulder, elbow, _, _, _] = Joint::arm(side);
        pose.set(shoulder, arm_down(side, 0.4 * s * twist));
        pose.set(elbow, local(0.6 * s, 0.0, 0.0));
    }
}

fn touch_floor(pose: &mut Pose, t: f32) {
    idle(pose, t);
    let down = cycle(t, 4.0);
    // the hips do not turn in this model (the suit measures from them): the whole bend
    // is the spine's
    pose.set(Joint::Spine, local(-1.1 * down, 0.0, 0.0));
    pose.set(Joint::Thoracic, local(-0.8 * down, 0.0, 0.0));
    pose.set(Joint::Neck, local(0.5 * down, 0.0, 0.0));
    pose.set(Joint::Head, local(0.3 * down, 0.0, 0.0));
    for side in [Side::Left, Side::Right] {
        let s = sign(side);
        let [_, shoulder, elbow, wrist, _, _] = Joint::arm(side);
        // the arms hang toward the floor as the back comes over
        pose.set(shoulder, arm_down(side, 1.9 * down));
        pose.set(elbow, local(0.1 * s, 0.0, 0.0));
        pose.set(wrist, local(-0.3 * s * down, 0.0, 0.0));
        let [hip, knee, ankle, _, _] = Joint::leg(side);
        pose.set(hip, local(0.3 * down, 0.0, 0.0));
        pose.set(knee, local(-0.6 * down, 0.0, 0.0));
        pose.set(ankle, local(0.3 * down, 0.0, 0.0));
    }
}

fn wrist_roll(pose: &mut Pose, t: f32) {
    idle(pose, t);
    let roll = (TAU * t / 1.6).sin();
    for side in [Side::Left, Side::Right] {
        let s = sign(side);
        let [_, shoulder, elbow, wrist, _, _] = Joint::arm(side);
        pose.set(shoulder, arm_down(side, 0.3));
        // the forearm turns about its own length: palm down to palm up
        pose.set(elbow, local(1.3 * s, 0.0, 1.4 * s * roll));
        pose.set(wrist, local(0.2 * s * roll, 0.0, 0.0));
    }
}

/// World bone orientations from local rotations on top of the homing pose.
pub fn world_rotations(
    homing: &[Quat; JOINT_COUNT],
    local: &[Quat; JOINT_COUNT],
) -> [Quat; JOINT_COUNT] {
    let mut world = [Quat::IDENTITY; JOINT_COUNT];
    world[Joint::Hips.index()] = homing[Joint::Hips.index()];
    for joint in &Joint::ALL[1..] {
        let j = joint.index();
        let p = joint
            .parent()
            .expect("only the hips have no parent")
            .index();
        world[j] = if joint.is_end() {
            world[p]
        } else {
            (world[p] * (homing[p].inverse() * homing[j]) * local[j]).normalize()
        };
    }
    world
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::SimPerformer;
    use crate::subject::Subject;

    /// Each stressing motion does what its name says, at its peak.
    #[test]
    fn the_stressing_motions_reach_their_extremes() {
        let performer = SimPerformer::new(Subject::default(), 1);
        let at = |motion, t, joint| performer.truth(motion, t).position(joint);
        // arms overhead: the wrists above the top of the head
        let top = at(Motion::ArmsOverhead, 1.5, Joint::HeadTop).y;
        assert!(at(Motion::ArmsOverhead, 1.5, Joint::LeftWrist).y > top);
        assert!(at(Motion::ArmsOverhead, 1.5, Joint::RightWrist).y > top);
        // touching the floor: the finger tips within a hand of it, the hips still up
        let tip = at(Motion::TouchFloor, 2.0, Joint::RightFingerTip).y;
        assert!(tip < 250.0, "{tip} mm");
        // deep flexion: the elbows bent to 140° and more, a heel drawn up behind
        let elbow = |t| {
            let pose = performer.truth(Motion::DeepFlexion, t);
            let upper = pose.position(Joint::LeftElbow) - pose.position(Joint::LeftShoulder);
            let fore = pose.position(Joint::LeftWrist) - pose.position(Joint::LeftElbow);
            upper.angle_between(fore).to_degrees()
        };
        assert!(elbow(1.2) > 140.0, "{}°", elbow(1.2));
        let pose = performer.truth(Motion::DeepFlexion, 2.4);
        let (left, right) = (
            pose.position(Joint::LeftAnkle).y,
            pose.position(Joint::RightAnkle).y,
        );
        assert!((left - right).abs() > 300.0, "{left} {right}");
        // the torso twist turns the shoulders about the spine, ±20° and more
        let shoulders = |t| {
            let pose = performer.truth(Motion::TorsoTwist, t);
            let d = pose.position(Joint::RightShoulder) - pose.position(Joint::LeftShoulder);
            d.x.atan2(d.z).to_degrees()
        };
        assert!(shoulders(0.7) - shoulders(2.1) > 40.0);
        // the wrist roll turns the hand about the forearm: palm down to palm up
        let hand = |t| {
            performer
                .truth(Motion::WristRoll, t)
                .rotation(Joint::LeftWrist)
        };
        let turned = hand(0.4).angle_between(hand(1.2)).to_degrees();
        assert!(turned > 120.0, "{turned}°");
        // the fingers curl into fists
        let curl = |t| {
            let pose = performer.truth(Motion::FingerCurl, t);
            (pose.position(Joint::LeftIndexTip) - pose.position(Joint::LeftWrist)).length()
        };
        assert!(curl(1.0) < curl(0.0) - 40.0);
    }
}
