//! Error measures between predicted and true poses, all in metres (the report converts to mm).
//!
//! - [`mpjpe_root`]: mean per-joint position error after moving both mid-hips to the origin.
//! - [`mpjpe_procrustes`]: the same after the best *similarity* transform (rotation, uniform
//!   scale, translation; no reflection) of the prediction onto the truth (Horn's quaternion method).
//! - [`SignTally`]: depth-sign accuracy on segments clearly out of the image plane.
//! - [`acceleration_error`]: jitter, the mean norm of the difference of second differences.

use pointlight_maths::mat3::{apply, from_quaternion};
use pointlight_maths::vec3::{dot, norm, sub};
use pointlight_skeleton::{Point3, Pose, Segment, JOINT_COUNT, SEGMENT_COUNT};

/// A segment counts for sign accuracy when its true depth extent exceeds this share of its length:
/// nearly-flat segments have no meaningful sign. The sign network's training accuracy counts the same.
pub use pointlight_prior::signs::COUNTED_DEPTH_SHARE as SIGN_DEPTH_SHARE;

/// Mean per-joint distance after root (mid-hip) alignment.
pub fn mpjpe_root(pred: &Pose, truth: &Pose) -> f64 {
    mean_distance(&pred.root_relative(), &truth.root_relative())
}

/// Mean per-joint distance after the best similarity transform of `pred` onto `truth`.
pub fn mpjpe_procrustes(pred: &Pose, truth: &Pose) -> f64 {
    mean_distance(&procrustes_align(pred, truth), truth)
}

/// `pred` moved by the rotation, uniform scale and translation that minimise the sum of squared
/// distances to `truth`. Rotations only (det = +1): a depth-reflected prediction stays wrong.
pub fn procrustes_align(pred: &Pose, truth: &Pose) -> Pose {
    let aligned = align(&pred.points, &truth.points, true);
    Pose::new(std::array::from_fn(|j| aligned[j]))
}

/// Points `pred` moved onto `truth` (the same number) by the best rotation and translation, and
/// with `with_scale` a uniform scale (Horn's quaternion method).
pub fn align(pred: &[Point3], truth: &[Point3], with_scale: bool) -> Vec<Point3> {
    let (cp, ct) = (centroid(pred), centroid(truth));
    let x: Vec<Point3> = pred.iter().map(|p| sub(*p, cp)).collect();
    let y: Vec<Point3> = truth.iter().map(|p| sub(*p, ct)).collect();
    // Cross-covariance S[a][b] = Σ x_a y_b, then Horn's symmetric 4 × 4 matrix.
    let mut s = [[0.0; 3]; 3];
    for (xi, yi) in x.iter().zip(&y) {
        for a in 0..3 {
            for b in 0..3 {
                s[a][b] += xi[a] * yi[b];
            }
        }
    }
    let n = [
        [s[0][0] + s[1][1] + s[2][2], s[1][2] - s[2][1], s[2][0] - s[0][2], s[0][1] - s[1][0]],
        [s[1][2] - s[2][1], s[0][0] - s[1][1] - s[2][2], s[0][1] + s[1][0], s[2][0] + s[0][2]],
        [s[2][0] - s[0][2], s[0][1] + s[1][0], -s[0][0] + s[1][1] - s[2][2], s[1][2] + s[2][1]],
        [s[0][1] - s[1][0], s[2][0] + s[0][2], s[1][2] + s[2][1], -s[0][0] - s[1][1] + s[2][2]],
    ];
    let r = from_quaternion(largest_eigenvector(n));
    let rotated: Vec<Point3> = x.iter().map(|p| apply(&r, *p)).collect();
    let num: f64 = rotated.iter().zip(&y).map(|(a, b)| dot(*a, *b)).sum();
    let den: f64 = x.iter().map(|p| dot(*p, *p)).sum();
    let scale = if with_scale && den > 0.0 { num / den } else { 1.0 };
    rotated.iter().map(|p| [ct[0] + scale * p[0], ct[1] + scale * p[1], ct[2] + scale * p[2]]).collect()
}

/// A segment's sign in one frame: not counted (nearly in the image plane), right or wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// Nearly in the image plane: no meaningful sign.
    Uncounted,
    /// The prediction's depth extent has the true sign.
    Right,
    /// The prediction's depth extent has the other sign.
    Wrong,
}

/// `pred`'s depth sign of every segment against `truth`'s, as [`SignTally`] counts them.
pub fn marks(pred: &Pose, truth: &Pose) -> [Mark; SEGMENT_COUNT] {
    Segment::ALL.map(|segment| mark(pred.segment_vector(segment)[2], truth, segment))
}

/// A predicted depth sign of `segment` (that of `predicted`: its Δz, or any value of the same sign)
/// against `truth`'s.
pub fn mark(predicted: f64, truth: &Pose, segment: Segment) -> Mark {
    let t = truth.segment_vector(segment)[2];
    if t.abs() <= SIGN_DEPTH_SHARE * truth.segment_length(segment) {
        Mark::Uncounted
    } else if predicted * t > 0.0 {
        Mark::Right
    } else {
        Mark::Wrong
    }
}

