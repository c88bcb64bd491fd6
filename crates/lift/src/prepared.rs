//! The pipeline's stages, for callers that look inside a reconstruction: a clip's tracks made
//! ready once ([`PreparedClip`]), then its scales, its candidates, and a [`Solution`] at given
//! lengths. [`crate::Request::run`] is these stages in order; the evaluation also takes the
//! candidates alone (an oracle picks among them) or solves at the true scales.

use crate::proportions::{self, estimate_lengths_corrected};
use crate::scale::{depth_factors, estimate_scales_corrected, DepthFactors};
use crate::{
    estimate_lengths, estimate_scales, input_tracks, missing, refine_lengths, single, steady, BoneLengths, Camera,
    Candidate, FactoredPrior, FixedSigns, FrameCandidates, FrameResult, FrameScores, LiftError, LiftedPath,
    MeasuredLengths, Options, Points2, Projection, Reconstruction, Search, SignPattern, Tracks, DEFAULT_FPS,
    LENGTH_SPREAD,
};
use pointlight_skeleton::ranges::METRES;
use pointlight_skeleton::{pose2d, JOINT_COUNT, SEGMENT_COUNT};
use rayon::prelude::*;

/// A clip's tracks, checked, with their frame numbers, frame rate, camera and the depth signs
/// its annotations fix.
#[derive(Clone, Debug)]
pub struct PreparedClip {
    numbers: Vec<u64>,
    fps: f64,
    tracks: Tracks,
    projection: Projection,
    fixed: Vec<FixedSigns>,
}

/// One solution at given lengths: the points lifted (unknown joints placed), candidates (3.6 kB a
/// frame) and scores (1.1 kB), each collected straight into place, the path and the scales.
#[derive(Clone, Debug)]
pub struct Solution {
    points: Vec<Points2>,
    frames: Vec<FrameCandidates>,
    scores: Vec<FrameScores>,
    /// The sign network's logits, when its evidence is in `scores`.
    sign_logits: Option<Vec<[f64; SEGMENT_COUNT]>>,
    path: Vec<SignPattern>,
    scales: Vec<f64>,
}

impl Solution {
    /// Each frame's candidates.
    pub fn candidates(&self) -> &[FrameCandidates] {
        &self.frames
    }

    /// Each frame's chosen configuration.
    pub fn path(&self) -> &[SignPattern] {
        &self.path
    }

    /// Each frame's [`depth_factors`] in this solution, its root `focal / scale` from the camera.
    fn depth_factors(&self, focal: f64) -> Vec<DepthFactors> {
        (0..self.path.len())
            .map(|n| depth_factors(&self.frames[n].camera_pose(self.path[n]), focal / self.scales[n]))
            .collect()
    }
}

impl PreparedClip {
    /// The tracks of `annotations` as `options` cleans them ([`input_tracks`], end gaps held up to
    /// [`missing::MAX_END_HOLD`] frames); a frame that knows too little is refused.
    pub fn new(annotations: &pose2d::Document, options: &Options) -> Result<PreparedClip, LiftError> {
        PreparedClip::with_end_hold(annotations, options, missing::MAX_END_HOLD)
    }

    /// [`PreparedClip::new`], holding a joint's position over end gaps (before its first or after
    /// its last sighting) of at most `max_end_hold` frames in sequence search; longer end gaps are
    /// left to the prior in each frame.
    pub fn with_end_hold(
        annotations: &pose2d::Document,
        options: &Options,
        max_end_hold: u64,
    ) -> Result<PreparedClip, LiftError> {
        options.validate()?;
        if annotations.frames.is_empty() {
            return Err(LiftError::value("the frame list is empty"));
        }
        let numbers: Vec<u64> = annotations.frames.iter().map(|f| f.frame).collect();
        let tracks = input_tracks(annotations, options, max_end_hold)?;
        for (number, known) in numbers.iter().zip(&tracks.known) {
            missing::check_known(known).map_err(|m| LiftError::value(m).at_frame(*number))?;
        }
        let projection = missing::projection(options.camera, annotations.image_size, &tracks.points, &tracks.seen);
        let fixed = annotations.frames.iter().map(|f| FixedSigns::new(&f.depth_signs)).collect();
        Ok(PreparedClip { numbers, fps: annotations.fps.unwrap_or(DEFAULT_FPS), tracks, projection, fixed })
    }

