//! Bone lengths measured on the clip itself. A segment's image length is at most s·L and comes
//! close to it whenever the segment lies near the image plane, so a high quantile of its image
//! length over the frames, divided by each frame's scale, measures L. The scale estimate needs
//! lengths in turn: start from the prior's proportions, and alternate. The overall size is not
//! observable from one camera, so the result is scaled to a given standing height.

use crate::scale::{
    estimate_scales, estimate_scales_corrected, image_length, quantile, segment_seen, DepthFactors, ScaleOptions,
    NO_DEPTH_CORRECTION,
};
use crate::{
    sequence, BoneLengths, FactoredPrior, FrameCandidates, LiftError, Options, Points2, Projection, SignPattern,
};
use pointlight_prior::proportions::PROPORTION_GROUPS;
use pointlight_skeleton::{Pose, Segment, JOINT_COUNT, SEGMENT_COUNT};
use rayon::prelude::*;

/// The quantile of a segment's image length (in metres at the frame's scale) taken as its length:
/// high, because most frames foreshorten a segment, but below 1, because click noise stretches it.
pub const LENGTH_QUANTILE: f64 = 0.95;

/// How well lengths measured on a clip are known, as a share of each: their candidates' depths are
/// the expected ones under that uncertainty ([`FrameCandidates::with_spread`]).
pub const LENGTH_SPREAD: f64 = 0.05;

/// Rounds of refinement with the signs when no lengths are given: one did better than three on the
/// orthographic views of `eval lengths` and costs a third of the time.
pub const LENGTH_REFINE_ROUNDS: usize = 1;

/// Rounds of scales from lengths, then lengths from scales.
pub const LENGTH_ROUNDS: usize = 3;

/// Left and right segments measured as one.
const PAIRS: [(Segment, Segment); 4] = [
    (Segment::LeftUpperArm, Segment::RightUpperArm),
    (Segment::LeftForearm, Segment::RightForearm),
    (Segment::LeftThigh, Segment::RightThigh),
    (Segment::LeftShin, Segment::RightShin),
];

/// The least share of its proportional length (the start's share at the size of the segments that
/// are not widths) that a measured width keeps. A clip that never shows the person facing the
/// camera measures the shoulders and hips far short, down to a tenth; a body narrower than this is
/// no adult's, and a narrow one seen a little turned stays above it. `eval lengths` states it.
pub const WIDTH_FLOOR: f64 = 0.5;

/// Lengths measured on a clip, and which segments were measured: a segment never seen whole
/// (a joint `null` in every frame), or never at [`SHOWN_SHARE`] of its length, is not measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasuredLengths {
    /// The lengths, at the requested height.
    pub lengths: BoneLengths,
    /// Whether each segment was measured (both ends seen in some frame), in [`Segment`] order.
    pub measured: [bool; SEGMENT_COUNT],
    /// Whether each segment was measured under [`WIDTH_FLOOR`] and raised to it (widths only).
    pub raised: [bool; SEGMENT_COUNT],
    /// Whether the segments not measured take the prior's proportion given the measured ones
    /// ([`FactoredPrior::proportions_given`]; the prior knows bodies), else the start's share.
    pub unmeasured_from_prior: bool,
    /// The proportions the estimate started from (the model's), which bound the widths' search.
    pub proportions: BoneLengths,
}

/// The clip's bone lengths (orthographic tracks), scaled to `height` metres, starting from the
/// proportions of `start`. Only the points in `seen` count: a segment is measured on the frames
/// that saw both its ends. `numbers` are the frames' numbers, for errors.
pub fn estimate_lengths(
    prior: &impl FactoredPrior,
    frames: &[Points2],
    seen: &[[bool; JOINT_COUNT]],
    numbers: &[u64],
    start: &BoneLengths,
    options: &ScaleOptions,
    height: f64,
) -> Result<MeasuredLengths, LiftError> {
    let factors = vec![NO_DEPTH_CORRECTION; frames.len()];
    estimate_lengths_corrected(prior, frames, seen, &factors, numbers, start, options, height)
}

