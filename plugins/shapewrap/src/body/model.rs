//! The body model of one performer: its tape layouts, homing (each tape's mounting
//! rotations) and the solve from region angles to a [`BodyPose`].
//!
//! Written for speed, as the kinematics under it: the solve runs a build of itself for
//! AVX2 where the processor has it (chosen at run time), keeps every buffer between
//! calls (a live solve allocates nothing) and renormalises with one Newton step. The
//! benchmark that justifies it is `cargo bench -p shapewrap --bench solve` (the
//! full-suit solve; figures in the README's "Benchmarks").

use super::joints::{forward_kinematics, joint_offsets};
use super::layout::{ChainPieces, TapeLayout};
use super::pose::{BodyPose, TapeAngles, TapeRuns};
use crate::calibration::RegionAngles;
use crate::kinematics::{solve_chains, ChainBase, ChainInput, ChainShape, RegionScratch};
use crate::skeleton::{BodyPart, Joint, JOINT_COUNT};
use crate::subject::Subject;
use bevy_ecs::resource::Resource;
use glam::{Quat, Vec3, Vec3A};
use std::sync::Arc;

/// The order tapes are solved in: a chain's parent bone is solved before it.
const SOLVE_ORDER: [BodyPart; 8] = [
    BodyPart::Back,
    BodyPart::Head,
    BodyPart::LeftArm,
    BodyPart::RightArm,
    BodyPart::LeftLeg,
    BodyPart::RightLeg,
    BodyPart::LeftHand,
    BodyPart::RightHand,
];

/// The body model of one performer: layouts, homing mounts and the solve.
#[derive(Resource, Clone, Debug)]
pub struct BodyModel {
    subject: Subject,
    /// Sub-steps per region of every tape, whatever its settings say.
    interval_override: Option<u32>,
    layouts: Vec<TapeLayout>,
    /// Each tape's chains cut into pieces, by [`BodyPart::index`].
    cuts: Vec<TapeCut>,
    /// The serial of the tape whose files gave each layout; `None`: the standard one.
    fitted: [Option<u16>; BodyPart::ALL.len()],
    /// [`TapeLayout::regions_used`] of each tape.
    regions_needed: [usize; BodyPart::ALL.len()],
    homing: [Quat; JOINT_COUNT],
    /// `C⁻¹` per measured joint: identity until homing.
    mounts_inv: [Quat; JOINT_COUNT],
    homed: bool,
    /// The calibration changed since homing was captured: the mounts were found from
    /// angles read with other flat offsets.
    homing_stale: bool,
    /// Each joint's offset in its parent's bone frame.
    offsets: [Vec3; JOINT_COUNT],
    scratch: Vec<ChainShape>,
    regions_scratch: RegionScratch,
}

/// The sub-steps per region of the default model (the plugin's, when none is inserted).
pub const DEFAULT_INTERVAL: u32 = 5;

impl Default for BodyModel {
    /// The default subject's model at [`DEFAULT_INTERVAL`].
    fn default() -> Self {
        BodyModel::new(Subject::default(), DEFAULT_INTERVAL)
    }
}

impl BodyPose {
    /// `model`'s homing pose, no tape present: what a pose shows before any is solved.
    pub fn homing(model: &BodyModel) -> Self {
        let mut pose = BodyPose {
            positions: [Vec3::ZERO; JOINT_COUNT],
            rotations: [Quat::IDENTITY; JOINT_COUNT],
            present: [false; BodyPart::ALL.len()],
            tapes: Default::default(),
            sequence: 0,
        };
        model.homing_pose(&mut pose);
        pose
    }
}

impl BodyModel {
    /// The model of `subject` on the standard layouts, solving each region in
    /// `interval` sub-steps until a tape's own files give its layout ([`Self::fit`]).
    pub fn new(subject: Subject, interval: u32) -> Self {
        let interval = interval.max(1);
        let layouts: Vec<TapeLayout> = BodyPart::ALL
            .iter()
            .map(|p| TapeLayout::standard(*p, &subject, interval))
            .collect();
        let mut homing = [Quat::IDENTITY; JOINT_COUNT];
        for joint in Joint::ALL {
            homing[joint.index()] = joint.homing_rotation();
        }
        // digits fan out by the subject's splay
        for layout in layouts.iter().filter(|l| l.part.is_hand()) {
            for chain in &layout.chains {
                let base = homing[chain.parent.index()] * chain.base_rotation;
                for joint in chain.segments.iter().filter_map(|s| s.joint) {
                    homing[joint.index()] = base;
                }
            }
        }
        for joint in Joint::ALL.iter().filter(|j| j.is_end()) {
            homing[joint.index()] = homing[joint.parent().unwrap().index()];
        }
        let offsets = joint_offsets(&subject);
        let regions_needed = std::array::from_fn(|i| layouts[i].regions_used());
        let cuts = layouts.iter().map(cut).collect();
        BodyModel {
            offsets,
            regions_needed,
            subject,
            interval_override: None,
            layouts,
            cuts,
            fitted: [None; BodyPart::ALL.len()],
            homing,
            mounts_inv: [Quat::IDENTITY; JOINT_COUNT],
            homed: false,
            homing_stale: false,
            scratch: Vec::new(),
            regions_scratch: RegionScratch::default(),
        }
    }

