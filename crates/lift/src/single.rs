//! Scoring the 2048 configurations of one frame through the factored prior.
//!
//! 64 upper + 2 × 32 lower + 8 coupling = 136 partial evaluations; any configuration's log-prior is
//! then `upper[u] + lower[torso(u)][l] + coupling[torso, shoulders, hips]`.

use crate::pattern::{
    SignPattern, HIPS_MASK, LOWER_BITS, LOWER_COUNT, SHOULDERS_MASK, SIGN_PATTERNS, TORSO_MASK, UPPER_BITS, UPPER_COUNT,
};
use crate::{FactoredPrior, FrameCandidates, Points2};
use pointlight_prior::signs::sign_log_probability;
use pointlight_skeleton::{Pose, Segment, JOINT_COUNT, SEGMENT_COUNT};
use rayon::prelude::*;

/// Partial prior evaluations of one frame: everything needed to score all 2048 configurations.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameScores {
    /// Indexed by the upper configuration `u`.
    pub upper: [f64; UPPER_COUNT],
    /// Indexed by the torso bit, then `l`.
    pub lower: [[f64; LOWER_COUNT]; 2],
    /// Indexed by `torso | shoulders << 1 | hips << 2`.
    pub coupling: [f64; 8],
}

/// Number of partial prior evaluations per frame.
pub const PARTIAL_EVALUATIONS: usize = UPPER_COUNT + 2 * LOWER_COUNT + 8;

impl FrameScores {
    /// Scores every partial pose of `frame` under `prior`, once.
    pub fn new(prior: &impl FactoredPrior, frame: &FrameCandidates) -> FrameScores {
        // On the stack and filled in place: this runs once per frame, and heap allocations and
        // pose copies were a measurable share of it.
        let mut upper_poses = [Pose::new([[0.0; 3]; JOINT_COUNT]); UPPER_COUNT];
        let mut lower_poses = [Pose::new([[0.0; 3]; JOINT_COUNT]); 2 * LOWER_COUNT];
        let mut coupling_poses = [Pose::new([[0.0; 3]; JOINT_COUNT]); 8];
        for (u, pose) in upper_poses.iter_mut().enumerate() {
            frame.fill_pose(SignPattern { upper: u, lower: 0 }, pose);
        }
        for (i, pose) in lower_poses.iter_mut().enumerate() {
            frame.fill_pose(SignPattern { upper: i / LOWER_COUNT, lower: i % LOWER_COUNT }, pose);
        }
        for (i, pose) in coupling_poses.iter_mut().enumerate() {
            frame.fill_pose(SignPattern { upper: i & 3, lower: i >> 2 }, pose);
        }
        let mut scores = FrameScores { upper: [0.0; UPPER_COUNT], lower: [[0.0; LOWER_COUNT]; 2], coupling: [0.0; 8] };
        prior.upper_terms(&upper_poses, &mut scores.upper);
        prior.lower_terms(&lower_poses, scores.lower.as_flattened_mut());
        prior.coupling_terms(&coupling_poses, &mut scores.coupling);
        scores
    }

    /// The log-prior of one configuration.
    #[inline]
    pub fn log_prior(&self, config: SignPattern) -> f64 {
        let (u, l) = (config.upper, config.lower);
        self.upper[u] + self.lower[u & TORSO_MASK][l] + self.coupling[coupling_index(u, l)]
    }

    /// Adds `weight` × the sign network's log-probability of each configuration's signs, from
    /// the frame's per-segment `logits` (pointing towards the camera): each segment's term goes
    /// to the partial that holds its bit, so the sum stays factored.
    pub fn add_sign_evidence(&mut self, logits: &[f64; SEGMENT_COUNT], weight: f64) {
        let table = SignTable::new(logits);
        let term = |bits: usize, segments: &[Segment]| -> f64 {
            weight * segments.iter().enumerate().map(|(i, s)| table.of(*s, bits >> i & 1 == 0)).sum::<f64>()
        };
        for (u, score) in self.upper.iter_mut().enumerate() {
            *score += term(u, &UPPER_BITS);
        }
        // The lower bits' term does not depend on the torso bit that picks the row.
        for l in 0..LOWER_COUNT {
            let added = term(l, &LOWER_BITS);
            for row in &mut self.lower {
                row[l] += added;
            }
        }
    }

