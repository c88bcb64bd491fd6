//! Bone-length statistics of the training data: the default segment lengths of `reconstruct`,
//! and the proportions of every distinct body.

use crate::proportions::ProportionPrior;
use pointlight_skeleton::{Pose, Segment, SEGMENT_COUNT};

/// Mean and standard deviation of each segment's length, in [`Segment`] order, metres, over the
/// poses of the takes that make the default body; and the proportion prior of all the bodies.
#[derive(Clone, Debug, PartialEq)]
pub struct BoneLengthStats {
    /// Mean length of each segment.
    pub mean: [f64; SEGMENT_COUNT],
    /// Standard deviation of each segment's length over the training poses.
    pub std: [f64; SEGMENT_COUNT],
    /// The proportions of the training data's distinct bodies, when it has enough of them.
    pub proportions: Option<ProportionPrior>,
}

impl BoneLengthStats {
    /// Two-pass mean and population standard deviation over `poses` (None when empty).
    pub fn from_poses<'a>(poses: impl Iterator<Item = &'a Pose> + Clone) -> Option<BoneLengthStats> {
        let n = poses.clone().count();
        if n == 0 {
            return None;
        }
        let mut mean = [0.0; SEGMENT_COUNT];
        for pose in poses.clone() {
            for s in Segment::ALL {
                mean[s.index()] += pose.segment_length(s);
            }
        }
        mean.iter_mut().for_each(|m| *m /= n as f64);
        let mut std = [0.0; SEGMENT_COUNT];
        for pose in poses {
            for s in Segment::ALL {
                let d = pose.segment_length(s) - mean[s.index()];
                std[s.index()] += d * d;
            }
        }
        std.iter_mut().for_each(|v| *v = (*v / n as f64).sqrt());
        Some(BoneLengthStats { mean, std, proportions: None })
    }

    /// Mean length of `segment`, metres.
    pub fn mean_of(&self, segment: Segment) -> f64 {
        self.mean[segment.index()]
    }

    /// Standard deviation of `segment`'s length, metres.
    pub fn std_of(&self, segment: Segment) -> f64 {
        self.std[segment.index()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::tests::dyadic_pose;

    #[test]
    fn matches_direct_formula() {
        let poses: Vec<Pose> = (0..5).map(dyadic_pose).collect();
        let stats = BoneLengthStats::from_poses(poses.iter()).unwrap();
        for s in Segment::ALL {
            let lengths: Vec<f64> = poses.iter().map(|p| p.segment_length(s)).collect();
            let mean = lengths.iter().sum::<f64>() / 5.0;
            let var = lengths.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / 5.0;
            assert!((stats.mean_of(s) - mean).abs() < 1e-15);
            assert!((stats.std_of(s) - var.sqrt()).abs() < 1e-15);
        }
        // Identical poses: zero spread.
        let same = [dyadic_pose(1); 3];
        assert!(BoneLengthStats::from_poses(same.iter()).unwrap().std.iter().all(|v| *v < 1e-15));
        assert_eq!(BoneLengthStats::from_poses([].iter()), None);
    }
}
