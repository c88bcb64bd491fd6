//! Standing a clip on the floor: one rigid motion for the whole clip, so that the motion itself
//! (leans, turns, jumps) is kept and only where the clip stands changes.
//!
//! - rotation: the mean trunk direction (mid-hip → mid-shoulder, unit per frame) onto +y by the
//!   smallest rotation, then a turn about +y that puts the mean facing direction on +z;
//! - translation: the lowest ankle of the whole clip onto y = 0 (ankles are the rig's lowest
//!   joints), and the first frame's mid-hip over the origin in x and z (its travel is kept).
//!
//! Facing is `(left hip − right hip) × trunk`: with the person's left along +x and up along +y
//! that is +z, the way the rig's T-pose faces (its elbows bend towards +z).

use crate::rotation::{apply, mul, reject, Mat3, IDENTITY};
use pointlight_maths::mat3::axis_rotation;
use pointlight_maths::vec3::{add, cross, dot, normalized, sub};
use pointlight_skeleton::{Joint, Point3, Pose, Sequence};

const UP: Point3 = [0.0, 1.0, 0.0];

/// The rigid motion `p ↦ rotation · p + translation` that grounds a clip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grounding {
    /// Rotation applied first.
    pub rotation: Mat3,
    /// Translation applied after the rotation, metres.
    pub translation: Point3,
    /// Angle in degrees between the clip's mean trunk direction and +y before grounding.
    pub lean_degrees: f64,
}

impl Grounding {
    /// The grounding of `sequence`. A mean trunk or facing direction that cancels out over the
    /// clip (zero length) leaves that part of the rotation out; an empty clip gets the identity.
    pub fn of(sequence: &Sequence) -> Grounding {
        let trunk = mean_direction(sequence, trunk_direction);
        let upright = trunk.map_or(IDENTITY, |t| rotation_onto(t, UP));
        let facing = mean_direction(sequence, facing_direction).map(|f| apply(&upright, f));
        let turn = facing.map_or(IDENTITY, |f| axis_rotation(1, (-f[0]).atan2(f[2])));
        let rotation = mul(&turn, &upright);
        let lowest = sequence
            .frames
            .iter()
            .flat_map(|pose| [Joint::LeftAnkle, Joint::RightAnkle].map(|a| apply(&rotation, pose.joint(a))[1]))
            .fold(f64::INFINITY, f64::min);
        let start = sequence.frames.first().map_or([0.0; 3], |pose| apply(&rotation, pose.mid_hip()));
        let translation = if lowest.is_finite() { [-start[0], -lowest, -start[2]] } else { [0.0; 3] };
        let lean_degrees = trunk.map_or(0.0, |t| dot(t, UP).clamp(-1.0, 1.0).acos().to_degrees());
        Grounding { rotation, translation, lean_degrees }
    }

    /// The grounded position of `p`.
    pub fn apply(&self, p: Point3) -> Point3 {
        add(apply(&self.rotation, p), self.translation)
    }

    /// `sequence` moved by this grounding, frame rate kept.
    pub fn grounded(&self, sequence: &Sequence) -> Sequence {
        let frames = sequence.frames.iter().map(|pose| Pose::new(pose.points.map(|p| self.apply(p)))).collect();
        Sequence { fps: sequence.fps, frames }
    }
}

/// Unit mid-hip → mid-shoulder direction; `None` for a zero-length trunk.
pub fn trunk_direction(pose: &Pose) -> Option<Point3> {
    normalized(sub(pose.mid_shoulder(), pose.mid_hip()))
}

/// Unit direction the body faces: perpendicular to the hip line and the trunk, forward.
pub fn facing_direction(pose: &Pose) -> Option<Point3> {
    let hips = sub(pose.joint(Joint::LeftHip), pose.joint(Joint::RightHip));
    normalized(cross(hips, trunk_direction(pose)?))
}

/// The normalised mean of the frames' unit directions (frames without one left out).
fn mean_direction(sequence: &Sequence, direction: fn(&Pose) -> Option<Point3>) -> Option<Point3> {
    normalized(sequence.frames.iter().filter_map(direction).fold([0.0; 3], add))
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
    use pointlight_maths::vec3::scale;

    fn assert_close(m: &Mat3, expected: &Mat3, tolerance: f64) {
        for r in 0..3 {
            for c in 0..3 {
                assert!((m[r][c] - expected[r][c]).abs() <= tolerance, "{m:?} vs {expected:?}");
            }
        }
    }

    #[test]
    fn rotation_onto_matches_the_axis_rotations_and_handles_opposite_vectors() {
        // +y leaned by θ about x is (0, cos θ, sin θ); taking it back is Rx(−θ).
        let theta = 7.9_f64.to_radians();
        let leaned = [0.0, theta.cos(), theta.sin()];
        assert_close(&rotation_onto(leaned, UP), &axis_rotation(0, -theta), 1e-15);
        // +x onto +z is a quarter turn about −y.
        assert_close(
            &rotation_onto([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
            &axis_rotation(1, -std::f64::consts::FRAC_PI_2),
            1e-15,
        );
        assert_close(&rotation_onto(UP, UP), &IDENTITY, 0.0);
        for from in [[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.6, -0.8, 0.0]] {
            let to = scale(from, -1.0);
            let m = rotation_onto(from, to);
            let moved = apply(&m, from);
            assert!((0..3).all(|k| (moved[k] - to[k]).abs() < 1e-15), "{from:?} -> {moved:?}");
            assert_close(&mul(&m, &crate::rotation::transpose(&m)), &IDENTITY, 1e-15);
        }
    }
}
