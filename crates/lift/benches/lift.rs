//! Speed of the single-frame search and of the sequence DP, against the brute-force DP.
//!
//! Uses the released prior (`models/prior-v1.bin`) when present, else a synthetic prior of the
//! same size as the thesis's (50 components on the 12-D upper and lower features, 5 on the 3-D coupling).
//! Run: `cargo bench -p pointlight-lift --bench lift`.
//!
//! The single-frame benchmarks are single-threaded and measured in this thread's CPU time: on a
//! shared 2-core machine wall time also counts the neighbours' time slices. The sequence
//! benchmarks use both cores (rayon) and are measured in wall time.

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::{criterion_group, criterion_main, Criterion};
use pointlight_gmm::GaussianMixture;
use pointlight_lift::missing::MAX_END_HOLD;
use pointlight_lift::sequence::{
    best_path, best_path_brute_force, TravelNorm, BRUTE_FORCE_OPERATIONS_PER_PAIR, FACTORED_OPERATIONS_PER_PAIR,
};
use pointlight_lift::{
    input_tracks, Camera, FactoredPrior, FrameCandidates, FrameScores, Lengths, Options, PreparedClip, Projection,
    Request, TrackOptions,
};
use pointlight_skeleton::pose2d;
use pointlight_skeleton::{Pose, JOINT_COUNT};
use pointlight_testkit::cpu::thread_cpu_ns;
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

/// Criterion measurement: CPU time of the benchmarking thread, shown like wall time.
struct ThreadCpuTime;

static WALL: WallTime = WallTime;

impl Measurement for ThreadCpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, start: u64) -> u64 {
        thread_cpu_ns() - start
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, value: &u64) -> f64 {
        *value as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        WALL.formatter()
    }
}

/// The data both kinds of benchmark run on: 1,800 random frames lifted and scored.
struct Fixture {
    lengths: pointlight_lift::BoneLengths,
    projection: Projection,
    clicks: Vec<pointlight_lift::Points2>,
    scale: f64,
    frames: Vec<FrameCandidates>,
    scores: Vec<FrameScores>,
}

fn fixture(prior: &impl FactoredPrior) -> Fixture {
    let lengths = common::lengths();
    let projection = Projection { camera: Camera::Orthographic, principal: [320.0, 240.0] };
    let clicks = common::random_sequence(&mut common::rng(1), &lengths, 1800);
    let scale = common::feasible_scale(&clicks[0], &[true; JOINT_COUNT], &lengths);
    let frames: Vec<FrameCandidates> =
        clicks.iter().map(|p| FrameCandidates::new(p, &projection, scale, &lengths)).collect();
    let scores: Vec<FrameScores> = frames.iter().map(|f| FrameScores::new(prior, f)).collect();
    Fixture { lengths, projection, clicks, scale, frames, scores }
}

fn single_frame_with(c: &mut Criterion<ThreadCpuTime>, prior: &impl FactoredPrior, name: &str) {
    let Fixture { lengths, projection, clicks, scale, frames, scores } = fixture(prior);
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
            (f.clamped(pointlight_lift::SignPattern { upper: 0, lower: 0 }), scores[7].best())
        })
    });
    g.finish();
}

