//! Training: mocap sequences → features → three GMMs (EM in `pointlight-gmm`) → [`Prior`].
//!
//! Deterministic for given sequences and parameters: frames are taken in order, mirrored
//! poses follow their originals, and the EM engine is seeded.

use crate::bones::BoneLengthStats;
use crate::features::{
    coupling_features, feature_fingerprint, lower_features, upper_features, COUPLING_DIM, FEATURE_SET_ID,
    FEATURE_VERSION, LOWER_DIM, UPPER_DIM,
};
use crate::format::hex;
use crate::info::{DataOrigin, DataSummary, ModelInfo, TermLikelihoods, TrainParams};
use crate::model::Prior;
use crate::proportions::{distinct_bodies, median_lengths, ProportionPrior};
use crate::signs::{train_signs, SignWindow, SIGN_RATE_HZ, SIGN_WINDOW};
use pointlight_gmm::{FitParams, GaussianMixture, GmmError, Init, IterationReport};
use pointlight_skeleton::{Pose, Sequence, SEGMENT_COUNT};
use sha2::{Digest, Sha256};

/// One training sequence and its subject (performer, or group of takes), the unit of the subject cap.
#[derive(Clone, Copy, Debug)]
pub struct Take<'a> {
    /// Who performed it.
    pub subject: &'a str,
    /// Its poses.
    pub sequence: &'a Sequence,
    /// Whether its poses count towards the bone-length statistics (the default body): a rig
    /// retargeted onto a figure whose joints are not where a person clicks teaches motion only.
    pub lengths: bool,
}

/// The three terms of the prior.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Term {
    /// Torso, shoulders and arms.
    Upper,
    /// Torso, hips and legs.
    Lower,
    /// Torso, shoulders and hips.
    Coupling,
}

impl Term {
    /// The term's name in reports and the model card.
    pub fn name(self) -> &'static str {
        match self {
            Term::Upper => "upper",
            Term::Lower => "lower",
            Term::Coupling => "coupling",
        }
    }
}

/// Progress of [`train`], for a terminal display.
#[derive(Clone, Debug, PartialEq)]
pub enum TrainEvent {
    /// Features are ready: `poses` rows go into the GMM of `term`.
    Started {
        /// The term.
        term: Term,
        /// Feature rows.
        poses: usize,
        /// GMM components.
        components: usize,
    },
    /// One EM iteration of one restart.
    Iteration {
        /// The term.
        term: Term,
        /// 0-based restart.
        restart: usize,
        /// 1-based iteration.
        iteration: usize,
        /// Mean log-likelihood per row at the iteration's start.
        mean_log_likelihood: f64,
    },
    /// The GMMs are done; the depth-sign network trains on `poses` poses for `epochs` epochs.
    Signs {
        /// Training poses (each seen through fresh cameras every epoch).
        poses: usize,
        /// Epochs.
        epochs: usize,
    },
}

/// How the EM of one term ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TermFit {
    /// Whether EM converged before `max_iter`.
    pub converged: bool,
    /// EM iterations of the best restart.
    pub iterations: usize,
    /// Mean log-likelihood per pose of the final GMM.
    pub mean_log_likelihood: f64,
}

/// What [`train`] did with the data.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainReport {
    /// Frames kept after subsampling, before mirroring.
    pub source_poses: usize,
    /// Of those, how many came from each take, in the order given.
    pub poses_per_take: Vec<usize>,
    /// Each take's body among the distinct bodies of the proportion prior (`None`: no pose kept).
    pub body_of_take: Vec<Option<usize>>,
    /// Frames dropped because a body frame was degenerate or a coordinate not finite.
    pub dropped_poses: usize,
    /// Rows fed to EM (after mirroring).
    pub poses: usize,
    /// The upper term's fit.
    pub upper: TermFit,
    /// The lower term's fit.
    pub lower: TermFit,
    /// The coupling term's fit.
    pub coupling: TermFit,
}

/// A trained prior and how training went.
pub struct Trained {
    /// The model.
    pub prior: Prior,
    /// How training went.
    pub report: TrainReport,
}

