//! 3×3 rotation matrices on [`Point3`], and the Z-X-Y Euler angles that BVH channels carry.
//!
//! One definition beside [`crate::vec3`], for the same reason: the motion-capture readers, the
//! BVH writer and the evaluation's cameras compose the same products and must get the same bits.

use crate::vec3::{cross, dot, normalized, reject};
use crate::Point3;

/// A matrix, row-major: `m[row][col]`, acting on column vectors.
pub type Mat3 = [[f64; 3]; 3];

/// The identity rotation.
pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The matrix product `a · b`.
pub fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for (r, row) in m.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c];
        }
    }
    m
}

/// The inverse of a rotation.
pub fn transpose(a: &Mat3) -> Mat3 {
    [0, 1, 2].map(|r| [a[0][r], a[1][r], a[2][r]])
}

/// `a · v`.
pub fn apply(a: &Mat3, v: Point3) -> Point3 {
    [
        a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2],
        a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2],
        a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2],
    ]
}

/// Right-handed rotation by `angle` radians about coordinate axis 0 (x), 1 (y) or 2 (z).
pub fn axis_rotation(axis: usize, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    match axis {
        0 => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
        1 => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
        _ => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

/// The rotation of a quaternion `[w, x, y, z]`, normalised first (any non-zero length).
pub fn from_quaternion(q: [f64; 4]) -> Mat3 {
    let n = (q.iter().map(|v| v * v).sum::<f64>()).sqrt();
    let [w, x, y, z] = q.map(|v| v / n);
    [
        [w * w + x * x - y * y - z * z, 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), w * w - x * x + y * y - z * z, 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), w * w - x * x - y * y + z * z],
    ]
}

/// Angles `[z, x, y]` in radians for BVH channels "Zrotation Xrotation Yrotation":
/// the rotation is Rz(z)·Rx(x)·Ry(y) (y applied first), which is how BVH readers compose
/// channels listed in that order.
pub type EulerZxy = [f64; 3];

/// The rotation of ZXY Euler angles (radians): `Rz · Rx · Ry`.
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