/// [`estimate_lengths`] through a pinhole: each frame's image lengths, and its scale's bounds,
/// multiplied by its segments' depth `factors` (Z / Z_root in a first solution), since a segment
/// nearer the camera than the root looks longer than it is at the root's depth.
#[allow(clippy::too_many_arguments)]
pub(crate) fn estimate_lengths_corrected(
    prior: &impl FactoredPrior,
    frames: &[Points2],
    seen: &[[bool; JOINT_COUNT]],
    factors: &[DepthFactors],
    numbers: &[u64],
    start: &BoneLengths,
    options: &ScaleOptions,
    height: f64,
) -> Result<MeasuredLengths, LiftError> {
    let start = start.scaled_to_height(height)?;
    let mut lengths = start;
    let mut measured = [false; SEGMENT_COUNT];
    let mut raised = [false; SEGMENT_COUNT];
    let mut unmeasured_from_prior = false;
    let mut metric = Vec::with_capacity(frames.len());
    for _ in 0..LENGTH_ROUNDS {
        let scales = estimate_scales_corrected(frames, seen, factors, numbers, &lengths, options)?;
        let mut measures = [f64::NAN; SEGMENT_COUNT];
        for segment in Segment::ALL {
            metric.clear();
            for (((points, seen), s), factors) in frames.iter().zip(seen).zip(&scales).zip(factors) {
                if segment_seen(seen, segment) {
                    metric.push(image_length(points, segment) / s * factors[segment.index()]);
                }
            }
            if !metric.is_empty() {
                measures[segment.index()] = quantile(&metric, LENGTH_QUANTILE);
            }
        }
        forget_unshown(&mut measures, &start);
        for (left, right) in PAIRS {
            let [l, r] = [left, right].map(|s| measures[s.index()]);
            // One side alone stands for both; NaN (neither seen) stays NaN.
            let both = if l.is_nan() {
                r
            } else if r.is_nan() {
                l
            } else {
                0.5 * (l + r)
            };
            measures[left.index()] = both;
            measures[right.index()] = both;
        }
        measured = measures.map(|m| !m.is_nan());
        // Each measured segment's size against the start: `size` of them all, `body` of all but the widths.
        let ratios = |of: &dyn Fn(&Segment) -> bool| -> Vec<f64> {
            let counted = Segment::ALL.iter().filter(|s| measured[s.index()] && of(s));
            counted.map(|s| measures[s.index()] / start.get(*s)).collect()
        };
        let all = ratios(&|_| true);
        if all.is_empty() {
            return Err(LiftError::value("no segment is seen whole in any frame: nothing to measure"));
        }
        let size = quantile(&all, 0.5);
        let others = ratios(&|s| !WIDTHS.contains(s));
        let body = if others.is_empty() { size } else { quantile(&others, 0.5) };
        let floors: [f64; SEGMENT_COUNT] = std::array::from_fn(|i| WIDTH_FLOOR * start.0[i] * body);
        raised = std::array::from_fn(|i| measured[i] && WIDTHS.contains(&Segment::ALL[i]) && measures[i] < floors[i]);
        // The unmeasured keep their starting share, at the measured segments' size against the start.
        let filled = std::array::from_fn(|i| match (measured[i], raised[i]) {
            (false, _) => start.0[i] * size,
            (true, true) => floors[i],
            (true, false) => measures[i],
        });
        // A segment never measured takes the prior's proportion given the segments measured. A
        // raised width keeps its floor: the prior would pull a narrow body back to the mean.
        let known = PROPORTION_GROUPS.map(|g| g.iter().all(|s| measured[s.index()] && !raised[s.index()]));
        let filled = match prior.proportions_given(&filled, &known) {
            Some(given) => {
                unmeasured_from_prior = true;
                std::array::from_fn(|i| if measured[i] { filled[i] } else { given[i] })
            }
            None => filled,
        };
        lengths = BoneLengths::new(filled)?.scaled_to_height(height)?;
    }
    Ok(MeasuredLengths { lengths, measured, raised, unmeasured_from_prior, proportions: start })
}