    pub fn subject(&self) -> &Subject {
        &self.subject
    }

    /// The sub-steps every tape is solved in, whatever its settings say (`--interval`);
    /// `None`: each tape's own `interp interval`.
    pub fn interval_override(&self) -> Option<u32> {
        self.interval_override
    }

    /// The model of `subject` solving every tape in `interval` sub-steps per region
    /// (`--interval`), or each in its own settings' (`None`; the standard layouts in
    /// [`DEFAULT_INTERVAL`]).
    pub fn for_subject(subject: Subject, interval: Option<u32>) -> Self {
        let mut model = BodyModel::new(subject, interval.unwrap_or(DEFAULT_INTERVAL));
        model.interval_override = interval.map(|i| i.max(1));
        model
    }

    pub fn layout(&self, part: BodyPart) -> &TapeLayout {
        &self.layouts[part.index()]
    }

    /// The serial number of the tape whose files gave `part`'s layout; `None` while it
    /// is the standard one.
    pub fn fitted(&self, part: BodyPart) -> Option<u16> {
        self.fitted[part.index()]
    }

    /// Takes `layout` (made from the files of tape `serial`, [`super::fit::fit_tape`])
    /// as `part`'s. Mounts found with another layout mean nothing on this one: that
    /// tape's are forgotten, and a homed model says homing is stale.
    pub fn fit(&mut self, part: BodyPart, serial: u16, layout: TapeLayout) {
        let i = part.index();
        for joint in self.layouts[i]
            .measured_joints()
            .chain(layout.measured_joints())
        {
            self.mounts_inv[joint.index()] = Quat::IDENTITY;
        }
        self.regions_needed[i] = layout.regions_used();
        self.cuts[i] = cut(&layout);
        self.layouts[i] = layout;
        self.fitted[i] = Some(serial);
        self.homing_stale = true;
    }

    /// The regions the `part` tape's layout reads: fewer angles than this and the tape
    /// is taken as absent.
    pub fn regions_needed(&self, part: BodyPart) -> usize {
        self.regions_needed[part.index()]
    }

