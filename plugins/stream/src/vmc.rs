//! VMC output (the Virtual Motion Capture protocol: OSC over UDP), what Unity, Unreal,
//! Blender and VTubing tools take in live. Each sample is a few OSC bundles of at most
//! 1,500 bytes: `/VMC/Ext/OK 1`, `/VMC/Ext/T` (seconds), `/VMC/Ext/Root/Pos`, and a
//! `/VMC/Ext/Bone/Pos` per mapped bone with its Unity `HumanBodyBones` name.
//!
//! Unity's frame: left-handed, X right, Y up, Z forward, metres. From ours (X forward,
//! Y up, Z right, mm) that is X and Z swapped. Bone rotations are local (to the parent
//! bone) and measured from the T-pose, the rest pose of a VRM-normalised humanoid, in
//! which every bone's rotation is the identity; bone positions are the T-pose offsets
//! from the parent, the hips' its position in the world.

use glam::{Quat, Vec3};
use rosc::{encoder, OscBundle, OscMessage, OscPacket, OscTime, OscType};
use shapewrap::body::forward_kinematics;
use shapewrap::conventions::t_pose;
use shapewrap::skeleton::JOINT_COUNT;
use shapewrap::{BodyModel, BodyPose};
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4};

/// VMC's usual receiving port.
pub const DEFAULT_PORT: u16 = 39_539;
/// Where VMC goes unless told otherwise: a receiver on this machine, on its usual port.
pub const DEFAULT_RECEIVER: SocketAddr =
    SocketAddr::V4(SocketAddrV4::new(Ipv4Addr::LOCALHOST, DEFAULT_PORT));
/// The largest datagram sent: an Ethernet frame's payload.
pub const MAX_BUNDLE: usize = 1_500;

/// The bones sent: our joints and the Unity humanoid bones they drive.
pub use shapewrap::skeleton::HUMANOID_BONES as BONES;

/// A point from our frame (mm) to Unity's (m).
pub fn unity_point(p: Vec3) -> Vec3 {
    Vec3::new(p.z, p.y, p.x) / 1000.0
}

/// A rotation from our frame to Unity's: swapping two axes permutes the vector part
/// and turns its sign.
pub fn unity_rotation(q: Quat) -> Quat {
    Quat::from_xyzw(-q.z, -q.y, -q.x, q.w)
}

/// What stays the same from sample to sample: the T-pose.
pub struct VmcSkeleton {
    rest: [Quat; JOINT_COUNT],
    /// Each mapped bone's T-pose offset from its parent bone, in Unity's frame (m).
    offsets: Vec<Vec3>,
    /// Each mapped bone's parent bone, as an index into [`BONES`].
    parents: Vec<Option<usize>>,
}

impl VmcSkeleton {
    pub fn new(model: &BodyModel) -> Self {
        let rest = t_pose(model);
        let mut rest_positions = [Vec3::ZERO; JOINT_COUNT];
        forward_kinematics(model.subject(), model.offsets(), &rest, &mut rest_positions);
        let parents: Vec<Option<usize>> = BONES
            .iter()
            .map(|(joint, _)| {
                let mut up = joint.parent();
                while let Some(parent) = up {
                    if let Some(i) = BONES.iter().position(|(j, _)| *j == parent) {
                        return Some(i);
                    }
                    up = parent.parent();
                }
                None
            })
            .collect();
        let offsets = BONES
            .iter()
            .zip(&parents)
            .map(|((joint, _), parent)| {
                let from = parent.map_or(Vec3::ZERO, |p| rest_positions[BONES[p].0.index()]);
                unity_point(rest_positions[joint.index()] - from)
            })
            .collect();
        VmcSkeleton {
            rest,
            offsets,
            parents,
        }
    }

    /// Each mapped bone's turn from the T-pose, in world axes, in Unity's frame.
    pub fn world_rotations(&self, pose: &BodyPose) -> Vec<Quat> {
        BONES
            .iter()
            .map(|(joint, _)| {
                let i = joint.index();
                unity_rotation((pose.rotations[i] * self.rest[i].inverse()).normalize())
            })
            .collect()
    }

    pub fn parent(&self, bone: usize) -> Option<usize> {
        self.parents[bone]
    }

    /// One sample as OSC bundles of at most [`MAX_BUNDLE`] bytes.
    pub fn bundles(&self, pose: &BodyPose, time_s: f32) -> Vec<Vec<u8>> {
        let world = self.world_rotations(pose);
        let mut messages = vec![
            message("/VMC/Ext/OK", vec![OscType::Int(1)]),
            message("/VMC/Ext/T", vec![OscType::Float(time_s)]),
            transform("/VMC/Ext/Root/Pos", "root", Vec3::ZERO, Quat::IDENTITY),
        ];
        for (bone, (joint, name)) in BONES.iter().enumerate() {
            let (position, rotation) = match self.parents[bone] {
                None => (unity_point(pose.position(*joint)), world[bone]),
                Some(parent) => (self.offsets[bone], world[parent].inverse() * world[bone]),
            };
            messages.push(transform("/VMC/Ext/Bone/Pos", name, position, rotation));
        }
        pack(messages)
    }
}

fn message(address: &str, args: Vec<OscType>) -> OscPacket {
    OscPacket::Message(OscMessage {
        addr: address.to_string(),
        args,
    })
}

fn transform(address: &str, name: &str, p: Vec3, q: Quat) -> OscPacket {
    let mut args = vec![OscType::String(name.to_string())];
    args.extend([p.x, p.y, p.z, q.x, q.y, q.z, q.w].map(OscType::Float));
    message(address, args)
}

/// Messages into as few bundles as fit [`MAX_BUNDLE`] each.
fn pack(messages: Vec<OscPacket>) -> Vec<Vec<u8>> {
    // "#bundle", the time tag; then a length before each element
    const BUNDLE_HEADER: usize = 16;
    let bundle = |content: Vec<OscPacket>| {
        let packet = OscPacket::Bundle(OscBundle {
            timetag: OscTime::from((0, 1)),
            content,
        });
        encoder::encode(&packet).expect("OSC messages always encode")
    };
    let mut bundles = Vec::new();
    let mut content = Vec::new();
    let mut size = BUNDLE_HEADER;
    for message in messages {
        let len = 4 + encoder::encode(&message)
            .expect("OSC messages always encode")
            .len();
        if size + len > MAX_BUNDLE && !content.is_empty() {
            bundles.push(bundle(std::mem::take(&mut content)));
            size = BUNDLE_HEADER;
        }
        size += len;
        content.push(message);
    }
    if !content.is_empty() {
        bundles.push(bundle(content));
    }
    bundles
}