/// The least share of its proportional length (at the body's measured size) a segment other than
/// a width must show in some frame to count as measured. One that pointed at the camera, or had
/// both ends clicked on one point, in every frame shows nothing of its length; averaged with its
/// twin it would halve the pair.
pub const SHOWN_SHARE: f64 = 0.25;

/// Marks as unmeasured (NaN) each segment other than a width whose measure falls short of
/// [`SHOWN_SHARE`], the body's size taken as the median of the others' measures against `start`.
fn forget_unshown(measures: &mut [f64; SEGMENT_COUNT], start: &BoneLengths) {
    let lengths = Segment::ALL.iter().filter(|s| !WIDTHS.contains(s) && !measures[s.index()].is_nan());
    let ratios: Vec<f64> = lengths.map(|s| measures[s.index()] / start.get(*s)).collect();
    if ratios.is_empty() {
        return;
    }
    let body = quantile(&ratios, 0.5);
    for s in Segment::ALL.iter().filter(|s| !WIDTHS.contains(s)) {
        if measures[s.index()] < SHOWN_SHARE * body * start.get(*s) {
            measures[s.index()] = f64::NAN;
        }
    }
}

/// Relative steps of the coordinate search over the groups' lengths, coarse to fine.
const REFINE_STEPS: [f64; 4] = [0.04, 0.02, 0.01, 0.005];

/// The shoulders' and the hips' widths, widened together first: a person who never faces the
/// camera squarely in a clip shows neither at its full width, so the clip measures both short
/// alike, often by more than the fine steps reach. The measure is a lower bound, so they only grow.
const WIDTHS: &[Segment] = &[Segment::Shoulders, Segment::Hips];

/// Relative steps of the widths' growth, coarse to fine; each is repeated while it lowers the cost.
const WIDTH_STEPS: [f64; 3] = [0.08, 0.04, 0.02];

/// Most moves of one width step: with the steps above, the widths grow at most 1.5-fold. Far
/// beyond the measure, the path's cost no longer tells widths apart reliably.
const WIDTH_REPEATS: usize = 3;

/// How far past the starting proportions (each width against the torso) the widths may grow: a
/// clip that shows a width measures it nearly whole, and the path's cost would widen it further.
const WIDTH_CAP: f64 = 1.1;

/// Weight (per m², in the sequence cost's units) of a segment's image overshooting its length:
/// a segment longer in the image than s·L is clamped, and its joint leaves its click.
const OVERSHOOT_WEIGHT: f64 = 50.0;

/// Frames the refinement scores: runs of consecutive frames (travel is between
/// neighbours), evenly spread, this many in all; every frame of a shorter clip. Public so that a
/// caller knows past which length a clip is sampled (the refinement's time stops growing there).
pub const REFINE_FRAMES: usize = 120;
/// Frames in each sampled run of the refinement.
const REFINE_RUN: usize = 30;

/// The indices of the frames of an `n`-frame clip that [`refine_lengths`] scores, in order.
pub(crate) fn refine_sample(n: usize) -> Vec<usize> {
    if n <= REFINE_FRAMES {
        return (0..n).collect();
    }
    let runs = REFINE_FRAMES / REFINE_RUN;
    // Run starts from 0 to n − REFINE_RUN, evenly spaced.
    (0..runs)
        .flat_map(|r| {
            let start = r * (n - REFINE_RUN) / (runs - 1);
            start..start + REFINE_RUN
        })
        .collect()
}

/// A solved clip: the points lifted (unknown joints placed), which were seen, the frames' numbers,
/// the camera and the chosen configurations.
pub struct LiftedPath<'a> {
    /// Whether each frame follows the one before it here in the clip (travel between them counts).
    pub follows: &'a [bool],
    /// Each frame's points, unknown joints placed.
    pub points: &'a [Points2],
    /// Which points were seen (only seen segments bound the scale and count as overshoot).
    pub seen: &'a [[bool; JOINT_COUNT]],
    /// The frames' numbers as written, for errors.
    pub numbers: &'a [u64],
    /// The camera the points were seen through.
    pub projection: &'a Projection,
    /// The chosen configuration of each frame.
    pub configs: &'a [SignPattern],
}

