//! The avatar. So far: the default mannequin ([`mannequin`]), a skinned glTF whose
//! joints are the ShapeWrap skeleton's, made by `make-mannequin`; and retargeting the
//! pose onto any glTF humanoid ([`retarget`]); [`AvatarPlugin`] drives characters'
//! bones from the pose each frame (mirror mode included); [`InspectPlugin`] keeps the
//! clicked joint's values and recent history for the inspection panel.

pub mod inspect;
pub mod mannequin;
pub mod plugin;
pub mod retarget;

pub use inspect::{InspectPlugin, JointInspector};
pub use plugin::{Avatar, AvatarBones, AvatarPlugin, AvatarSystems, OnJoint};
