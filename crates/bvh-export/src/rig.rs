//! The exported skeleton: 15 BVH joints over the 12 tracked ones, in a T-pose rest.
//!
//! ```text
//! hips (root, mid-hip) ─┬─ left_hip ─ left_knee ─ left_ankle ─ End Site (foot)
//!                       ├─ right_hip ─ right_knee ─ right_ankle ─ End Site
//!                       └─ spine (mid-hip) ─ chest (mid-shoulder) ─┬─ left_shoulder ─ left_elbow ─ left_wrist ─ End Site (hand)
//!                                                                  └─ right_shoulder ─ ...
//! ```
//! Rest pose (T-pose, facing +z, y up, left side at +x): legs straight down, arms straight out
//! to the sides, torso straight up. The spine is split in two joints because the torso and the
//! shoulder line are not orthogonal in real poses: one rigid joint with fixed offsets could not
//! place both the mid-shoulder and the shoulders exactly. The same holds for the hips, so the
//! root carries only the hip line and the spine joint (zero offset) carries the torso.

use pointlight_skeleton::{Endpoint, Joint, Point3, Segment, Sequence, SEGMENT_COUNT};

/// Where a rig joint sits on the tracked pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigJoint {
    /// Joint name in the BVH hierarchy.
    pub name: &'static str,
    /// Index of the parent rig joint; `None` for the root.
    pub parent: Option<usize>,
    /// The tracked point it follows.
    pub at: Endpoint,
    /// The segment whose rest length the offset from the parent carries, if any.
    pub offset_segment: Option<Segment>,
    /// Rest direction of the offset from the parent (unit, or zero for the root and spine).
    pub offset_direction: Point3,
    /// End Site offset as (direction, fraction of the parent segment's length): the hand and
    /// foot are not tracked, so the sites only give Blender and friends a bone tail to draw.
    pub end_site: Option<(Point3, Segment, f64)>,
}

/// Hand length as a fraction of the forearm's, foot length as a fraction of the shin's
/// (Winter, "Biomechanics and Motor Control of Human Movement", Fig. 4.1 body proportions:
/// hand 0.108 H / forearm 0.146 H, foot 0.152 H / leg 0.246 H).
const HAND_OVER_FOREARM: f64 = 0.108 / 0.146;
const FOOT_OVER_SHIN: f64 = 0.152 / 0.246;

const X: Point3 = [1.0, 0.0, 0.0];
const NEG_X: Point3 = [-1.0, 0.0, 0.0];
const UP: Point3 = [0.0, 1.0, 0.0];
const DOWN: Point3 = [0.0, -1.0, 0.0];
const FORWARD: Point3 = [0.0, 0.0, 1.0];
const ZERO: Point3 = [0.0, 0.0, 0.0];

/// Rig index of the root (the mid-hip).
pub const HIPS: usize = 0;
/// Rig index of the spine joint, between the mid-hip and the chest.
pub const SPINE: usize = 7;
/// Rig index of the chest (the mid-shoulder).
pub const CHEST: usize = 8;