/// Correct and counted depth signs, summed over frames.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SignTally {
    /// Segments whose predicted sign matched.
    pub correct: usize,
    /// Segments counted.
    pub counted: usize,
}

impl SignTally {
    /// Adds one frame: every segment whose true |Δz| exceeds [`SIGN_DEPTH_SHARE`] of its length
    /// is counted, and is correct when the prediction's Δz has the same strict sign.
    pub fn add(&mut self, pred: &Pose, truth: &Pose) {
        for mark in marks(pred, truth) {
            self.counted += usize::from(mark != Mark::Uncounted);
            self.correct += usize::from(mark == Mark::Right);
        }
    }

    /// Adds another tally.
    pub fn merge(&mut self, other: SignTally) {
        self.correct += other.correct;
        self.counted += other.counted;
    }

    /// Share of counted segments with the right sign (NaN when none was counted).
    pub fn accuracy(&self) -> f64 {
        self.correct as f64 / self.counted as f64
    }
}

/// Sum and count of per-joint acceleration errors over a sequence (root-relative poses):
/// `|(p[t+1] − 2p[t] + p[t−1]) − (q[t+1] − 2q[t] + q[t−1])|` per joint and inner frame.
pub fn acceleration_error(pred: &[Pose], truth: &[Pose]) -> (f64, usize) {
    assert_eq!(pred.len(), truth.len(), "prediction and truth must have the same frames");
    let rel = |s: &[Pose]| s.iter().map(Pose::root_relative).collect::<Vec<_>>();
    let (p, q) = (rel(pred), rel(truth));
    let mut sum = 0.0;
    let mut count = 0;
    for t in 1..p.len().saturating_sub(1) {
        for j in 0..JOINT_COUNT {
            let mut d = [0.0; 3];
            for (k, dk) in d.iter_mut().enumerate() {
                let ap = p[t + 1].points[j][k] - 2.0 * p[t].points[j][k] + p[t - 1].points[j][k];
                let aq = q[t + 1].points[j][k] - 2.0 * q[t].points[j][k] + q[t - 1].points[j][k];
                *dk = ap - aq;
            }
            sum += norm(d);
            count += 1;
        }
    }
    (sum, count)
}

fn mean_distance(a: &Pose, b: &Pose) -> f64 {
    a.points.iter().zip(&b.points).map(|(p, q)| norm(sub(*p, *q))).sum::<f64>() / JOINT_COUNT as f64
}

fn centroid(points: &[Point3]) -> Point3 {
    let mut c = [0.0; 3];
    for p in points {
        for k in 0..3 {
            c[k] += p[k] / points.len() as f64;
        }
    }
    c
}

