//! Joint inspection: the joint a user clicked, its position and orientation in Global
//! Position and Orientation units (mm; roll, pitch, yaw in degrees, as the GPO file
//! writes them), and the last seconds of both for a plot. Part of the capture, not of
//! the window: [`InspectPlugin`] records the joint from every solved pose, at the
//! suit's rate, on the capture's thread; the studio copies the samples over and its
//! console draws them.

use bevy::prelude::*;
use shapewrap::conventions::roll_pitch_yaw;
use shapewrap::{BodyPose, Joint, SuitSystems};
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// One sample of the inspected joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointSample {
    /// Seconds since inspection of this joint began.
    pub time_s: f32,
    /// X forward at homing, Y up, Z right; mm.
    pub position: [f32; 3],
    /// Roll, pitch, yaw; degrees.
    pub angles: [f32; 3],
}

/// The inspected joint and its recent history.
#[derive(Resource, Debug)]
pub struct JointInspector {
    joint: Option<Joint>,
    history: VecDeque<JointSample>,
    /// How much history is kept.
    pub span: Duration,
    started: Option<Instant>,
    last_sequence: u64,
}

impl Default for JointInspector {
    fn default() -> Self {
        JointInspector {
            joint: None,
            history: VecDeque::new(),
            span: Duration::from_secs(10),
            started: None,
            last_sequence: 0,
        }
    }
}

impl JointInspector {
    /// Inspects `joint` (what a click on its pick proxy does); the history starts anew.
    pub fn select(&mut self, joint: Option<Joint>) {
        if self.joint != joint {
            self.joint = joint;
            self.history.clear();
            self.started = None;
        }
    }

    pub fn joint(&self) -> Option<Joint> {
        self.joint
    }

    /// The latest sample.
    pub fn current(&self) -> Option<&JointSample> {
        self.history.back()
    }

    /// The samples of the last `span`, oldest first.
    pub fn history(&self) -> impl Iterator<Item = &JointSample> {
        self.history.iter()
    }

    /// Adds the inspected joint's sample of `pose`, taken at `now`.
    pub fn record(&mut self, pose: &BodyPose, now: Instant) {
        let Some(joint) = self.joint else {
            return;
        };
        let started = *self.started.get_or_insert(now);
        self.push(JointSample {
            time_s: now.duration_since(started).as_secs_f32(),
            position: pose.position(joint).to_array(),
            angles: roll_pitch_yaw(pose.rotation(joint)),
        });
    }

    /// Adds a sample taken elsewhere (the studio window shows what the capture recorded
    /// at the suit's rate); samples older than `span` before it go.
    pub fn push(&mut self, sample: JointSample) {
        let oldest = sample.time_s - self.span.as_secs_f32();
        self.history.push_back(sample);
        while self.history.front().is_some_and(|s| s.time_s < oldest) {
            self.history.pop_front();
        }
    }

    /// The samples recorded after `time_s`, oldest first.
    pub fn since(&self, time_s: f32) -> impl Iterator<Item = &JointSample> {
        // the history is in time order: no need to look at what came before
        let start = self.history.partition_point(|s| s.time_s <= time_s);
        self.history.range(start..)
    }
}

/// Keeps the [`JointInspector`] up to date with every solved pose.
pub struct InspectPlugin;

impl Plugin for InspectPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<JointInspector>()
            .add_systems(PreUpdate, follow_pose.after(SuitSystems::Solve));
    }
}

fn follow_pose(pose: Res<BodyPose>, mut inspector: ResMut<JointInspector>) {
    if pose.sequence != inspector.last_sequence {
        inspector.last_sequence = pose.sequence;
        inspector.record(&pose, Instant::now());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shapewrap::sim::{Motion, SimPerformer};
    use shapewrap::Subject;

    #[test]
    fn the_inspected_joint_in_gpo_units_and_its_recent_history() {
        let performer = SimPerformer::new(Subject::default(), 1);
        let mut inspector = JointInspector {
            span: Duration::from_secs(1),
            ..JointInspector::default()
        };
        let start = Instant::now();
        let pose = performer.truth(Motion::Walk, 0.0);
        inspector.record(&pose, start);
        assert!(inspector.current().is_none(), "nothing is inspected yet");
        inspector.select(Some(Joint::LeftElbow));
        for k in 0..300 {
            let pose = performer.truth(Motion::Walk, k as f32 / 100.0);
            inspector.record(&pose, start + Duration::from_millis(10 * k));
        }
        let last = performer.truth(Motion::Walk, 2.99);
        let current = inspector.current().unwrap();
        assert_eq!(current.position, last.position(Joint::LeftElbow).to_array());
        assert_eq!(
            current.angles,
            roll_pitch_yaw(last.rotation(Joint::LeftElbow))
        );
        // a second of it, oldest first
        let history: Vec<_> = inspector.history().collect();
        assert_eq!(history.len(), 101);
        assert!(history.windows(2).all(|w| w[0].time_s < w[1].time_s));
        assert!((history[0].time_s - 1.99).abs() < 1e-3);
        // what came after a time, for a copy elsewhere; the copy keeps the same span
        let newer: Vec<JointSample> = inspector.since(2.9).copied().collect();
        assert_eq!(newer.len(), 9);
        let mut copy = JointInspector {
            span: Duration::from_secs(1),
            ..JointInspector::default()
        };
        copy.select(Some(Joint::LeftElbow));
        inspector.history().for_each(|s| copy.push(*s));
        assert_eq!(copy.history().count(), 101);
        assert_eq!(copy.current(), inspector.current());
        // another joint: the history starts again
        inspector.select(Some(Joint::Head));
        assert!(inspector.current().is_none());
    }
}
