//! [`AvatarPlugin`]: characters driven by the [`BodyPose`] every frame. An [`Avatar`]
//! entity's descendants are matched to its rig's bones by `Name` (a loaded glTF scene
//! spawns its nodes with names, and may do so some frames later); then each frame the
//! bones' local rotations are set from the retargeted pose, and the hips move with the
//! performer's. In mirror mode the pose is first mirrored: left and right swapped, as
//! the performer sees themselves in a mirror.

use crate::mirror::{counterpart, mirror};
use crate::retarget::{Retarget, Rig};
use crate::space::gltf_point;
use bevy_app::{App, Plugin, PostUpdate};
use bevy_ecs::prelude::*;
use bevy_transform::prelude::*;
use bevy_transform::TransformSystems;
use glam::Quat;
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

/// Sits on one of an avatar's joints as the avatar shows it (the studio's pick spheres):
/// placed once the avatars are posed and their transforms propagated, in the same
/// update, so that it is where the joint is drawn in that frame. In mirror mode the
/// performer's `joint` is shown by its counterpart's bone, and it sits there. A root
/// entity (its global transform is set with its transform).
#[derive(Component, Clone, Copy, Debug)]
#[require(Transform)]
pub struct OnJoint {
    pub avatar: Entity,
    pub joint: Joint,
}

#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AvatarSystems {
    /// The bones found and posed, before transform propagation.
    Drive,
    /// [`OnJoint`] entities placed, after it (before anything culls or draws them).
    Follow,
}

/// The entity of each of an avatar's rig bones, once all are found.
#[derive(Component)]
pub struct AvatarBones(pub Vec<Entity>);

pub struct AvatarPlugin;

impl Plugin for AvatarPlugin {
    fn build(&self, app: &mut App) {
        app.configure_sets(
            PostUpdate,
            (
                AvatarSystems::Drive.before(TransformSystems::Propagate),
                AvatarSystems::Follow.after(TransformSystems::Propagate),
            ),
        )
        .add_systems(
            PostUpdate,
            (
                (find_bones, drive_avatars)
                    .chain()
                    .in_set(AvatarSystems::Drive),
                follow_joints.in_set(AvatarSystems::Follow),
            ),
        );
    }
}

/// Each [`OnJoint`] on the bone that shows its joint, as posed in this update (placed
/// before, on the previous update's bones, the pick spheres trailed a moving body by a
/// frame: 30 cm at the head in a squat).
fn follow_joints(
    avatars: Query<(&Avatar, &AvatarBones)>,
    bones: Query<&GlobalTransform, Without<OnJoint>>,
    mut followers: Query<(&OnJoint, &mut Transform, &mut GlobalTransform)>,
) {
    for (on, mut transform, mut global) in &mut followers {
        let Ok((avatar, found)) = avatars.get(on.avatar) else {
            continue;
        };
        // mirrored, the performer's left wrist is drawn by the character's right one
        let shown_by = if avatar.mirror {
            counterpart(on.joint)
        } else {
            on.joint
        };
        let Some((bone, _)) = avatar.retarget.mapped().find(|(_, j)| *j == shown_by) else {
            continue;
        };
        if let Ok(at) = bones.get(found.0[bone]) {
            transform.translation = at.translation();
            // propagation has run: the global transform too, for this frame's drawing
            *global = GlobalTransform::from(*transform);
        }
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
