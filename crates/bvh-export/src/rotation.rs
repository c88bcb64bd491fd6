//! 3×3 rotations, orthonormal frames and the ZXY Euler angles that BVH channels carry.

use pointlight_skeleton::vec3::{cross, dot, normalized, scale, sub};
use pointlight_skeleton::Point3;

/// A rotation matrix, row-major: `m[row][col]`, acting on column vectors.
pub type Mat3 = [[f64; 3]; 3];

pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

pub fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for (r, row) in m.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c];
        }
    }
    m
}

pub fn transpose(a: &Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for (r, row) in m.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = a[c][r];
        }
    }
    m
}

pub fn apply(a: &Mat3, v: Point3) -> Point3 {
    [
        a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2],
        a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2],
        a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2],
    ]
}

/// The part of `v` orthogonal to the unit vector `axis`.
pub fn reject(v: Point3, axis: Point3) -> Point3 {
    sub(v, scale(axis, dot(v, axis)))
}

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

/// Rotation by `angle` radians about a principal axis (0 = x, 1 = y, 2 = z).
pub fn axis_rotation(axis: usize, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    match axis {
        0 => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
        1 => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
        _ => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

/// Angles `[z, x, y]` in radians for BVH channels "Zrotation Xrotation Yrotation":
/// the rotation is Rz(z)·Rx(x)·Ry(y) (y applied first), which is how BVH readers compose
/// channels listed in that order.
pub type EulerZxy = [f64; 3];

pub fn from_euler_zxy(e: EulerZxy) -> Mat3 {
    mul(&axis_rotation(2, e[0]), &mul(&axis_rotation(0, e[1]), &axis_rotation(1, e[2])))
}

/// The ZXY angles of `m` closest to `previous` (per-angle 2π shifts and the second
/// solution branch are both considered), so that curves stay continuous across frames.
pub fn to_euler_zxy_near(m: &Mat3, previous: EulerZxy) -> EulerZxy {
    // m = Rz·Rx·Ry gives m[2][1] = sin x, m[0][1] = -sin z cos x, m[1][1] = cos z cos x,
    // m[2][0] = -cos x sin y, m[2][2] = cos x cos y.
    let sx = m[2][1].clamp(-1.0, 1.0);
    let x = sx.asin();
    let cx = x.cos();
    let (z, y) = if cx > 1e-9 {
        (f64::atan2(-m[0][1], m[1][1]), f64::atan2(-m[2][0], m[2][2]))
    } else {
        // Gimbal lock: only z ± y is defined; keep the previous y and solve z from row 0/1.
        let y = previous[2];
        let zy = f64::atan2(m[1][0], m[0][0]);
        (if sx > 0.0 { zy - y } else { zy + y }, y)
    };
    let first = [z, x, y];
    let second = [z + std::f64::consts::PI, std::f64::consts::PI - x, y + std::f64::consts::PI];
    let a = unwrap_near(first, previous);
    let b = unwrap_near(second, previous);
    if distance(a, previous) <= distance(b, previous) {
        a
    } else {
        b
    }
}

fn unwrap_near(angles: EulerZxy, previous: EulerZxy) -> EulerZxy {
    let tau = std::f64::consts::TAU;
    let mut out = angles;
    for (o, p) in out.iter_mut().zip(previous) {
        *o -= tau * ((*o - p) / tau).round();
    }
    out
}

fn distance(a: EulerZxy, b: EulerZxy) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use pointlight_skeleton::vec3::norm;

    fn max_diff(a: &Mat3, b: &Mat3) -> f64 {
        (0..9).map(|i| (a[i / 3][i % 3] - b[i / 3][i % 3]).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn euler_round_trips_on_a_grid_including_gimbal_lock() {
        let half_pi = std::f64::consts::FRAC_PI_2;
        for z in [-3.0, -1.2, 0.0, 0.4, 2.9] {
            for x in [-half_pi, -1.0, 0.0, 0.7, half_pi] {
                for y in [-2.5, -0.3, 0.0, 1.1, 3.1] {
                    let m = from_euler_zxy([z, x, y]);
                    let back = to_euler_zxy_near(&m, [0.0; 3]);
                    assert!(max_diff(&from_euler_zxy(back), &m) < 1e-9, "{z} {x} {y} -> {back:?}");
                }
            }
        }
    }

    #[test]
    fn euler_composition_matches_its_definition_on_basis_vectors() {
        // Rz(90°)·Rx(90°)·Ry(90°) applied to x: Ry takes x to -z, Rx takes -z to y, Rz takes y to -x.
        let q = std::f64::consts::FRAC_PI_2;
        let v = apply(&from_euler_zxy([q, q, q]), [1.0, 0.0, 0.0]);
        assert!(norm(sub(v, [-1.0, 0.0, 0.0])) < 1e-12, "{v:?}");
    }

    #[test]
    fn a_full_turn_gives_continuous_angles() {
        // Spinning about an oblique axis for two turns: every step is small, so must be the angles'.
        let axis = normalized([0.3, 1.0, -0.5]).unwrap();
        let mut previous = [0.0; 3];
        for step in 0..=720 {
            let angle = (step as f64).to_radians();
            let m = rodrigues(axis, angle);
            let e = to_euler_zxy_near(&m, previous);
            assert!(max_diff(&from_euler_zxy(e), &m) < 1e-9);
            assert!(distance(e, previous).sqrt() < 0.1, "jump at step {step}: {previous:?} -> {e:?}");
            previous = e;
        }
    }

    fn rodrigues(axis: Point3, angle: f64) -> Mat3 {
        let (s, c) = angle.sin_cos();
        let [x, y, z] = axis;
        let t = 1.0 - c;
        [
            [c + x * x * t, x * y * t - z * s, x * z * t + y * s],
            [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
            [z * x * t - y * s, z * y * t + x * s, c + z * z * t],
        ]
    }

    #[test]
    fn frame_is_orthonormal_and_keeps_its_primary_axis() {
        let p = normalized([1.0, 2.0, -0.5]).unwrap();
        let f = frame(p, [0.0, 1.0, 0.0]).unwrap();
        assert!(max_diff(&mul(&transpose(&f), &f), &IDENTITY) < 1e-12);
        assert!(norm(sub(apply(&f, [1.0, 0.0, 0.0]), p)) < 1e-12);
        assert!(frame(p, scale(p, 3.0)).is_none());
    }
}