    /// The tapes whose angles cover their layout; a shorter one (a calibration with too
    /// few regions, refused with a message where it was loaded) is left out rather than
    /// read past its end.
    fn usable<'a>(&self, angles: &TapeAngles<'a>) -> TapeAngles<'a> {
        std::array::from_fn(|i| angles[i].filter(|a| a.len() >= self.regions_needed[i]))
    }

    /// Bone orientations of the homing pose.
    pub fn homing_rotations(&self) -> &[Quat; JOINT_COUNT] {
        &self.homing
    }

    pub fn is_homed(&self) -> bool {
        self.homed
    }

    /// Homed, but with a calibration that has changed since: home again.
    pub fn homing_stale(&self) -> bool {
        self.homed && self.homing_stale
    }

    /// The flat offsets changed after homing: the pose is solved on with the old
    /// mounts, and says so, until homing is captured again.
    pub fn mark_homing_stale(&mut self) {
        self.homing_stale = true;
    }

    /// Mounting rotations `C` found by homing, per measured joint.
    pub fn mounts(&self) -> [Quat; JOINT_COUNT] {
        self.mounts_inv.map(|q| q.inverse())
    }

    /// Each joint's offset in its parent's bone frame (mm).
    pub fn offsets(&self) -> &[Vec3; JOINT_COUNT] {
        &self.offsets
    }

    /// Writes the homing pose (no tape input) into `pose`.
    pub fn homing_pose(&self, pose: &mut BodyPose) {
        pose.rotations = self.homing;
        pose.present = [false; BodyPart::ALL.len()];
        for shape in &mut pose.tapes {
            shape.bases.clear();
        }
        forward_kinematics(
            &self.subject,
            &self.offsets,
            &pose.rotations,
            &mut pose.positions,
        );
    }

    /// Captures homing: the performer holds the homing pose while `angles` are read.
    /// Every present tape's mounting rotations are found from it.
    pub fn capture_homing(&mut self, angles: &TapeAngles) {
        let angles = &self.usable(angles);
        for part in SOLVE_ORDER {
            let i = part.index();
            let Some(regions) = angles[i] else {
                continue;
            };
            let cut = &self.cuts[i];
            for (c, chain) in self.layouts[i].chains.iter().enumerate() {
                let base = self.homing[chain.parent.index()] * chain.base_rotation;
                let mut shape = ChainShape::default();
                let input = cut.input(
                    c,
                    ChainBase {
                        rotation: base,
                        position: Vec3A::ZERO,
                    },
                    regions,
                );
                solve_chains(
                    &[input],
                    std::slice::from_mut(&mut shape),
                    &mut RegionScratch::default(),
                );
                for (segment, &end) in chain.segments.iter().zip(&cut.segment_ends[c]) {
                    let Some(joint) = segment.joint else { continue };
                    let f = segment_frame(base, &shape, end).normalize();
                    self.mounts_inv[joint.index()] =
                        (f.inverse() * self.homing[joint.index()]).normalize();
                }
            }
        }
        self.homed = true;
        self.homing_stale = false;
    }

    /// Forgets homing: tapes are taken to lie exactly along their bones.
    pub fn clear_homing(&mut self) {
        self.mounts_inv = [Quat::IDENTITY; JOINT_COUNT];
        self.homed = false;
        self.homing_stale = false;
    }

    /// Solves one sample: bone orientations from the present tapes (the homing pose for
    /// the rest), then joint positions, then the tape shapes.
    pub fn solve(&mut self, angles: &TapeAngles, pose: &mut BodyPose) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor was just found to have AVX2.
            return unsafe { self.solve_avx2(angles, pose) };
        }
        self.solve_portable(angles, pose)
    }

    /// The same solve compiled for AVX2: wider SIMD for the per-region work.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn solve_avx2(&mut self, angles: &TapeAngles, pose: &mut BodyPose) {
        self.solve_portable(angles, pose)
    }

    /// The same solve built for the baseline instruction set alone (SSE2 on x86-64),
    /// whatever the processor has: public only for the benchmark that compares the two
    /// builds; use [`BodyModel::solve`].
    #[doc(hidden)]
    #[inline(always)]
    pub fn solve_portable(&mut self, angles: &TapeAngles, pose: &mut BodyPose) {
        let angles = &self.usable(angles);
        pose.rotations = self.homing;
        for part in BodyPart::ALL {
            let i = part.index();
            pose.present[i] = angles[i].is_some();
            let shape = &mut pose.tapes[i];
            shape.bases.clear();
            shape.angles.clear();
            if let Some(regions) = angles[i] {
                shape.angles.extend_from_slice(regions);
                if !Arc::ptr_eq(&shape.runs, &self.cuts[i].runs) {
                    shape.runs = self.cuts[i].runs.clone();
                }
            }
        }
        // chains clamped to the hips first, then those clamped to bones they measure
        self.solve_chains(&CLAMPED_TO_HIPS, 0, angles, pose);
        self.solve_chains(&CLAMPED_TO_MEASURED, CLAMPED_TO_HIPS.len(), angles, pose);
        for (end, parent) in END_JOINTS {
            pose.rotations[end.index()] = pose.rotations[parent.index()];
        }
        forward_kinematics(
            &self.subject,
            &self.offsets,
            &pose.rotations,
            &mut pose.positions,
        );
        for (layout, shape) in self.layouts.iter().zip(&mut pose.tapes) {
            // every chain of a tape is clamped to the same joint
            shape.origin = pose.positions[layout.chains[0].parent.index()];
        }
        pose.sequence += 1;
    }

    /// Solves every chain of these parts; their parents are already solved. Their shapes
    /// are worked out in the scratch from `slot` on: the same slots every time, so that
    /// every buffer keeps its size and nothing is allocated.
    #[inline(always)]
    fn solve_chains(
        &mut self,
        parts: &[BodyPart],
        slot: usize,
        angles: &TapeAngles,
        pose: &mut BodyPose,
    ) {
        let mut inputs = [EMPTY_CHAIN; MAX_CHAINS];
        let mut count = 0;
        for part in parts {
            let i = part.index();
            let Some(regions) = angles[i] else { continue };
            for (c, chain) in self.layouts[i].chains.iter().enumerate() {
                let parent = pose.rotations[chain.parent.index()];
                let base = ChainBase {
                    rotation: parent * chain.base_rotation,
                    position: Vec3A::from(parent * chain.base_offset),
                };
                inputs[count] = self.cuts[i].input(c, base, regions);
                count += 1;
            }
        }
        let inputs = &inputs[..count];
        if self.scratch.len() < slot + count {
            self.scratch.resize_with(slot + count, ChainShape::default);
        }
        let shapes = &mut self.scratch[slot..slot + count];
        solve_chains(inputs, shapes, &mut self.regions_scratch);
        let mut solved = shapes.iter_mut().zip(inputs);
        for part in parts {
            let i = part.index();
            if angles[i].is_none() {
                continue;
            }
            let ends = &self.cuts[i].segment_ends;
            for (chain, ends) in self.layouts[i].chains.iter().zip(ends) {
                let (shape, input) = solved.next().expect("one shape per chain");
                for (segment, &end) in chain.segments.iter().zip(ends) {
                    let Some(joint) = segment.joint else { continue };
                    let f = segment_frame(input.base.rotation, shape, end);
                    let j = joint.index();
                    pose.rotations[j] = unit(f * self.mounts_inv[j]);
                }
                pose.tapes[i].bases.push(input.base);
            }
        }
    }
}