fn sequence_with(c: &mut Criterion, prior: &(impl FactoredPrior + Sync), name: &str) {
    let Fixture { lengths, clicks, frames, scores, .. } = fixture(prior);
    println!(
        "{name}: {FACTORED_OPERATIONS_PER_PAIR} min-plus operations per frame pair (brute force and thesis: {BRUTE_FORCE_OPERATIONS_PER_PAIR}, {:.1}x more)",
        BRUTE_FORCE_OPERATIONS_PER_PAIR as f64 / FACTORED_OPERATIONS_PER_PAIR as f64
    );

    let mut g = c.benchmark_group(format!("sequence_1800/{name}"));
    g.sample_size(10);
    g.bench_function("dp_only", |b| b.iter(|| best_path(black_box(&frames), &scores, 0.05, TravelNorm::Distance)));
    let doc = pose2d::Document {
        image_size: Some([640.0, 480.0]),
        fps: Some(30.0),
        frames: clicks.iter().enumerate().map(|(i, p)| pose2d::Frame::clicked(i as u64, p)).collect(),
    };
    // `reconstruct --bone-lengths`: the entry point with the fixture's lengths given.
    let given = |options: &Options| Request {
        annotations: black_box(&doc),
        lengths: Lengths::Given(lengths),
        options: *options,
    };
    // The tracks as the pipeline cleans them (swaps, robust confidence-weighted smoothing), against
    // plain smoothing of the same clicks, alone and in the whole pipeline.
    let plain = Options {
        tracks: TrackOptions { relabel: false, robust: false, ..TrackOptions::DEFAULT },
        ..Options::default()
    };
    // The acceleration refinement of the DP's path ([`pointlight_lift::steady`]) alone, and the
    // whole pipeline without it.
    let dp = best_path(&frames, &scores, 0.05, TravelNorm::Distance);
    g.bench_function("steadiness_refinement_only", |b| {
        b.iter(|| {
            let mut path = dp.clone();
            let objective = (0.05, TravelNorm::Distance, pointlight_lift::DEFAULT_STEADINESS);
            pointlight_lift::steady::refine_path(black_box(&frames), &scores, objective, &mut path);
            path
        })
    });
    let unrefined = Options { steadiness: 0.0, ..Options::default() };
    // The sign network's forward pass over every frame alone, and the whole pipeline without it.
    g.bench_function("sign_network_only", |b| b.iter(|| prior.sign_logits(black_box(&clicks), 30.0)));
    let without_signs = Options { sign_weight: 0.0, ..Options::default() };
    for (name, options) in [
        ("whole_pipeline", Options::default()),
        ("whole_pipeline_plain_smoothing", plain),
        ("whole_pipeline_without_steadiness", unrefined),
        ("whole_pipeline_without_sign_network", without_signs),
    ] {
        g.bench_function(name, |b| b.iter(|| given(&options).run(prior).unwrap()));
    }
    for (name, options) in [("tracks_cleaned", Options::default()), ("tracks_plain_smoothing", plain)] {
        g.bench_function(name, |b| b.iter(|| input_tracks(black_box(&doc), &options, MAX_END_HOLD).unwrap()));
    }
    // The whole pipeline when no lengths are given (`reconstruct` without --bone-lengths): lengths
    // measured, the clip solved, the lengths refined with the signs, the clip solved again; through
    // a pinhole the lengths are measured once more, at each segment's depth in a first solution.
    let pinhole = Options { camera: pointlight_lift::Camera::Pinhole { focal: 1000.0 }, ..Options::default() };
    g.bench_function("whole_pipeline_pinhole", |b| b.iter(|| given(&pinhole).run(prior).unwrap()));
    for (name, options) in [
        ("whole_pipeline_estimating_lengths", Options::default()),
        ("whole_pipeline_estimating_lengths_pinhole", pinhole),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let clip = PreparedClip::new(black_box(&doc), &options).unwrap();
                let height = lengths.implied_height();
                let rounds = pointlight_lift::LENGTH_REFINE_ROUNDS;
                let (solved, _) =
                    clip.solve_measuring_lengths(prior, &lengths, &options, (height, rounds), &mut |_| {}).unwrap();
                clip.result(&solved, &options).unwrap()
            })
        });
    }
    g.finish();

    // Placing the clip in the scene (contacts, floor, root path, feet held: `reconstruct`'s last
    // step) against the whole pipeline before it, on the shipped example's real walk.
    let walk = pose2d::Document::read(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/walk.pose2d.json"
    )))
    .unwrap();
    let request =
        Request { annotations: &walk, lengths: Lengths::Estimated { height: None }, options: Options::default() };
    let mut g = c.benchmark_group(format!("example_walk_86/{name}"));
    g.sample_size(10);
    g.bench_function("whole_pipeline", |b| b.iter(|| request.run(prior).unwrap()));
    let outcome = request.run(prior).unwrap();
    g.bench_function("placing_only", |b| {
        b.iter(|| {
            let mut placed = black_box(&outcome).clone();
            placed.place(pointlight_lift::Camera::Orthographic, true);
            placed
        })
    });
    g.finish();

    let mut g = c.benchmark_group(format!("brute_force_dp/{name}"));
    g.sample_size(10);
    // 3 frames = 2 frame pairs: divide by 2 for the time per pair.
    g.bench_function("3_frames", |b| {
        b.iter(|| best_path_brute_force(black_box(&frames[..3]), &scores[..3], 0.05, TravelNorm::Distance))
    });
    g.bench_function("factored_3_frames", |b| {
        b.iter(|| best_path(black_box(&frames[..3]), &scores[..3], 0.05, TravelNorm::Distance))
    });
    g.finish();
}

/// The released prior when present, else the synthetic one of the same size.
enum Priors {
    Released(Box<pointlight_prior::Prior>),
    Synthetic(Box<SyntheticGmmPrior>),
}

fn priors() -> Priors {
    let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/prior-v1.bin"));
    match pointlight_prior::Prior::load(path) {
        Ok(prior) => Priors::Released(Box::new(prior)),
        Err(e) => {
            println!("{e}: using a synthetic prior of the released size");
            let mut rng = common::rng(3);
            Priors::Synthetic(Box::new(SyntheticGmmPrior {
                upper: random_gmm(12, 50, &mut rng),
                lower: random_gmm(12, 50, &mut rng),
                coupling: random_gmm(3, 5, &mut rng),
            }))
        }
    }
}

fn single_frame(c: &mut Criterion<ThreadCpuTime>) {
    match priors() {
        Priors::Released(prior) => single_frame_with(c, &*prior, "released_prior"),
        Priors::Synthetic(prior) => single_frame_with(c, &*prior, "synthetic_prior"),
    }
}

fn sequence(c: &mut Criterion) {
    match priors() {
        Priors::Released(prior) => sequence_with(c, &*prior, "released_prior"),
        Priors::Synthetic(prior) => sequence_with(c, &*prior, "synthetic_prior"),
    }
}

criterion_group! {
    name = cpu_time;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = single_frame
}
criterion_group!(wall_time, sequence);
criterion_main!(cpu_time, wall_time);
