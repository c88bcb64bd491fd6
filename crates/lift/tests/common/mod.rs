//! Test and benchmark support: random clicks and synthetic factored priors.
#![allow(dead_code)] // each test binary uses its own part

use pointlight_lift::{estimate_scales, BoneLengths, FactoredPrior, Points2, ScaleMode, ScaleOptions, ScaleSegments};
use pointlight_skeleton::{Pose, Segment, JOINT_COUNT};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub const UPPER_SEGMENTS: [Segment; 6] = [
    Segment::Torso,
    Segment::Shoulders,
    Segment::LeftUpperArm,
    Segment::LeftForearm,
    Segment::RightUpperArm,
    Segment::RightForearm,
];
pub const LOWER_SEGMENTS: [Segment; 6] =
    [Segment::Torso, Segment::Hips, Segment::LeftThigh, Segment::LeftShin, Segment::RightThigh, Segment::RightShin];
pub const COUPLING_SEGMENTS: [Segment; 3] = [Segment::Torso, Segment::Shoulders, Segment::Hips];

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

pub fn lengths() -> BoneLengths {
    BoneLengths::new([0.36, 0.30, 0.26, 0.30, 0.26, 0.22, 0.44, 0.42, 0.44, 0.42, 0.52]).unwrap()
}

/// One frame's smallest feasible scale over every segment with both ends in `seen`.
pub fn feasible_scale(points: &Points2, seen: &[bool; JOINT_COUNT], lengths: &BoneLengths) -> f64 {
    let options = ScaleOptions { mode: ScaleMode::Frame, segments: ScaleSegments::All, ..ScaleOptions::default() };
    estimate_scales(&[*points], Some(&[*seen]), &[0], lengths, &options).unwrap()[0]
}

/// A random concave quadratic of the listed segments' 3D vectors.
#[derive(Clone)]
pub struct Quadratic {
    segments: Vec<Segment>,
    /// Row-major n × n, with n = 3 × segments.
    q: Vec<f64>,
    linear: Vec<f64>,
}

impl Quadratic {
    fn random(segments: &[Segment], rng: &mut ChaCha8Rng) -> Quadratic {
        let n = 3 * segments.len();
        let m: Vec<f64> = (0..n * n).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let mut q = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                q[i * n + j] = (0..n).map(|k| m[k * n + i] * m[k * n + j]).sum();
            }
        }
        let linear = (0..n).map(|_| rng.gen_range(-2.0..2.0)).collect();
        Quadratic { segments: segments.to_vec(), q, linear }
    }

    fn eval(&self, pose: &Pose) -> f64 {
        let x: Vec<f64> = self.segments.iter().flat_map(|s| pose.segment_vector(*s)).collect();
        let n = x.len();
        let quad: f64 = (0..n).map(|i| (0..n).map(|j| x[i] * self.q[i * n + j] * x[j]).sum::<f64>()).sum();
        let lin: f64 = x.iter().zip(&self.linear).map(|(a, b)| a * b).sum();
        lin - quad
    }
}

/// Upper, lower and coupling terms that each read only their segments, as the trait requires.
#[derive(Clone)]
pub struct QuadraticPrior {
    pub upper: Quadratic,
    pub lower: Quadratic,
    pub coupling: Quadratic,
}

impl QuadraticPrior {
    pub fn random(seed: u64) -> QuadraticPrior {
        let mut r = rng(seed);
        QuadraticPrior {
            upper: Quadratic::random(&UPPER_SEGMENTS, &mut r),
            lower: Quadratic::random(&LOWER_SEGMENTS, &mut r),
            coupling: Quadratic::random(&COUPLING_SEGMENTS, &mut r),
        }
    }
}

impl FactoredPrior for QuadraticPrior {
    fn upper_term(&self, pose: &Pose) -> f64 {
        self.upper.eval(pose)
    }
    fn lower_term(&self, pose: &Pose) -> f64 {
        self.lower.eval(pose)
    }
    fn coupling_term(&self, pose: &Pose) -> f64 {
        self.coupling.eval(pose)
    }
}

