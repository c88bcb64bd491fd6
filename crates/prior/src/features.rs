//! Body-frame features of a pose: what the three GMMs of the prior see.
//!
//! Every feature is a unit segment direction expressed in a frame built from the body itself,
//! so the prior does not depend on where the camera stands (invariant to any rotation of the
//! whole pose) but does see handedness (a reflected pose has its body-frame z components
//! negated).
//!
//! - Upper frame: `y` = torso direction, `x` = shoulder line made orthogonal to `y`,
//!   `z` = `x × y`. Lower frame: the same with the hip line instead of the shoulder line.
//! - [`upper_features`]: left upper arm, left forearm, right upper arm, right forearm in the
//!   upper frame. Depends on torso, shoulders and the 4 arm segments only.
//! - [`lower_features`]: left thigh, left shin, right thigh, right shin in the lower frame.
//!   Depends on torso, hips and the 4 leg segments only.
//! - [`coupling_features`]: the hip line in the upper frame. Depends on torso, shoulders and
//!   hips only.
//!
//! - [`window_inputs`]: what the depth-sign network (`signs`) sees of a window of frames' 2D
//!   joints, a feature of the model like the others, so the fingerprint covers it too.
//!
//! The arithmetic uses only `+ - * / sqrt` (IEEE-exact everywhere), so features and the
//! fingerprint below are bit-identical on every platform, and mirroring relates features exactly.

use pointlight_maths::vec3::{cross, dot, unit};
use pointlight_skeleton::pose2d::Points2;
use pointlight_skeleton::{Joint, Point3, Pose, Segment, JOINT_COUNT};
use sha2::{Digest, Sha256};

/// Names the feature definition; stored in the model file and checked on load.
pub const FEATURE_SET_ID: &str = "body-frame-unit-directions";
/// Bump whenever any feature function changes its output.
pub const FEATURE_VERSION: u32 = 3;

/// The sign network's window: its frames as offsets from the middle one, counted at
/// `signs::SIGN_RATE_HZ`.
pub const SIGN_WINDOW: [isize; 5] = [-4, -2, 0, 2, 4];
/// Inputs of the sign network: per window frame, the 12 joints' normalised image offsets (u, v).
pub const SIGN_INPUTS: usize = SIGN_WINDOW.len() * 2 * JOINT_COUNT;

/// Dimension of the upper features: 4 arm segments × 3 direction components.
pub const UPPER_DIM: usize = 12;
/// Dimension of the lower features: 4 leg segments × 3 direction components.
pub const LOWER_DIM: usize = 12;
/// Dimension of the coupling features: the hip line's direction.
pub const COUPLING_DIM: usize = 3;

/// Segments the upper term reads, in feature order after the frame segments.
pub const UPPER_LIMBS: [Segment; 4] =
    [Segment::LeftUpperArm, Segment::LeftForearm, Segment::RightUpperArm, Segment::RightForearm];
/// Segments the lower term reads, in feature order after the frame segments.
pub const LOWER_LIMBS: [Segment; 4] = [Segment::LeftThigh, Segment::LeftShin, Segment::RightThigh, Segment::RightShin];

/// An orthonormal right-handed frame (rows are the axes in world coordinates).
struct BodyFrame {
    x: Point3,
    y: Point3,
    z: Point3,
}

impl BodyFrame {
    /// `y` along `up`, `x` along `across` with its `y` part removed, `z = x × y`.
    fn new(up: Point3, across: Point3) -> BodyFrame {
        let y = unit(up);
        let d = dot(across, y);
        let x = unit([across[0] - d * y[0], across[1] - d * y[1], across[2] - d * y[2]]);
        BodyFrame { x, y, z: cross(x, y) }
    }

    /// The unit direction of `v` in this frame.
    fn direction(&self, v: Point3) -> Point3 {
        let u = unit(v);
        [dot(u, self.x), dot(u, self.y), dot(u, self.z)]
    }
}

