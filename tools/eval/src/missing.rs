//! `eval missing`: joints hidden from the clicks (`null` in the annotations), reconstructed by
//! `pointlight-lift`, scored on the hidden joints and on all joints against the same clips with
//! every click given.
//!
//! Test subject 002, prior trained without it ([`Protocol::train_subjects`]), orthographic views at
//! [`TUNING_NOISE_PX`] of click noise, the subject's own bone lengths, lift's default settings
//! (the ones the protocol chose). Points are hidden independently, or in runs of [`RUN_FRAMES`]
//! frames ([`Pattern`]), at each of [`RATES`]; the masks are seeded per clip and pattern.

use crate::camera::IMAGE_SIZE;
use crate::harness::{make_views, CameraKind, Score, View};
use crate::protocol::{EvalError, Protocol, TEST_SUBJECT, TUNING_NOISE_PX};
use pointlight_lift::missing::{check_known, infer_missing, Fit, MAX_END_HOLD};
use pointlight_lift::{BoneLengths, FactoredPrior, Options, PreparedClip, Projection, Search};
use pointlight_maths::vec3::{norm, sub};
use pointlight_skeleton::{Joint, Pose, JOINT_COUNT};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::time::Instant;

/// Shares of the points hidden.
pub const RATES: [f64; 2] = [0.05, 0.2];
/// Length of a run of hidden frames in [`Pattern::Runs`].
pub const RUN_FRAMES: usize = 10;
/// Lengths of the end gaps of the hold-or-prior comparison, frames.
pub const END_GAPS: [usize; 6] = [3, 10, 20, 25, 30, 45];

/// How points are hidden.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pattern {
    /// Each point on its own.
    Points,
    /// Each joint starts a run of [`RUN_FRAMES`] hidden frames at each frame with probability
    /// q = 1 − (1 − rate)^(1/RUN_FRAMES), which hides `rate` of its points (away from the clip's start).
    Runs,
}

impl Pattern {
    /// Name in tables.
    pub fn name(self) -> &'static str {
        match self {
            Pattern::Points => "single points",
            Pattern::Runs => "runs of 10 frames",
        }
    }
}

/// Which points of a clip of `frames` frames are seen. A frame that would then know too little
/// for the single-frame search ([`check_known`]) gets hidden points back at random (a shoulder or
/// hip first), so that both searches get the same masks.
pub fn hide(frames: usize, pattern: Pattern, rate: f64, rng: &mut ChaCha8Rng) -> Vec<[bool; JOINT_COUNT]> {
    let mut seen = vec![[true; JOINT_COUNT]; frames];
    match pattern {
        Pattern::Points => seen.iter_mut().flatten().for_each(|s| *s = !rng.gen_bool(rate)),
        Pattern::Runs => {
            let start = 1.0 - (1.0 - rate).powf(1.0 / RUN_FRAMES as f64);
            for j in 0..JOINT_COUNT {
                for t in 0..frames {
                    if rng.gen_bool(start) {
                        seen[t..(t + RUN_FRAMES).min(frames)].iter_mut().for_each(|s| s[j] = false);
                    }
                }
            }
        }
    }
    for frame in &mut seen {
        while check_known(frame).is_err() {
            let pair_missing = |left: Joint| !frame[left.index()] && !frame[left.mirror().index()];
            let pool: Vec<usize> = if pair_missing(Joint::LeftShoulder) {
                vec![Joint::LeftShoulder.index(), Joint::RightShoulder.index()]
            } else if pair_missing(Joint::LeftHip) {
                vec![Joint::LeftHip.index(), Joint::RightHip.index()]
            } else {
                (0..JOINT_COUNT).filter(|j| !frame[*j]).collect()
            };
            frame[pool[rng.gen_range(0..pool.len())]] = true;
        }
    }
    seen
}