/// A random but plausible 3D pose (metres, mid-hip near the origin), with the given lengths.
pub fn random_pose(rng: &mut ChaCha8Rng, lengths: &BoneLengths) -> Pose {
    use pointlight_skeleton::Joint::*;
    let dir = |rng: &mut ChaCha8Rng, base: [f64; 3], len: f64| {
        let v: [f64; 3] = std::array::from_fn(|i| base[i] + rng.gen_range(-0.8..0.8));
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|c| c * len / n)
    };
    let add = |a: [f64; 3], b: [f64; 3]| [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
    let scale = |a: [f64; 3], k: f64| a.map(|c| c * k);
    let mut p = [[0.0; 3]; JOINT_COUNT];
    let hips = dir(rng, [1.0, 0.0, 0.0], lengths.get(Segment::Hips));
    p[LeftHip.index()] = scale(hips, -0.5);
    p[RightHip.index()] = scale(hips, 0.5);
    let mid_shoulder = dir(rng, [0.0, 1.0, 0.0], lengths.get(Segment::Torso));
    let shoulders = dir(rng, [1.0, 0.0, 0.0], lengths.get(Segment::Shoulders));
    p[LeftShoulder.index()] = add(mid_shoulder, scale(shoulders, -0.5));
    p[RightShoulder.index()] = add(mid_shoulder, scale(shoulders, 0.5));
    // The mean direction of each limb segment (every one hanging down), in `LIMB_CHAINS` order.
    let bases = [
        [0.0, -1.0, 0.0],
        [0.0, -1.0, 0.5],
        [0.0, -1.0, 0.0],
        [0.0, -1.0, 0.5],
        [0.0, -1.0, 0.2],
        [0.0, -1.0, -0.2],
        [0.0, -1.0, 0.2],
        [0.0, -1.0, -0.2],
    ];
    for ((parent, child, seg), base) in Segment::LIMB_CHAINS.into_iter().zip(bases) {
        let d = dir(rng, base, lengths.get(seg));
        p[child.index()] = add(p[parent.index()], d);
    }
    Pose::new(p)
}

/// Orthographic image of a pose at `scale` pixels per metre, principal point `centre`.
pub fn project(pose: &Pose, scale: f64, centre: [f64; 2]) -> Points2 {
    pose.points.map(|[x, y, _]| [centre[0] + x * scale, centre[1] - y * scale])
}

/// Random clicks: a random pose seen at a random scale, with pixel noise of `noise`.
pub fn random_clicks(rng: &mut ChaCha8Rng, lengths: &BoneLengths, noise: f64) -> Points2 {
    let pose = random_pose(rng, lengths);
    let scale = rng.gen_range(200.0..400.0);
    let mut points = project(&pose, scale, [320.0, 240.0]);
    for p in points.iter_mut().flatten() {
        *p += rng.gen_range(-noise..=noise);
    }
    points
}

/// A smooth random walk of poses: each frame the previous one plus small joint-wise perturbations,
/// re-projected (segment lengths are only approximately kept, like real clicks).
pub fn random_sequence(rng: &mut ChaCha8Rng, lengths: &BoneLengths, frames: usize) -> Vec<Points2> {
    let mut pose = random_pose(rng, lengths);
    (0..frames)
        .map(|_| {
            for p in pose.points.iter_mut().flatten() {
                *p += rng.gen_range(-0.02..0.02);
            }
            project(&pose, 300.0, [320.0, 240.0])
        })
        .collect()
}

/// A small prior trained on random poses by the real training code: the real model's shape
/// (body-frame features, GMMs scored in batches) without needing the released file.
pub fn trained_prior(seed: u64) -> pointlight_prior::Prior {
    let lengths = lengths();
    let mut r = rng(seed);
    let frames = (0..600).map(|_| random_pose(&mut r, &lengths)).collect();
    let sequence = pointlight_skeleton::Sequence { fps: 30.0, frames };
    let params = pointlight_prior::TrainParams {
        components: 6,
        coupling_components: 2,
        max_iter: 40,
        sample_hz: 30.0,
        seed,
        ..Default::default()
    };
    let take = pointlight_prior::Take { subject: "random", sequence: &sequence, lengths: true };
    pointlight_prior::train(&[take], &params, &mut |_| {}).expect("training on random poses").prior
}

/// The released model, which ships in `models/`.
pub fn released_prior() -> pointlight_prior::Prior {
    let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/prior-v1.bin"));
    pointlight_prior::Prior::load(path).expect("the released model loads")
}

/// `reconstruct --bone-lengths`: the entry point with `lengths` given.
pub fn reconstruct(
    annotations: &pointlight_skeleton::pose2d::Document,
    prior: &(impl FactoredPrior + Sync),
    lengths: &BoneLengths,
    options: &pointlight_lift::Options,
) -> Result<pointlight_lift::Reconstruction, pointlight_lift::LiftError> {
    let request =
        pointlight_lift::Request { annotations, lengths: pointlight_lift::Lengths::Given(*lengths), options: *options };
    request.run(prior).map(|outcome| outcome.reconstruction)
}

/// The clip's lengths measured from `start` at `height` metres and refined `rounds` times, and
/// the reconstruction at them.
pub fn reconstruct_measuring_lengths(
    annotations: &pointlight_skeleton::pose2d::Document,
    prior: &(impl FactoredPrior + Sync),
    start: &BoneLengths,
    options: &pointlight_lift::Options,
    (height, rounds): (f64, usize),
) -> Result<(pointlight_lift::Reconstruction, pointlight_lift::MeasuredLengths), pointlight_lift::LiftError> {
    let clip = pointlight_lift::PreparedClip::new(annotations, options)?;
    let (solved, measured) = clip.solve_measuring_lengths(prior, start, options, (height, rounds), &mut |_| {})?;
    Ok((clip.result(&solved, options)?, measured))
}