fn upper_frame(pose: &Pose) -> BodyFrame {
    BodyFrame::new(pose.segment_vector(Segment::Torso), pose.segment_vector(Segment::Shoulders))
}

fn lower_frame(pose: &Pose) -> BodyFrame {
    BodyFrame::new(pose.segment_vector(Segment::Torso), pose.segment_vector(Segment::Hips))
}

fn limb_features(frame: &BodyFrame, pose: &Pose, limbs: &[Segment; 4]) -> [f64; 12] {
    let mut out = [0.0; 12];
    for (chunk, limb) in out.chunks_exact_mut(3).zip(limbs) {
        chunk.copy_from_slice(&frame.direction(pose.segment_vector(*limb)));
    }
    out
}

/// The four arm directions in the upper-body frame (NaN if torso and shoulder line are parallel or zero).
pub fn upper_features(pose: &Pose) -> [f64; UPPER_DIM] {
    limb_features(&upper_frame(pose), pose, &UPPER_LIMBS)
}

/// The four leg directions in the lower-body frame (NaN if torso and hip line are parallel or zero).
pub fn lower_features(pose: &Pose) -> [f64; LOWER_DIM] {
    limb_features(&lower_frame(pose), pose, &LOWER_LIMBS)
}

/// The hip-line direction in the upper-body frame: how the pelvis is turned and tilted
/// against the shoulders.
pub fn coupling_features(pose: &Pose) -> [f64; COUPLING_DIM] {
    upper_frame(pose).direction(pose.segment_vector(Segment::Hips))
}

/// Fixed poses built from dyadic rationals (exact in binary), varied enough that any change
/// to a feature function changes at least one output bit.
pub(crate) fn canonical_poses() -> Vec<Pose> {
    (0..16u32)
        .map(|k| {
            let mut points = [[0.0; 3]; JOINT_COUNT];
            for (j, p) in points.iter_mut().enumerate() {
                let a = ((k * 7 + j as u32 * 13) % 17) as f64 / 64.0;
                let b = ((k * 5 + j as u32 * 11) % 19) as f64 / 64.0;
                let c = ((k * 3 + j as u32 * 29) % 23) as f64 / 64.0;
                // Shoulders high, hips in the middle, legs low: a human-like layout with jitter.
                let height = [1.5, 1.5, 1.25, 1.25, 1.0, 1.0, 0.95, 0.95, 0.5, 0.5, 0.0, 0.0][j];
                let side = if j % 2 == 0 { -0.2 } else { 0.2 };
                *p = [side + a - 0.125, height + b - 0.125, c - 0.125];
            }
            Pose::new(points)
        })
        .collect()
}

