//! The avatar: characters that follow the performer's [`BodyPose`](shapewrap::BodyPose)
//! in the studio's 3-D view. It knows bones and glTF; it knows nothing of the suit's
//! devices, the takes or the window (the capture solves the pose, the studio shows it).
//!
//! # Stages
//!
//! 1. **The character.** [`mannequin`] makes the default mannequin, a skinned glTF whose
//!    joints are the ShapeWrap skeleton's (the `make-mannequin` program writes it), and
//!    the test characters with Mixamo and VRM bone names.
//! 2. **Retargeting.** [`retarget`] loads any glTF humanoid's [`Rig`](retarget::Rig),
//!    matches its bones to our joints through a [`BoneMap`](retarget::BoneMap) and turns
//!    a pose into each bone's local rotation, rest-pose differences corrected.
//! 3. **Driving the bones.** [`AvatarPlugin`] finds each [`Avatar`]'s bones by name and
//!    sets their rotations from the pose every frame ([`AvatarSystems::Drive`], before
//!    transform propagation), then places the [`OnJoint`] pick spheres where the joints
//!    are drawn ([`AvatarSystems::Follow`], after it).
//!
//! Beside them: [`space`], the conversion between our frame (mm, X forward, Y up,
//! Z right) and glTF's, and [`mirror`], mirror mode (left and right swapped, as the
//! performer sees themselves in a mirror).

pub mod mannequin;
pub mod mirror;
pub mod plugin;
pub mod retarget;
pub mod space;

pub use plugin::{Avatar, AvatarBones, AvatarPlugin, AvatarSystems, OnJoint};
