//! Speed of the single-frame search and of the sequence DP, against the brute-force DP.
//!
//! Uses the released prior (`models/prior-v1.bin`) when present, else a synthetic prior of the
//! same size as the thesis's (50 components on the 12-D upper and lower features, 5 on the 3-D coupling).
//! Run: `cargo bench -p pointlight-lift --bench lift`.

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use pointlight_gmm::GaussianMixture;
use pointlight_lift::sequence::{best_path, best_path_brute_force, TravelNorm, BRUTE_FORCE_OPERATIONS_PER_PAIR, FACTORED_OPERATIONS_PER_PAIR};
use pointlight_lift::{pose2d, Camera, FactoredPrior, FrameCandidates, FrameScores, Options, Projection};
use pointlight_skeleton::Pose;
use rand::Rng;
use std::hint::black_box;

/// Random mixtures with the released model's shapes, scored on the real features.
struct SyntheticGmmPrior {
    upper: GaussianMixture,
    lower: GaussianMixture,
    coupling: GaussianMixture,
}

fn random_gmm(dim: usize, k: usize, rng: &mut impl Rng) -> GaussianMixture {
    let means = (0..k * dim).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let mut cov = vec![0.0; k * dim * dim];
    for c in 0..k {
        for i in 0..dim {
            cov[c * dim * dim + i * dim + i] = rng.gen_range(0.05..0.3);
        }
    }
    GaussianMixture::from_parts(dim, vec![1.0 / k as f64; k], means, cov).unwrap()
}

impl FactoredPrior for SyntheticGmmPrior {
    fn upper_term(&self, p: &Pose) -> f64 {
        self.upper.log_density(&pointlight_prior::upper_features(p))
    }
    fn lower_term(&self, p: &Pose) -> f64 {
        self.lower.log_density(&pointlight_prior::lower_features(p))
    }
    fn coupling_term(&self, p: &Pose) -> f64 {
        self.coupling.log_density(&pointlight_prior::coupling_features(p))
    }
    fn upper_terms(&self, poses: &[Pose], out: &mut [f64]) {
        let xs: Vec<f64> = poses.iter().flat_map(pointlight_prior::upper_features).collect();
        self.upper.log_density_batch(&xs, out);
    }
    fn lower_terms(&self, poses: &[Pose], out: &mut [f64]) {
        let xs: Vec<f64> = poses.iter().flat_map(pointlight_prior::lower_features).collect();
        self.lower.log_density_batch(&xs, out);
    }
    fn coupling_terms(&self, poses: &[Pose], out: &mut [f64]) {
        let xs: Vec<f64> = poses.iter().flat_map(pointlight_prior::coupling_features).collect();
        self.coupling.log_density_batch(&xs, out);
    }
}

fn bench_with(c: &mut Criterion, prior: &(impl FactoredPrior + Sync), name: &str) {
    let lengths = common::lengths();
    let projection = Projection { camera: Camera::Orthographic, principal: [320.0, 240.0] };
    let clicks = common::random_sequence(&mut common::rng(1), &lengths, 1800);
    let scale = pointlight_lift::feasible_scale(&clicks[0], &lengths);
    let frames: Vec<FrameCandidates> = clicks.iter().map(|p| FrameCandidates::new(p, &projection, scale, &lengths)).collect();
    let scores: Vec<FrameScores> = frames.iter().map(|f| FrameScores::new(prior, f)).collect();
    println!(
        "{name}: {FACTORED_OPERATIONS_PER_PAIR} min-plus operations per frame pair (brute force and thesis: {BRUTE_FORCE_OPERATIONS_PER_PAIR}, {:.1}x more)",
        BRUTE_FORCE_OPERATIONS_PER_PAIR as f64 / FACTORED_OPERATIONS_PER_PAIR as f64
    );

    let mut g = c.benchmark_group(format!("single_frame/{name}"));
    g.bench_function("candidates_scores_best", |b| {
        b.iter(|| {
            let f = FrameCandidates::new(black_box(&clicks[7]), &projection, scale, &lengths);
            FrameScores::new(prior, &f).best()
        })
    });
    g.bench_function("prior_scores_only", |b| b.iter(|| FrameScores::new(prior, black_box(&frames[7]))));
    g.bench_function("candidates_and_best_without_prior", |b| {
        b.iter(|| {
            let f = FrameCandidates::new(black_box(&clicks[7]), &projection, scale, &lengths);
            (f.clamped(pointlight_lift::Config { upper: 0, lower: 0 }), scores[7].best())
        })
    });
    g.finish();

    let mut g = c.benchmark_group(format!("sequence_1800/{name}"));
    g.sample_size(10);
    g.bench_function("dp_only", |b| b.iter(|| best_path(black_box(&frames), &scores, 0.05, TravelNorm::Distance)));
    let doc = pose2d::Document {
        image_size: Some([640.0, 480.0]),
        fps: Some(30.0),
        frames: clicks.iter().enumerate().map(|(i, p)| pose2d::Frame::clicked(i as u64, p)).collect(),
    };
    g.bench_function("whole_pipeline", |b| {
        b.iter(|| pointlight_lift::reconstruct(black_box(&doc), prior, &lengths, &Options::default()).unwrap())
    });
    g.finish();

    let mut g = c.benchmark_group(format!("brute_force_dp/{name}"));
    g.sample_size(10);
    // 3 frames = 2 frame pairs: divide by 2 for the time per pair.
    g.bench_function("3_frames", |b| b.iter(|| best_path_brute_force(black_box(&frames[..3]), &scores[..3], 0.05, TravelNorm::Distance)));
    g.bench_function("factored_3_frames", |b| b.iter(|| best_path(black_box(&frames[..3]), &scores[..3], 0.05, TravelNorm::Distance)));
    g.finish();
}

fn benches(c: &mut Criterion) {
    let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/prior-v1.bin"));
    match pointlight_prior::Prior::load(path) {
        Ok(prior) => bench_with(c, &prior, "released_prior"),
        Err(e) => {
            println!("{e}: using a synthetic prior of the released size");
            let mut rng = common::rng(3);
            let prior = SyntheticGmmPrior {
                upper: random_gmm(12, 50, &mut rng),
                lower: random_gmm(12, 50, &mut rng),
                coupling: random_gmm(3, 5, &mut rng),
            };
            bench_with(c, &prior, "synthetic_prior");
        }
    }
}

criterion_group!(lift, benches);
criterion_main!(lift);