/// Errors of one run over every clip, summed so that clips merge exactly.
#[derive(Clone, Copy, Debug, Default)]
pub struct Tally {
    /// All joints: root-aligned MPJPE, PA-MPJPE, signs, acceleration.
    pub all: Score,
    /// Root-aligned distances of the hidden points, metres, and their number.
    pub hidden_error: f64,
    /// Hidden points.
    pub hidden: usize,
    /// The same points' errors when every click is given.
    pub complete_error: f64,
    /// `hidden_error` and `hidden` by joint.
    pub by_joint: [(f64, usize); JOINT_COUNT],
}

impl Tally {
    fn merge(&mut self, other: &Tally) {
        self.all.merge(&other.all);
        self.hidden_error += other.hidden_error;
        self.hidden += other.hidden;
        self.complete_error += other.complete_error;
        for (a, b) in self.by_joint.iter_mut().zip(&other.by_joint) {
            a.0 += b.0;
            a.1 += b.1;
        }
    }

    /// Millimetres.
    pub fn hidden_mpjpe(&self) -> f64 {
        1000.0 * self.hidden_error / self.hidden as f64
    }

    /// Millimetres.
    pub fn complete_mpjpe(&self) -> f64 {
        1000.0 * self.complete_error / self.hidden as f64
    }
}

/// Each joint's root-aligned distance to the truth.
fn joint_errors(pred: &Pose, truth: &Pose) -> [f64; JOINT_COUNT] {
    let (p, t) = (pred.root_relative(), truth.root_relative());
    std::array::from_fn(|j| norm(sub(p.points[j], t.points[j])))
}

/// One clip lifted from its clicks with the unseen ones `null`.
fn lift(
    view: &View,
    seen: &[[bool; JOINT_COUNT]],
    search: Search,
    max_end_hold: u64,
    lengths: &BoneLengths,
    prior: &(impl FactoredPrior + Sync),
) -> Result<Vec<Pose>, EvalError> {
    let mut annotations = view.annotations();
    for (frame, seen) in annotations.frames.iter_mut().zip(seen) {
        for (p, s) in frame.points.iter_mut().zip(seen) {
            if !s {
                *p = None;
            }
        }
    }
    let options = Options { camera: view.camera.lift_camera(), search, ..Options::default() };
    let lifted = || {
        let clip = PreparedClip::with_end_hold(&annotations, &options, max_end_hold)?;
        clip.result(&clip.solve(prior, lengths, 0.0, &options)?, &options)
    };
    let result = lifted().map_err(|e| e.with_path(view.label.clone()))?;
    Ok(result.frames.into_iter().map(|f| f.chosen.pose).collect())
}

/// Scores one search on every view with the masks `masks` (one per view), against `complete`
/// (the same search's poses from every click).
fn run(
    views: &[View],
    masks: &[Vec<[bool; JOINT_COUNT]>],
    complete: &[Vec<Pose>],
    search: Search,
    max_end_hold: u64,
    prior: &(impl FactoredPrior + Sync),
) -> Result<Tally, EvalError> {
    let per_view: Vec<Tally> = views
        .par_iter()
        .zip(masks)
        .zip(complete)
        .map(|((view, seen), complete)| {
            let lengths = BoneLengths::new(view.true_lengths())?;
            let pred = lift(view, seen, search, max_end_hold, &lengths, prior)?;
            let mut tally = Tally { all: Score::of_clip(&pred, &view.truth), ..Tally::default() };
            for (((p, c), t), seen) in pred.iter().zip(complete).zip(&view.truth).zip(seen) {
                let (e, ec) = (joint_errors(p, t), joint_errors(c, t));
                for j in (0..JOINT_COUNT).filter(|j| !seen[*j]) {
                    tally.hidden_error += e[j];
                    tally.complete_error += ec[j];
                    tally.hidden += 1;
                    tally.by_joint[j].0 += e[j];
                    tally.by_joint[j].1 += 1;
                }
            }
            Ok(tally)
        })
        .collect::<Result<_, EvalError>>()?;
    let mut total = Tally::default();
    per_view.iter().for_each(|t| total.merge(t));
    Ok(total)
}