/// The cost of `path`'s configurations at `lengths` (scales estimated from them): the sequence
/// cost (travel between the frames that follow each other + α · (−log-prior)) plus a fixed weight
/// times each seen segment's squared overshoot of its length, in metres at the frame's scale,
/// plus [`Options::proportion_weight`] times the prior's proportion penalty of the lengths.
pub fn cost_at_lengths(
    path: &LiftedPath,
    prior: &(impl FactoredPrior + Sync),
    (lengths, spread): (&BoneLengths, f64),
    options: &Options,
) -> Result<f64, LiftError> {
    options.validate()?;
    let scales = estimate_scales(path.points, Some(path.seen), path.numbers, lengths, &options.scale)?;
    let mut previous: Option<Pose> = None;
    let mut cost = 0.0;
    let poses: Vec<(Pose, f64)> = (0..path.points.len())
        .into_par_iter()
        .map(|n| {
            let candidates = FrameCandidates::with_spread(&path.points[n], path.projection, scales[n], lengths, spread);
            let pose = candidates.pose(path.configs[n]);
            (pose, prior.log_prior(&pose))
        })
        .collect();
    let frames = path.points.iter().zip(path.seen).zip(&scales).zip(path.follows).zip(poses);
    for ((((points, seen), &s), follows), (pose, log_prior)) in frames {
        cost -= options.alpha * log_prior;
        if let Some(previous) = previous.as_ref().filter(|_| *follows) {
            cost += sequence::travel(previous, &pose, options.travel);
        }
        for segment in Segment::ALL.into_iter().filter(|g| segment_seen(seen, *g)) {
            let over = (image_length(points, segment) / s - lengths.get(segment)).max(0.0);
            cost += OVERSHOOT_WEIGHT * over * over;
        }
        previous = Some(pose);
    }
    if options.proportion_weight > 0.0 {
        cost += options.proportion_weight * prior.proportion_penalty(&lengths.0);
    }
    Ok(cost)
}

