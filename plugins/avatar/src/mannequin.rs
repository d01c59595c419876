//! The characters this program makes: the default mannequin, a skinned glTF humanoid
//! whose joints are the ShapeWrap skeleton's, one node per joint with its name; and, for
//! the retargeting tests, the same body with Mixamo or Unity humanoid (VRM) bone names,
//! in an A-pose and at another size. Made by a program, not drawn by hand, so that they
//! always match the skeleton.
//!
//! In glTF's frame ([`crate::space`]): right-handed, X to the character's left, Y up,
//! Z forward, metres. A bone's translation is its T-pose offset from its parent; the
//! mannequin's bind pose is the T-pose (arms out to the sides, palms down), with every
//! joint's rotation the identity; an A-pose character has its upper arms turned down at
//! the shoulders.
//! Each bone is an eight-sided tube from its joint to each child joint, skinned to the
//! joint; near the joint its vertices share their weight with the parent bone, so that
//! elbows and knees bend smoothly.

use crate::mirror::mirror_point;
use crate::space::gltf_point;
use glam::{Mat4, Quat, Vec3};
use serde_json::json;
use shapewrap::body::forward_kinematics;
use shapewrap::conventions::t_pose;
use shapewrap::skeleton::JOINT_COUNT;
use shapewrap::{BodyModel, BodyPart, BodyPose, Joint};

/// Sides of each bone's tube.
const SIDES: usize = 8;

/// Each present tape's fibre, as drawn over a character standing at the origin (glTF's
/// frame, m): the solved shape from the joint it is clamped to, beside the bones it
/// measures. In mirror mode reflected as the character is, so that each tape stays on
/// the limb that shows it.
pub fn tape_lines(pose: &BodyPose, mirror: bool) -> Vec<(BodyPart, Vec<Vec3>)> {
    let mut lines = Vec::new();
    for part in BodyPart::ALL {
        if !pose.present[part.index()] {
            continue;
        }
        for chain in pose.tapes[part.index()].world_chains() {
            let points = chain.into_iter().map(|p| {
                let p = if mirror { mirror_point(p) } else { p };
                gltf_point(p)
            });
            lines.push((part, points.collect()));
        }
    }
    lines
}

/// Each joint's T-pose position in glTF's frame.
pub fn bind_positions(model: &BodyModel) -> [Vec3; JOINT_COUNT] {
    let mut positions = [Vec3::ZERO; JOINT_COUNT];
    forward_kinematics(
        model.subject(),
        model.offsets(),
        &t_pose(model),
        &mut positions,
    );
    positions.map(gltf_point)
}

/// How thick a bone's tube is (m).
fn radius(joint: Joint) -> f32 {
    use Joint::*;
    let name = joint.name();
    match joint {
        Hips | Spine | Thoracic => 0.11,
        Neck => 0.05,
        Head => 0.09,
        LeftCollar | RightCollar => 0.05,
        LeftShoulder | RightShoulder | LeftHip | RightHip => 0.06,
        LeftElbow | RightElbow | LeftKnee | RightKnee => 0.045,
        LeftWrist | RightWrist | LeftKnuckle | RightKnuckle => 0.025,
        LeftAnkle | RightAnkle | LeftFootKnuckle | RightFootKnuckle => 0.04,
        _ if name.contains("Thumb")
            || name.contains("Mcp")
            || name.contains("Pip")
            || name.contains("Dip") =>
        {
            0.009
        }
        _ => 0.02,
    }
}

/// The mesh: positions, normals, joints (4 per vertex), weights (4 per vertex), indices.
#[derive(Default)]
pub struct SkinnedMesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub joints: Vec<[u16; 4]>,
    pub weights: Vec<[f32; 4]>,
    pub indices: Vec<u32>,
}

