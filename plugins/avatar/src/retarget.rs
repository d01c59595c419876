//! Retargeting: the performer's pose onto any glTF humanoid. Its bones are found by
//! name through a bone map (presets for our mannequin, Mixamo `mixamorig:*` and Unity
//! humanoid / VRM names, or a map file the user edits), and rest-pose differences are
//! corrected: each mapped bone is first turned so that it points the way the same bone
//! points in our T-pose, then turned as the performer's bone turned from the T-pose. A
//! character in an A-pose or a T-pose follows the same. Bones the map leaves out keep
//! their rest rotation relative to their parent.

use crate::space::{gltf_frame, gltf_point};
use glam::{Mat4, Quat, Vec3};
use serde::{Deserialize, Serialize};
use shapewrap::body::forward_kinematics;
use shapewrap::conventions::t_pose;
use shapewrap::skeleton::{humanoid_name, JOINT_COUNT};
use shapewrap::{BodyModel, BodyPose, Joint};
use std::path::Path;

mod error;
pub use error::{BoneMapError, GltfNode, RigError};

/// The Mixamo bone a joint drives (without the `mixamorig:` prefix), if any.
pub fn mixamo_name(joint: Joint) -> Option<&'static str> {
    use Joint::*;
    Some(match joint {
        Hips => "Hips",
        Spine => "Spine",
        Thoracic => "Spine2",
        Neck => "Neck",
        Head => "Head",
        HeadTop => "HeadTop_End",
        LeftCollar => "LeftShoulder",
        LeftShoulder => "LeftArm",
        LeftElbow => "LeftForeArm",
        LeftWrist => "LeftHand",
        RightCollar => "RightShoulder",
        RightShoulder => "RightArm",
        RightElbow => "RightForeArm",
        RightWrist => "RightHand",
        LeftHip => "LeftUpLeg",
        LeftKnee => "LeftLeg",
        LeftAnkle => "LeftFoot",
        LeftFootKnuckle => "LeftToeBase",
        LeftToeTip => "LeftToe_End",
        RightHip => "RightUpLeg",
        RightKnee => "RightLeg",
        RightAnkle => "RightFoot",
        RightFootKnuckle => "RightToeBase",
        RightToeTip => "RightToe_End",
        _ => return mixamo_digit(joint),
    })
}

/// `LeftHandIndex1` … for the digits (Mixamo numbers a digit's bones from the hand).
fn mixamo_digit(joint: Joint) -> Option<&'static str> {
    const NAMES: [&str; 40] = [
        "LeftHandThumb1",
        "LeftHandThumb2",
        "LeftHandThumb3",
        "LeftHandThumb4",
        "LeftHandIndex1",
        "LeftHandIndex2",
        "LeftHandIndex3",
        "LeftHandIndex4",
        "LeftHandMiddle1",
        "LeftHandMiddle2",
        "LeftHandMiddle3",
        "LeftHandMiddle4",
        "LeftHandRing1",
        "LeftHandRing2",
        "LeftHandRing3",
        "LeftHandRing4",
        "LeftHandPinky1",
        "LeftHandPinky2",
        "LeftHandPinky3",
        "LeftHandPinky4",
        "RightHandThumb1",
        "RightHandThumb2",
        "RightHandThumb3",
        "RightHandThumb4",
        "RightHandIndex1",
        "RightHandIndex2",
        "RightHandIndex3",
        "RightHandIndex4",
        "RightHandMiddle1",
        "RightHandMiddle2",
        "RightHandMiddle3",
        "RightHandMiddle4",
        "RightHandRing1",
        "RightHandRing2",
        "RightHandRing3",
        "RightHandRing4",
        "RightHandPinky1",
        "RightHandPinky2",
        "RightHandPinky3",
        "RightHandPinky4",
    ];
    let first = Joint::LeftThumbCmc.index();
    joint
        .index()
        .checked_sub(first)
        .and_then(|k| NAMES.get(k).copied())
}

/// Which of a character's bones each of our joints drives.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoneMap {
    pub bones: Vec<MappedBone>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MappedBone {
    /// Our joint's name (the bone that starts at it).
    pub joint: String,
    /// The character's node name.
    pub bone: String,
}

