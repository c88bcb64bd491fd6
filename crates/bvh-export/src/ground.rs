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

use crate::rotation::{apply, mul, Mat3, IDENTITY};
use pointlight_maths::mat3::axis_rotation;
pub use pointlight_maths::mat3::rotation_onto;
use pointlight_maths::vec3::{add, cross, dot, normalized, sub};
use pointlight_skeleton::pose3d::Floor;
use pointlight_skeleton::{Joint, Point3, Pose, Sequence};

const UP: Point3 = [0.0, 1.0, 0.0];

/// The rigid motion `p ↦ rotation · p + translation` that grounds a clip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grounding {
    /// Rotation applied first.
    pub rotation: Mat3,
    /// Translation applied after the rotation, metres.
    pub translation: Point3,
    /// Angle in degrees between the clip's mean trunk direction and the up it was stood on.
    pub lean_degrees: f64,
}

impl Grounding {
    /// The grounding of `sequence`. A mean trunk or facing direction that cancels out over the
    /// clip (zero length) leaves that part of the rotation out; an empty clip gets the identity.
    pub fn of(sequence: &Sequence) -> Grounding {
        Grounding::standing(sequence, mean_direction(sequence, trunk_direction), None)
    }

    /// The grounding of `sequence` on a floor already found (as `reconstruct` finds it under the
    /// feet): its up onto +y, the floor onto y = 0.
    pub fn on_floor(sequence: &Sequence, floor: &Floor) -> Grounding {
        Grounding::standing(sequence, Some(floor.up), Some(floor.height))
    }

    /// `up` onto +y, the mean facing onto +z, and the floor (at `floor` along `up`, else under
    /// the lowest ankle) onto y = 0.
    fn standing(sequence: &Sequence, up: Option<Point3>, floor: Option<f64>) -> Grounding {
        let upright = up.map_or(IDENTITY, |u| rotation_onto(u, UP));
        let facing = mean_direction(sequence, facing_direction).map(|f| apply(&upright, f));
        let turn = facing.map_or(IDENTITY, |f| axis_rotation(1, (-f[0]).atan2(f[2])));
        let rotation = mul(&turn, &upright);
        let lowest = floor.unwrap_or_else(|| {
            sequence
                .frames
                .iter()
                .flat_map(|pose| [Joint::LeftAnkle, Joint::RightAnkle].map(|a| apply(&rotation, pose.joint(a))[1]))
                .fold(f64::INFINITY, f64::min)
        });
        let start = sequence.frames.first().map_or([0.0; 3], |pose| apply(&rotation, pose.mid_hip()));
        let translation = if lowest.is_finite() { [-start[0], -lowest, -start[2]] } else { [0.0; 3] };
        // The lean is the trunk's from the input's +y, or from the floor's up.
        let from = if floor.is_some() { up.unwrap_or(UP) } else { UP };
        let lean_degrees = mean_direction(sequence, trunk_direction)
            .map_or(0.0, |t| dot(t, from).clamp(-1.0, 1.0).acos().to_degrees());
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

#[cfg(test)]
mod tests {
    use super::*;
    use pointlight_maths::vec3::scale;

    #[test]
    fn on_a_found_floor_its_points_go_to_y_zero_and_its_up_to_plus_y() {
        let up = pointlight_maths::vec3::unit([0.2, 0.95, -0.1]);
        let height = -0.9;
        // A figure standing on that floor, facing the camera (+z).
        let across = pointlight_maths::vec3::unit(cross(up, [0.0, 0.0, 1.0]));
        let at = |side: f64, rise: f64| add(scale(up, height + rise), scale(across, side));
        let mut points = [[0.0; 3]; pointlight_skeleton::JOINT_COUNT];
        for joint in Joint::ALL {
            let side = if joint.name().starts_with("left") { 0.15 } else { -0.15 };
            let rise = match joint {
                Joint::LeftAnkle | Joint::RightAnkle => 0.0,
                Joint::LeftKnee | Joint::RightKnee => 0.45,
                Joint::LeftHip | Joint::RightHip => 0.9,
                _ => 1.4,
            };
            points[joint.index()] = at(side, rise);
        }
        let sequence = Sequence { fps: 30.0, frames: vec![Pose::new(points); 3] };
        let g = Grounding::on_floor(&sequence, &Floor { up, height });
        let on_floor = add(scale(up, height), scale(across, 2.0));
        assert!(g.apply(on_floor)[1].abs() < 1e-12);
        let lifted = apply(&g.rotation, up);
        assert!((lifted[1] - 1.0).abs() < 1e-12, "{lifted:?}");
        let ankle = g.apply(points[Joint::LeftAnkle.index()]);
        assert!(ankle[1].abs() < 1e-12);
        assert!(g.lean_degrees < 1e-6);
    }
}