/// Eigenvector of the largest eigenvalue of a symmetric 4 × 4 matrix.
fn largest_eigenvector(a: [[f64; 4]; 4]) -> [f64; 4] {
    let (values, v) = pointlight_maths::eigen::symmetric(a);
    let best = (0..4).max_by(|&i, &j| values[i].total_cmp(&values[j])).unwrap_or(0);
    [v[0][best], v[1][best], v[2][best], v[3][best]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::rotation_yaw_pitch_roll;
    use pointlight_maths::mat3::Mat3;

    fn sample_pose() -> Pose {
        Pose::new(pointlight_testkit::irregular_points())
    }

    fn transform(pose: &Pose, r: &Mat3, scale: f64, shift: Point3) -> Pose {
        let mut out = *pose;
        for p in &mut out.points {
            let q = apply(r, *p);
            *p = [scale * q[0] + shift[0], scale * q[1] + shift[1], scale * q[2] + shift[2]];
        }
        out
    }

    #[test]
    fn mpjpe_of_a_known_offset() {
        let truth = sample_pose();
        let mut pred = truth;
        // A constant shift disappears after root alignment.
        for p in &mut pred.points {
            p[0] += 0.7;
            p[2] -= 0.2;
        }
        assert!(mpjpe_root(&pred, &truth) < 1e-12);
        // Moving one joint (not a hip) by 12 cm costs 12 cm / 12 joints = 1 cm.
        pred.points[pointlight_skeleton::Joint::LeftWrist.index()][1] += 0.12;
        assert!((mpjpe_root(&pred, &truth) - 0.01).abs() < 1e-12);
    }

    #[test]
    fn procrustes_of_a_rotated_scaled_copy_is_zero() {
        let truth = sample_pose();
        let r = rotation_yaw_pitch_roll(2.3, -0.4, 0.9);
        let pred = transform(&truth, &r, 1.7, [3.0, -1.0, 0.5]);
        assert!(mpjpe_root(&pred, &truth) > 0.1, "the copy must differ before alignment");
        assert!(mpjpe_procrustes(&pred, &truth) < 1e-9);
    }

    #[test]
    fn procrustes_does_not_undo_a_reflection_and_beats_other_rotations() {
        let truth = sample_pose();
        let mut reflected = truth;
        for p in &mut reflected.points {
            p[2] = -p[2];
        }
        assert!(mpjpe_procrustes(&reflected, &truth) > 1e-3, "a reflection is not a rotation");
        // Procrustes minimises the sum of squared distances: compare that.
        let sq = |a: Point3, b: Point3| dot(sub(a, b), sub(a, b));
        let fitted = procrustes_align(&reflected, &truth);
        let aligned: f64 = fitted.points.iter().zip(&truth.points).map(|(a, b)| sq(*a, *b)).sum();
        // Brute-force reference: no rotation on a coarse grid (with the optimal scale and
        // centroid translation applied by the same formula) does better.
        let (cp, ct) = (centroid(&reflected.points), centroid(&truth.points));
        for i in 0..12 {
            for j in 0..6 {
                for k in 0..12 {
                    let r = rotation_yaw_pitch_roll(i as f64 * 0.52, j as f64 * 0.52 - 1.3, k as f64 * 0.52);
                    let x: Vec<Point3> = reflected.points.iter().map(|p| apply(&r, sub(*p, cp))).collect();
                    let y: Vec<Point3> = truth.points.iter().map(|p| sub(*p, ct)).collect();
                    let s = x.iter().zip(&y).map(|(a, b)| dot(*a, *b)).sum::<f64>()
                        / x.iter().map(|a| dot(*a, *a)).sum::<f64>();
                    let s = s.max(0.0); // a negative scale would be a reflection
                    let err: f64 = x.iter().zip(&y).map(|(a, b)| sq([s * a[0], s * a[1], s * a[2]], *b)).sum();
                    assert!(aligned <= err + 1e-9, "grid rotation beat Procrustes: {err} < {aligned}");
                }
            }
        }
    }

    #[test]
    fn sign_accuracy_on_a_hand_made_case() {
        use pointlight_skeleton::Joint::*;
        let mut points = [[0.0; 3]; JOINT_COUNT];
        points[LeftHip.index()] = [-0.1, 1.0, 0.0];
        points[RightHip.index()] = [0.1, 1.0, 0.0];
        points[LeftShoulder.index()] = [-0.2, 1.5, 0.0];
        points[RightShoulder.index()] = [0.2, 1.5, 0.0];
        points[LeftElbow.index()] = [-0.2, 1.2, 0.2]; // upper arm: Δz = +0.2 of length ~0.36: counted
        points[LeftWrist.index()] = [-0.2, 0.95, 0.21]; // forearm: Δz = 0.01: not counted
        points[RightElbow.index()] = [0.2, 1.2, -0.25]; // counted
        points[RightWrist.index()] = [0.2, 1.0, -0.25];
        points[LeftKnee.index()] = [-0.1, 0.55, 0.0];
        points[LeftAnkle.index()] = [-0.1, 0.1, 0.0];
        points[RightKnee.index()] = [0.1, 0.55, 0.3]; // thigh counted
        points[RightAnkle.index()] = [0.1, 0.1, 0.3];
        let truth = Pose::new(points);
        let mut pred = truth;
        pred.points[RightElbow.index()][2] = 0.25; // right upper arm flipped (and forearm stays flat)
        pred.points[RightWrist.index()][2] = 0.25;
        let mut tally = SignTally::default();
        tally.add(&pred, &truth);
        assert_eq!(tally, SignTally { correct: 2, counted: 3 });
        // A flat prediction gets no counted sign right.
        let mut flat = truth;
        for p in &mut flat.points {
            p[2] = 0.0;
        }
        let mut zero = SignTally::default();
        zero.add(&flat, &truth);
        assert_eq!(zero, SignTally { correct: 0, counted: 3 });
        assert!((tally.accuracy() - 2.0 / 3.0).abs() < 1e-15);
    }

    #[test]
    fn acceleration_error_of_a_parabolic_wobble() {
        // Truth still; prediction's left wrist follows x = t²/2 · a: second difference a everywhere.
        let truth = vec![sample_pose(); 6];
        let a = 0.004;
        let pred: Vec<Pose> = (0..6)
            .map(|t| {
                let mut p = sample_pose();
                p.points[pointlight_skeleton::Joint::LeftWrist.index()][0] += a * (t * t) as f64 / 2.0;
                p
            })
            .collect();
        let (sum, count) = acceleration_error(&pred, &truth);
        assert_eq!(count, 4 * JOINT_COUNT);
        assert!((sum / count as f64 - a / JOINT_COUNT as f64).abs() < 1e-15);
        // A constant velocity drift has no acceleration.
        let drift: Vec<Pose> = (0..6)
            .map(|t| {
                let mut p = sample_pose();
                p.points[0][1] += 0.01 * t as f64;
                p
            })
            .collect();
        assert!(acceleration_error(&drift, &truth).0 < 1e-12);
    }
}
