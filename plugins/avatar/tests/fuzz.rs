//! Property-based fuzzing of what `--avatar` and `--bone-map` read: glTF rigs (`.gltf`
//! JSON and `.glb` containers) and bone-map files. Arbitrary bytes, and valid files
//! mutated: node trees with cycles, nodes of two parents, indices out of range, odd
//! transforms (zero scale, zero quaternions, huge values), GLB chunks whose declared
//! lengths lie, byte-level damage. Each must never panic or hang, and allocate in
//! proportion to its input; a rig that loads is a tree, and retargets.
//!
//! Long run: `FUZZ_CASES=1000000 cargo test --release -p shapestudio-avatar --test fuzz -- --ignored --nocapture`.

#[path = "../../shapewrap/tests/fuzz/support.rs"]
mod support;

use avatar::retarget::{BoneMap, MappedBone, Retarget, Rig, RigError};
use proptest::collection::vec;
use proptest::prelude::*;
use serde_json::{json, Value};
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyModel, BodyPose, Joint, Subject};
use std::path::{Path, PathBuf};
use std::sync::LazyLock;
use support::{bound, bounded, fuzz, long_cases, mutate, mutate_text, mutations, Mutation};

static MODEL: LazyLock<BodyModel> = LazyLock::new(|| BodyModel::new(Subject::default(), 5));
static POSE: LazyLock<BodyPose> =
    LazyLock::new(|| SimPerformer::new(Subject::default(), 1).truth(Motion::Walk, 0.4));

// ---- glTF rigs ----

#[derive(Clone, Debug)]
enum Transform {
    None,
    Trs {
        translation: [f32; 3],
        rotation: [f32; 4],
        scale: [f32; 3],
    },
    Matrix([f32; 16]),
}

#[derive(Clone, Debug)]
struct Node {
    name: Option<String>,
    /// Its parent among the nodes before it (a tree), if any.
    parent: Option<usize>,
    transform: Transform,
}

/// An edge that breaks the tree: a cycle, a second parent, a child out of range.
#[derive(Clone, Debug)]
enum Break {
    Child(usize, usize),
}

#[derive(Clone, Debug)]
struct Gltf {
    nodes: Vec<Node>,
    breaks: Vec<Break>,
    /// Per skin, its joints as node indices (some may be out of range).
    skins: Vec<Vec<usize>>,
    /// As a `.glb` container: its declared lengths, wrong at times.
    glb: Option<Glb>,
    mutations: Vec<Mutation>,
}

#[derive(Clone, Debug)]
struct Glb {
    total: Option<u32>,
    json: Option<u32>,
    bin: Option<(u32, u32)>,
}

fn float() -> impl Strategy<Value = f32> {
    prop_oneof![
        8 => -2.0f32..2.0,
        1 => prop_oneof![Just(0.0f32), Just(1e30), Just(-1e30), Just(f32::MAX), Just(f32::MIN_POSITIVE)],
    ]
}

fn transform() -> impl Strategy<Value = Transform> {
    prop_oneof![
        3 => Just(Transform::None),
        4 => (vec(float(), 3), vec(float(), 4), prop_oneof![4 => Just(vec![1.0f32; 3]), 1 => vec(float(), 3)])
            .prop_map(|(t, r, s)| Transform::Trs {
                translation: [t[0], t[1], t[2]],
                rotation: [r[0], r[1], r[2], r[3]],
                scale: [s[0], s[1], s[2]],
            }),
        1 => vec(float(), 16).prop_map(|m| Transform::Matrix(std::array::from_fn(|i| m[i]))),
    ]
}