/// The lengths near `measured`'s that make `path` cheapest ([`cost_at_lengths`]), at the same height:
/// first the two widths widened together (`WIDTHS`, steps from 8 % down to 2 %, each repeated
/// while it pays, neither past `WIDTH_CAP` of its starting proportion to the torso), then a
/// coordinate search over the left-right groups with relative steps from 4 % down to 0.5 %.
/// Segments the clip never saw keep their lengths' share.
pub fn refine_lengths(
    path: &LiftedPath,
    prior: &(impl FactoredPrior + Sync),
    measured: &MeasuredLengths,
    spread: f64,
    options: &Options,
) -> Result<BoneLengths, LiftError> {
    options.validate()?;
    let height = measured.lengths.implied_height();
    let mut best = (measured.lengths, cost_at_lengths(path, prior, (&measured.lengths, spread), options)?);
    let all_measured = |group: &[Segment]| group.iter().all(|s| measured.measured[s.index()]);
    let to_torso = |l: &BoneLengths, s: Segment| l.get(s) / l.get(Segment::Torso);
    let within_cap =
        |l: &BoneLengths| WIDTHS.iter().all(|w| to_torso(l, *w) <= WIDTH_CAP * to_torso(&measured.proportions, *w));
    // Moves `group` by `factor` up to `times` times while the cost falls and the lengths are
    // `allowed`; whether it moved.
    let move_group = |best: &mut (BoneLengths, f64),
                      group: &[Segment],
                      factor: f64,
                      times: usize,
                      allowed: &dyn Fn(&BoneLengths) -> bool| {
        let mut moved = false;
        for _ in 0..times {
            let mut trial = best.0;
            group.iter().for_each(|s| trial.0[s.index()] *= factor);
            let trial = trial.scaled_to_height(height)?;
            if !allowed(&trial) {
                break;
            }
            let cost = cost_at_lengths(path, prior, (&trial, spread), options)?;
            if cost >= best.1 {
                break;
            }
            *best = (trial, cost);
            moved = true;
        }
        Ok::<bool, LiftError>(moved)
    };
    if all_measured(WIDTHS) {
        for step in WIDTH_STEPS {
            move_group(&mut best, WIDTHS, 1.0 + step, WIDTH_REPEATS, &within_cap)?;
        }
    }
    for step in REFINE_STEPS {
        for group in PROPORTION_GROUPS.into_iter().filter(|g| all_measured(g)) {
            if !move_group(&mut best, group, 1.0 + step, 1, &|_| true)? {
                move_group(&mut best, group, 1.0 - step, 1, &|_| true)?;
            }
        }
    }
    Ok(best.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ScaleMode;

    // A prior that knows no bodies: the clip's measure and the start's shares alone.
    use crate::UniformPrior as NoBodies;

    /// A stick figure in the image plane at `scale` px/m whose limbs swing in and out of depth:
    /// each frame projects the 3-D segments orthographically.
    fn clip(lengths: &BoneLengths, scale: f64, frames: usize) -> Vec<Points2> {
        use pointlight_skeleton::Joint::*;
        (0..frames)
            .map(|f| {
                let t = f as f64 * 0.13;
                // Depth angle of each limb: side-on (cos 1) now and then.
                let c = |phase: f64| (t + phase).sin().abs().max(0.3);
                let mut p = [[0.0; 2]; 12];
                let l = |s: Segment| lengths.get(s) * scale;
                let (hips, shoulders, torso) = (l(Segment::Hips), l(Segment::Shoulders), l(Segment::Torso));
                p[LeftHip.index()] = [hips / 2.0, 0.0];
                p[RightHip.index()] = [-hips / 2.0, 0.0];
                p[LeftShoulder.index()] = [shoulders / 2.0, -torso];
                p[RightShoulder.index()] = [-shoulders / 2.0, -torso];
                let down = |from: [f64; 2], length: f64, cos: f64| [from[0], from[1] + length * cos];
                p[LeftElbow.index()] = down(p[LeftShoulder.index()], l(Segment::LeftUpperArm), c(0.0));
                p[RightElbow.index()] = down(p[RightShoulder.index()], l(Segment::RightUpperArm), c(1.0));
                p[LeftWrist.index()] = down(p[LeftElbow.index()], l(Segment::LeftForearm), c(2.0));
                p[RightWrist.index()] = down(p[RightElbow.index()], l(Segment::RightForearm), c(3.0));
                p[LeftKnee.index()] = down(p[LeftHip.index()], l(Segment::LeftThigh), c(4.0));
                p[RightKnee.index()] = down(p[RightHip.index()], l(Segment::RightThigh), c(5.0));
                p[LeftAnkle.index()] = down(p[LeftKnee.index()], l(Segment::LeftShin), c(6.0));
                p[RightAnkle.index()] = down(p[RightKnee.index()], l(Segment::RightShin), c(0.5));
                p
            })
            .collect()
    }

    #[test]
    fn the_refinement_scores_evenly_spread_runs_of_a_long_clip() {
        assert_eq!(refine_sample(50), (0..50).collect::<Vec<_>>());
        assert_eq!(refine_sample(REFINE_FRAMES).len(), REFINE_FRAMES);
        for n in [REFINE_FRAMES + 1, 1800, 100_000] {
            let sample = refine_sample(n);
            assert_eq!(sample.len(), REFINE_FRAMES);
            assert!(sample.windows(2).all(|w| w[0] < w[1]) && *sample.last().unwrap() == n - 1 && sample[0] == 0);
            // Runs of consecutive frames, which abut only in a clip barely longer than the sample.
            let breaks = sample.windows(2).filter(|w| w[1] != w[0] + 1).count();
            let runs = REFINE_FRAMES / REFINE_RUN;
            assert!(breaks < runs && (n < 2 * REFINE_FRAMES || breaks == runs - 1), "{n}: {breaks}");
        }
    }

    #[test]
    fn a_clip_gives_back_its_own_proportions_at_the_height_asked() {
        // A body unlike the start: narrow shoulders and hips, long legs.
        let truth = BoneLengths::new([0.26, 0.29, 0.25, 0.29, 0.25, 0.14, 0.50, 0.50, 0.50, 0.50, 0.48]).unwrap();
        let start = BoneLengths::new([0.36, 0.26, 0.25, 0.26, 0.25, 0.19, 0.46, 0.49, 0.46, 0.49, 0.49]).unwrap();
        let frames = clip(&truth, 300.0, 200);
        let numbers: Vec<u64> = (0..frames.len() as u64).collect();
        let options = ScaleOptions { mode: ScaleMode::Sequence, ..ScaleOptions::default() };
        let seen = vec![[true; JOINT_COUNT]; frames.len()];
        let got =
            estimate_lengths(&NoBodies, &frames, &seen, &numbers, &start, &options, truth.implied_height()).unwrap();
        assert_eq!(got.raised, [false; SEGMENT_COUNT], "narrow, but seen at full width");
        let got = got.lengths;
        assert!((got.implied_height() - truth.implied_height()).abs() < 1e-9);
        for s in Segment::ALL {
            let error = got.get(s) / truth.get(s) - 1.0;
            assert!(error.abs() < 0.02, "{}: {:.3} m for {:.3} m", s.name(), got.get(s), truth.get(s));
        }
        // The start's proportions are far off: it is the clip that was measured.
        assert!((start.scaled_to_height(truth.implied_height()).unwrap().get(Segment::Shoulders) / 0.26 - 1.0) > 0.2);
        assert!(estimate_lengths(&NoBodies, &frames, &seen, &numbers, &start, &options, f64::NAN).is_err());
    }

    #[test]
    fn through_a_pinhole_each_segment_is_measured_at_its_own_depth() {
        use crate::scale::depth_factors;
        let truth = BoneLengths::new([0.36, 0.29, 0.25, 0.29, 0.25, 0.19, 0.47, 0.49, 0.47, 0.49, 0.49]).unwrap();
        // The figure of `clip` in metres, each limb's far end towards the camera by what its
        // length leaves, the mid-hip 2.5 m in front of a 1000 px pinhole.
        let (focal, root_depth) = (1000.0, 2.5);
        let poses: Vec<Pose> = clip(&truth, 1.0, 200)
            .iter()
            .map(|p| {
                let mut pose = Pose::new(p.map(|[x, y]| [x, -y, 0.0]));
                for (parent, child, segment) in Segment::LIMB_CHAINS {
                    let d = pose.segment_length(segment);
                    let z = pose.joint(parent)[2] + (truth.get(segment).powi(2) - d * d).max(0.0).sqrt();
                    pose.points[child.index()][2] = z;
                }
                pose
            })
            .collect();
        let frames: Vec<Points2> = poses
            .iter()
            .map(|p| p.points.map(|[x, y, z]| [focal * x / (root_depth - z), -focal * y / (root_depth - z)]))
            .collect();
        let factors: Vec<DepthFactors> = poses.iter().map(|p| depth_factors(p, root_depth)).collect();
        let numbers: Vec<u64> = (0..frames.len() as u64).collect();
        let seen = vec![[true; JOINT_COUNT]; frames.len()];
        let options = ScaleOptions { mode: ScaleMode::Sequence, ..ScaleOptions::default() };
        let height = truth.implied_height();
        let worst = |got: &MeasuredLengths| {
            Segment::ALL.iter().map(|s| (got.lengths.get(*s) / truth.get(*s) - 1.0).abs()).fold(0.0, f64::max)
        };
        let plain = estimate_lengths(&NoBodies, &frames, &seen, &numbers, &truth, &options, height).unwrap();
        let corrected =
            estimate_lengths_corrected(&NoBodies, &frames, &seen, &factors, &numbers, &truth, &options, height)
                .unwrap();
        assert!(worst(&corrected) < 0.02, "corrected: {:.3}", worst(&corrected));
        assert!(worst(&plain) > 2.0 * worst(&corrected), "at the root's depth: {:.3}", worst(&plain));
    }

    #[test]
    fn widths_never_seen_facing_the_camera_are_raised_to_the_floor_and_flagged() {
        use pointlight_skeleton::Joint;
        let truth = BoneLengths::new([0.36, 0.29, 0.25, 0.29, 0.25, 0.19, 0.47, 0.49, 0.47, 0.49, 0.49]).unwrap();
        // Seen from the side: the shoulders and hips at a fifth of their width in every frame.
        let mut frames = clip(&truth, 250.0, 150);
        for p in &mut frames {
            for (l, r) in [(Joint::LeftShoulder, Joint::RightShoulder), (Joint::LeftHip, Joint::RightHip)] {
                let mid = (p[l.index()][0] + p[r.index()][0]) / 2.0;
                p[l.index()][0] = mid + 0.2 * (p[l.index()][0] - mid);
                p[r.index()][0] = mid + 0.2 * (p[r.index()][0] - mid);
            }
        }
        let numbers: Vec<u64> = (0..frames.len() as u64).collect();
        let seen = vec![[true; JOINT_COUNT]; frames.len()];
        let options = ScaleOptions { mode: ScaleMode::Sequence, ..ScaleOptions::default() };
        let got =
            estimate_lengths(&NoBodies, &frames, &seen, &numbers, &truth, &options, truth.implied_height()).unwrap();
        let widths = [Segment::Shoulders, Segment::Hips];
        for s in Segment::ALL {
            assert_eq!(got.raised[s.index()], widths.contains(&s), "{}", s.name());
        }
        for s in widths {
            // The floor's share of the proportional width (the others are measured true), not a fifth.
            let share = got.lengths.get(s) / truth.scaled_to_height(got.lengths.implied_height()).unwrap().get(s);
            assert!((share - WIDTH_FLOOR).abs() < 0.03, "{}: {share:.3}", s.name());
        }
    }

    #[test]
    fn a_segment_never_seen_keeps_the_start_share_and_is_flagged() {
        use pointlight_skeleton::Joint;
        let truth = BoneLengths::new([0.36, 0.29, 0.25, 0.29, 0.25, 0.19, 0.47, 0.49, 0.47, 0.49, 0.49]).unwrap();
        let frames = clip(&truth, 250.0, 150);
        let numbers: Vec<u64> = (0..frames.len() as u64).collect();
        // The right wrist is never seen: the right forearm has only its left twin.
        let mut seen = vec![[true; JOINT_COUNT]; frames.len()];
        seen.iter_mut().for_each(|s| s[Joint::RightWrist.index()] = false);
        let options = ScaleOptions { mode: ScaleMode::Sequence, ..ScaleOptions::default() };
        let got =
            estimate_lengths(&NoBodies, &frames, &seen, &numbers, &truth, &options, truth.implied_height()).unwrap();
        assert!(got.measured.iter().all(|m| *m), "the left forearm measures the right one");
        let r = got.lengths.get(Segment::RightForearm) / truth.get(Segment::RightForearm);
        assert!((r - 1.0).abs() < 0.02, "{r}");
        // Neither wrist seen: both forearms come from the start's share, flagged.
        seen.iter_mut().for_each(|s| s[Joint::LeftWrist.index()] = false);
        let got =
            estimate_lengths(&NoBodies, &frames, &seen, &numbers, &truth, &options, truth.implied_height()).unwrap();
        assert!(!got.measured[Segment::LeftForearm.index()] && !got.measured[Segment::RightForearm.index()]);
        assert!(got.measured[Segment::LeftUpperArm.index()]);
        let r = got.lengths.get(Segment::LeftForearm) / truth.get(Segment::LeftForearm);
        assert!((r - 1.0).abs() < 0.03, "{r}");
        let nothing = vec![[false; JOINT_COUNT]; frames.len()];
        assert!(estimate_lengths(&NoBodies, &frames, &nothing, &numbers, &truth, &options, 1.7).is_err());
    }

    #[test]
    fn a_segment_whose_ends_coincide_in_every_frame_is_not_measured() {
        use pointlight_skeleton::Joint;
        let truth = BoneLengths::new([0.36, 0.29, 0.25, 0.29, 0.25, 0.19, 0.47, 0.49, 0.47, 0.49, 0.49]).unwrap();
        let mut frames = clip(&truth, 250.0, 150);
        let numbers: Vec<u64> = (0..frames.len() as u64).collect();
        let seen = vec![[true; JOINT_COUNT]; frames.len()];
        let options = ScaleOptions { mode: ScaleMode::Sequence, ..ScaleOptions::default() };
        let estimate = |frames: &[Points2]| {
            estimate_lengths(&NoBodies, frames, &seen, &numbers, &truth, &options, truth.implied_height()).unwrap()
        };
        let share = |got: &MeasuredLengths, s: Segment| got.lengths.get(s) / truth.get(s);
        // The left elbow clicked on its shoulder: the right upper arm measures both, not half of it.
        frames.iter_mut().for_each(|p| p[Joint::LeftElbow.index()] = p[Joint::LeftShoulder.index()]);
        let got = estimate(&frames);
        assert!(got.measured.iter().all(|m| *m), "the twin stands for the left upper arm");
        assert!((share(&got, Segment::LeftUpperArm) - 1.0).abs() < 0.02, "{}", share(&got, Segment::LeftUpperArm));
        // Both: neither upper arm is measured; they keep the start's share, like segments never seen.
        frames.iter_mut().for_each(|p| p[Joint::RightElbow.index()] = p[Joint::RightShoulder.index()]);
        let got = estimate(&frames);
        for s in [Segment::LeftUpperArm, Segment::RightUpperArm] {
            assert!(!got.measured[s.index()], "{}", s.name());
            assert!((share(&got, s) - 1.0).abs() < 0.03, "{}: {}", s.name(), share(&got, s));
        }
        assert!(got.measured[Segment::LeftForearm.index()]);
    }

    #[test]
    fn a_segment_never_seen_takes_the_prior_proportion_given_the_measured_ones() {
        use pointlight_skeleton::Joint;
        let prior = pointlight_prior::Prior::released();
        let bodies = prior.bone_lengths().proportions.clone().expect("the released model has a proportion prior");
        let truth = BoneLengths::new([0.36, 0.29, 0.25, 0.29, 0.25, 0.19, 0.47, 0.49, 0.47, 0.49, 0.49]).unwrap();
        let frames = clip(&truth, 250.0, 150);
        let numbers: Vec<u64> = (0..frames.len() as u64).collect();
        let mut seen = vec![[true; JOINT_COUNT]; frames.len()];
        for s in seen.iter_mut() {
            s[Joint::LeftWrist.index()] = false;
            s[Joint::RightWrist.index()] = false;
        }
        let options = ScaleOptions { mode: ScaleMode::Sequence, ..ScaleOptions::default() };
        let height = truth.implied_height();
        let got = estimate_lengths(&prior, &frames, &seen, &numbers, &truth, &options, height).unwrap();
        let forearms = [Segment::LeftForearm, Segment::RightForearm];
        assert!(got.unmeasured_from_prior);
        for s in Segment::ALL {
            assert_eq!(!got.measured[s.index()], forearms.contains(&s), "{s:?}");
        }
        // The forearms are the conditional given every other group, at the measured size.
        let mut known = [true; pointlight_prior::proportions::GROUP_COUNT];
        known[2] = false;
        let want = bodies.conditional(&got.lengths.0, &known).unwrap();
        let r = got.lengths.get(Segment::LeftForearm) / want[Segment::LeftForearm.index()];
        assert!((r - 1.0).abs() < 1e-9, "{r}");
        let without = estimate_lengths(&NoBodies, &frames, &seen, &numbers, &truth, &options, height).unwrap();
        assert_ne!(without.lengths.get(Segment::LeftForearm), got.lengths.get(Segment::LeftForearm));
        assert!(!without.unmeasured_from_prior);
    }
}
