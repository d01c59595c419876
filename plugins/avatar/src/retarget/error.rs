//! Why a bone map or a rig could not be read. Each message carries the inner error's
//! text itself (as the studio has always shown it), so no variant also offers that error
//! as its `source()`: a chain printer (anyhow's `{:?}`, `{:#}`) would say it twice.

use std::fmt;
use std::io;
use std::path::PathBuf;

/// Why [`BoneMap::load`](super::BoneMap::load) or [`BoneMap::save`](super::BoneMap::save)
/// failed.
#[derive(Debug, thiserror::Error)]
pub enum BoneMapError {
    #[error("{}: {error}", .path.display())]
    Read { path: PathBuf, error: io::Error },
    /// The file is not TOML, or not a bone map's.
    #[error("{}: {error}", .path.display())]
    Parse {
        path: PathBuf,
        error: toml::de::Error,
    },
    /// A `joint = "…"` that names none of our joints.
    #[error("{}: `{joint}` is not a joint", .path.display())]
    UnknownJoint { path: PathBuf, joint: String },
    #[error("{0}")]
    Serialize(toml::ser::Error),
    #[error("{}: {error}", .path.display())]
    Write { path: PathBuf, error: io::Error },
}

/// Why [`Rig::from_gltf`](super::Rig::from_gltf) refused a file.
#[derive(Debug, thiserror::Error)]
pub enum RigError {
    /// Not glTF, or glTF the `gltf` crate does not accept (indices out of range, say).
    #[error("{0}")]
    Gltf(gltf::Error),
    #[error("the file has no skin")]
    NoSkin,
    /// Every bone of the skin has a parent in it.
    #[error("the skin has no root")]
    NoRoot,
    #[error("{parent} has a child {child} that is not a node")]
    ChildNotANode { parent: GltfNode, child: usize },
    /// The nodes do not form trees: `node` is a child of both `first` and `second`.
    #[error("{node} has two parents, {first} and {second}: glTF nodes must form trees")]
    TwoParents {
        node: GltfNode,
        first: GltfNode,
        second: GltfNode,
    },
    /// Following the parents up from `node` comes back to it.
    #[error("the glTF nodes' children form a cycle through {node}: nodes must form trees")]
    Cycle { node: GltfNode },
}

/// A node of a glTF file, as a message names it: ``node 3 (`Hips`)``, or `node 3`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GltfNode {
    pub index: usize,
    pub name: Option<String>,
}

impl fmt::Display for GltfNode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.name {
            Some(name) => write!(f, "node {} (`{name}`)", self.index),
            None => write!(f, "node {}", self.index),
        }
    }
}