/// Names a rig may have: ours, Mixamo's and VRM's (so that a map is guessed and bones
/// are retargeted), or anything.
fn name() -> impl Strategy<Value = Option<String>> {
    let ours = (0..Joint::ALL.len()).prop_map(|j| Joint::ALL[j].name().to_string());
    let mixamo = prop_oneof![
        Just("Hips"),
        Just("Spine"),
        Just("LeftArm"),
        Just("LeftForeArm"),
        Just("Head")
    ]
    .prop_map(|n| format!("mixamorig:{n}"));
    prop_oneof![
        1 => Just(None),
        4 => ours.prop_map(Some),
        1 => mixamo.prop_map(Some),
        1 => "[ -~]{0,8}".prop_map(Some),
    ]
}

fn gltf() -> impl Strategy<Value = Gltf> {
    let node = (
        name(),
        any::<prop::sample::Index>(),
        any::<bool>(),
        transform(),
    );
    let glb = prop_oneof![
        3 => Just(None),
        1 => (
            proptest::option::weighted(0.2, any::<u32>()),
            proptest::option::weighted(0.2, any::<u32>()),
            proptest::option::weighted(0.3, (any::<u32>(), 0..64u32)),
        )
            .prop_map(|(total, json, bin)| Some(Glb { total, json, bin })),
    ];
    (
        vec(node, 0..24),
        prop_oneof![3 => Just(vec![]), 1 => vec((any::<prop::sample::Index>(), 0..30usize), 1..3)],
        prop_oneof![
            6 => Just(1usize),
            1 => Just(0usize),
            1 => Just(2usize),
        ],
        vec(any::<prop::sample::Index>(), 0..24),
        any::<bool>(),
        glb,
        prop_oneof![4 => Just(vec![]), 1 => mutations(2)],
    )
        .prop_map(
            |(nodes, breaks, skins, extra, all_joints, glb, mutations)| {
                let n = nodes.len();
                let nodes: Vec<Node> = nodes
                    .into_iter()
                    .enumerate()
                    .map(|(i, (name, parent, rooted, transform))| Node {
                        name,
                        parent: (i > 0 && !rooted).then(|| parent.index(i)),
                        transform,
                    })
                    .collect();
                let breaks = breaks
                    .into_iter()
                    .map(|(from, to)| Break::Child(from.index(n.max(1)), to))
                    .collect();
                // the skin: every node, or some (a node listed twice at times)
                let joints: Vec<usize> = if all_joints {
                    (0..n).collect()
                } else {
                    extra.iter().map(|i| i.index(n + 1)).collect()
                };
                Gltf {
                    nodes,
                    breaks,
                    skins: vec![joints; skins],
                    glb,
                    mutations,
                }
            },
        )
}