/// The inputs of one window of frames (its middle frame in the middle): each frame's joints'
/// image offsets (pixels, v down) from the middle frame's mid-hip, over the middle frame's
/// root-mean-square size, turned so that the middle frame's torso (mid-hip to mid-shoulder)
/// points up the image, so that neither image position, scale nor the camera's roll matters but
/// the motion does: a depth sign does not change when the camera turns about its axis, and a
/// person lying down then looks like one standing. A torso shorter in the image than
/// [`MIN_TORSO_FOR_ROLL`] of that size (pointing at the camera) has no direction to trust and is
/// not turned. A middle frame of coincident or non-finite points, or any non-finite offset,
/// gives zeros (no evidence).
pub fn window_inputs(window: [&Points2; SIGN_WINDOW.len()]) -> [f64; SIGN_INPUTS] {
    let points = window[SIGN_WINDOW.len() / 2];
    let mid = |a: Joint, b: Joint| {
        let (a, b) = (points[a.index()], points[b.index()]);
        [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]
    };
    let centre = mid(Joint::LeftHip, Joint::RightHip);
    let squared = |p: &[f64; 2]| (p[0] - centre[0]) * (p[0] - centre[0]) + (p[1] - centre[1]) * (p[1] - centre[1]);
    let size = (points.iter().map(squared).sum::<f64>() / JOINT_COUNT as f64).sqrt();
    let mut out = [0.0; SIGN_INPUTS];
    if !(size.is_finite() && size > 0.0) {
        return out;
    }
    let shoulders = mid(Joint::LeftShoulder, Joint::RightShoulder);
    let torso = [shoulders[0] - centre[0], shoulders[1] - centre[1]];
    let torso_length = (torso[0] * torso[0] + torso[1] * torso[1]).sqrt();
    // The rotation taking the torso's direction (dx, dy) to straight up the image, (0, -1).
    let [dx, dy] = if torso_length >= MIN_TORSO_FOR_ROLL * size {
        [torso[0] / torso_length, torso[1] / torso_length]
    } else {
        [0.0, -1.0]
    };
    for (chunk, frame) in out.chunks_exact_mut(2 * JOINT_COUNT).zip(window) {
        for (o, p) in chunk.chunks_exact_mut(2).zip(frame) {
            let (u, v) = ((p[0] - centre[0]) / size, (p[1] - centre[1]) / size);
            o[0] = -dy * u + dx * v;
            o[1] = -dx * u - dy * v;
        }
    }
    if out.iter().any(|v| !v.is_finite()) {
        return [0.0; SIGN_INPUTS];
    }
    out
}

/// The shortest image torso, as a share of the figure's root-mean-square size, whose direction
/// turns the sign network's inputs upright.
pub const MIN_TORSO_FOR_ROLL: f64 = 0.25;

/// SHA-256 over the bits of every feature of the canonical poses, and of the sign network's inputs
/// for windows of their images. Stored in the model file: a change to the feature code without a
/// new [`FEATURE_VERSION`] shows up as a mismatch.
pub fn feature_fingerprint() -> [u8; 32] {
    fingerprint_of(
        &|pose| {
            let mut v = upper_features(pose).to_vec();
            v.extend(lower_features(pose));
            v.extend(coupling_features(pose));
            v
        },
        &window_inputs,
    )
}