impl BoneMap {
    fn from_names(name: impl Fn(Joint) -> Option<String>) -> Self {
        BoneMap {
            bones: Joint::ALL
                .iter()
                .filter_map(|j| {
                    name(*j).map(|bone| MappedBone {
                        joint: j.name().into(),
                        bone,
                    })
                })
                .collect(),
        }
    }

    /// Our mannequin: every joint by its own name.
    pub fn mannequin() -> Self {
        Self::from_names(|j| Some(j.name().into()))
    }

    /// Mixamo rigs (`mixamorig:Hips`, …).
    pub fn mixamo() -> Self {
        Self::from_names(|j| mixamo_name(j).map(|n| format!("mixamorig:{n}")))
    }

    /// Unity humanoid bone names, as VRM characters use them.
    pub fn vrm() -> Self {
        Self::from_names(|j| humanoid_name(j).map(str::to_string))
    }

    /// The preset whose names the character has most of.
    pub fn guess(rig: &Rig) -> Self {
        [Self::mannequin(), Self::mixamo(), Self::vrm()]
            .into_iter()
            .max_by_key(|map| {
                map.bones
                    .iter()
                    .filter(|b| rig.find(&b.bone).is_some())
                    .count()
            })
            .expect("three presets")
    }

    pub fn load(path: &Path) -> Result<Self, BoneMapError> {
        let text = std::fs::read_to_string(path).map_err(|error| BoneMapError::Read {
            path: path.into(),
            error,
        })?;
        let map: BoneMap = toml::from_str(&text).map_err(|error| BoneMapError::Parse {
            path: path.into(),
            error,
        })?;
        for bone in &map.bones {
            if !Joint::ALL.iter().any(|j| j.name() == bone.joint) {
                return Err(BoneMapError::UnknownJoint {
                    path: path.into(),
                    joint: bone.joint.clone(),
                });
            }
        }
        Ok(map)
    }

    pub fn save(&self, path: &Path) -> Result<(), BoneMapError> {
        let text = toml::to_string(self).map_err(BoneMapError::Serialize)?;
        std::fs::write(path, text).map_err(|error| BoneMapError::Write {
            path: path.into(),
            error,
        })
    }

    fn joint_of(&self, bone: &str) -> Option<Joint> {
        let mapped = self.bones.iter().find(|b| b.bone == bone)?;
        Joint::ALL
            .iter()
            .copied()
            .find(|j| j.name() == mapped.joint)
    }
}

/// A character's skeleton: the joints of its glTF skin.
#[derive(Clone, Debug)]
pub struct Rig {
    pub names: Vec<String>,
    /// Each bone's parent bone (an index here), if the parent is in the skin.
    pub parents: Vec<Option<usize>>,
    /// Rest translation and rotation, local to the parent.
    pub rest: Vec<(Vec3, Quat)>,
    /// The world transform above the skeleton's root (an armature node's, say).
    pub above: Mat4,
    /// Every bone, each after its parent.
    order: Vec<usize>,
}

