//! Orthonormal frames from bone directions; the rotation algebra itself is `pointlight_maths::mat3`.

pub use pointlight_maths::mat3::{apply, from_euler_zxy, mul, to_euler_zxy_near, transpose, EulerZxy, Mat3, IDENTITY};
use pointlight_maths::vec3::{cross, normalized};
use pointlight_skeleton::Point3;

pub use pointlight_maths::vec3::reject;

/// The orthonormal frame whose first axis is the unit vector `primary` and whose second axis
/// is `reference` made orthogonal to it; columns (primary, second, primary × second).
/// `None` when `reference` is (nearly) parallel to `primary`.
pub fn frame(primary: Point3, reference: Point3) -> Option<Mat3> {
    let second = normalized(reject(reference, primary))?;
    let third = cross(primary, second);
    Some(columns(primary, second, third))
}

fn columns(a: Point3, b: Point3, c: Point3) -> Mat3 {
    [[a[0], b[0], c[0]], [a[1], b[1], c[1]], [a[2], b[2], c[2]]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use pointlight_maths::vec3::{norm, scale, sub};

    #[test]
    fn frame_is_orthonormal_and_keeps_its_primary_axis() {
        let p = normalized([1.0, 2.0, -0.5]).unwrap();
        let f = frame(p, [0.0, 1.0, 0.0]).unwrap();
        let ftf = mul(&transpose(&f), &f);
        assert!(ftf.iter().flatten().zip(IDENTITY.iter().flatten()).all(|(a, b)| (a - b).abs() < 1e-12));
        assert!(norm(sub(apply(&f, [1.0, 0.0, 0.0]), p)) < 1e-12);
        assert!(frame(p, scale(p, 3.0)).is_none());
    }
}
