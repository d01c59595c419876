//! [`AvatarPlugin`]: characters driven by the [`BodyPose`] every frame. An [`Avatar`]
//! entity's descendants are matched to its rig's bones by `Name` (a loaded glTF scene
//! spawns its nodes with names, and may do so some frames later); then each frame the
//! bones' local rotations are set from the retargeted pose, and the hips move with the
//! performer's. In mirror mode the pose is first mirrored: left and right swapped, as
//! the performer sees themselves in a mirror.

use crate::mannequin::gltf_point;
use crate::retarget::{Retarget, Rig};
use bevy_app::{App, Plugin, PostUpdate};
use bevy_ecs::prelude::*;
use bevy_transform::prelude::*;
use bevy_transform::TransformSystems;
use glam::{Quat, Vec3};
use shapewrap::{BodyPose, Joint};

/// A character following the pose.
#[derive(Component)]
pub struct Avatar {
    pub retarget: Retarget,
    /// Left and right swapped, as in a mirror.
    pub mirror: bool,
    /// The character's hips height over ours: the hips' travel is scaled by it.
    scale: f32,
}

impl Avatar {
    pub fn new(retarget: Retarget, our_hips_height_m: f32) -> Self {
        let rest: Vec<Quat> = retarget.rig().rest.iter().map(|(_, r)| *r).collect();
        let world = retarget.rig().world(&rest);
        let hips = retarget
            .mapped()
            .find(|(_, j)| *j == Joint::Hips)
            .map(|(b, _)| world[b].0.y);
        Avatar {
            retarget,
            mirror: false,
            scale: hips.map_or(1.0, |h| h / our_hips_height_m),
        }
    }
}

/// The entity of each of an avatar's rig bones, once all are found.
#[derive(Component)]
pub struct AvatarBones(pub Vec<Entity>);

pub struct AvatarPlugin;

impl Plugin for AvatarPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            PostUpdate,
            (find_bones, drive_avatars)
                .chain()
                .before(TransformSystems::Propagate),
        );
    }
}

/// Spawns a bare rig (an entity per bone, named, at rest) under `root`: an avatar
/// without a mesh, and what the tests drive.
pub fn spawn_rig(commands: &mut Commands, root: Entity, rig: &Rig) {
    let entities: Vec<Entity> = rig
        .names
        .iter()
        .zip(&rig.rest)
        .map(|(name, (t, r))| {
            commands
                .spawn((
                    Name::new(name.clone()),
                    Transform::from_translation(*t).with_rotation(*r),
                ))
                .id()
        })
        .collect();
    for (bone, parent) in rig.parents.iter().enumerate() {
        let parent = parent.map_or(root, |p| entities[p]);
        commands.entity(parent).add_child(entities[bone]);
    }
}

fn find_bones(
    mut commands: Commands,
    avatars: Query<(Entity, &Avatar), Without<AvatarBones>>,
    children: Query<&Children>,
    names: Query<&Name>,
) {
    for (entity, avatar) in &avatars {
        let mut by_name = std::collections::HashMap::new();
        for descendant in children.iter_descendants(entity) {
            if let Ok(name) = names.get(descendant) {
                by_name
                    .entry(name.as_str().to_string())
                    .or_insert(descendant);
            }
        }
        let found: Option<Vec<Entity>> = avatar
            .retarget
            .rig()
            .names
            .iter()
            .map(|name| by_name.get(name).copied())
            .collect();
        if let Some(bones) = found {
            commands.entity(entity).insert(AvatarBones(bones));
        }
    }
}

fn drive_avatars(
    pose: Res<BodyPose>,
    avatars: Query<(&Avatar, &AvatarBones)>,
    mut transforms: Query<&mut Transform>,
) {
    for (avatar, bones) in &avatars {
        let mirrored;
        let pose = if avatar.mirror {
            mirrored = mirror(&pose);
            &mirrored
        } else {
            &*pose
        };
        let local = avatar.retarget.local_rotations(pose);
        for (bone, entity) in bones.0.iter().enumerate() {
            if let Ok(mut transform) = transforms.get_mut(*entity) {
                transform.rotation = local[bone];
            }
        }
        // the hips travel with the performer's (the rig's root carries them)
        let rig = avatar.retarget.rig();
        if let Some((hips, _)) = avatar.retarget.mapped().find(|(_, j)| *j == Joint::Hips) {
            if rig.parents[hips].is_none() {
                if let Ok(mut transform) = transforms.get_mut(bones.0[hips]) {
                    transform.translation = gltf_point(pose.position(Joint::Hips)) * avatar.scale;
                }
            }
        }
    }
}

/// The pose as seen in a mirror: reflected through the performer's own plane of
/// symmetry (our Z, to the right, turned round) with left and right swapped.
pub fn mirror(pose: &BodyPose) -> BodyPose {
    let mut out = pose.clone();
    for joint in Joint::ALL {
        let other = counterpart(*joint).index();
        let p: Vec3 = pose.positions[other];
        let q: Quat = pose.rotations[other];
        out.positions[joint.index()] = Vec3::new(p.x, p.y, -p.z);
        // a reflection through the XY plane turns a rotation's axis by −M and keeps its angle
        out.rotations[joint.index()] = Quat::from_xyzw(-q.x, -q.y, q.z, q.w);
    }
    out
}

/// The same joint on the other side (itself on the midline).
pub fn counterpart(joint: Joint) -> Joint {
    let name = joint.name();
    let other = if let Some(rest) = name.strip_prefix("Left") {
        format!("Right{rest}")
    } else if let Some(rest) = name.strip_prefix("Right") {
        format!("Left{rest}")
    } else {
        return joint;
    };
    *Joint::ALL
        .iter()
        .find(|j| j.name() == other)
        .expect("every side joint has its counterpart")
}