/// The masks of every view for one pattern and rate: stream by view, pattern and rate.
fn masks(protocol: &Protocol, views: &[View], pattern: Pattern, rate_index: usize) -> Vec<Vec<[bool; JOINT_COUNT]>> {
    views
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let mut rng = ChaCha8Rng::seed_from_u64(protocol.seed);
            rng.set_stream((4 * i + 2 * pattern as usize + rate_index) as u64);
            hide(v.clicks.len(), pattern, RATES[rate_index], &mut rng)
        })
        .collect()
}

/// One joint per clip (in turn) hidden for its first and last `gap` frames.
fn end_gap_masks(views: &[View], gap: usize) -> Vec<Vec<[bool; JOINT_COUNT]>> {
    views
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let n = v.clicks.len();
            (0..n)
                .map(|t| std::array::from_fn(|j| j != i % JOINT_COUNT || (gap..n.saturating_sub(gap)).contains(&t)))
                .collect()
        })
        .collect()
}

/// Whether the single-frame search or the prior is to blame for its errors: for every
/// [`AUDIT_STEP`]-th frame of each view and each joint hidden alone, whether the searched point is
/// at least as good a [`Fit`] as the joint's real (noisy) click, at the view's true scale. Counts
/// (at least as good, searched) per joint.
fn search_against_truth(
    views: &[View],
    prior: &(impl FactoredPrior + Sync),
) -> Result<[(usize, usize); JOINT_COUNT], EvalError> {
    let per_view: Vec<[(usize, usize); JOINT_COUNT]> = views
        .par_iter()
        .map(|view| {
            let lengths = BoneLengths::new(view.true_lengths())?;
            let projection = Projection::new(view.camera.lift_camera(), Some(IMAGE_SIZE), &[]);
            let mut counts = [(0, 0); JOINT_COUNT];
            for (clicks, s) in view.clicks.iter().zip(&view.true_scales).step_by(AUDIT_STEP) {
                for (j, count) in counts.iter_mut().enumerate() {
                    let mut known = [true; JOINT_COUNT];
                    known[j] = false;
                    let searched = infer_missing(clicks, &known, &projection, *s, &lengths, prior)?;
                    let fit = Fit::of(&searched, &known, &projection, *s, &lengths, prior);
                    let truth = Fit::of(clicks, &known, &projection, *s, &lengths, prior);
                    count.0 += usize::from(!truth.better_than(&fit));
                    count.1 += 1;
                }
            }
            Ok(counts)
        })
        .collect::<Result<_, EvalError>>()?;
    let mut total = [(0, 0); JOINT_COUNT];
    for counts in per_view {
        for (t, c) in total.iter_mut().zip(counts) {
            t.0 += c.0;
            t.1 += c.1;
        }
    }
    Ok(total)
}

/// Frames between two checks of [`search_against_truth`].
const AUDIT_STEP: usize = 20;