impl Rig {
    /// The first skin of a `.glb` or `.gltf` file's bytes.
    pub fn from_gltf(bytes: &[u8]) -> Result<Self, RigError> {
        let gltf = gltf::Gltf::from_slice(bytes).map_err(RigError::Gltf)?;
        let skin = gltf.skins().next().ok_or(RigError::NoSkin)?;
        let joints: Vec<gltf::Node> = skin.joints().collect();
        let nodes: Vec<gltf::Node> = gltf.nodes().collect();
        // checked once here, so that the walks up the tree below always end
        let parent_node = node_parents(&nodes)?;
        let local =
            |node: &gltf::Node| -> Mat4 { Mat4::from_cols_array_2d(&node.transform().matrix()) };
        // a node listed twice in the skin is the first of its bones
        let mut bone_of = std::collections::HashMap::new();
        for (bone, joint) in joints.iter().enumerate() {
            bone_of.entry(joint.index()).or_insert(bone);
        }
        let parents = joints
            .iter()
            .map(|joint| {
                let parent = parent_node[joint.index()]?;
                bone_of.get(&parent).copied()
            })
            .collect::<Vec<_>>();
        let rest = joints
            .iter()
            .map(|joint| {
                let (t, r, _) = joint.transform().decomposed();
                (Vec3::from(t), Quat::from_array(r).normalize())
            })
            .collect();
        // the transforms above the root joint
        let root = parents
            .iter()
            .position(Option::is_none)
            .ok_or(RigError::NoRoot)?;
        let mut above = Mat4::IDENTITY;
        let mut at = parent_node[joints[root].index()];
        while let Some(node) = at {
            above = local(&nodes[node]) * above;
            at = parent_node[node];
        }
        // each bone's depth, remembered so that a long chain costs its length once (the
        // walks end: the nodes form no cycle)
        let mut depths: Vec<Option<usize>> = vec![None; joints.len()];
        for start in 0..joints.len() {
            let mut path = Vec::new();
            let mut bone = start;
            let mut above_depth = loop {
                if let Some(depth) = depths[bone] {
                    break Some(depth);
                }
                path.push(bone);
                match parents[bone] {
                    Some(parent) => bone = parent,
                    None => break None,
                }
            };
            for &b in path.iter().rev() {
                let depth = above_depth.map_or(0, |d| d + 1);
                depths[b] = Some(depth);
                above_depth = Some(depth);
            }
        }
        let mut order: Vec<usize> = (0..joints.len()).collect();
        order.sort_by_key(|&b| depths[b]);
        Ok(Rig {
            names: joints
                .iter()
                .map(|j| j.name().unwrap_or_default().to_string())
                .collect(),
            parents,
            rest,
            above,
            order,
        })
    }

    /// Every bone, each after its parent.
    pub fn parents_first(&self) -> &[usize] {
        &self.order
    }