impl Gltf {
    fn json(&self) -> Value {
        let mut nodes: Vec<Value> = self
            .nodes
            .iter()
            .map(|node| {
                let mut v = json!({});
                if let Some(name) = &node.name {
                    v["name"] = json!(name);
                }
                match &node.transform {
                    Transform::None => {}
                    Transform::Trs {
                        translation,
                        rotation,
                        scale,
                    } => {
                        v["translation"] = json!(translation);
                        v["rotation"] = json!(rotation);
                        v["scale"] = json!(scale);
                    }
                    Transform::Matrix(m) => v["matrix"] = json!(m),
                }
                v
            })
            .collect();
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); nodes.len()];
        for (i, node) in self.nodes.iter().enumerate() {
            if let Some(p) = node.parent {
                children[p].push(i);
            }
        }
        for Break::Child(from, to) in &self.breaks {
            if let Some(c) = children.get_mut(*from) {
                c.push(*to);
            }
        }
        for (node, children) in nodes.iter_mut().zip(children) {
            if !children.is_empty() {
                node["children"] = json!(children);
            }
        }
        let roots: Vec<usize> = (0..self.nodes.len())
            .filter(|i| self.nodes[*i].parent.is_none())
            .collect();
        let skins: Vec<Value> = self.skins.iter().map(|j| json!({ "joints": j })).collect();
        json!({
            "asset": { "version": "2.0" },
            "scene": 0,
            "scenes": [{ "nodes": roots }],
            "nodes": nodes,
            "skins": skins,
        })
    }

    fn bytes(&self) -> Vec<u8> {
        let mut json = serde_json::to_vec(&self.json()).expect("JSON");
        let bytes = match &self.glb {
            None => json,
            Some(glb) => {
                while !json.len().is_multiple_of(4) {
                    json.push(b' ');
                }
                let mut chunks = Vec::new();
                chunks.extend_from_slice(&glb.json.unwrap_or(json.len() as u32).to_le_bytes());
                chunks.extend_from_slice(b"JSON");
                chunks.extend_from_slice(&json);
                if let Some((declared, actual)) = glb.bin {
                    chunks.extend_from_slice(&declared.to_le_bytes());
                    chunks.extend_from_slice(b"BIN\0");
                    chunks.extend(std::iter::repeat_n(0u8, 4 * actual as usize));
                }
                let mut out = b"glTF".to_vec();
                out.extend_from_slice(&2u32.to_le_bytes());
                let total = glb.total.unwrap_or(12 + chunks.len() as u32);
                out.extend_from_slice(&total.to_le_bytes());
                out.extend_from_slice(&chunks);
                out
            }
        };
        let mut bytes = bytes;
        mutate(&mut bytes, &self.mutations);
        bytes
    }

    /// A tree as the glTF spec wants it, with a skin of nodes in range.
    fn is_tree(&self) -> bool {
        self.breaks.is_empty()
            && self
                .skins
                .first()
                .is_some_and(|j| j.iter().all(|&k| k < self.nodes.len()))
    }
}

/// Loads a rig; checks what a loaded rig promises: one parent at most per bone and no
/// cycle, every bone after its parent in `parents_first`, and it retargets.
fn check_rig(bytes: &[u8]) -> Result<(), RigError> {
    let rig = bounded(bytes, bound(bytes.len(), 64, 256 << 10), || {
        Rig::from_gltf(bytes)
    })?;
    let bones = rig.names.len();
    assert_eq!(rig.parents.len(), bones);
    assert_eq!(rig.rest.len(), bones);
    for start in 0..bones {
        let mut at = start;
        let mut steps = 0;
        while let Some(parent) = rig.parents[at] {
            assert!(parent < bones);
            steps += 1;
            assert!(steps <= bones, "bone {start}'s parents form a cycle");
            at = parent;
        }
    }
    let order = rig.parents_first();
    let mut seen = vec![false; bones];
    for &b in order {
        assert!(!seen[b], "bone {b} twice in parents_first");
        if let Some(p) = rig.parents[b] {
            assert!(seen[p], "bone {b} before its parent {p}");
        }
        seen[b] = true;
    }
    assert!(seen.iter().all(|s| *s), "every bone in parents_first");
    bounded(bytes, bound(bytes.len(), 64, 4 << 20), || {
        let map = BoneMap::guess(&rig);
        let retarget = Retarget::new(rig, &map, &MODEL);
        let local = retarget.local_rotations(&POSE);
        assert_eq!(local.len(), bones);
        assert_eq!(retarget.rig().world(&local).len(), bones);
    });
    Ok(())
}

fn gltf_arbitrary(cases: u32) {
    fuzz(
        "glTF rig, arbitrary bytes",
        cases,
        prop_oneof![
            vec(any::<u8>(), 0..512),
            (vec(any::<u8>(), 0..64), any::<u32>()).prop_map(|(tail, len)| {
                // a GLB header declaring any length
                let mut b = b"glTF\x02\0\0\0".to_vec();
                b.extend_from_slice(&len.to_le_bytes());
                b.extend_from_slice(&tail);
                b
            }),
            "\\{[\"a-z:,\\[\\]{}0-9 ]{0,200}\\}".prop_map(String::into_bytes),
        ],
        |bytes| check_rig(&bytes).is_ok(),
    );
}

