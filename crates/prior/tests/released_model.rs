//! The released model `models/prior-v1.bin` (embedded by `reconstruct`) is valid for this build
//! and behaves like a human-pose prior.

use pointlight_prior::{Prior, FEATURE_SET_ID};
use pointlight_skeleton::{Joint, Pose, Segment, JOINT_COUNT};

const MODEL: &[u8] = include_bytes!("../../../models/prior-v1.bin");

fn released() -> Prior {
    Prior::verify_bytes(MODEL, "models/prior-v1.bin").unwrap()
}

#[test]
fn the_built_in_model_is_the_released_file() {
    assert_eq!(Prior::released().to_bytes(), MODEL);
}

/// A person facing +z, y up (so their left is +x): elbows bent with the hands in front,
/// knees slightly bent forward.
fn standing(arm_forward: f64, knee_forward: f64) -> Pose {
    let mut p = [[0.0; 3]; JOINT_COUNT];
    let mut set = |j: Joint, v: [f64; 3]| p[j.index()] = v;
    for (side, x) in [(0usize, 1.0), (1, -1.0)] {
        let pick = |l: Joint, r: Joint| if side == 0 { l } else { r };
        set(pick(Joint::LeftShoulder, Joint::RightShoulder), [0.18 * x, 1.45, 0.0]);
        set(pick(Joint::LeftElbow, Joint::RightElbow), [0.2 * x, 1.2, 0.0]);
        set(pick(Joint::LeftWrist, Joint::RightWrist), [0.2 * x, 1.2 - (1.0 - arm_forward) * 0.25, arm_forward * 0.25]);
        set(pick(Joint::LeftHip, Joint::RightHip), [0.1 * x, 0.95, 0.0]);
        set(pick(Joint::LeftKnee, Joint::RightKnee), [0.1 * x, 0.5, knee_forward * 0.15]);
        set(pick(Joint::LeftAnkle, Joint::RightAnkle), [0.1 * x, 0.05, 0.0]);
    }
    Pose::new(p)
}

fn depth_reflected(pose: &Pose) -> Pose {
    Pose::new(pose.points.map(|[x, y, z]| [x, y, -z]))
}

#[test]
fn released_model_verifies_and_records_its_training() {
    let prior = released();
    let info = prior.info();
    assert_eq!(info.feature_set_id, FEATURE_SET_ID);
    assert!(info.data.origin.excluded_subjects.is_empty(), "the release is trained on all the shared data");
    assert!(info.data.poses > 10_000);
    assert_eq!(prior.upper_gmm().n_components(), info.training.components);
    // Adult bone lengths (metres). The spread is between bodies: the shared data has several rigs
    // (the Character Creator rig's thigh is 47 cm, the Daz-friendly rig's 37 cm).
    let bones = prior.bone_lengths();
    for (segment, lo, hi) in
        [(Segment::Torso, 0.35, 0.65), (Segment::LeftThigh, 0.35, 0.55), (Segment::RightForearm, 0.18, 0.35)]
    {
        let m = bones.mean_of(segment);
        assert!(lo < m && m < hi, "{}: {m}", segment.name());
        assert!(bones.std_of(segment) < 0.15 * m, "{}: spread {}", segment.name(), bones.std_of(segment));
    }
}

#[test]
fn natural_poses_beat_their_depth_reflections() {
    let prior = released();
    // Hands in front of the body and knees bending forward are common; their depth reflection
    // (hands behind, knees bending backwards) is rare or impossible.
    let pose = standing(0.8, 0.3);
    let reflected = depth_reflected(&pose);
    assert!(
        prior.upper_term(&pose) > prior.upper_term(&reflected) + 1.0,
        "{} vs {}",
        prior.upper_term(&pose),
        prior.upper_term(&reflected)
    );
    assert!(
        prior.lower_term(&pose) > prior.lower_term(&reflected) + 1.0,
        "{} vs {}",
        prior.lower_term(&pose),
        prior.lower_term(&reflected)
    );
    assert!(prior.log_prior(&pose).is_finite());
}

#[test]
fn truncations_of_the_released_model_are_errors() {
    for len in (0..MODEL.len()).step_by(997).chain([MODEL.len() - 1]) {
        assert!(Prior::from_bytes(&MODEL[..len], "models/prior-v1.bin").is_err(), "length {len}");
    }
}
