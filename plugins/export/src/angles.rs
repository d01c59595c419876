//! The writers' Euler-angle maths, written for speed: it lives in [`shapewrap::euler`]
//! (the body's angle conventions are made from it too) and is named here for the
//! writers.

pub use shapewrap::euler::{atan2_4, degrees_by_rotation, ScaledMatrices};