/// The most chains one solve step handles: three tapes and two five-digit gloves.
const MAX_CHAINS: usize = 16;

const EMPTY_CHAIN: ChainInput = ChainInput {
    base: ChainBase {
        rotation: Quat::IDENTITY,
        position: Vec3A::ZERO,
    },
    angles: &[],
    lengths: &[],
    pieces: &[],
    interval: 1,
};

/// A tape's layout cut for the solve: its chains' pieces, shared with the poses' tape
/// shapes, and where each chain's segments end among them.
#[derive(Clone, Debug)]
struct TapeCut {
    runs: Arc<TapeRuns>,
    /// Per chain, per segment: how many pieces run up to its end.
    segment_ends: Vec<Vec<usize>>,
}

impl TapeCut {
    /// Chain `c` from `base` over the tape's region `angles`.
    #[inline(always)]
    fn input<'a>(
        &'a self,
        c: usize,
        base: ChainBase,
        angles: &'a [RegionAngles],
    ) -> ChainInput<'a> {
        ChainInput {
            base,
            angles,
            lengths: &self.runs.region_lengths,
            pieces: &self.runs.chains[c],
            interval: self.runs.interval,
        }
    }
}

/// Each chain of a layout cut into pieces.
fn cut(layout: &TapeLayout) -> TapeCut {
    let (chains, segment_ends) = layout
        .chains
        .iter()
        .map(|c| {
            let ChainPieces {
                pieces,
                segment_ends,
            } = c.pieces(layout.interval);
            (pieces, segment_ends)
        })
        .unzip();
    TapeCut {
        runs: Arc::new(TapeRuns {
            interval: layout.interval,
            region_lengths: layout.region_lengths.clone(),
            chains,
        }),
        segment_ends,
    }
}

/// The tape frame at the end of a segment that ends after `pieces` pieces of the chain
/// (none: at the clamp, `base`).
#[inline(always)]
fn segment_frame(base: Quat, shape: &ChainShape, pieces: usize) -> Quat {
    match pieces {
        0 => base,
        n => shape.piece_ends[n - 1],
    }
}

/// Back to unit length after a few products: one Newton step, no square root.
#[inline]
fn unit(q: Quat) -> Quat {
    q * (1.5 - 0.5 * q.length_squared())
}

/// Tapes whose chains are clamped to the hips.
const CLAMPED_TO_HIPS: [BodyPart; 5] = [
    BodyPart::Back,
    BodyPart::LeftArm,
    BodyPart::RightArm,
    BodyPart::LeftLeg,
    BodyPart::RightLeg,
];

/// Tapes clamped to bones other tapes measure: the head tape to the thoracic bone, the
/// gloves to the hands.
const CLAMPED_TO_MEASURED: [BodyPart; 3] =
    [BodyPart::Head, BodyPart::LeftHand, BodyPart::RightHand];