    /// The bone lengths measured on the clip's tracks, at `height` metres, from the proportions
    /// of `start` ([`estimate_lengths`]; a pinhole's perspective is not corrected for).
    pub fn measure_lengths(
        &self,
        prior: &impl FactoredPrior,
        start: &BoneLengths,
        options: &Options,
        height: f64,
    ) -> Result<MeasuredLengths, LiftError> {
        let tracks = &self.tracks;
        estimate_lengths(prior, &tracks.points, &tracks.seen, &self.numbers, start, &options.scale, height)
    }

    /// Each frame's scale at `lengths` (known to within `spread`): estimated from the tracks, and
    /// through a pinhole corrected by each limb's depth in a first solution, since limbs nearer
    /// the camera than the root look too long for the root's depth and push the bounds up.
    pub fn scales(
        &self,
        prior: &(impl FactoredPrior + Sync),
        lengths: &BoneLengths,
        spread: f64,
        options: &Options,
    ) -> Result<Vec<f64>, LiftError> {
        let (tracks, numbers) = (&self.tracks, &self.numbers);
        let scales = estimate_scales(&tracks.points, Some(&tracks.seen), numbers, lengths, &options.scale)?;
        let Camera::Pinhole { focal } = options.camera else {
            return Ok(scales);
        };
        let first = self.solve_at(prior, (lengths, spread), options, scales)?;
        estimate_scales_corrected(
            &tracks.points,
            &tracks.seen,
            &first.depth_factors(focal),
            numbers,
            lengths,
            &options.scale,
        )
    }

    /// Each frame's points (unknown joints placed by the prior) and candidates at `scales`, for
    /// lengths known to within `spread` ([`FrameCandidates::with_spread`]), the signs that the
    /// annotations fix held ([`FrameCandidates::fix_signs`]).
    pub fn candidates(
        &self,
        prior: &(impl FactoredPrior + Sync),
        (lengths, spread): (&BoneLengths, f64),
        scales: &[f64],
    ) -> Result<(Vec<Points2>, Vec<FrameCandidates>), LiftError> {
        let (tracks, numbers, projection) = (&self.tracks, &self.numbers, &self.projection);
        let points: Vec<Points2> = (0..numbers.len())
            .into_par_iter()
            .map(|n| {
                let (points, known) = (&tracks.points[n], &tracks.known[n]);
                if known.iter().all(|k| *k) {
                    Ok(*points)
                } else {
                    missing::infer_missing(points, known, projection, scales[n], lengths, prior)
                        .map_err(|e| e.at_frame(numbers[n]))
                }
            })
            .collect::<Result<_, LiftError>>()?;
        let frames: Vec<FrameCandidates> = points
            .par_iter()
            .zip(scales)
            .zip(&self.fixed)
            .map(|((points, &s), fixed)| {
                let mut candidates = FrameCandidates::with_spread(points, projection, s, lengths, spread);
                if !fixed.is_empty() {
                    candidates.fix_signs(*fixed);
                }
                candidates
            })
            .collect();
        Ok((points, frames))
    }

    /// Candidates and scores of every frame at `scales`, and the chosen configurations, for lengths
    /// known to within `spread`.
    pub fn solve_at(
        &self,
        prior: &(impl FactoredPrior + Sync),
        lengths: (&BoneLengths, f64),
        options: &Options,
        scales: Vec<f64>,
    ) -> Result<Solution, LiftError> {
        let (points, frames) = self.candidates(prior, lengths, &scales)?;
        let (scores, sign_logits) = single::frame_scores(prior, &frames, (&points, self.fps), options.sign_weight);
        // One frame has no travel: the DP would only repeat the single-frame search in f32.
        let path: Vec<SignPattern> = match options.search {
            Search::Sequence if frames.len() > 1 => steady::sequence_path(&frames, &scores, options),
            _ => scores.iter().map(|s| s.best().0).collect(),
        };
        // A fixed segment's two signs are one pose: the search may have named either.
        let path = path.iter().zip(&self.fixed).map(|(c, fixed)| fixed.apply(*c)).collect();
        Ok(Solution { points, frames, scores, sign_logits, path, scales })
    }

