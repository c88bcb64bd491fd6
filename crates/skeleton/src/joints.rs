//! Joint and segment identities, their canonical names and their order.

/// Number of annotated joints.
pub const JOINT_COUNT: usize = 12;
/// Number of stick-figure segments.
pub const SEGMENT_COUNT: usize = 11;

/// The 12 joints, in the canonical order used by every file of the project.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Joint {
    /// Left glenohumeral joint centre.
    LeftShoulder,
    /// Right glenohumeral joint centre.
    RightShoulder,
    /// Left elbow joint centre.
    LeftElbow,
    /// Right elbow joint centre.
    RightElbow,
    /// Left wrist joint centre.
    LeftWrist,
    /// Right wrist joint centre.
    RightWrist,
    /// Left hip joint centre.
    LeftHip,
    /// Right hip joint centre.
    RightHip,
    /// Left knee joint centre.
    LeftKnee,
    /// Right knee joint centre.
    RightKnee,
    /// Left ankle joint centre.
    LeftAnkle,
    /// Right ankle joint centre.
    RightAnkle,
}

impl Joint {
    /// Every joint, in canonical order.
    pub const ALL: [Joint; JOINT_COUNT] = [
        Joint::LeftShoulder,
        Joint::RightShoulder,
        Joint::LeftElbow,
        Joint::RightElbow,
        Joint::LeftWrist,
        Joint::RightWrist,
        Joint::LeftHip,
        Joint::RightHip,
        Joint::LeftKnee,
        Joint::RightKnee,
        Joint::LeftAnkle,
        Joint::RightAnkle,
    ];

    const NAMES: [&'static str; JOINT_COUNT] = [
        "left_shoulder",
        "right_shoulder",
        "left_elbow",
        "right_elbow",
        "left_wrist",
        "right_wrist",
        "left_hip",
        "right_hip",
        "left_knee",
        "right_knee",
        "left_ankle",
        "right_ankle",
    ];

    /// Position in the canonical order (0..12).
    pub fn index(self) -> usize {
        self as usize
    }

    /// The canonical snake_case name, as written in every file.
    pub fn name(self) -> &'static str {
        Self::NAMES[self.index()]
    }

    /// The joint of a canonical name; `None` for any other string.
    pub fn from_name(name: &str) -> Option<Joint> {
        Self::NAMES.iter().position(|n| *n == name).map(|i| Self::ALL[i])
    }

    /// The same joint on the other side of the body.
    pub fn mirror(self) -> Joint {
        // Left and right alternate in the canonical order.
        Self::ALL[self.index() ^ 1]
    }

    /// True for shoulders, elbows and wrists.
    pub fn is_upper(self) -> bool {
        self.index() < 6
    }
}

/// One end of a segment: a joint, or the midpoint of the hips or shoulders (the torso's ends).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Endpoint {
    /// The joint itself.
    Joint(Joint),
    /// Midpoint of the two hips.
    MidHip,
    /// Midpoint of the two shoulders.
    MidShoulder,
}

/// The 11 segments of the stick figure, in canonical order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Segment {
    /// Left shoulder to right shoulder.
    Shoulders,
    /// Left shoulder to left elbow.
    LeftUpperArm,
    /// Left elbow to left wrist.
    LeftForearm,
    /// Right shoulder to right elbow.
    RightUpperArm,
    /// Right elbow to right wrist.
    RightForearm,
    /// Left hip to right hip.
    Hips,
    /// Left hip to left knee.
    LeftThigh,
    /// Left knee to left ankle.
    LeftShin,
    /// Right hip to right knee.
    RightThigh,
    /// Right knee to right ankle.
    RightShin,
    /// Mid-hip to mid-shoulder.
    Torso,
}

impl Segment {
    /// Every segment, in canonical order.
    pub const ALL: [Segment; SEGMENT_COUNT] = [
        Segment::Shoulders,
        Segment::LeftUpperArm,
        Segment::LeftForearm,
        Segment::RightUpperArm,
        Segment::RightForearm,
        Segment::Hips,
        Segment::LeftThigh,
        Segment::LeftShin,
        Segment::RightThigh,
        Segment::RightShin,
        Segment::Torso,
    ];

    pub(crate) const NAMES: [&'static str; SEGMENT_COUNT] = [
        "shoulders",
        "left_upper_arm",
        "left_forearm",
        "right_upper_arm",
        "right_forearm",
        "hips",
        "left_thigh",
        "left_shin",
        "right_thigh",
        "right_shin",
        "torso",
    ];

