mod common;

use common::*;
use pointlight_lift::config::{Config, CONFIG_COUNT};
use pointlight_lift::{Camera, FactoredPrior, FrameCandidates, FrameScores, Projection, PARTIAL_EVALUATIONS};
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
        let scale = pointlight_lift::feasible_scale(&clicks, &lengths) * 1.1;
        let frame = FrameCandidates::new(&clicks, &projection, scale, &lengths);
        let counting = Counting { inner: &prior, calls: Cell::new(0) };
        let scores = FrameScores::new(&counting, &frame);
        assert_eq!(counting.calls.get(), PARTIAL_EVALUATIONS);
        assert_eq!(PARTIAL_EVALUATIONS, 136);

        // Brute force: the full prior on each of the 2048 full poses.
        let brute: Vec<f64> = (0..CONFIG_COUNT).map(|i| prior.log_prior(&frame.pose(Config::from_index(i)))).collect();
        for (i, b) in brute.iter().enumerate() {
            assert!((scores.log_prior(Config::from_index(i)) - b).abs() < 1e-9 * b.abs().max(1.0));
        }
        let best = (0..CONFIG_COUNT).max_by(|a, b| brute[*a].total_cmp(&brute[*b])).unwrap();
        let (config, log_prior) = scores.best();
        assert_eq!(config, Config::from_index(best), "seed {seed}");
        assert!((log_prior - brute[best]).abs() < 1e-9 * log_prior.abs().max(1.0));

        let mut order: Vec<usize> = (0..CONFIG_COUNT).collect();
        order.sort_by(|a, b| brute[*b].total_cmp(&brute[*a]));
        let top: Vec<usize> = scores.top_k(5).iter().map(|(c, _)| c.index()).collect();
        assert_eq!(top, order[..5].to_vec());
    }
}
