//! The small vector ([`vec3`]) and 3×3 rotation ([`mat3`]) algebra of pointlight, defined once so
//! that the same expression gives the same bits in every crate: the prior's feature fingerprint,
//! the motion-capture readers, the BVH writer and the evaluation's cameras rely on it.
#![warn(missing_docs)]

pub mod eigen;
pub mod linear;
pub mod mat3;
pub mod vec3;

/// A point or vector in metres.
pub type Point3 = [f64; 3];