fn gltf_structured(cases: u32) {
    fuzz(
        "glTF rig, node trees (with cycles, two parents, bad indices), GLB, mutated",
        cases,
        gltf(),
        |gltf| {
            let bytes = gltf.bytes();
            let loaded = check_rig(&bytes);
            if let Err(e) = &loaded {
                // a tree with a skin loads, as JSON and in a container that tells the truth
                let honest = gltf
                    .glb
                    .as_ref()
                    .is_none_or(|g| g.total.is_none() && g.json.is_none() && g.bin.is_none());
                if gltf.is_tree() && gltf.mutations.is_empty() && honest {
                    let rooted = gltf.skins[0].iter().any(|&j| {
                        gltf.nodes[j]
                            .parent
                            .is_none_or(|p| !gltf.skins[0].contains(&p))
                    });
                    assert!(
                        !rooted || gltf.skins[0].is_empty(),
                        "a tree is refused: {e}"
                    );
                }
            }
            loaded.is_ok()
        },
    );
}

#[test]
fn fuzz_gltf_rig() {
    gltf_arbitrary(support::SHORT_CASES);
    gltf_structured(support::SHORT_CASES);
}

#[test]
#[ignore = "long fuzz run: FUZZ_CASES inputs (default 10^6), in release"]
fn fuzz_gltf_rig_long() {
    gltf_arbitrary(long_cases());
    gltf_structured(long_cases());
}

// ---- bone maps ----

fn scratch_file(test: &str) -> PathBuf {
    support::scratch(test).join("character.bonemap.toml")
}

fn bone_map_text() -> impl Strategy<Value = String> {
    let joint = prop_oneof![
        8 => (0..Joint::ALL.len()).prop_map(|j| Joint::ALL[j].name().to_string()),
        1 => "[ -~]{0,10}",
    ];
    let bone = prop_oneof!["[ -~]{0,12}", Just("mixamorig:Hips".to_string())];
    prop_oneof![
        vec((joint, bone), 0..12).prop_map(|bones| {
            let map = BoneMap {
                bones: bones
                    .into_iter()
                    .map(|(joint, bone)| MappedBone { joint, bone })
                    .collect(),
            };
            toml::to_string(&map).unwrap_or_default()
        }),
        Just(toml::to_string(&BoneMap::mixamo()).unwrap()),
    ]
}

fn check_bone_map(path: &Path, text: &str) -> bool {
    std::fs::write(path, text).expect("writing the input");
    let Ok(map) = bounded(text.as_bytes(), bound(text.len(), 64, 64 << 10), || {
        BoneMap::load(path)
    }) else {
        return false;
    };
    for bone in &map.bones {
        assert!(
            Joint::ALL.iter().any(|j| j.name() == bone.joint),
            "{}",
            bone.joint
        );
    }
    map.save(path).expect("saving the map");
    assert_eq!(BoneMap::load(path).expect("its own file"), map);
    true
}

fn bone_map_arbitrary(cases: u32) {
    let path = scratch_file("bone-map-text");
    fuzz(
        "bone map file, arbitrary text",
        cases,
        prop_oneof![any::<String>(), support::toml_like()],
        |text| check_bone_map(&path, &text),
    );
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}

fn bone_map_structured(cases: u32) {
    let path = scratch_file("bone-map-file");
    fuzz(
        "bone map file, joints and bones of any name, mutated",
        cases,
        (bone_map_text(), mutations(3)),
        |(text, mutations)| check_bone_map(&path, &mutate_text(&text, &mutations)),
    );
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}

#[test]
fn fuzz_bone_map() {
    bone_map_arbitrary(support::SHORT_CASES);
    bone_map_structured(support::SHORT_CASES);
}

#[test]
#[ignore = "long fuzz run: FUZZ_CASES inputs (default 10^6), in release"]
fn fuzz_bone_map_long() {
    bone_map_arbitrary(long_cases());
    bone_map_structured(long_cases());
}
