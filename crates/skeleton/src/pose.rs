//! Poses (12 points in metres) and sequences of them.

use crate::joints::{Endpoint, Joint, Segment, JOINT_COUNT};
use pointlight_maths::vec3::{midpoint, norm, sub};
use pointlight_maths::Point3;

/// One body pose: the 12 joints in canonical order, in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// The joints' positions in canonical joint order, metres.
    pub points: [Point3; JOINT_COUNT],
}

impl Pose {
    /// A pose of these joint positions.
    pub fn new(points: [Point3; JOINT_COUNT]) -> Pose {
        Pose { points }
    }

    /// Position of `joint`.
    pub fn joint(&self, joint: Joint) -> Point3 {
        self.points[joint.index()]
    }

    /// Midpoint of the hips: the root, the torso's start.
    pub fn mid_hip(&self) -> Point3 {
        midpoint(self.joint(Joint::LeftHip), self.joint(Joint::RightHip))
    }

    /// Midpoint of the shoulders: the torso's end.
    pub fn mid_shoulder(&self) -> Point3 {
        midpoint(self.joint(Joint::LeftShoulder), self.joint(Joint::RightShoulder))
    }

    /// Position of a segment end.
    pub fn endpoint(&self, endpoint: Endpoint) -> Point3 {
        match endpoint {
            Endpoint::Joint(j) => self.joint(j),
            Endpoint::MidHip => self.mid_hip(),
            Endpoint::MidShoulder => self.mid_shoulder(),
        }
    }

    /// End minus start of a segment (see [`Segment::endpoints`] for its orientation).
    pub fn segment_vector(&self, segment: Segment) -> Point3 {
        let (a, b) = segment.endpoints();
        sub(self.endpoint(b), self.endpoint(a))
    }

    /// Distance between the segment's ends, metres.
    pub fn segment_length(&self, segment: Segment) -> f64 {
        norm(self.segment_vector(segment))
    }

    /// The left-right mirror image: sides swapped and x negated. Mirroring twice gives the pose back exactly.
    pub fn mirrored(&self) -> Pose {
        let mut points = [[0.0; 3]; JOINT_COUNT];
        for joint in Joint::ALL {
            let [x, y, z] = self.joint(joint.mirror());
            points[joint.index()] = [-x, y, z];
        }
        Pose { points }
    }

    /// The same pose with the mid-hip moved to the origin.
    pub fn root_relative(&self) -> Pose {
        let root = self.mid_hip();
        let mut points = self.points;
        for p in &mut points {
            *p = sub(*p, root);
        }
        Pose { points }
    }

    /// Whether every coordinate is finite.
    pub fn is_finite(&self) -> bool {
        self.points.iter().flatten().all(|v| v.is_finite())
    }
}

/// Poses sampled at a fixed frame rate.
#[derive(Clone, Debug, PartialEq)]
pub struct Sequence {
    /// Frames per second.
    pub fps: f64,
    /// One pose per frame, in time order.
    pub frames: Vec<Pose>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_pose() -> Pose {
        Pose::new(pointlight_testkit::irregular_points())
    }

    #[test]
    fn segment_lengths_match_hand_computation() {
        let mut points = [[0.0; 3]; JOINT_COUNT];
        points[Joint::LeftHip.index()] = [-0.1, 1.0, 0.0];
        points[Joint::RightHip.index()] = [0.1, 1.0, 0.0];
        points[Joint::LeftShoulder.index()] = [-0.2, 1.5, 0.0];
        points[Joint::RightShoulder.index()] = [0.2, 1.5, 0.0];
        points[Joint::LeftElbow.index()] = [-0.2, 1.2, 0.4];
        let pose = Pose::new(points);
        assert_eq!(pose.segment_length(Segment::Torso), 0.5);
        assert!((pose.segment_length(Segment::Shoulders) - 0.4).abs() < 1e-15);
        assert!((pose.segment_length(Segment::Hips) - 0.2).abs() < 1e-15);
        assert!((pose.segment_length(Segment::LeftUpperArm) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn mirroring_is_exact_and_swaps_segment_lengths() {
        let pose = sample_pose();
        let mirrored = pose.mirrored();
        assert_eq!(mirrored.mirrored(), pose, "mirroring twice must be bit-exact");
        for s in Segment::ALL {
            assert!((mirrored.segment_length(s) - pose.segment_length(s.mirror())).abs() < 1e-12);
        }
        // Swapping sides and reflecting keeps the body's own handedness: the left arm's
        // triple product with torso and shoulder line equals the mirrored right arm's.
        let triple = |p: &Pose, arm: Segment| {
            let a = p.segment_vector(Segment::Torso);
            let b = p.segment_vector(Segment::Shoulders);
            let c = p.segment_vector(arm);
            let cross = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
            cross[0] * c[0] + cross[1] * c[1] + cross[2] * c[2]
        };
        let original = triple(&pose, Segment::LeftUpperArm);
        assert!(original.abs() > 1e-6, "the sample pose must not be degenerate");
        assert!((original - triple(&mirrored, Segment::RightUpperArm)).abs() < 1e-12);
    }

    #[test]
    fn root_relative_puts_mid_hip_at_origin() {
        let pose = sample_pose().root_relative();
        let root = pose.mid_hip();
        assert!(root.iter().all(|v| v.abs() < 1e-15));
    }
}