/// Why training failed.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// Settings out of range.
    #[error("invalid training parameters: {0}")]
    Params(String),
    /// No pose survived subsampling and the degenerate-frame filter.
    #[error("no usable poses in the training data")]
    NoPoses,
    /// The sign network's training failed.
    #[error("training the sign network: {0}")]
    Signs(pointlight_mlp::MlpError),
    /// EM failed on one term's features.
    #[error("fitting the {} GMM: {source}", term.name())]
    Gmm {
        /// The term.
        term: Term,
        /// What EM reported.
        source: GmmError,
    },
}

/// Poses per second to take from each take: `sample_hz`, lowered for takes and subjects over their caps.
fn sampling_rates(takes: &[Take<'_>], params: &TrainParams) -> Vec<f64> {
    let seconds = |t: &Take<'_>| t.sequence.frames.len() as f64 / t.sequence.fps;
    let mut rates: Vec<f64> = takes
        .iter()
        .map(|t| match params.weighting.take_seconds {
            Some(cap) if seconds(t) > cap => params.sample_hz * cap / seconds(t),
            _ => params.sample_hz,
        })
        .collect();
    if let Some(cap) = params.weighting.subject_seconds {
        let mut subjects: Vec<&str> = takes.iter().map(|t| t.subject).collect();
        subjects.sort_unstable();
        subjects.dedup();
        for subject in subjects {
            let members = || takes.iter().zip(0..).filter(move |(t, _)| t.subject == subject);
            // Seconds of the subject's takes as the take cap left them.
            let kept: f64 = members().map(|(t, i)| seconds(t) * rates[i] / params.sample_hz).sum();
            if kept > cap {
                for (_, i) in members() {
                    rates[i] *= cap / kept;
                }
            }
        }
    }
    rates
}

/// Indices of the frames at times k / `rate` seconds (k = 0, 1, ...) of `frames` frames at `fps`:
/// the frame at or before each time, so every frame when `rate` ≥ `fps`.
fn frames_at_rate(frames: usize, fps: f64, rate: f64) -> impl Iterator<Item = usize> {
    let step = (fps / rate).max(1.0);
    (0..).map(move |k: usize| (k as f64 * step) as usize).take_while(move |&i| i < frames)
}

/// Whether every feature of `pose` is finite (its body frames are not degenerate).
fn usable(pose: &Pose) -> bool {
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    pose.is_finite()
        && finite(&upper_features(pose))
        && finite(&lower_features(pose))
        && finite(&coupling_features(pose))
}

/// The usable poses of each take at its rate. Returns the poses, the count per take, and how
/// many sampled frames were dropped as unusable.
fn sample_poses(takes: &[Take<'_>], rates: &[f64]) -> (Vec<Pose>, Vec<usize>, usize) {
    let (frames, per_take, dropped) = sample_frames(takes, rates);
    (frames.iter().map(|&(t, i)| takes[t].sequence.frames[i]).collect(), per_take, dropped)
}

/// The (take, frame) of every usable pose of each take at its rate, in order; the count per take,
/// and how many sampled frames were dropped as unusable.
fn sample_frames(takes: &[Take<'_>], rates: &[f64]) -> (Vec<(usize, usize)>, Vec<usize>, usize) {
    let (mut frames, mut per_take, mut dropped) = (Vec::new(), Vec::with_capacity(takes.len()), 0);
    for (t, (take, &rate)) in takes.iter().zip(rates).enumerate() {
        let before = frames.len();
        for i in frames_at_rate(take.sequence.frames.len(), take.sequence.fps, rate) {
            if usable(&take.sequence.frames[i]) {
                frames.push((t, i));
            } else {
                dropped += 1;
            }
        }
        per_take.push(frames.len() - before);
    }
    (frames, per_take, dropped)
}

/// The sign network's training windows: around each sampled frame, the take's poses at the
/// window's offsets in time (at [`SIGN_RATE_HZ`], clamped to the take), mirrored too when
/// `mirror` (each mirrored window after its original, as the poses are).
fn sign_windows(takes: &[Take<'_>], frames: &[(usize, usize)], mirror: bool) -> Vec<SignWindow> {
    let mut windows = Vec::with_capacity(frames.len() * (1 + usize::from(mirror)));
    for &(t, i) in frames {
        let sequence = takes[t].sequence;
        let step = sequence.fps / SIGN_RATE_HZ;
        let window: SignWindow = SIGN_WINDOW.map(|offset| {
            let at = (i as f64 + offset as f64 * step).round().clamp(0.0, (sequence.frames.len() - 1) as f64);
            sequence.frames[at as usize]
        });
        windows.push(window);
        if mirror {
            windows.push(window.map(|p| p.mirrored()));
        }
    }
    windows
}

/// The distinct bodies of `takes`, whose poses lie one after the other in `source`
/// (`poses_per_take` of each), and each take's body: a subject's body has the median of its
/// takes' median lengths (one performer's takes are calibrated apart by a few percent), and
/// subjects with one rig's lengths are one body.
fn take_bodies(
    takes: &[Take<'_>],
    source: &[Pose],
    poses_per_take: &[usize],
) -> (Vec<[f64; SEGMENT_COUNT]>, Vec<Option<usize>>) {
    let mut start = 0;
    let lengths: Vec<Option<[f64; SEGMENT_COUNT]>> = poses_per_take
        .iter()
        .map(|&n| {
            start += n;
            median_lengths(&source[start - n..start])
        })
        .collect();
    let mut subjects: Vec<&str> = Vec::new();
    for (take, l) in takes.iter().zip(&lengths) {
        if l.is_some() && !subjects.contains(&take.subject) {
            subjects.push(take.subject);
        }
    }
    let subject_lengths: Vec<[f64; SEGMENT_COUNT]> = subjects
        .iter()
        .map(|subject| {
            let of: Vec<[f64; SEGMENT_COUNT]> =
                takes.iter().zip(&lengths).filter(|(t, _)| t.subject == *subject).filter_map(|(_, l)| *l).collect();
            std::array::from_fn(|s| {
                let mut column: Vec<f64> = of.iter().map(|l| l[s]).collect();
                column.sort_by(f64::total_cmp);
                column[column.len() / 2]
            })
        })
        .collect();
    let (bodies, of_subject) = distinct_bodies(&subject_lengths);
    let of_take = takes
        .iter()
        .zip(&lengths)
        .map(|(t, l)| l.and_then(|_| subjects.iter().position(|s| *s == t.subject).map(|i| of_subject[i])))
        .collect();
    (bodies, of_take)
}

/// SHA-256 (hex) of the coordinates' bits, in order.
fn poses_digest(poses: &[Pose]) -> String {
    let mut hasher = Sha256::new();
    for v in poses.iter().flat_map(|p| p.points.iter().flatten()) {
        hasher.update(v.to_bits().to_le_bytes());
    }
    hex(&hasher.finalize())
}

/// Row-major N × D feature matrix of `poses`.
fn feature_matrix<const D: usize>(poses: &[Pose], features: fn(&Pose) -> [f64; D]) -> Vec<f64> {
    let mut out = Vec::with_capacity(poses.len() * D);
    for pose in poses {
        out.extend_from_slice(&features(pose));
    }
    out
}

/// What the covariance floor may be: the features are unit directions, so a floor of 0.1 is
/// already a broad prior, and 1e308 a flat one that tells no pose from another.
pub const REG_COVAR: pointlight_skeleton::ranges::Bounds =
    pointlight_skeleton::ranges::Bounds { min: 0.0, max: 0.1, unit: "" };

/// Fits the three GMMs on `sequences` and assembles the prior. The data summary's digest and
/// file count are left empty: the caller, who knows the files, fills them with [`Prior::with_data`].
pub fn train(
    takes: &[Take<'_>],
    params: &TrainParams,
    progress: &mut dyn FnMut(TrainEvent),
) -> Result<Trained, TrainError> {
    if params.components == 0 || params.coupling_components == 0 || params.n_init == 0 {
        return Err(TrainError::Params("components, coupling_components and n_init must be at least 1".into()));
    }
    REG_COVAR.check(params.reg_covar).map_err(|m| TrainError::Params(format!("reg_covar {m}")))?;
    let positive = |v: f64| v.is_finite() && v > 0.0;
    let caps = [params.weighting.take_seconds, params.weighting.subject_seconds];
    if !positive(params.sample_hz) || caps.iter().flatten().any(|&c| !positive(c)) {
        return Err(TrainError::Params("sample_hz and the weighting caps must be positive".into()));
    }
    if let Some(take) = takes.iter().find(|t| !positive(t.sequence.fps)) {
        return Err(TrainError::Params(format!(
            "a take of subject {:?} has frame rate {}",
            take.subject, take.sequence.fps
        )));
    }
    let (frames, poses_per_take, dropped_poses) = sample_frames(takes, &sampling_rates(takes, params));
    let source: Vec<Pose> = frames.iter().map(|&(t, i)| takes[t].sequence.frames[i]).collect();
    if source.is_empty() {
        return Err(TrainError::NoPoses);
    }
    // The takes' poses lie one after the other in `source`.
    let (mut measured, mut start): (Vec<&Pose>, usize) = (Vec::new(), 0);
    for (take, &n) in takes.iter().zip(&poses_per_take) {
        if take.lengths {
            measured.extend(&source[start..start + n]);
        }
        start += n;
    }
    let mut bones = BoneLengthStats::from_poses(measured.iter().copied())
        .ok_or_else(|| TrainError::Params("no take counts towards the bone-length statistics".into()))?;
    let (bodies, body_of_take) = take_bodies(takes, &source, &poses_per_take);
    bones.proportions = ProportionPrior::fit(&bodies);
    let poses: Vec<Pose> =
        if params.mirror { source.iter().flat_map(|p| [*p, p.mirrored()]).collect() } else { source.clone() };

    let mut fit =
        |term: Term, data: Vec<f64>, dim: usize, components: usize| -> Result<(GaussianMixture, TermFit), TrainError> {
            progress(TrainEvent::Started { term, poses: poses.len(), components });
            let fit_params = FitParams {
                n_components: components,
                seed: params.seed,
                tol: params.tolerance,
                max_iter: params.max_iter,
                n_init: params.n_init,
                reg_covar: params.reg_covar,
                init: Init::KMeans { max_iter: params.kmeans_iter, tol: params.tolerance },
            };
            let report = pointlight_gmm::fit(&data, dim, &fit_params, &mut |it: IterationReport| {
                progress(TrainEvent::Iteration {
                    term,
                    restart: it.restart,
                    iteration: it.iteration,
                    mean_log_likelihood: it.mean_log_likelihood,
                })
            })
            .map_err(|source| TrainError::Gmm { term, source })?;
            let summary = TermFit {
                converged: report.converged,
                iterations: report.n_iter,
                mean_log_likelihood: report.mean_log_likelihood,
            };
            Ok((report.model, summary))
        };
    let (upper, upper_fit) = fit(Term::Upper, feature_matrix(&poses, upper_features), UPPER_DIM, params.components)?;
    let (lower, lower_fit) = fit(Term::Lower, feature_matrix(&poses, lower_features), LOWER_DIM, params.components)?;
    let (coupling, coupling_fit) =
        fit(Term::Coupling, feature_matrix(&poses, coupling_features), COUPLING_DIM, params.coupling_components)?;

    let train_log_likelihood = TermLikelihoods {
        upper: upper_fit.mean_log_likelihood,
        lower: lower_fit.mean_log_likelihood,
        coupling: coupling_fit.mean_log_likelihood,
        total: upper_fit.mean_log_likelihood + lower_fit.mean_log_likelihood + coupling_fit.mean_log_likelihood,
    };
    let info = ModelInfo {
        feature_set_id: FEATURE_SET_ID.to_string(),
        feature_version: FEATURE_VERSION,
        feature_fingerprint: hex(&feature_fingerprint()),
        training: params.clone(),
        data: DataSummary {
            origin: DataOrigin::default(),
            poses: poses.len() as u64,
            poses_digest: poses_digest(&source),
        },
        train_log_likelihood,
        held_out: None,
        sign_fit: None,
        written_by: env!("CARGO_PKG_VERSION").to_string(),
    };
    let signs = if params.signs.epochs > 0 {
        progress(TrainEvent::Signs { poses: poses.len(), epochs: params.signs.epochs });
        let windows = sign_windows(takes, &frames, params.mirror);
        Some(train_signs(&windows, &params.signs, params.seed).map_err(TrainError::Signs)?)
    } else {
        None
    };
    let info = ModelInfo { sign_fit: signs.as_ref().map(|(_, fit)| *fit), ..info };
    let prior =
        Prior::from_parts(upper, lower, coupling, bones, signs.map(|(m, _)| m), info).map_err(TrainError::Params)?;
    let report = TrainReport {
        source_poses: source.len(),
        poses_per_take,
        body_of_take,
        dropped_poses,
        poses: poses.len(),
        upper: upper_fit,
        lower: lower_fit,
        coupling: coupling_fit,
    };
    Ok(Trained { prior, report })
}

/// Mean log-likelihood of each term over the usable frames of `sequences`, at the training
/// data's `sample_hz` (uncapped: every second of held-out motion counts the same). Returns None
/// when no frame is usable.
pub fn evaluate(prior: &Prior, sequences: &[Sequence]) -> Option<(TermLikelihoods, usize)> {
    let takes: Vec<Take<'_>> = sequences.iter().map(|sequence| Take { subject: "", sequence, lengths: true }).collect();
    let rates = vec![prior.info.training.sample_hz; takes.len()];
    let (poses, _, _) = sample_poses(&takes, &rates);
    if poses.is_empty() {
        return None;
    }
    let mean = |gmm: &GaussianMixture, data: Vec<f64>| {
        let mut out = vec![0.0; poses.len()];
        gmm.log_density_batch(&data, &mut out);
        out.iter().sum::<f64>() / poses.len() as f64
    };
    let upper = mean(&prior.upper, feature_matrix(&poses, upper_features));
    let lower = mean(&prior.lower, feature_matrix(&poses, lower_features));
    let coupling = mean(&prior.coupling, feature_matrix(&poses, coupling_features));
    Some((TermLikelihoods { upper, lower, coupling, total: upper + lower + coupling }, poses.len()))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::features::tests::{dyadic_pose, transform};
    use crate::info::Weighting;
    use pointlight_maths::mat3::from_quaternion;

    /// A walking-like synthetic sequence: limbs swing, the body turns, heights vary.
    pub(crate) fn synthetic_sequence(frames: usize, phase: f64) -> Sequence {
        let base = dyadic_pose(1);
        let frames = (0..frames)
            .map(|i| {
                let t = i as f64 * 0.07 + phase;
                let mut p = base.points;
                for (j, point) in p.iter_mut().enumerate().skip(2) {
                    // Arms and legs only: hips (6, 7) stay put.
                    if !(6..8).contains(&j) {
                        let swing = (t + j as f64).sin() * 0.15;
                        point[2] += swing;
                        point[0] += (t * 0.5 + j as f64).cos() * 0.05;
                    }
                }
                let pose = Pose::new(p);
                transform(&pose, from_quaternion([1.0, 0.0, (t * 0.3).sin(), 0.0]), [t, 0.0, 0.0])
            })
            .collect();
        Sequence { fps: 60.0, frames }
    }

    /// Every frame of the 60 fps synthetic sequences.
    fn small_params() -> TrainParams {
        TrainParams { components: 3, coupling_components: 2, sample_hz: 60.0, mirror: false, ..TrainParams::default() }
    }

    /// Each sequence its own subject.
    pub(crate) fn takes(sequences: &[Sequence]) -> Vec<Take<'_>> {
        const NAMES: [&str; 4] = ["s0", "s1", "s2", "s3"];
        sequences
            .iter()
            .zip(NAMES.iter().cycle())
            .map(|(sequence, subject)| Take { subject, sequence, lengths: true })
            .collect()
    }

    #[test]
    fn training_is_deterministic_and_its_likelihood_matches_evaluation() {
        let data = [synthetic_sequence(300, 0.0), synthetic_sequence(200, 1.0)];
        let mut iterations = 0;
        let a = train(&takes(&data), &small_params(), &mut |e| {
            iterations += matches!(e, TrainEvent::Iteration { .. }) as usize
        })
        .unwrap();
        let b = train(&takes(&data), &small_params(), &mut |_| {}).unwrap();
        assert!(iterations > 0);
        assert_eq!(a.prior.to_bytes(), b.prior.to_bytes(), "same data and seed must give the same bytes");
        assert_eq!(a.report.poses, 500);
        // The EM's reported mean log-likelihood is the mean of our per-pose scores (the engine's
        // fast scorer rounds differently from the scalar reference, hence the relative 1e-6).
        let (ll, n) = evaluate(&a.prior, &data).unwrap();
        assert_eq!(n, 500);
        let fit = a.prior.info().train_log_likelihood;
        for (x, y) in [(ll.upper, fit.upper), (ll.lower, fit.lower), (ll.coupling, fit.coupling), (ll.total, fit.total)]
        {
            assert!((x - y).abs() < 1e-6 * y.abs().max(1.0), "{x} vs {y}");
        }
        let pose = data[0].frames[10];
        let direct: f64 = a.prior.log_prior(&pose);
        assert!(
            (direct - (a.prior.upper_term(&pose) + a.prior.lower_term(&pose) + a.prior.coupling_term(&pose))).abs()
                < 1e-12
        );
    }

    #[test]
    fn mirroring_and_subsampling_count_poses_and_bones_use_originals() {
        let data = [synthetic_sequence(101, 0.0)];
        let params = TrainParams { mirror: true, sample_hz: 30.0, ..small_params() };
        let trained = train(&takes(&data), &params, &mut |_| {}).unwrap();
        assert_eq!(trained.report.source_poses, 51);
        assert_eq!(trained.report.poses, 102);
        let kept: Vec<Pose> = data[0].frames.iter().step_by(2).copied().collect();
        assert_eq!(trained.prior.bone_lengths(), &BoneLengthStats::from_poses(kept.iter()).unwrap());
        assert_eq!(trained.prior.info().training, params);
        // The pose digest sees a one-ulp change of one coordinate of a kept frame.
        let mut nudged = data.clone();
        let x = &mut nudged[0].frames[4].points[3][1];
        *x = f64::from_bits(x.to_bits() + 1);
        let other = train(&takes(&nudged), &params, &mut |_| {}).unwrap();
        assert_ne!(other.prior.info().data.poses_digest, trained.prior.info().data.poses_digest);
    }

    #[test]
    fn only_takes_that_count_for_lengths_make_the_bone_statistics() {
        let body = synthetic_sequence(60, 0.0);
        let mut giant = synthetic_sequence(90, 1.0);
        giant.frames.iter_mut().for_each(|p| p.points.iter_mut().flatten().for_each(|v| *v *= 1.5));
        let both = [
            Take { subject: "a", sequence: &body, lengths: true },
            Take { subject: "b", sequence: &giant, lengths: false },
        ];
        let trained = train(&both, &small_params(), &mut |_| {}).unwrap();
        assert_eq!(trained.report.source_poses, 150, "the giant's motion is trained on");
        assert_eq!(trained.prior.bone_lengths(), &BoneLengthStats::from_poses(body.frames.iter()).unwrap());
        let none = [Take { lengths: false, ..both[0] }];
        assert!(matches!(train(&none, &small_params(), &mut |_| {}), Err(TrainError::Params(_))));
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let mut data = synthetic_sequence(20, 0.0);
        assert!(matches!(train(&[], &small_params(), &mut |_| {}), Err(TrainError::NoPoses)));
        let flat = TrainParams { reg_covar: 1e308, ..small_params() };
        let Err(e) = train(&[], &flat, &mut |_| {}) else { panic!("a flat prior was fitted") };
        let e = e.to_string();
        assert!(e.contains("reg_covar must be 0 to 0.1, got 1e308"), "{e}");
        let one = [data.clone()];
        for bad in [
            TrainParams { sample_hz: 0.0, ..small_params() },
            TrainParams { sample_hz: f64::NAN, ..small_params() },
            TrainParams { weighting: Weighting { take_seconds: Some(-1.0), subject_seconds: None }, ..small_params() },
        ] {
            assert!(matches!(train(&takes(&one), &bad, &mut |_| {}), Err(TrainError::Params(_))));
        }
        let still = [Sequence { fps: 0.0, ..data.clone() }];
        assert!(matches!(train(&takes(&still), &small_params(), &mut |_| {}), Err(TrainError::Params(_))));
        // Degenerate frames are dropped and counted.
        data.frames[3].points[0] = [f64::NAN; 3];
        let trained = train(&takes(&[data.clone()]), &small_params(), &mut |_| {}).unwrap();
        assert_eq!(trained.report.dropped_poses, 1);
        // More components than poses: the EM's error, naming the term.
        let few = TrainParams { components: 50, ..small_params() };
        let e = train(&takes(&[data]), &few, &mut |_| {}).err().unwrap().to_string();
        assert!(e.contains("upper"), "{e}");
    }

    #[test]
    fn frames_are_picked_by_time_whatever_the_rate() {
        // Brute force: the last frame at or before each sample time k / rate.
        let reference = |frames: usize, fps: f64, rate: f64| -> Vec<usize> {
            let mut out = Vec::new();
            for k in 0.. {
                let t = k as f64 / rate.min(fps);
                let i = (0..frames).rev().find(|&i| i as f64 / fps <= t + 1e-9);
                if t * fps >= frames as f64 {
                    break;
                }
                out.push(i.unwrap());
            }
            out
        };
        for (frames, fps, rate) in
            [(10, 60.0, 30.0), (13, 120.0, 30.0), (7, 30.0, 30.0), (9, 25.0, 30.0), (50, 120.0, 7.3)]
        {
            assert_eq!(
                frames_at_rate(frames, fps, rate).collect::<Vec<_>>(),
                reference(frames, fps, rate),
                "{frames} at {fps} fps, {rate} Hz"
            );
        }
        // One second of motion gives 30 poses at 30, 60 and 120 fps alike.
        for fps in [30.0, 60.0, 120.0] {
            assert_eq!(frames_at_rate(fps as usize, fps, 30.0).count(), 30);
        }
    }

    #[test]
    fn caps_thin_long_takes_and_large_subjects() {
        let long = Sequence { fps: 60.0, frames: vec![dyadic_pose(1); 60 * 40] };
        let short = Sequence { fps: 120.0, frames: vec![dyadic_pose(1); 120 * 2] };
        let takes = [
            Take { subject: "salsa", sequence: &long, lengths: true },
            Take { subject: "salsa", sequence: &long, lengths: true },
            Take { subject: "008", sequence: &short, lengths: true },
        ];
        let params = |take_seconds, subject_seconds| TrainParams {
            sample_hz: 30.0,
            weighting: Weighting { take_seconds, subject_seconds },
            ..TrainParams::default()
        };
        let counts = |p: &TrainParams| sample_poses(&takes, &sampling_rates(&takes, p)).1;
        assert_eq!(counts(&params(None, None)), [1200, 1200, 60]);
        // A 40 s take capped at 10 s counts 300 poses, spread over all 40 s.
        assert_eq!(counts(&params(Some(10.0), None)), [300, 300, 60]);
        let rates = sampling_rates(&takes, &params(Some(10.0), None));
        let picked: Vec<usize> = frames_at_rate(long.frames.len(), 60.0, rates[0]).collect();
        assert_eq!((picked[0], picked[1], *picked.last().unwrap()), (0, 8, 2392));
        // Then the subject: 20 s of salsa capped at 5 s, 2.5 s each; 008's 2 s are under it.
        assert_eq!(counts(&params(Some(10.0), Some(5.0))), [75, 75, 60]);
        assert_eq!(counts(&params(None, Some(5.0))), [75, 75, 60]);
    }
}