/// The report (markdown) of `eval missing`.
pub fn report(protocol: &Protocol) -> Result<String, EvalError> {
    let start = Instant::now();
    let prior = protocol.train_prior(&protocol.train_subjects())?;
    let clips = protocol.clips_of(TEST_SUBJECT)?;
    let views = make_views(&clips, CameraKind::Orthographic, TUNING_NOISE_PX, protocol.seed);
    let points: usize = views.iter().map(|v| v.clicks.len() * JOINT_COUNT).sum();
    // Each search's poses from every click, and their scores.
    let complete_of = |search: Search| -> Result<(Vec<Vec<Pose>>, Score), EvalError> {
        let poses: Vec<Vec<Pose>> = views
            .par_iter()
            .map(|v| {
                lift(
                    v,
                    &vec![[true; JOINT_COUNT]; v.clicks.len()],
                    search,
                    MAX_END_HOLD,
                    &BoneLengths::new(v.true_lengths())?,
                    &prior,
                )
            })
            .collect::<Result<_, EvalError>>()?;
        let mut score = Score::default();
        views.iter().zip(&poses).for_each(|(v, p)| score.merge(&Score::of_clip(p, &v.truth)));
        Ok((poses, score))
    };
    let mut doc = String::from(INTRO);
    let _ = writeln!(
        doc,
        "| hidden | share hidden | search | MPJPE hidden joints (mm) | same joints, all clicks given (mm) | MPJPE all joints (mm) | all joints, all clicks given (mm) | sign accuracy | sign accuracy, all clicks given |\n\
         |---|---:|---|---:|---:|---:|---:|---:|---:|"
    );
    // The points pattern at the highest rate, per search, for the by-joint table.
    let mut by_joint = Vec::new();
    for search in [Search::Sequence, Search::Single] {
        let (complete_poses, complete) = complete_of(search)?;
        for pattern in [Pattern::Points, Pattern::Runs] {
            for (r, rate) in RATES.iter().enumerate() {
                let masks = masks(protocol, &views, pattern, r);
                let t = run(&views, &masks, &complete_poses, search, MAX_END_HOLD, &prior)?;
                if pattern == Pattern::Points && r + 1 == RATES.len() {
                    by_joint.push(t);
                }
                let _ = writeln!(
                    doc,
                    "| {} at {:.0}% | {:.1}% | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1}% | {:.1}% |",
                    pattern.name(),
                    100.0 * rate,
                    100.0 * t.hidden as f64 / points as f64,
                    search_name(search),
                    t.hidden_mpjpe(),
                    t.complete_mpjpe(),
                    t.all.mean_mpjpe_root(),
                    complete.mean_mpjpe_root(),
                    100.0 * t.all.signs.accuracy(),
                    100.0 * complete.signs.accuracy()
                );
            }
        }
    }
    let _ = writeln!(
        doc,
        "\n## By joint\n\nSingle points hidden at {:.0}%: MPJPE (mm) of the hidden points of each joint.\n\n\
         | joint | hidden points | sequence | single frame | search at least as good as the click |\n|---|---:|---:|---:|---:|",
        100.0 * RATES[RATES.len() - 1]
    );
    let audit = search_against_truth(&views, &prior)?;
    for j in Joint::ALL {
        let [(seq, n), (single, _)] = [by_joint[0].by_joint[j.index()], by_joint[1].by_joint[j.index()]];
        let (good, searched) = audit[j.index()];
        let _ = writeln!(
            doc,
            "| {} | {n} | {:.1} | {:.1} | {:.0}% |",
            j.name(),
            1000.0 * seq / n as f64,
            1000.0 * single / n as f64,
            100.0 * good as f64 / searched as f64
        );
    }
    let (good, searched) = audit.iter().fold((0, 0), |a, c| (a.0 + c.0, a.1 + c.1));
    let _ = writeln!(
        doc,
        "\nLast column: with the joint hidden alone in every {AUDIT_STEP}th frame, the share of searches whose point \
         fits at least as well as the joint's real click (feasibility, then log-prior; true scale): {:.0}% of {searched}. \
         Where that share is high, the single-frame error is the prior's: its conditional mode is not where \
         the joint was.",
        100.0 * good as f64 / searched as f64
    );
    let _ = writeln!(
        doc,
        "\n## End gaps: hold or prior\n\nSequence search. In each clip one joint (in turn) is hidden for its first and last \
         `gap` frames: the pipeline either holds its nearest seen offset from its anchor or leaves those frames to the \
         single-frame prior search (`PreparedClip::with_end_hold`). Errors of the hidden points.\n\n\
         | gap (frames) | hidden points | hold (mm) | prior (mm) | all clicks given (mm) |\n|---:|---:|---:|---:|---:|"
    );
    let (complete_poses, _) = complete_of(Search::Sequence)?;
    for gap in END_GAPS {
        let masks = end_gap_masks(&views, gap);
        let hold = run(&views, &masks, &complete_poses, Search::Sequence, u64::MAX, &prior)?;
        let by_prior = run(&views, &masks, &complete_poses, Search::Sequence, 0, &prior)?;
        let _ = writeln!(
            doc,
            "| {gap} | {} | {:.1} | {:.1} | {:.1} |",
            hold.hidden,
            hold.hidden_mpjpe(),
            by_prior.hidden_mpjpe(),
            hold.complete_mpjpe()
        );
    }
    let _ = writeln!(
        doc,
        "\nTest subject {TEST_SUBJECT}: {} clips of {} frames; seed {}; {}; run time {:.0} s.",
        views.len(),
        crate::data::CLIP_FRAMES,
        protocol.seed,
        if protocol.quick { "QUICK run (few clips, small prior)" } else { "full run" },
        start.elapsed().as_secs_f64()
    );
    Ok(doc)
}