    /// The solution at `lengths` (known to within `spread`), at the scales estimated from them
    /// ([`PreparedClip::scales`]).
    pub fn solve(
        &self,
        prior: &(impl FactoredPrior + Sync),
        lengths: &BoneLengths,
        spread: f64,
        options: &Options,
    ) -> Result<Solution, LiftError> {
        let scales = self.scales(prior, lengths, spread, options)?;
        self.solve_at(prior, (lengths, spread), options, scales)
    }

    /// The solution without known lengths: measured on the clip ([`estimate_lengths`], at `height`
    /// metres, from the proportions of `start`), then refined with the depth signs `rounds` times
    /// (lengths → best path → the lengths that make that path cheapest → best path, until the
    /// lengths stop changing; [`refine_lengths`]). Lengths measured so are known only roughly:
    /// their candidates' depths are the expected ones ([`LENGTH_SPREAD`]). Each step is named to
    /// `stage` before it starts.
    pub fn solve_measuring_lengths(
        &self,
        prior: &(impl FactoredPrior + Sync),
        start: &BoneLengths,
        options: &Options,
        (height, rounds): (f64, usize),
        stage: &mut dyn FnMut(&str),
    ) -> Result<(Solution, MeasuredLengths), LiftError> {
        let tracks = &self.tracks;
        stage("measuring the bone lengths on the clip");
        let mut measured = self.measure_lengths(prior, start, options, height)?;
        let spread = LENGTH_SPREAD;
        let frames = self.numbers.len();
        if let Camera::Pinhole { focal } = options.camera {
            stage(&format!("solving {frames} frames at the first measure, to measure again at each depth"));
            // Those are lengths at the root's depth: measure again at each segment's depth in the
            // solution at the first measure.
            let factors = self.solve(prior, &measured.lengths, spread, options)?.depth_factors(focal);
            measured = estimate_lengths_corrected(
                prior,
                &tracks.points,
                &tracks.seen,
                &factors,
                &self.numbers,
                start,
                &options.scale,
                height,
            )?;
        }
        // The search scores a fixed number of frames, so that its time does not grow with the
        // clip: a longer clip's sampled runs are solved alone, at the whole clip's scales, for it.
        let sample = proportions::refine_sample(self.numbers.len());
        let whole = sample.len() == self.numbers.len();
        let mut solved: Option<Solution> = None;
        for round in 1..=rounds {
            stage(&format!("refining the lengths with the depth signs (round {round} of {rounds})"));
            let (points, configs) = if whole {
                let s = self.solve(prior, &measured.lengths, spread, options)?;
                let sampled = (s.points.clone(), s.path.clone());
                solved = Some(s);
                sampled
            } else {
                self.solve_runs(prior, (&measured.lengths, spread), options, &sample)?
            };
            let seen: Vec<[bool; JOINT_COUNT]> = sample.iter().map(|n| tracks.seen[*n]).collect();
            let numbers: Vec<u64> = sample.iter().map(|n| self.numbers[*n]).collect();
            let follows: Vec<bool> = sample.iter().enumerate().map(|(i, n)| i > 0 && sample[i - 1] + 1 == *n).collect();
            let path = LiftedPath {
                follows: &follows,
                points: &points,
                seen: &seen,
                numbers: &numbers,
                projection: &self.projection,
                configs: &configs,
            };
            let refined = refine_lengths(&path, prior, &measured, spread, options)?;
            if refined == measured.lengths {
                break;
            }
            measured.lengths = refined;
            solved = None;
        }
        let solved = match solved {
            Some(solved) => solved,
            None => {
                stage(&format!("scoring {frames} frames' candidates and choosing the path"));
                self.solve(prior, &measured.lengths, spread, options)?
            }
        };
        Ok((solved, measured))
    }

