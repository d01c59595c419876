//! The avatar. So far: the default mannequin ([`mannequin`]), a skinned glTF whose
//! joints are the ShapeWrap skeleton's, made by `make-mannequin`; and retargeting the
//! pose onto any glTF humanoid ([`retarget`]).

pub mod mannequin;
pub mod retarget;