/// The rig joints in BVH (depth-first) order; parents come before their children.
pub const RIG: [RigJoint; 15] = {
    use Endpoint::{Joint as J, MidHip, MidShoulder};
    use Joint::*;
    const fn joint(
        name: &'static str,
        parent: usize,
        at: Endpoint,
        offset_segment: Option<Segment>,
        offset_direction: Point3,
    ) -> RigJoint {
        RigJoint { name, parent: Some(parent), at, offset_segment, offset_direction, end_site: None }
    }
    const fn with_site(mut j: RigJoint, direction: Point3, segment: Segment, fraction: f64) -> RigJoint {
        j.end_site = Some((direction, segment, fraction));
        j
    }
    [
        RigJoint {
            name: "hips",
            parent: None,
            at: MidHip,
            offset_segment: None,
            offset_direction: ZERO,
            end_site: None,
        },
        joint("left_hip", 0, J(LeftHip), Some(Segment::Hips), X),
        joint("left_knee", 1, J(LeftKnee), Some(Segment::LeftThigh), DOWN),
        with_site(
            joint("left_ankle", 2, J(LeftAnkle), Some(Segment::LeftShin), DOWN),
            FORWARD,
            Segment::LeftShin,
            FOOT_OVER_SHIN,
        ),
        joint("right_hip", 0, J(RightHip), Some(Segment::Hips), NEG_X),
        joint("right_knee", 4, J(RightKnee), Some(Segment::RightThigh), DOWN),
        with_site(
            joint("right_ankle", 5, J(RightAnkle), Some(Segment::RightShin), DOWN),
            FORWARD,
            Segment::RightShin,
            FOOT_OVER_SHIN,
        ),
        joint("spine", 0, MidHip, None, ZERO),
        joint("chest", 7, MidShoulder, Some(Segment::Torso), UP),
        joint("left_shoulder", 8, J(LeftShoulder), Some(Segment::Shoulders), X),
        joint("left_elbow", 9, J(LeftElbow), Some(Segment::LeftUpperArm), X),
        with_site(
            joint("left_wrist", 10, J(LeftWrist), Some(Segment::LeftForearm), X),
            X,
            Segment::LeftForearm,
            HAND_OVER_FOREARM,
        ),
        joint("right_shoulder", 8, J(RightShoulder), Some(Segment::Shoulders), NEG_X),
        joint("right_elbow", 12, J(RightElbow), Some(Segment::RightUpperArm), NEG_X),
        with_site(
            joint("right_wrist", 13, J(RightWrist), Some(Segment::RightForearm), NEG_X),
            NEG_X,
            Segment::RightForearm,
            HAND_OVER_FOREARM,
        ),
    ]
};

/// Number of joints of the exported rig.
pub const RIG_JOINT_COUNT: usize = RIG.len();

/// Rest offsets (metres) of every rig joint from its parent, from the sequence's bone lengths.
#[derive(Clone, Debug, PartialEq)]
pub struct RestPose {
    /// Median length of each segment over the frames, canonical segment order.
    pub lengths: [f64; SEGMENT_COUNT],
    /// Rest offset of each rig joint from its parent, metres.
    pub offsets: [Point3; RIG_JOINT_COUNT],
    /// End Site offset of each rig joint that ends a chain, metres.
    pub end_sites: [Option<Point3>; RIG_JOINT_COUNT],
}

impl RestPose {
    /// Median segment lengths over the frames; the hip and shoulder lines are split evenly
    /// on both sides of their midpoint (which is where the root and the chest sit).
    pub fn from_sequence(sequence: &Sequence) -> RestPose {
        let mut lengths = [0.0; SEGMENT_COUNT];
        let mut buffer = Vec::with_capacity(sequence.frames.len());
        for segment in Segment::ALL {
            buffer.clear();
            buffer.extend(sequence.frames.iter().map(|p| p.segment_length(segment)));
            lengths[segment.index()] = median(&mut buffer);
        }
        RestPose::from_lengths(lengths)
    }

    /// The rest pose of these segment lengths (canonical order), split evenly on both sides as [`RestPose::from_sequence`] does.
    pub fn from_lengths(lengths: [f64; SEGMENT_COUNT]) -> RestPose {
        let mut offsets = [ZERO; RIG_JOINT_COUNT];
        let mut end_sites = [None; RIG_JOINT_COUNT];
        for (i, j) in RIG.iter().enumerate() {
            if let Some(segment) = j.offset_segment {
                let half = matches!(segment, Segment::Hips | Segment::Shoulders);
                let length = lengths[segment.index()] * if half { 0.5 } else { 1.0 };
                offsets[i] = j.offset_direction.map(|v| v * length);
            }
            end_sites[i] = j.end_site.map(|(d, segment, fraction)| d.map(|v| v * lengths[segment.index()] * fraction));
        }
        RestPose { lengths, offsets, end_sites }
    }
}

fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parents_precede_children_and_every_tracked_joint_appears_once() {
        for (i, j) in RIG.iter().enumerate() {
            assert!(j.parent.is_none_or(|p| p < i), "{}", j.name);
        }
        for joint in Joint::ALL {
            let count = RIG.iter().filter(|j| j.at == Endpoint::Joint(joint)).count();
            assert_eq!(count, 1, "{}", joint.name());
        }
        assert_eq!(RIG[HIPS].name, "hips");
        assert_eq!(RIG[SPINE].name, "spine");
        assert_eq!(RIG[CHEST].name, "chest");
    }

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), 2.5);
    }
}