impl SkinnedMesh {
    /// A tube from `from` to `to`, skinned to `joint` (and near `from`, half to `parent`).
    fn tube(&mut self, from: Vec3, to: Vec3, r: f32, joint: usize, parent: Option<usize>) {
        let axis = (to - from).normalize_or_zero();
        if axis == Vec3::ZERO {
            return;
        }
        let side = axis.any_orthonormal_vector();
        let up = axis.cross(side);
        let base = self.positions.len() as u32;
        // three rings: at the joint (shared with the parent), a little along, at the child
        for (ring, t) in [0.0f32, 0.15, 1.0].into_iter().enumerate() {
            let centre = from + (to - from) * t;
            for k in 0..SIDES {
                let angle = k as f32 / SIDES as f32 * std::f32::consts::TAU;
                let normal = side * angle.cos() + up * angle.sin();
                self.positions.push(centre + normal * r);
                self.normals.push(normal);
                let (joints, weights) = match (ring, parent) {
                    (0, Some(p)) => ([joint as u16, p as u16, 0, 0], [0.5, 0.5, 0.0, 0.0]),
                    _ => ([joint as u16, 0, 0, 0], [1.0, 0.0, 0.0, 0.0]),
                };
                self.joints.push(joints);
                self.weights.push(weights);
            }
        }
        for ring in 0..2u32 {
            for k in 0..SIDES as u32 {
                let a = base + ring * SIDES as u32 + k;
                let b = base + ring * SIDES as u32 + (k + 1) % SIDES as u32;
                let (c, d) = (a + SIDES as u32, b + SIDES as u32);
                // counter-clockwise seen from outside
                self.indices.extend([a, b, d, a, d, c]);
            }
        }
        // caps
        for (ring, normal) in [(0u32, -axis), (2, axis)] {
            let centre = self.positions.len() as u32;
            let at = if ring == 0 { from } else { to };
            self.positions.push(at);
            self.normals.push(normal);
            let first = base + ring * SIDES as u32;
            self.joints.push(self.joints[first as usize]);
            self.weights.push(self.weights[first as usize]);
            for k in 0..SIDES as u32 {
                let (a, b) = (first + k, first + (k + 1) % SIDES as u32);
                if ring == 0 {
                    self.indices.extend([centre, b, a]);
                } else {
                    self.indices.extend([centre, a, b]);
                }
            }
        }
    }
}

/// A character's mesh around its joints' bind positions.
pub fn mesh(positions: &[Vec3; JOINT_COUNT], scale: f32) -> SkinnedMesh {
    let mut mesh = SkinnedMesh::default();
    for child in Joint::ALL {
        let Some(joint) = child.parent() else {
            continue;
        };
        let parent = joint.parent().map(Joint::index);
        mesh.tube(
            positions[joint.index()],
            positions[child.index()],
            tube_radius(joint, *child) * scale,
            joint.index(),
            parent,
        );
    }
    mesh
}

/// A tube's radius: its joint's, except where the trunk or the hand branches into
/// limbs and digits, which take the limb's or digit's.
fn tube_radius(joint: Joint, child: Joint) -> f32 {
    use Joint::*;
    match (joint, child) {
        (Hips, LeftHip | RightHip) | (Thoracic, LeftCollar | RightCollar) => radius(child),
        (LeftWrist, c) | (RightWrist, c) if !matches!(c, LeftKnuckle | RightKnuckle) => radius(c),
        _ => radius(joint),
    }
}

/// What differs between the characters: bone names, rest pose and size.
pub struct Character {
    pub name: &'static str,
    /// Each joint's node name.
    pub bone_name: fn(Joint) -> String,
    /// Each joint's rest rotation, local to its parent.
    pub rest: [Quat; JOINT_COUNT],
    /// Size, times the default subject's.
    pub scale: f32,
}

/// Rest rotations with the upper arms turned down by `degrees` from the T-pose.
fn a_pose(degrees: f32) -> [Quat; JOINT_COUNT] {
    let mut rest = [Quat::IDENTITY; JOINT_COUNT];
    // the left arm points to +X: down is a turn about +Z by minus the angle
    rest[Joint::LeftShoulder.index()] = Quat::from_rotation_z(-degrees.to_radians());
    rest[Joint::RightShoulder.index()] = Quat::from_rotation_z(degrees.to_radians());
    rest
}