/// End joints and their parents.
const END_JOINTS: [(Joint, Joint); 15] = {
    use Joint::*;
    [
        (HeadTop, Head),
        (LeftFingerTip, LeftKnuckle),
        (RightFingerTip, RightKnuckle),
        (LeftToeTip, LeftFootKnuckle),
        (RightToeTip, RightFootKnuckle),
        (LeftThumbTip, LeftThumbIp),
        (LeftIndexTip, LeftIndexDip),
        (LeftMiddleTip, LeftMiddleDip),
        (LeftRingTip, LeftRingDip),
        (LeftSmallTip, LeftSmallDip),
        (RightThumbTip, RightThumbIp),
        (RightIndexTip, RightIndexDip),
        (RightMiddleTip, RightMiddleDip),
        (RightRingTip, RightRingDip),
        (RightSmallTip, RightSmallDip),
    ]
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::layout::REGIONS_PER_TAPE;
    use std::f32::consts::FRAC_PI_2;

    #[test]
    fn the_homing_pose_stands_on_the_floor() {
        let pose = BodyPose::homing(&BodyModel::default());
        let subject = Subject::default();
        let hips = pose.position(Joint::Hips);
        assert!((hips.y - subject.standing_hip_height()).abs() < 1e-3);
        let ankle = pose.position(Joint::LeftAnkle);
        assert!((ankle.y - subject.ankle_height).abs() < 1e-3);
        assert!(ankle.z < 0.0, "left is -Z");
        let wrist = pose.position(Joint::RightWrist);
        let shoulder = pose.position(Joint::RightShoulder);
        let reach = wrist - shoulder;
        assert!(
            (reach.x - subject.upper_arm - subject.forearm).abs() < 1e-3,
            "{reach}"
        );
        assert!(pose.position(Joint::HeadTop).y > 1600.0);
    }

    #[test]
    fn straight_tapes_solve_to_the_homing_pose_once_homed() {
        let mut model = BodyModel::new(Subject::default(), 5);
        let straight = [RegionAngles::default(); REGIONS_PER_TAPE];
        let angles: TapeAngles = [Some(&straight[..]); 8];
        model.capture_homing(&angles);
        let reference = BodyPose::homing(&model);
        let mut pose = reference.clone();
        model.solve(&angles, &mut pose);
        for joint in Joint::ALL {
            let d = pose.position(*joint) - reference.position(*joint);
            assert!(d.length() < 1e-2, "{joint}: {d}");
        }
        assert!(pose.tapes[BodyPart::LeftHand.index()].chain_count() == 5);
    }

    #[test]
    fn a_tape_with_too_few_regions_is_left_out_not_read_past_its_end() {
        let mut model = BodyModel::new(Subject::default(), 5);
        assert_eq!(model.regions_needed(BodyPart::LeftArm), 16);
        assert_eq!(model.regions_needed(BodyPart::LeftHand), 15);
        let straight = [RegionAngles::default(); REGIONS_PER_TAPE];
        let short = [RegionAngles::default(); 8];
        let mut angles: TapeAngles = [Some(&straight[..]); 8];
        angles[BodyPart::LeftArm.index()] = Some(&short[..]);
        model.capture_homing(&angles);
        let mut pose = BodyPose::homing(&model);
        model.solve(&angles, &mut pose);
        assert!(!pose.is_present(BodyPart::LeftArm));
        assert!(pose.is_present(BodyPart::Back) && pose.is_present(BodyPart::RightArm));
        assert!(pose.positions.iter().all(|p| p.is_finite()));
    }

    #[test]
    fn a_bent_elbow_moves_only_what_hangs_from_it() {
        let mut model = BodyModel::new(Subject::default(), 5);
        let straight = vec![RegionAngles::default(); REGIONS_PER_TAPE];
        let angles: TapeAngles = [Some(&straight[..]); 8];
        model.capture_homing(&angles);
        let mut bent = straight.clone();
        // the left forearm segment is regions 7..10: bend it 90° in its middle region
        bent[8].bend = FRAC_PI_2;
        let mut input = angles;
        input[BodyPart::LeftArm.index()] = Some(&bent[..]);
        let reference = BodyPose::homing(&model);
        let mut pose = reference.clone();
        model.solve(&input, &mut pose);
        let elbow = pose.position(Joint::LeftElbow) - reference.position(Joint::LeftElbow);
        assert!(elbow.length() < 1e-3, "{elbow}");
        let forearm = pose.position(Joint::LeftWrist) - pose.position(Joint::LeftElbow);
        let upper = pose.position(Joint::LeftElbow) - pose.position(Joint::LeftShoulder);
        assert!((forearm.length() - Subject::default().forearm).abs() < 1e-3);
        assert!(
            forearm.dot(upper).abs() < 0.1,
            "a right angle: {forearm} {upper}"
        );
        let hand = pose.position(Joint::LeftFingerTip) - pose.position(Joint::LeftWrist);
        assert!(hand.normalize().abs_diff_eq(forearm.normalize(), 1e-4));
        assert!(
            (pose.position(Joint::RightWrist) - reference.position(Joint::RightWrist)).length()
                < 1e-2
        );
    }
}
