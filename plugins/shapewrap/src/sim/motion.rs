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
}

impl Motion {
    pub const ALL: [Motion; 7] = [
        Motion::Flat,
        Motion::Homing,
        Motion::Idle,
        Motion::ArmWave,
        Motion::Walk,
        Motion::Squat,
        Motion::Reach,
    ];

    /// The motions a performer makes (all but lying flat).
    pub const LIBRARY: [Motion; 6] = [
        Motion::Homing,
        Motion::Idle,
        Motion::ArmWave,
        Motion::Walk,
        Motion::Squat,
        Motion::Reach,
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
