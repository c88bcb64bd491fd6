mod common;

use common::*;
use pointlight_lift::{
    Camera, FactoredPrior, FrameCandidates, FrameScores, Projection, SignPattern, PARTIAL_EVALUATIONS, SIGN_PATTERNS,
};
use pointlight_skeleton::JOINT_COUNT;
use std::cell::Cell;

/// Counts evaluations, to check the factored search stays within its budget.
struct Counting<'a> {
    inner: &'a QuadraticPrior,
    calls: Cell<usize>,
}

impl FactoredPrior for Counting<'_> {
    fn upper_term(&self, p: &pointlight_skeleton::Pose) -> f64 {
        self.calls.set(self.calls.get() + 1);
        self.inner.upper_term(p)
    }
    fn lower_term(&self, p: &pointlight_skeleton::Pose) -> f64 {
        self.calls.set(self.calls.get() + 1);
        self.inner.lower_term(p)
    }
    fn coupling_term(&self, p: &pointlight_skeleton::Pose) -> f64 {
        self.calls.set(self.calls.get() + 1);
        self.inner.coupling_term(p)
    }
}

#[test]
fn factored_search_equals_brute_force_over_all_2048_poses() {
    let lengths = lengths();
    let projection = Projection { camera: Camera::Orthographic, principal: [320.0, 240.0] };
    for seed in 0..12 {
        let prior = QuadraticPrior::random(seed);
        let mut r = rng(100 + seed);
        let clicks = random_clicks(&mut r, &lengths, 2.0);
        let scale = feasible_scale(&clicks, &[true; JOINT_COUNT], &lengths) * 1.1;
        let frame = FrameCandidates::new(&clicks, &projection, scale, &lengths);
        let counting = Counting { inner: &prior, calls: Cell::new(0) };
        let scores = FrameScores::new(&counting, &frame);
        assert_eq!(counting.calls.get(), PARTIAL_EVALUATIONS);
        assert_eq!(PARTIAL_EVALUATIONS, 136);

        // Brute force: the full prior on each of the 2048 full poses.
        let brute: Vec<f64> =
            (0..SIGN_PATTERNS).map(|i| prior.log_prior(&frame.pose(SignPattern::from_index(i)))).collect();
        for (i, b) in brute.iter().enumerate() {
            assert!((scores.log_prior(SignPattern::from_index(i)) - b).abs() < 1e-9 * b.abs().max(1.0));
        }
        // Ties (a segment at zero depth makes both of its signs one pose) go to the lowest index.
        let best = (0..SIGN_PATTERNS).fold(0, |b, i| if brute[i] > brute[b] { i } else { b });
        let (config, log_prior) = scores.best();
        assert_eq!(config, SignPattern::from_index(best), "seed {seed}");
        assert!((log_prior - brute[best]).abs() < 1e-9 * log_prior.abs().max(1.0));

        let mut order: Vec<usize> = (0..SIGN_PATTERNS).collect();
        order.sort_by(|a, b| brute[*b].total_cmp(&brute[*a]));
        let top: Vec<usize> = scores.top_k(5).iter().map(|(c, _)| c.index()).collect();
        assert_eq!(top, order[..5].to_vec());
    }
}

/// With a trained prior the factored scores come from batched f32 GMM scoring: brute force with
/// the same batch scorer on all 2048 full poses must agree exactly, and the f64 per-pose prior
/// to within the scorer's precision.
fn check_against_brute_force(prior: &pointlight_prior::Prior, seeds: std::ops::Range<u64>) {
    let lengths = lengths();
    let projection = Projection { camera: Camera::Orthographic, principal: [320.0, 240.0] };
    for seed in seeds {
        let clicks = random_clicks(&mut rng(seed), &lengths, 1.0);
        let frame = FrameCandidates::new(
            &clicks,
            &projection,
            feasible_scale(&clicks, &[true; JOINT_COUNT], &lengths),
            &lengths,
        );
        let scores = FrameScores::new(prior, &frame);
        let poses: Vec<_> = (0..SIGN_PATTERNS).map(|i| frame.pose(SignPattern::from_index(i))).collect();
        let mut terms = [vec![0.0; SIGN_PATTERNS], vec![0.0; SIGN_PATTERNS], vec![0.0; SIGN_PATTERNS]];
        prior.upper_terms(&poses, &mut terms[0]);
        prior.lower_terms(&poses, &mut terms[1]);
        prior.coupling_terms(&poses, &mut terms[2]);
        let brute: Vec<f64> = (0..SIGN_PATTERNS).map(|i| terms[0][i] + terms[1][i] + terms[2][i]).collect();
        for (i, pose) in poses.iter().enumerate() {
            assert_eq!(scores.log_prior(SignPattern::from_index(i)), brute[i], "config {i}");
            let exact = pointlight_prior::Prior::log_prior(prior, pose);
            assert!((exact - brute[i]).abs() < 1e-3 * exact.abs().max(1.0), "{exact} vs {}", brute[i]);
        }
        // Ties (a segment at zero depth makes both of its signs one pose) go to the lowest index.
        let best = (0..SIGN_PATTERNS).fold(0, |b, i| if brute[i] > brute[b] { i } else { b });
        assert_eq!(scores.best().0, SignPattern::from_index(best), "seed {seed}");
    }
}

