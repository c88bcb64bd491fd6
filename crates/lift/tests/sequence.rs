mod common;

use common::*;
use pointlight_lift::sequence::{
    best_path, best_path_brute_force, path_cost, TravelNorm, BRUTE_FORCE_OPERATIONS_PER_PAIR,
    FACTORED_OPERATIONS_PER_PAIR,
};
use pointlight_lift::{Camera, FrameCandidates, FrameScores, Projection};
use pointlight_skeleton::JOINT_COUNT;

fn problem(seed: u64, frames: usize) -> (Vec<FrameCandidates>, Vec<FrameScores>) {
    let lengths = lengths();
    let prior = QuadraticPrior::random(seed);
    let mut r = rng(1000 + seed);
    let clicks = random_sequence(&mut r, &lengths, frames);
    let projection = Projection { camera: Camera::Orthographic, principal: [320.0, 240.0] };
    let candidates: Vec<FrameCandidates> = clicks
        .iter()
        .map(|c| FrameCandidates::new(c, &projection, feasible_scale(c, &[true; JOINT_COUNT], &lengths), &lengths))
        .collect();
    let scores = candidates.iter().map(|c| FrameScores::new(&prior, c)).collect();
    (candidates, scores)
}

#[test]
fn factored_dp_gives_the_brute_force_path() {
    assert_eq!(FACTORED_OPERATIONS_PER_PAIR, 131_072);
    assert_eq!(BRUTE_FORCE_OPERATIONS_PER_PAIR, 4_194_304);
    let cases = [
        (1, 0.05, TravelNorm::Distance),
        (2, 0.5, TravelNorm::Distance),
        (3, 0.01, TravelNorm::Distance),
        (4, 0.002, TravelNorm::SquaredDistance),
    ];
    for (seed, alpha, norm) in cases {
        let (frames, scores) = problem(seed, 5);
        let fast = best_path(&frames, &scores, alpha, norm);
        let brute = best_path_brute_force(&frames, &scores, alpha, norm);
        assert_eq!(fast, brute, "seed {seed}");
        // The prior alone would choose differently somewhere, or the test would not exercise travel.
        let single: Vec<_> = scores.iter().map(|s| s.best().0).collect();
        if seed >= 3 {
            assert_ne!(fast, single, "travel must matter at small alpha");
        }
    }
}

#[test]
fn dp_path_is_no_worse_than_other_paths() {
    for (alpha, norm) in [(0.05, TravelNorm::Distance), (0.005, TravelNorm::SquaredDistance)] {
        no_worse_than_other_paths(alpha, norm);
    }
}

fn no_worse_than_other_paths(alpha: f64, norm: TravelNorm) {
    // Long enough to cross the DP's internal chunks of 128 frames.
    let (frames, scores) = problem(7, 300);
    let best = best_path(&frames, &scores, alpha, norm);
    let cost = path_cost(&frames, &scores, alpha, norm, &best);
    let single: Vec<_> = scores.iter().map(|s| s.best().0).collect();
    // f32 accumulation: allow a relative 1e-5.
    assert!(cost <= path_cost(&frames, &scores, alpha, norm, &single) * (1.0 + 1e-5) + 1e-5);
    let mut r = rng(9);
    for k in 0..40 {
        // Perturb one frame's configuration of the optimum (chunk boundaries included): never cheaper.
        let mut other = best.clone();
        let n = [0, 127, 128, 129, 255, 256, 299]
            .get(k)
            .copied()
            .unwrap_or_else(|| rand::Rng::gen_range(&mut r, 0..other.len()));
        other[n] = pointlight_lift::SignPattern::from_index(rand::Rng::gen_range(&mut r, 0..2048));
        assert!(cost <= path_cost(&frames, &scores, alpha, norm, &other) + 1e-4 * cost.abs().max(1.0));
    }
    assert!(best_path(&[], &[], alpha, norm).is_empty());
}

#[test]
fn factored_dp_gives_the_brute_force_path_with_a_trained_prior() {
    let lengths = lengths();
    let prior = trained_prior(11);
    let clicks = random_sequence(&mut rng(12), &lengths, 4);
    let projection = Projection { camera: Camera::Orthographic, principal: [320.0, 240.0] };
    let frames: Vec<FrameCandidates> = clicks
        .iter()
        .map(|c| FrameCandidates::new(c, &projection, feasible_scale(c, &[true; JOINT_COUNT], &lengths), &lengths))
        .collect();
    let scores: Vec<FrameScores> = frames.iter().map(|c| FrameScores::new(&prior, c)).collect();
    for norm in [TravelNorm::Distance, TravelNorm::SquaredDistance] {
        assert_eq!(best_path(&frames, &scores, 0.05, norm), best_path_brute_force(&frames, &scores, 0.05, norm));
    }
}