    /// Position in canonical order, the index of every per-segment array.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The canonical snake_case name, as written in every file.
    pub fn name(self) -> &'static str {
        Self::NAMES[self.index()]
    }

    /// The segment of a canonical name; `None` for any other string.
    pub fn from_name(name: &str) -> Option<Segment> {
        Self::NAMES.iter().position(|n| *n == name).map(|i| Self::ALL[i])
    }

    /// Start and end of the segment. The vector end − start is the segment's direction:
    /// left to right for `shoulders` and `hips`, proximal to distal for limbs, up for `torso`.
    pub fn endpoints(self) -> (Endpoint, Endpoint) {
        use Endpoint::{Joint as J, MidHip, MidShoulder};
        use Joint::*;
        match self {
            Segment::Shoulders => (J(LeftShoulder), J(RightShoulder)),
            Segment::LeftUpperArm => (J(LeftShoulder), J(LeftElbow)),
            Segment::LeftForearm => (J(LeftElbow), J(LeftWrist)),
            Segment::RightUpperArm => (J(RightShoulder), J(RightElbow)),
            Segment::RightForearm => (J(RightElbow), J(RightWrist)),
            Segment::Hips => (J(LeftHip), J(RightHip)),
            Segment::LeftThigh => (J(LeftHip), J(LeftKnee)),
            Segment::LeftShin => (J(LeftKnee), J(LeftAnkle)),
            Segment::RightThigh => (J(RightHip), J(RightKnee)),
            Segment::RightShin => (J(RightKnee), J(RightAnkle)),
            Segment::Torso => (MidHip, MidShoulder),
        }
    }

    /// The eight limb segments with their proximal and distal joints, each limb from the body out
    /// (arms, then legs): walking it in order places every joint after the one it hangs from.
    pub const LIMB_CHAINS: [(Joint, Joint, Segment); 8] = {
        use Joint::*;
        [
            (LeftShoulder, LeftElbow, Segment::LeftUpperArm),
            (LeftElbow, LeftWrist, Segment::LeftForearm),
            (RightShoulder, RightElbow, Segment::RightUpperArm),
            (RightElbow, RightWrist, Segment::RightForearm),
            (LeftHip, LeftKnee, Segment::LeftThigh),
            (LeftKnee, LeftAnkle, Segment::LeftShin),
            (RightHip, RightKnee, Segment::RightThigh),
            (RightKnee, RightAnkle, Segment::RightShin),
        ]
    };

    /// The segment on the other side of the body (`shoulders`, `hips` and `torso` map to themselves).
    pub fn mirror(self) -> Segment {
        use Segment::*;
        match self {
            LeftUpperArm => RightUpperArm,
            RightUpperArm => LeftUpperArm,
            LeftForearm => RightForearm,
            RightForearm => LeftForearm,
            LeftThigh => RightThigh,
            RightThigh => LeftThigh,
            LeftShin => RightShin,
            RightShin => LeftShin,
            other => other,
        }
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn limb_chains_are_the_limb_segments_endpoints_from_the_body_out() {
        let mut placed = vec![Joint::LeftShoulder, Joint::RightShoulder, Joint::LeftHip, Joint::RightHip];
        for (parent, child, segment) in Segment::LIMB_CHAINS {
            assert_eq!(segment.endpoints(), (Endpoint::Joint(parent), Endpoint::Joint(child)));
            assert!(placed.contains(&parent) && !placed.contains(&child), "{}", segment.name());
            placed.push(child);
        }
        assert_eq!(placed.len(), JOINT_COUNT);
    }

    use super::*;

    #[test]
    fn names_round_trip_and_order_is_canonical() {
        for (i, j) in Joint::ALL.iter().enumerate() {
            assert_eq!(j.index(), i);
            assert_eq!(Joint::from_name(j.name()), Some(*j));
        }
        for (i, s) in Segment::ALL.iter().enumerate() {
            assert_eq!(s.index(), i);
            assert_eq!(Segment::from_name(s.name()), Some(*s));
        }
        assert_eq!(Joint::from_name("left_toe"), None);
    }

    #[test]
    fn mirror_swaps_sides_and_is_an_involution() {
        for j in Joint::ALL {
            assert_eq!(j.mirror().mirror(), j);
            assert_ne!(j.mirror(), j);
            assert_eq!(j.mirror().name().replace("right", "left"), j.name().replace("right", "left"));
        }
        for s in Segment::ALL {
            assert_eq!(s.mirror().mirror(), s);
        }
        assert_eq!(Segment::LeftShin.mirror(), Segment::RightShin);
        assert_eq!(Segment::Torso.mirror(), Segment::Torso);
    }
}