/// The fingerprint of any feature functions: all features of a pose, concatenated, and the sign
/// network's inputs of a window.
fn fingerprint_of(
    features: &dyn Fn(&Pose) -> Vec<f64>,
    sign_inputs: &dyn Fn([&Points2; SIGN_WINDOW.len()]) -> [f64; SIGN_INPUTS],
) -> [u8; 32] {
    let mut hasher = Sha256::new();
    hasher.update(FEATURE_SET_ID.as_bytes());
    hasher.update(FEATURE_VERSION.to_le_bytes());
    let poses = canonical_poses();
    for pose in &poses {
        for v in features(pose) {
            hasher.update(v.to_bits().to_le_bytes());
        }
    }
    // Each pose seen side-on at 256 px per metre (v down), in windows of consecutive poses.
    let images: Vec<Points2> = poses.iter().map(|p| p.points.map(|q| [256.0 * q[0], -256.0 * q[1]])).collect();
    for k in 0..images.len() {
        let window = std::array::from_fn(|i| &images[(k + i) % images.len()]);
        for v in sign_inputs(window) {
            hasher.update(v.to_bits().to_le_bytes());
        }
    }
    hasher.finalize().into()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use pointlight_maths::mat3::from_quaternion;
    use pointlight_skeleton::Joint;

    /// A standing, slightly twisted pose with dyadic coordinates (sums and halves are exact).
    pub(crate) fn dyadic_pose(variant: u32) -> Pose {
        let v = variant as f64 / 128.0;
        let mut p = [[0.0; 3]; JOINT_COUNT];
        p[Joint::LeftShoulder.index()] = [-0.1875, 1.5, 0.0625 + v];
        p[Joint::RightShoulder.index()] = [0.1875, 1.4375, -0.03125];
        p[Joint::LeftElbow.index()] = [-0.25, 1.25, 0.125];
        p[Joint::RightElbow.index()] = [0.3125, 1.1875 + v, 0.0625];
        p[Joint::LeftWrist.index()] = [-0.1875, 1.0, 0.3125];
        p[Joint::RightWrist.index()] = [0.375, 0.9375, -0.125 + v];
        p[Joint::LeftHip.index()] = [-0.125, 0.9375, 0.03125];
        p[Joint::RightHip.index()] = [0.125, 0.9375 - v, -0.0625];
        p[Joint::LeftKnee.index()] = [-0.15625, 0.5, 0.1875];
        p[Joint::RightKnee.index()] = [0.125 + v, 0.5, -0.0625];
        p[Joint::LeftAnkle.index()] = [-0.1875, 0.0625, 0.0];
        p[Joint::RightAnkle.index()] = [0.125, 0.0625, -0.25];
        Pose::new(p)
    }

    pub(crate) fn transform(pose: &Pose, m: [[f64; 3]; 3], shift: Point3) -> Pose {
        let mut points = pose.points;
        for p in &mut points {
            let q = *p;
            for (r, out) in p.iter_mut().enumerate() {
                *out = m[r][0] * q[0] + m[r][1] * q[1] + m[r][2] * q[2] + shift[r];
            }
        }
        Pose::new(points)
    }

    fn all_features(pose: &Pose) -> Vec<f64> {
        let mut v = upper_features(pose).to_vec();
        v.extend(lower_features(pose));
        v.extend(coupling_features(pose));
        v
    }

    #[test]
    fn features_match_a_hand_built_frame() {
        // Upright torso, shoulder line along +x: the body frame is the world frame, so
        // features are the plain unit directions.
        let mut pose = dyadic_pose(0);
        let mut p = pose.points;
        p[Joint::LeftShoulder.index()] = [-0.25, 1.5, 0.0];
        p[Joint::RightShoulder.index()] = [0.25, 1.5, 0.0];
        p[Joint::LeftHip.index()] = [-0.125, 1.0, 0.0];
        p[Joint::RightHip.index()] = [0.125, 1.0, 0.0];
        p[Joint::LeftElbow.index()] = [-0.25, 1.5, 0.5]; // straight forward (+z)
        pose = Pose::new(p);
        let up = upper_features(&pose);
        assert_eq!(&up[0..3], &[0.0, 0.0, 1.0]);
        // Left forearm from elbow (-0.25,1.5,0.5) to wrist (-0.1875,1.0,0.3125).
        let d: [f64; 3] = [0.0625, -0.5, -0.1875];
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        for i in 0..3 {
            assert!((up[3 + i] - d[i] / n).abs() < 1e-15);
        }
        assert_eq!(coupling_features(&pose), [1.0, 0.0, 0.0]);
    }

    #[test]
    fn features_are_unit_directions_invariant_to_rotation_and_translation() {
        let pose = dyadic_pose(3);
        let base = all_features(&pose);
        for chunk in base.chunks(3) {
            assert!((chunk.iter().map(|v| v * v).sum::<f64>() - 1.0).abs() < 1e-14);
        }
        let quats = [[1.0, 0.2, -0.3, 0.5], [0.1, 1.0, 0.0, 0.0], [0.3, -0.7, 0.2, 0.9], [0.0, 0.0, 1.0, 0.0]];
        for q in quats {
            let moved = transform(&pose, from_quaternion(q), [1.5, -0.25, 3.0]);
            for (a, b) in all_features(&moved).iter().zip(&base) {
                assert!((a - b).abs() < 1e-12, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn reflection_negates_body_frame_depth() {
        // A reflection keeps x and y components and negates z (the frame is rebuilt right-handed).
        let pose = dyadic_pose(1);
        let reflected = transform(&pose, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]], [0.0; 3]);
        let (a, b) = (all_features(&pose), all_features(&reflected));
        for (ca, cb) in a.chunks(3).zip(b.chunks(3)) {
            assert!((ca[0] - cb[0]).abs() < 1e-15 && (ca[1] - cb[1]).abs() < 1e-15);
            assert!((ca[2] + cb[2]).abs() < 1e-15);
        }
        assert!(a.chunks(3).any(|c| c[2].abs() > 0.05), "the test pose must have depth");
    }

    #[test]
    fn mirroring_swaps_limbs_and_negates_body_x_bit_exactly() {
        for variant in 0..8 {
            let pose = dyadic_pose(variant);
            // Make coordinates non-dyadic too, so the exactness is not an accident of easy numbers.
            let pose = transform(&pose, from_quaternion([0.9, 0.1 * variant as f64, -0.3, 0.2]), [0.1, 0.0, 0.7]);
            let m = pose.mirrored();
            let flip_x = |c: &[f64]| [-c[0], c[1], c[2]];
            for (features, mirrored) in
                [(upper_features(&pose), upper_features(&m)), (lower_features(&pose), lower_features(&m))]
            {
                // Limb order: left proximal, left distal, right proximal, right distal.
                let expected: Vec<f64> =
                    [2, 3, 0, 1].iter().flat_map(|&l| flip_x(&features[3 * l..3 * l + 3])).collect();
                assert_eq!(mirrored.to_vec(), expected);
            }
            let c = coupling_features(&pose);
            assert_eq!(coupling_features(&m), [c[0], -c[1], -c[2]]);
        }
    }

    #[test]
    fn each_feature_set_reads_only_its_segments() {
        let pose = dyadic_pose(2);
        let (up, low, cp) = (upper_features(&pose), lower_features(&pose), coupling_features(&pose));
        // Move the legs: upper and coupling features are bit-identical.
        let mut p = pose.points;
        for j in [Joint::LeftKnee, Joint::RightKnee, Joint::LeftAnkle, Joint::RightAnkle] {
            p[j.index()][2] += 0.375;
        }
        let legs_moved = Pose::new(p);
        assert_eq!(upper_features(&legs_moved), up);
        assert_eq!(coupling_features(&legs_moved), cp);
        assert_ne!(lower_features(&legs_moved), low);
        // Move the arms: lower and coupling unchanged.
        let mut p = pose.points;
        for j in [Joint::LeftElbow, Joint::RightElbow, Joint::LeftWrist, Joint::RightWrist] {
            p[j.index()][0] -= 0.25;
        }
        let arms_moved = Pose::new(p);
        assert_eq!(lower_features(&arms_moved), low);
        assert_eq!(coupling_features(&arms_moved), cp);
        assert_ne!(upper_features(&arms_moved), up);
    }

    #[test]
    fn fingerprint_is_stable_and_sensitive() {
        assert_eq!(feature_fingerprint(), feature_fingerprint());
        assert_eq!(feature_fingerprint(), fingerprint_of(&all_features, &window_inputs));
        // The canonical poses are not degenerate: every feature is finite.
        for pose in canonical_poses() {
            assert!(all_features(&pose).iter().all(|v| v.is_finite()));
        }
        // A one-ulp change of one feature, or a change of feature order, changes the fingerprint.
        let nudged = |pose: &Pose| {
            let mut v = all_features(pose);
            v[7] = f64::from_bits(v[7].to_bits() + 1);
            v
        };
        assert_ne!(fingerprint_of(&nudged, &window_inputs), feature_fingerprint());
        let reordered = |pose: &Pose| {
            let mut v = all_features(pose);
            v.swap(0, 1);
            v
        };
        assert_ne!(fingerprint_of(&reordered, &window_inputs), feature_fingerprint());
        // So does a one-ulp change of one input of the sign network.
        let nudged_inputs = |window: [&Points2; SIGN_WINDOW.len()]| {
            let mut v = window_inputs(window);
            v[30] = f64::from_bits(v[30].to_bits() + 1);
            v
        };
        assert_ne!(fingerprint_of(&all_features, &nudged_inputs), feature_fingerprint());
    }
}