    pub fn find(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// World positions and rotations with these local rotations (rest translations).
    pub fn world(&self, local: &[Quat]) -> Vec<(Vec3, Quat)> {
        let (_, above_rotation, above_translation) = self.above.to_scale_rotation_translation();
        let mut world: Vec<Option<(Vec3, Quat)>> = vec![None; self.names.len()];
        for &b in &self.order {
            let (parent_position, parent_rotation) = match self.parents[b] {
                Some(p) => world[p].expect("parents first"),
                None => (above_translation, above_rotation),
            };
            let position = parent_position + parent_rotation * self.rest[b].0;
            world[b] = Some((position, parent_rotation * local[b]));
        }
        world.into_iter().map(|w| w.expect("every bone")).collect()
    }
}

/// Each node's parent node. The glTF spec makes the nodes disjoint trees, but the `gltf`
/// crate does not check it, and a cycle would make every walk up the tree endless: a node
/// with two parents, or nodes whose children lead back to themselves, are refused.
fn node_parents(nodes: &[gltf::Node]) -> Result<Vec<Option<usize>>, RigError> {
    let label = |index: usize| GltfNode {
        index,
        name: nodes.get(index).and_then(|n| n.name()).map(str::to_string),
    };
    let mut parents: Vec<Option<usize>> = vec![None; nodes.len()];
    for node in nodes {
        for child in node.children() {
            let slot = parents
                .get_mut(child.index())
                .ok_or_else(|| RigError::ChildNotANode {
                    parent: label(node.index()),
                    child: child.index(),
                })?;
            if let Some(first) = *slot {
                return Err(RigError::TwoParents {
                    node: label(child.index()),
                    first: label(first),
                    second: label(node.index()),
                });
            }
            *slot = Some(node.index());
        }
    }
    // with one parent each, a walk up from a node either reaches a root or comes back to a
    // node of its own walk; each node is walked once
    #[derive(Clone, Copy, PartialEq)]
    enum Seen {
        Not,
        OnThisWalk,
        Done,
    }
    let mut seen = vec![Seen::Not; nodes.len()];
    for start in 0..nodes.len() {
        let mut walk = Vec::new();
        let mut at = Some(start);
        while let Some(node) = at {
            match seen[node] {
                Seen::Done => break,
                Seen::OnThisWalk => return Err(RigError::Cycle { node: label(node) }),
                Seen::Not => {
                    seen[node] = Seen::OnThisWalk;
                    walk.push(node);
                    at = parents[node];
                }
            }
        }
        for node in walk {
            seen[node] = Seen::Done;
        }
    }
    Ok(parents)
}

/// The performer's pose onto one character.
pub struct Retarget {
    rig: Rig,
    /// The joint each bone follows.
    joints: Vec<Option<Joint>>,
    /// Per bone: its world rotation when the character stands in our T-pose (its rest,
    /// corrected top down so that every bone points as ours do).
    corrected_rest: Vec<Quat>,
    t_pose: [Quat; JOINT_COUNT],
}

impl Retarget {
    pub fn new(rig: Rig, map: &BoneMap, model: &BodyModel) -> Self {
        let joints: Vec<Option<Joint>> = rig.names.iter().map(|n| map.joint_of(n)).collect();
        let rest_local: Vec<Quat> = rig.rest.iter().map(|(_, r)| *r).collect();
        let rest_world = rig.world(&rest_local);
        let t_pose = t_pose(model);
        let mut t_positions = [Vec3::ZERO; JOINT_COUNT];
        forward_kinematics(model.subject(), model.offsets(), &t_pose, &mut t_positions);
        // top down: each bone carried by its parent's correction, then turned so that it
        // points to its first following child as in our T-pose
        let bones = rig.names.len();
        let mut corrected_rest = vec![Quat::IDENTITY; bones];
        for &b in rig.parents_first() {
            let carried = match rig.parents[b] {
                Some(p) => corrected_rest[p] * rest_world[p].1.inverse(),
                None => Quat::IDENTITY,
            };
            let pre = carried * rest_world[b].1;
            let child = (0..bones).find(|c| rig.parents[*c] == Some(b) && joints[*c].is_some());
            let arc = match (joints[b], child.and_then(|c| Some((c, joints[c]?)))) {
                (Some(joint), Some((child, child_joint))) => {
                    let have = carried * (rest_world[child].0 - rest_world[b].0);
                    let want =
                        gltf_point(t_positions[child_joint.index()] - t_positions[joint.index()]);
                    if have.length() > 1e-6 && want.length() > 1e-6 {
                        Quat::from_rotation_arc(have.normalize(), want.normalize())
                    } else {
                        Quat::IDENTITY
                    }
                }
                _ => Quat::IDENTITY,
            };
            corrected_rest[b] = (arc * pre).normalize();
        }
        Retarget {
            rig,
            joints,
            corrected_rest,
            t_pose,
        }
    }

    pub fn rig(&self) -> &Rig {
        &self.rig
    }

    /// The bones that follow a joint.
    pub fn mapped(&self) -> impl Iterator<Item = (usize, Joint)> + '_ {
        self.joints
            .iter()
            .enumerate()
            .filter_map(|(b, j)| j.map(|j| (b, j)))
    }

    /// Every bone's local rotation for the pose.
    pub fn local_rotations(&self, pose: &BodyPose) -> Vec<Quat> {
        let (_, above, _) = self.rig.above.to_scale_rotation_translation();
        let mut world = vec![Quat::IDENTITY; self.rig.names.len()];
        let mut local = vec![Quat::IDENTITY; self.rig.names.len()];
        let frame = gltf_frame();
        for &b in self.rig.parents_first() {
            let parent_world = self.rig.parents[b].map_or(above, |p| world[p]);
            world[b] = match self.joints[b] {
                Some(joint) => {
                    let i = joint.index();
                    // the performer's turn from the T-pose, in glTF's frame
                    let turn =
                        frame * (pose.rotations[i] * self.t_pose[i].inverse()) * frame.inverse();
                    (turn * self.corrected_rest[b]).normalize()
                }
                None => parent_world * self.rig.rest[b].1,
            };
            local[b] = (parent_world.inverse() * world[b]).normalize();
        }
        local
    }
}
