//! The avatar. So far: the default mannequin ([`mannequin`]), a skinned glTF whose
//! joints are the ShapeWrap skeleton's, made by `make-mannequin`.

pub mod mannequin;