impl Character {
    /// The default mannequin: our joint names, the T-pose.
    pub fn mannequin() -> Self {
        Character {
            name: "Mannequin",
            bone_name: |joint| joint.name().to_string(),
            rest: [Quat::IDENTITY; JOINT_COUNT],
            scale: 1.0,
        }
    }

    /// A test character named as Mixamo names its rigs, in an A-pose, smaller.
    pub fn mixamo_test() -> Self {
        Character {
            name: "MixamoTest",
            bone_name: |joint| match crate::retarget::mixamo_name(joint) {
                Some(name) => format!("mixamorig:{name}"),
                None => format!("extra:{}", joint.name()),
            },
            rest: a_pose(45.0),
            scale: 0.92,
        }
    }

    /// A test character with Unity humanoid (VRM) bone names, in an A-pose, taller.
    pub fn vrm_test() -> Self {
        Character {
            name: "VrmTest",
            bone_name: |joint| match shapewrap::skeleton::humanoid_name(joint) {
                Some(name) => name.to_string(),
                None => format!("extra_{}", joint.name()),
            },
            rest: a_pose(30.0),
            scale: 1.06,
        }
    }

    /// Each joint's bind transform in the world: rotation and position.
    pub fn bind(&self, model: &BodyModel) -> ([Quat; JOINT_COUNT], [Vec3; JOINT_COUNT]) {
        let t_pose = bind_positions(model);
        let mut rotations = [Quat::IDENTITY; JOINT_COUNT];
        let mut positions = [Vec3::ZERO; JOINT_COUNT];
        for joint in Joint::ALL {
            let i = joint.index();
            match joint.parent() {
                None => {
                    rotations[i] = self.rest[i];
                    positions[i] = t_pose[i] * self.scale;
                }
                Some(parent) => {
                    let p = parent.index();
                    rotations[i] = rotations[p] * self.rest[i];
                    positions[i] = positions[p] + rotations[p] * self.translation(&t_pose, *joint);
                }
            }
        }
        (rotations, positions)
    }

    /// A joint's translation from its parent: its T-pose offset, scaled.
    fn translation(&self, t_pose: &[Vec3; JOINT_COUNT], joint: Joint) -> Vec3 {
        let from = joint.parent().map_or(Vec3::ZERO, |p| t_pose[p.index()]);
        (t_pose[joint.index()] - from) * self.scale
    }

    /// The character as a binary glTF (`.glb`).
    pub fn glb(&self, model: &BodyModel) -> Vec<u8> {
        glb(self, model)
    }
}