#[test]
fn factored_search_equals_brute_force_with_a_trained_prior() {
    check_against_brute_force(&trained_prior(5), 0..8);
}

#[test]
fn factored_search_equals_brute_force_with_the_released_prior() {
    check_against_brute_force(&released_prior(), 0..8);
}

#[test]
fn sign_evidence_adds_each_configurations_sign_log_probability() {
    let lengths = lengths();
    let projection = Projection { camera: Camera::Orthographic, principal: [320.0, 240.0] };
    let prior = QuadraticPrior::random(3);
    let clicks = random_clicks(&mut rng(7), &lengths, 2.0);
    let scale = feasible_scale(&clicks, &[true; JOINT_COUNT], &lengths) * 1.1;
    let frame = FrameCandidates::new(&clicks, &projection, scale, &lengths);
    let before = FrameScores::new(&prior, &frame);
    let logits: [f64; pointlight_skeleton::SEGMENT_COUNT] = std::array::from_fn(|s| 1.5 - 0.4 * s as f64);
    let weight = 0.75;
    let mut after = before.clone();
    after.add_sign_evidence(&logits, weight);
    // Brute force: every configuration's signs, each segment's log σ(±logit), summed.
    for i in 0..SIGN_PATTERNS {
        let config = SignPattern::from_index(i);
        let evidence: f64 =
            config.signs().iter().zip(&logits).map(|(sign, z)| -(1.0 + (-f64::from(*sign) * z).exp()).ln()).sum();
        assert!((pointlight_lift::sign_evidence(&logits, weight, config) - weight * evidence).abs() < 1e-9);
        let expected = before.log_prior(config) + weight * evidence;
        assert!((after.log_prior(config) - expected).abs() < 1e-9, "configuration {i}");
    }
    // Evidence for every segment pointing towards the camera makes all-towards (index 0) win
    // once it is strong enough.
    after = before.clone();
    after.add_sign_evidence(&[20.0; pointlight_skeleton::SEGMENT_COUNT], 10.0);
    assert_eq!(after.best().0, SignPattern::from_index(0));
}

/// A prior with an opinion on the signs: every segment towards the camera at odds e².
struct Opinionated(QuadraticPrior);

impl FactoredPrior for Opinionated {
    fn upper_term(&self, p: &pointlight_skeleton::Pose) -> f64 {
        self.0.upper_term(p)
    }
    fn lower_term(&self, p: &pointlight_skeleton::Pose) -> f64 {
        self.0.lower_term(p)
    }
    fn coupling_term(&self, p: &pointlight_skeleton::Pose) -> f64 {
        self.0.coupling_term(p)
    }
    fn sign_logits(
        &self,
        frames: &[pointlight_lift::Points2],
        _fps: f64,
    ) -> Option<Vec<[f64; pointlight_skeleton::SEGMENT_COUNT]>> {
        Some(vec![[2.0; pointlight_skeleton::SEGMENT_COUNT]; frames.len()])
    }
}

#[test]
fn frame_scores_add_the_priors_sign_evidence_only_at_a_positive_weight() {
    let lengths = lengths();
    let projection = Projection { camera: Camera::Orthographic, principal: [320.0, 240.0] };
    let prior = Opinionated(QuadraticPrior::random(5));
    let clicks: Vec<_> = (0..3).map(|i| random_clicks(&mut rng(20 + i), &lengths, 2.0)).collect();
    let scale = feasible_scale(&clicks[0], &[true; JOINT_COUNT], &lengths) * 1.5;
    let frames: Vec<FrameCandidates> =
        clicks.iter().map(|c| FrameCandidates::new(c, &projection, scale, &lengths)).collect();
    let (plain, none) = pointlight_lift::frame_scores(&prior, &frames, (&clicks, 30.0), 0.0);
    assert!(none.is_none());
    let (with, logits) = pointlight_lift::frame_scores(&prior, &frames, (&clicks, 30.0), 0.5);
    let logits = logits.expect("the prior has a sign model");
    for ((frame, plain), (with, z)) in frames.iter().zip(&plain).zip(with.iter().zip(&logits)) {
        assert_eq!(*plain, FrameScores::new(&prior, frame));
        let mut expected = plain.clone();
        expected.add_sign_evidence(z, 0.5);
        assert_eq!(*with, expected);
    }
    // The same prior without the sign model's opinion scores as the plain one.
    let (bare, none) = pointlight_lift::frame_scores(&prior.0, &frames, (&clicks, 30.0), 0.5);
    assert!(none.is_none());
    assert_eq!(bare, plain);
}