/// The smallest rotation taking the unit vector `from` onto the unit vector `to` (Rodrigues);
/// for opposite vectors, the half turn about an axis perpendicular to both.
pub fn rotation_onto(from: Point3, to: Point3) -> Mat3 {
    let axis = cross(from, to);
    let cosine = dot(from, to);
    if cosine < -1.0 + 1e-12 {
        let perpendicular = [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
            .into_iter()
            .find_map(|e| normalized(reject(e, from)))
            .expect("two orthogonal axes are never both parallel to one vector");
        let mut half_turn = [[0.0; 3]; 3];
        for (r, row) in half_turn.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = 2.0 * perpendicular[r] * perpendicular[c] - if r == c { 1.0 } else { 0.0 };
            }
        }
        return half_turn;
    }
    // R = I + [a]× + [a]×² / (1 + cos), with [a]×² = a aᵀ − |a|² I.
    let k = 1.0 / (1.0 + cosine);
    let skew = [[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]];
    let mut m = IDENTITY;
    for (r, row) in m.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            let square = axis[r] * axis[c] - if r == c { dot(axis, axis) } else { 0.0 };
            *v += skew[r][c] + k * square;
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quaternion_about_an_axis_is_that_axis_rotation_whatever_its_length() {
        for axis in 0..3 {
            for angle in [-2.5, -0.4, 0.0, 0.7, 3.0] {
                let (s, c) = (angle / 2.0_f64).sin_cos();
                let mut q = [3.0 * c, 0.0, 0.0, 0.0];
                q[1 + axis] = 3.0 * s;
                let (got, want) = (from_quaternion(q), axis_rotation(axis, angle));
                for r in 0..3 {
                    for k in 0..3 {
                        assert!((got[r][k] - want[r][k]).abs() < 1e-12, "axis {axis}, angle {angle}: {got:?}");
                    }
                }
            }
        }
    }
    use crate::vec3::{norm, normalized, sub};
    use std::f64::consts::FRAC_PI_2;

    fn max_diff(a: &Mat3, b: &Mat3) -> f64 {
        (0..9).map(|i| (a[i / 3][i % 3] - b[i / 3][i % 3]).abs()).fold(0.0, f64::max)
    }

    /// Rodrigues' formula: the closed form of a rotation by `angle` about the unit vector `axis`.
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

    const UNITS: [Point3; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

    #[test]
    fn a_quarter_turn_about_each_axis_moves_the_basis_as_the_right_hand_says() {
        // (axis, the basis vector it moves, where that goes): x: y → z, y: z → x, z: x → y.
        for (axis, from, to) in [(0, 1, 2), (1, 2, 0), (2, 0, 1)] {
            let r = axis_rotation(axis, FRAC_PI_2);
            assert!(norm(sub(apply(&r, UNITS[axis]), UNITS[axis])) < 1e-15, "axis {axis} stays");
            assert!(norm(sub(apply(&r, UNITS[from]), UNITS[to])) < 1e-15, "axis {axis}");
            assert!(norm(sub(apply(&r, UNITS[to]), sub([0.0; 3], UNITS[from]))) < 1e-15, "axis {axis}");
        }
    }

    #[test]
    fn axis_rotations_match_rodrigues() {
        for (axis, unit) in UNITS.iter().enumerate() {
            for angle in [-2.0, -0.4, 0.0, 0.7, FRAC_PI_2, 3.0] {
                assert!(max_diff(&axis_rotation(axis, angle), &rodrigues(*unit, angle)) < 1e-15);
            }
        }
    }

    #[test]
    fn products_compose_and_the_transpose_inverts() {
        let a = rodrigues(normalized([0.3, 1.0, -0.5]).unwrap(), 0.9);
        let b = rodrigues(normalized([-1.0, 0.2, 0.4]).unwrap(), -2.1);
        let v = [0.7, -0.1, 0.4];
        assert!(norm(sub(apply(&mul(&a, &b), v), apply(&a, apply(&b, v)))) < 1e-15);
        assert!(max_diff(&mul(&transpose(&a), &a), &IDENTITY) < 1e-15);
        assert!(max_diff(&mul(&a, &transpose(&a)), &IDENTITY) < 1e-15);
        assert_eq!(transpose(&transpose(&b)), b);
        // Two quarter turns about z are a half turn: x → −x, y → −y.
        let half = mul(&axis_rotation(2, FRAC_PI_2), &axis_rotation(2, FRAC_PI_2));
        assert!(max_diff(&half, &[[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]) < 1e-15);
    }

    #[test]
    fn euler_composition_matches_its_definition_on_basis_vectors() {
        // Rz(90°)·Rx(90°)·Ry(90°) applied to x: Ry takes x to -z, Rx takes -z to y, Rz takes y to -x.
        let q = FRAC_PI_2;
        let v = apply(&from_euler_zxy([q, q, q]), [1.0, 0.0, 0.0]);
        assert!(norm(sub(v, [-1.0, 0.0, 0.0])) < 1e-12, "{v:?}");
    }

    #[test]
    fn euler_round_trips_on_a_grid_including_gimbal_lock() {
        for z in [-3.0, -1.2, 0.0, 0.4, 2.9] {
            for x in [-FRAC_PI_2, -1.0, 0.0, 0.7, FRAC_PI_2] {
                for y in [-2.5, -0.3, 0.0, 1.1, 3.1] {
                    let m = from_euler_zxy([z, x, y]);
                    let back = to_euler_zxy_near(&m, [0.0; 3]);
                    assert!(max_diff(&from_euler_zxy(back), &m) < 1e-9, "{z} {x} {y} -> {back:?}");
                }
            }
        }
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

    #[test]
    fn rotation_onto_matches_the_axis_rotations_and_handles_opposite_vectors() {
        // +y leaned by θ about x is (0, cos θ, sin θ); taking it back is Rx(−θ).
        let theta = 7.9_f64.to_radians();
        let leaned = [0.0, theta.cos(), theta.sin()];
        assert!(max_diff(&rotation_onto(leaned, [0.0, 1.0, 0.0]), &axis_rotation(0, -theta)) <= 1e-15);
        // +x onto +z is a quarter turn about −y.
        let quarter = axis_rotation(1, -std::f64::consts::FRAC_PI_2);
        assert!(max_diff(&rotation_onto([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]), &quarter) <= 1e-15);
        assert_eq!(max_diff(&rotation_onto([0.0, 1.0, 0.0], [0.0, 1.0, 0.0]), &IDENTITY), 0.0);
        for from in [[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.6, -0.8, 0.0]] {
            let to = from.map(|x| -x);
            let m = rotation_onto(from, to);
            let moved = apply(&m, from);
            assert!((0..3).all(|k| (moved[k] - to[k]).abs() < 1e-15), "{from:?} -> {moved:?}");
            assert!(max_diff(&mul(&m, &transpose(&m)), &IDENTITY) <= 1e-15);
        }
    }
}