fn glb(character: &Character, model: &BodyModel) -> Vec<u8> {
    let t_pose = bind_positions(model);
    let (bind_rotations, positions) = character.bind(model);
    let mesh = mesh(&positions, character.scale);
    // the binary buffer: each attribute, then the inverse bind matrices, then indices
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut put = |bytes: Vec<u8>, target: Option<u32>| {
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let view = json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len()});
        let view = match target {
            Some(t) => {
                let mut v = view;
                v["target"] = json!(t);
                v
            }
            None => view,
        };
        bin.extend(bytes);
        views.push(view);
        views.len() - 1
    };
    let floats = |values: &mut dyn Iterator<Item = f32>| -> Vec<u8> {
        values.flat_map(f32::to_le_bytes).collect()
    };
    const ARRAY_BUFFER: u32 = 34962;
    const ELEMENT_ARRAY_BUFFER: u32 = 34963;
    let position_view = put(
        floats(&mut mesh.positions.iter().flat_map(|p| p.to_array())),
        Some(ARRAY_BUFFER),
    );
    let normal_view = put(
        floats(&mut mesh.normals.iter().flat_map(|n| n.to_array())),
        Some(ARRAY_BUFFER),
    );
    let joints_view = put(
        mesh.joints
            .iter()
            .flatten()
            .flat_map(|j| j.to_le_bytes())
            .collect(),
        Some(ARRAY_BUFFER),
    );
    let weights_view = put(
        floats(&mut mesh.weights.iter().flatten().copied()),
        Some(ARRAY_BUFFER),
    );
    let inverse_binds: Vec<Mat4> = positions
        .iter()
        .zip(&bind_rotations)
        .map(|(p, r)| Mat4::from_rotation_translation(*r, *p).inverse())
        .collect();
    let bind_view = put(
        floats(&mut inverse_binds.iter().flat_map(|m| m.to_cols_array())),
        None,
    );
    let index_view = put(
        mesh.indices.iter().flat_map(|i| i.to_le_bytes()).collect(),
        Some(ELEMENT_ARRAY_BUFFER),
    );
    let (min, max) = mesh.positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let vertices = mesh.positions.len();
    const FLOAT: u32 = 5126;
    const UNSIGNED_SHORT: u32 = 5123;
    const UNSIGNED_INT: u32 = 5125;
    let accessors = json!([
        {"bufferView": position_view, "componentType": FLOAT, "count": vertices, "type": "VEC3",
         "min": min.to_array(), "max": max.to_array()},
        {"bufferView": normal_view, "componentType": FLOAT, "count": vertices, "type": "VEC3"},
        {"bufferView": joints_view, "componentType": UNSIGNED_SHORT, "count": vertices, "type": "VEC4"},
        {"bufferView": weights_view, "componentType": FLOAT, "count": vertices, "type": "VEC4"},
        {"bufferView": bind_view, "componentType": FLOAT, "count": JOINT_COUNT, "type": "MAT4"},
        {"bufferView": index_view, "componentType": UNSIGNED_INT, "count": mesh.indices.len(), "type": "SCALAR"},
    ]);
    // nodes 0..68 are the joints, in Joint::ALL order; then the mesh's node
    let mut nodes: Vec<serde_json::Value> = Joint::ALL
        .iter()
        .map(|joint| {
            let children: Vec<usize> = Joint::ALL
                .iter()
                .filter(|c| c.parent() == Some(*joint))
                .map(|c| c.index())
                .collect();
            let mut node = json!({
                "name": (character.bone_name)(*joint),
                "translation": character.translation(&t_pose, *joint).to_array(),
            });
            let rest = character.rest[joint.index()];
            if rest != Quat::IDENTITY {
                node["rotation"] = json!(rest.to_array());
            }
            if !children.is_empty() {
                node["children"] = json!(children);
            }
            node
        })
        .collect();
    nodes.push(json!({"name": character.name, "mesh": 0, "skin": 0}));
    let document = json!({
        "asset": {"version": "2.0", "generator": "shapestudio make-mannequin"},
        "scene": 0,
        "scenes": [{"name": character.name, "nodes": [Joint::Hips.index(), JOINT_COUNT]}],
        "nodes": nodes,
        "meshes": [{"name": character.name, "primitives": [{
            "attributes": {"POSITION": 0, "NORMAL": 1, "JOINTS_0": 2, "WEIGHTS_0": 3},
            "indices": 5,
            "material": 0,
        }]}],
        "materials": [{"name": "Clay", "pbrMetallicRoughness": {
            "baseColorFactor": [0.72, 0.66, 0.58, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.8,
        }}],
        "skins": [{"name": "ShapeWrap", "joints": (0..JOINT_COUNT).collect::<Vec<_>>(),
                   "skeleton": Joint::Hips.index(), "inverseBindMatrices": 4}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
    });
    container(
        &serde_json::to_vec(&document).expect("the document serialises"),
        bin,
    )
}

/// The GLB container: a header, the JSON chunk and the binary chunk, each padded to 4.
fn container(json: &[u8], mut bin: Vec<u8>) -> Vec<u8> {
    let mut json = json.to_vec();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}