    /// The frames of `range` alone.
    fn subset(&self, range: std::ops::Range<usize>) -> PreparedClip {
        let t = &self.tracks;
        PreparedClip {
            numbers: self.numbers[range.clone()].to_vec(),
            fps: self.fps,
            tracks: Tracks {
                points: t.points[range.clone()].to_vec(),
                seen: t.seen[range.clone()].to_vec(),
                known: t.known[range.clone()].to_vec(),
                relabelled: t.relabelled[range.clone()].to_vec(),
            },
            projection: self.projection,
            fixed: self.fixed[range].to_vec(),
        }
    }

    /// The points lifted and the path of the frames of `sample` (increasing indices), each run of
    /// consecutive frames solved alone at the whole clip's scales (no perspective correction).
    fn solve_runs(
        &self,
        prior: &(impl FactoredPrior + Sync),
        lengths: (&BoneLengths, f64),
        options: &Options,
        sample: &[usize],
    ) -> Result<(Vec<Points2>, Vec<SignPattern>), LiftError> {
        let (tracks, numbers) = (&self.tracks, &self.numbers);
        let scales = estimate_scales(&tracks.points, Some(&tracks.seen), numbers, lengths.0, &options.scale)?;
        let (mut points, mut path) = (Vec::with_capacity(sample.len()), Vec::with_capacity(sample.len()));
        let mut rest = sample;
        while let Some(&start) = rest.first() {
            let run = rest.iter().enumerate().take_while(|(i, n)| **n == start + i).count();
            let solved = self.subset(start..start + run).solve_at(
                prior,
                lengths,
                options,
                scales[start..start + run].to_vec(),
            )?;
            points.extend(solved.points);
            path.extend(solved.path);
            rest = &rest[run..];
        }
        Ok((points, path))
    }

    /// Frame `n`'s `k` best configurations that keep its fixed signs: each fixed segment's two
    /// signs are one pose, listed once.
    fn alternatives(&self, n: usize, scores: &FrameScores, k: usize) -> impl Iterator<Item = (SignPattern, f64)> {
        let fixed = self.fixed[n];
        let copies = 1 << fixed.segments().iter().filter(|f| **f).count();
        let listed = if k == 0 { Vec::new() } else { scores.top_k(k.saturating_mul(copies)) };
        listed.into_iter().filter(move |(c, _)| fixed.allows(*c)).take(k)
    }

    /// The reconstruction `solved` gives: each frame's chosen pose, scale and flags, and the
    /// `top_k` of `options`.
    pub fn result(&self, solved: &Solution, options: &Options) -> Result<Reconstruction, LiftError> {
        let Solution { frames, scores, sign_logits, path, scales, .. } = solved;
        // The scores hold the sign network's evidence too: the prior's own share is reported.
        let candidate = |n: usize, config: SignPattern, score: f64| Candidate {
            config,
            log_prior: score
                - sign_logits.as_ref().map_or(0.0, |z| single::sign_evidence(&z[n], options.sign_weight, config)),
            pose: frames[n].camera_pose(config),
        };
        let results = path
            .iter()
            .enumerate()
            .map(|(n, config)| FrameResult {
                frame: self.numbers[n],
                chosen: candidate(n, *config, scores[n].log_prior(*config)),
                scale: scales[n],
                clamped: frames[n].clamped(*config),
                candidates: self
                    .alternatives(n, &scores[n], options.top_k)
                    .map(|(c, lp)| candidate(n, c, lp))
                    .collect(),
                inferred: self.tracks.seen[n].map(|seen| !seen),
                relabelled: self.tracks.relabelled[n],
                fixed: self.fixed[n].segments(),
            })
            .collect::<Vec<FrameResult>>();
        // A tiny figure far from the image centre can land beyond any pose3d reader's range.
        for f in &results {
            if let Some(far) = f.chosen.pose.points.iter().flatten().find(|v| !METRES.contains(**v)) {
                let message = format!(
                    "the pose lands {far:.3e} m from the camera's axis, outside ±{} m (a figure a few pixels tall \
                     far from the image centre?)",
                    METRES.max
                );
                return Err(LiftError::value(message).at_frame(f.frame));
            }
        }
        Ok(Reconstruction { fps: self.fps, frames: results, scene: None })
    }
}