fn search_name(search: Search) -> &'static str {
    match search {
        Search::Sequence => "sequence",
        Search::Single => "single frame",
    }
}

/// The head of `docs/eval-missing.md`.
const INTRO: &str = "# Missing joints\n\n\
Generated by `eval missing --output docs/eval-missing.md` (run by `bash scripts/eval.sh`; `--quick` \
for a smoke test). Test subject 002 in 4 s clips at 30 fps, prior trained on 001, 003, 005, 006, \
random orthographic cameras, 2 px click noise, the subject's own bone lengths, lift's default \
settings. Hidden points are `null` in the annotations. A frame left with too little for the \
single-frame search (fewer than 6 joints, or no shoulder or no hip) gets hidden points back at \
random, so both searches see the same masks (hence the share hidden below the target).\n\n\
- MPJPE hidden joints: root-aligned error of the hidden points only (a hidden hip moves the root \
  too); next to it, the same points' error when every click is given. MPJPE all joints and sign \
  accuracy over every point, as in `docs/eval.md`.\n\
- Sequence search bridges a joint's gaps in its 2D track, interpolating its offset from its \
  anchor (the next joint towards the torso), and holds that offset over end gaps of up to 25 \
  frames (longer ones go to the prior, see the last table); single-frame search places every \
  hidden joint by the prior's grid search.\n\n";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Clicks;

    #[test]
    fn masks_hide_about_their_rate_and_leave_every_frame_solvable() {
        for pattern in [Pattern::Points, Pattern::Runs] {
            for rate in RATES {
                let mut rng = ChaCha8Rng::seed_from_u64(1);
                let seen: Vec<_> = (0..40).flat_map(|_| hide(120, pattern, rate, &mut rng)).collect();
                assert!(seen.iter().all(|f| check_known(f).is_ok()));
                // Skip each clip's first run length, where runs started before frame 0 are missing.
                let tail: Vec<&[bool; JOINT_COUNT]> = seen.chunks(120).flat_map(|c| &c[RUN_FRAMES..]).collect();
                let hidden = tail.iter().flat_map(|f| f.iter()).filter(|s| !**s).count() as f64
                    / (tail.len() * JOINT_COUNT) as f64;
                // The fix-ups give back a little at 20%.
                assert!((hidden - rate).abs() < 0.2 * rate, "{pattern:?} {rate}: {hidden}");
            }
        }
        // Runs hide whole stretches: most hidden points have a hidden neighbour in time.
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let seen = hide(120, Pattern::Runs, 0.2, &mut rng);
        let hidden: Vec<(usize, usize)> =
            (0..120).flat_map(|t| (0..JOINT_COUNT).map(move |j| (t, j))).filter(|&(t, j)| !seen[t][j]).collect();
        let runs = hidden.iter().filter(|&&(t, j)| (t > 0 && !seen[t - 1][j]) || (t < 119 && !seen[t + 1][j])).count();
        assert!(runs as f64 > 0.9 * hidden.len() as f64);
    }

    use crate::harness::tests::Tilted;

    /// A stick figure swinging its limbs, 120 frames.
    fn swinging_clip() -> crate::data::Clip {
        let frames = (0..crate::data::CLIP_FRAMES)
            .map(|t| {
                let a = 0.5 * (t as f64 * 0.15).sin();
                let mut p = [[0.0; 3]; JOINT_COUNT];
                for (side, x) in [(0, -1.0), (1, 1.0)] {
                    let swing = if side == 0 { a } else { -a };
                    p[side] = [0.18 * x, 1.5, 0.0];
                    p[2 + side] = [0.2 * x, 1.5 - 0.3 * swing.cos(), 0.3 * swing.sin()];
                    p[4 + side] = [0.2 * x, 1.5 - 0.55 * swing.cos(), 0.55 * swing.sin()];
                    p[6 + side] = [0.1 * x, 1.0, 0.0];
                    p[8 + side] = [0.1 * x, 1.0 - 0.45 * swing.cos(), -0.45 * swing.sin()];
                    p[10 + side] = [0.1 * x, 1.0 - 0.9 * swing.cos(), -0.9 * swing.sin()];
                }
                Pose::new(p)
            })
            .collect();
        crate::data::Clip { label: "swing".into(), frames }
    }

    #[test]
    fn tallies_count_exactly_the_hidden_points_and_a_short_gap_is_bridged_closely() {
        let views = make_views(&[swinging_clip()], CameraKind::Orthographic, 0.0, 5);
        let n = views[0].clicks.len();
        let all_seen = vec![vec![[true; JOINT_COUNT]; n]];
        let lengths = BoneLengths::new(views[0].true_lengths()).unwrap();
        let complete = vec![lift(&views[0], &all_seen[0], Search::Sequence, MAX_END_HOLD, &lengths, &Tilted).unwrap()];
        let none = run(&views, &all_seen, &complete, Search::Sequence, MAX_END_HOLD, &Tilted).unwrap();
        assert_eq!((none.hidden, none.all.frames), (0, n));
        // The left wrist hidden over frames 40..44: bridged linearly over a smooth swing.
        let mut masks = all_seen.clone();
        (40..44).for_each(|t| masks[0][t][Joint::LeftWrist.index()] = false);
        let t = run(&views, &masks, &complete, Search::Sequence, MAX_END_HOLD, &Tilted).unwrap();
        assert_eq!(t.hidden, 4);
        assert_eq!(t.by_joint[Joint::LeftWrist.index()].1, 4);
        // Reference: the same points' errors recomputed from the lifted poses.
        let pred = lift(&views[0], &masks[0], Search::Sequence, MAX_END_HOLD, &lengths, &Tilted).unwrap();
        let w = Joint::LeftWrist.index();
        let brute: f64 = (40..44).map(|t| joint_errors(&pred[t], &views[0].truth[t])[w]).sum();
        assert!((t.hidden_error - brute).abs() < 1e-12, "{} vs {brute}", t.hidden_error);
        // The image-plane part of the bridged wrist does not depend on the prior's signs: a linear
        // bridge over 4 frames of a smooth swing stays close to the complete clicks' answer.
        for t in 40..44 {
            let (a, b) = (pred[t].root_relative().points[w], complete[0][t].root_relative().points[w]);
            let xy = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
            assert!(xy < 0.02, "frame {t}: {xy} m");
        }
    }

    #[test]
    fn end_gap_masks_hide_one_joint_at_both_ends() {
        let clicks: Vec<Clicks> = vec![[[0.0; 2]; JOINT_COUNT]; 20];
        let view = View {
            label: "v".into(),
            camera: CameraKind::Orthographic,
            noise_px: 0.0,
            truth: vec![Pose::new([[0.0; 3]; JOINT_COUNT]); 20],
            clicks,
            true_scales: vec![1.0; 20],
            truth_in_scene: Vec::new(),
            up: [0.0, 1.0, 0.0],
        };
        let masks = end_gap_masks(&[view.clone(), view], 3);
        let hidden = |m: &Vec<[bool; JOINT_COUNT]>| {
            m.iter()
                .enumerate()
                .flat_map(|(t, f)| (0..JOINT_COUNT).filter(|j| !f[*j]).map(move |j| (t, j)))
                .collect::<Vec<_>>()
        };
        assert_eq!(hidden(&masks[0]), [(0, 0), (1, 0), (2, 0), (17, 0), (18, 0), (19, 0)]);
        assert_eq!(hidden(&masks[1]).iter().map(|p| p.1).collect::<Vec<_>>(), [1; 6]);
    }
}
