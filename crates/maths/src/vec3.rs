//! The small vector algebra on [`Point3`] that every crate of the workspace needs.
//!
//! One definition, so that the same expression gives the same bits everywhere (the prior's
//! feature fingerprint depends on it).

use crate::Point3;

/// `a + b`.
pub fn add(a: Point3, b: Point3) -> Point3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a − b`.
pub fn sub(a: Point3, b: Point3) -> Point3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `s · a`.
pub fn scale(a: Point3, s: f64) -> Point3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// Dot product.
pub fn dot(a: Point3, b: Point3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cross product `a × b`.
pub fn cross(a: Point3, b: Point3) -> Point3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Euclidean length.
pub fn norm(a: Point3) -> f64 {
    dot(a, a).sqrt()
}

/// `a / |a|`, dividing each component (a zero vector gives NaNs: see [`normalized`]).
pub fn unit(a: Point3) -> Point3 {
    let n = norm(a);
    [a[0] / n, a[1] / n, a[2] / n]
}

/// `a / |a|`, or `None` when `a` is too short to have a direction.
pub fn normalized(a: Point3) -> Option<Point3> {
    (norm(a) > 1e-12).then(|| unit(a))
}

/// `a + s·(b − a)`.
pub fn lerp(a: Point3, b: Point3, s: f64) -> Point3 {
    [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), a[2] + s * (b[2] - a[2])]
}

/// `(a + b) / 2`.
pub fn midpoint(a: Point3, b: Point3) -> Point3 {
    [(a[0] + b[0]) * 0.5, (a[1] + b[1]) * 0.5, (a[2] + b[2]) * 0.5]
}

/// The part of `v` orthogonal to the unit vector `axis`.
pub fn reject(v: Point3, axis: Point3) -> Point3 {
    sub(v, scale(axis, dot(v, axis)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_forms() {
        let (x, y, z) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
        assert_eq!(cross(x, y), z);
        assert_eq!(cross(y, z), x);
        assert_eq!(dot([1.0, 2.0, 3.0], [4.0, -5.0, 6.0]), 12.0);
        assert_eq!(norm([3.0, 4.0, 12.0]), 13.0);
        assert_eq!(unit([0.0, 0.0, -2.0]), [0.0, 0.0, -1.0]);
        assert_eq!(normalized([1e-13, 0.0, 0.0]), None);
        assert_eq!(lerp([0.0; 3], [2.0, 4.0, 6.0], 0.25), [0.5, 1.0, 1.5]);
        assert_eq!(midpoint([0.0; 3], [2.0, 4.0, 6.0]), [1.0, 2.0, 3.0]);
        assert_eq!(add(sub([1.0, 2.0, 3.0], [0.5; 3]), [0.5; 3]), [1.0, 2.0, 3.0]);
        assert_eq!(scale([1.0, -2.0, 3.0], 2.0), [2.0, -4.0, 6.0]);
    }
}