    /// All 2048 log-priors, indexed by [`SignPattern::index`].
    pub fn all(&self) -> Vec<f64> {
        (0..SIGN_PATTERNS).map(|i| self.log_prior(SignPattern::from_index(i))).collect()
    }

    /// The most likely configuration (ties: the lowest [`SignPattern::index`]), found per
    /// (torso, shoulders, hips) triple: the best arms given torso and shoulders, the best legs
    /// given torso and hips, plus the coupling.
    pub fn best(&self) -> (SignPattern, f64) {
        let mut best: Option<(SignPattern, f64)> = None;
        for triple in 0..8 {
            let (t, sh, h) = (triple & 1, triple >> 1 & 1, triple >> 2);
            let u = first_max((0..16).map(|arms| t | sh << 1 | arms << 2), |u| self.upper[u]);
            let l = first_max((0..16).map(|legs| h | legs << 1), |l| self.lower[t][l]);
            let candidate =
                (SignPattern { upper: u, lower: l }, self.upper[u] + self.lower[t][l] + self.coupling[triple]);
            best = match best {
                Some(b) if b.1 > candidate.1 || (b.1 == candidate.1 && b.0.index() < candidate.0.index()) => Some(b),
                _ => Some(candidate),
            };
        }
        best.expect("eight triples")
    }

    /// The `k` most likely configurations, best first (ties in index order).
    pub fn top_k(&self, k: usize) -> Vec<(SignPattern, f64)> {
        let all = self.all();
        let mut order: Vec<usize> = (0..SIGN_PATTERNS).collect();
        order.sort_by(|a, b| all[*b].total_cmp(&all[*a]).then(a.cmp(b)));
        order.into_iter().take(k).map(|i| (SignPattern::from_index(i), all[i])).collect()
    }
}

/// The first item with the largest score (indices increase along `items`, so ties go to the lowest).
fn first_max(items: impl Iterator<Item = usize>, score: impl Fn(usize) -> f64) -> usize {
    let mut best: Option<(usize, f64)> = None;
    for i in items {
        let s = score(i);
        if best.is_none_or(|(_, b)| s > b) {
            best = Some((i, s));
        }
    }
    best.expect("a non-empty set").0
}

/// Every frame's scores under `prior`, with the prior's sign evidence from `clip` (the frames'
/// 2D joints and their frame rate) added at `sign_weight` when the prior has a sign model and the
/// weight is positive; the network's logits are returned when they were added (see
/// [`sign_evidence`]).
pub fn frame_scores(
    prior: &(impl FactoredPrior + Sync),
    frames: &[FrameCandidates],
    clip: (&[Points2], f64),
    sign_weight: f64,
) -> (Vec<FrameScores>, Option<Vec<[f64; SEGMENT_COUNT]>>) {
    let mut scores: Vec<FrameScores> = frames.par_iter().map(|c| FrameScores::new(prior, c)).collect();
    let logits = if sign_weight > 0.0 { prior.sign_logits(clip.0, clip.1) } else { None };
    if let Some(logits) = &logits {
        scores.par_iter_mut().zip(logits).for_each(|(s, z)| s.add_sign_evidence(z, sign_weight));
    }
    (scores, logits)
}

/// `weight` × the sign network's log-probability of `config`'s signs from one frame's `logits`:
/// what [`FrameScores::add_sign_evidence`] adds to that configuration's score.
pub fn sign_evidence(logits: &[f64; SEGMENT_COUNT], weight: f64, config: SignPattern) -> f64 {
    weight * config.signs().iter().zip(logits).map(|(sign, z)| sign_log_probability(*z, *sign > 0)).sum::<f64>()
}

/// Each segment's log-probability of either sign from its logit, computed once per frame: the
/// partials sum them over 64 + 32 configurations.
struct SignTable([[f64; 2]; SEGMENT_COUNT]);

impl SignTable {
    fn new(logits: &[f64; SEGMENT_COUNT]) -> SignTable {
        SignTable(logits.map(|z| [sign_log_probability(z, false), sign_log_probability(z, true)]))
    }

    /// log p of `segment` pointing `towards` the camera, or away.
    #[inline]
    fn of(&self, segment: Segment, towards: bool) -> f64 {
        self.0[segment.index()][usize::from(towards)]
    }
}

/// Index of the coupling term's (torso, shoulders, hips) bits.
#[inline]
pub(crate) fn coupling_index(u: usize, l: usize) -> usize {
    (u & (TORSO_MASK | SHOULDERS_MASK)) | (l & HIPS_MASK) << 2
}
