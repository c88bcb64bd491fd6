//! `eval detector`: 2D input as a pose detector gives it, lifted by `pointlight-lift`.
//!
//! A detector's points differ from clicks in four ways, each a parameter of [`Corruption`]:
//! - noise of several pixels, larger where the detector is less sure: each point draws a
//!   confidence c uniformly from [[`CONFIDENCE_LOW`], 1], and its noise's standard deviation is
//!   proportional to (1.1 − c), scaled so that its mean square is the nominal noise;
//! - left/right inversions (Ronchi and Perona's term): for 1–3 frames, the labels of a whole arm,
//!   a whole leg, or one pair (elbows, wrists, knees or ankles) are exchanged, at the detector's
//!   usual confidence;
//! - outliers: a point 30–100 px off its place for 1–2 frames, at a low confidence (0.1–0.6);
//! - dropouts: points missing (`null`), each on its own.
//!
//! Test subject 002 (prior trained without it), sequence mode, the subject's own bone lengths.
//! Each clip's corruption comes from its own ChaCha stream. The track options are chosen on the
//! validation subjects, each held out from a prior trained on the others.

use crate::harness::{make_views, CameraKind, Score, Settings, View};
use crate::missing::{hide, Pattern};
use crate::protocol::{EvalError, Protocol, TEST_SUBJECT, VALIDATION_SUBJECTS};
use pointlight_lift::{BoneLengths, FactoredPrior, Lengths, Request, Search, TrackOptions};
use pointlight_skeleton::pose2d;
use pointlight_skeleton::{Joint, JOINT_COUNT};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::time::Instant;

/// Lowest confidence of a point that is neither an outlier nor missing.
pub const CONFIDENCE_LOW: f64 = 0.6;

/// Root mean square of (1.1 − c) for c uniform on [0.6, 1]: normalises the noise.
const NOISE_SHAPE_RMS: f64 = 0.321_455_025_366_970_8;

/// Pairs closer than this in the image (pixels, true positions) make swaps that no track can show:
/// recall is also reported over the others.
pub const SEPARATED_PX: f64 = 15.0;

/// How a view's 2D points are corrupted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corruption {
    /// Root mean square of each coordinate's noise, pixels.
    pub noise_px: f64,
    /// Share of frames with a label swap.
    pub swap_rate: f64,
    /// Share of points missing.
    pub missing_rate: f64,
    /// Share of points that are outliers.
    pub outlier_rate: f64,
    /// Whether points carry a confidence (else they are clicks, and the noise is uniform).
    pub confidences: bool,
}

/// The condition of the table's headline.
pub const HEADLINE: Corruption =
    Corruption { noise_px: 5.0, swap_rate: 0.03, missing_rate: 0.05, outlier_rate: 0.01, confidences: true };

/// Careful clicks: the reference of the headline.
pub const CLICKS: Corruption =
    Corruption { noise_px: 3.0, swap_rate: 0.0, missing_rate: 0.0, outlier_rate: 0.0, confidences: false };

/// One corrupted view, and the truth about its corruption.
pub struct Detected {
    /// The corrupted clicks, as a pose2d document.
    pub annotations: pose2d::Document,
    /// Per frame, the joints whose labels were exchanged (both joints of each pair).
    pub swapped: Vec<[bool; JOINT_COUNT]>,
    /// Per frame and pair (its left joint's index / 2), the true image distance of its two joints.
    pub separation: Vec<[f64; JOINT_COUNT / 2]>,
}

/// The label sets a swap exchanges, as left joints.
const SWAP_KINDS: [&[Joint]; 6] = [
    &[Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftWrist],
    &[Joint::LeftHip, Joint::LeftKnee, Joint::LeftAnkle],
    &[Joint::LeftElbow],
    &[Joint::LeftWrist],
    &[Joint::LeftKnee],
    &[Joint::LeftAnkle],
];

/// `view` (noise-free clicks) as a detector with `corruption` would report it.
pub fn detect(view: &View, corruption: &Corruption, rng: &mut ChaCha8Rng) -> Detected {
    let n = view.clicks.len();
    let unit = Normal::new(0.0, 1.0).expect("unit normal");
    let mut annotations = view.annotations();
    let separation = view
        .clicks
        .iter()
        .map(|c| std::array::from_fn(|k| (c[2 * k][0] - c[2 * k + 1][0]).hypot(c[2 * k][1] - c[2 * k + 1][1])))
        .collect();
    for frame in &mut annotations.frames {
        for point in frame.points.iter_mut().flatten() {
            let (c, sigma) = if corruption.confidences {
                let c = rng.gen_range(CONFIDENCE_LOW..=1.0);
                (Some(c), corruption.noise_px * (1.1 - c) / NOISE_SHAPE_RMS)
            } else {
                (None, corruption.noise_px)
            };
            point.uv = point.uv.map(|x| x + sigma * unit.sample(rng));
            point.confidence = c;
        }
    }
    // Outliers: runs of 1–2 frames.
    for j in 0..JOINT_COUNT {
        let mut t = 0;
        while t < n {
            if rng.gen_bool(corruption.outlier_rate / 1.5) {
                let (angle, distance) = (rng.gen_range(0.0..std::f64::consts::TAU), rng.gen_range(30.0..100.0));
                for frame in annotations.frames[t..(t + rng.gen_range(1..=2)).min(n)].iter_mut() {
                    if let Some(p) = frame.points[j].as_mut() {
                        p.uv = [p.uv[0] + distance * angle.cos(), p.uv[1] + distance * angle.sin()];
                        p.confidence = corruption.confidences.then(|| rng.gen_range(0.1..0.6));
                    }
                }
                t += 3;
            } else {
                t += 1;
            }
        }
    }
    // Swaps: runs of 1–3 frames (2 on average).
    let mut swapped = vec![[false; JOINT_COUNT]; n];
    let mut t = 0;
    while t < n {
        if rng.gen_bool(corruption.swap_rate / 2.0) {
            let kind = SWAP_KINDS[rng.gen_range(0..SWAP_KINDS.len())];
            let end = (t + rng.gen_range(1..=3)).min(n);
            for (frame, swapped) in annotations.frames[t..end].iter_mut().zip(&mut swapped[t..end]) {
                for left in kind {
                    let (l, r) = (left.index(), left.mirror().index());
                    frame.points.swap(l, r);
                    swapped[l] = true;
                    swapped[r] = true;
                }
            }
            t += 4;
        } else {
            t += 1;
        }
    }
    let seen = hide(n, Pattern::Points, corruption.missing_rate, rng);
    for (frame, seen) in annotations.frames.iter_mut().zip(&seen) {
        for (p, seen) in frame.points.iter_mut().zip(seen) {
            if !seen {
                *p = None;
            }
        }
    }
    Detected { annotations, swapped, separation }
}

/// Errors and swap findings of one run, summed over clips.
#[derive(Clone, Copy, Debug, Default)]
pub struct Tally {
    /// Pose errors of the lifted clips.
    pub score: Score,
    /// Pair-frames swapped, relabelled by lift, and both.
    pub planted: usize,
    /// Pair-frames lift relabelled.
    pub found: usize,
    /// Pair-frames relabelled that were swapped.
    pub right: usize,
    /// Of the planted ones, those whose pair lies at least [`SEPARATED_PX`] apart, and those found.
    pub planted_separated: usize,
    /// Of the separated swaps, those lift found.
    pub right_separated: usize,
}

impl Tally {
    fn merge(&mut self, other: &Tally) {
        self.score.merge(&other.score);
        self.planted += other.planted;
        self.found += other.found;
        self.right += other.right;
        self.planted_separated += other.planted_separated;
        self.right_separated += other.right_separated;
    }

    /// Share of relabelled pair-frames that were swapped.
    pub fn precision(&self) -> f64 {
        self.right as f64 / self.found as f64
    }

    /// Share of swapped pair-frames that lift relabelled.
    pub fn recall(&self) -> f64 {
        self.right as f64 / self.planted as f64
    }

    /// [`Tally::recall`] over the separated pairs only.
    pub fn recall_separated(&self) -> f64 {
        self.right_separated as f64 / self.planted_separated as f64
    }
}

/// The bone lengths a run lifts with.
#[derive(Clone, Copy, Debug)]
pub enum RunLengths {
    /// Each clip's own.
    Own,
    /// None given: estimated on each clip, as `reconstruct` does without `--bone-lengths`.
    Estimated,
}

/// Lifts every view of `views` corrupted by `corruption` with `settings` and `lengths`, and
/// scores it.
pub fn run(
    protocol: &Protocol,
    views: &[View],
    corruption: &Corruption,
    (settings, lengths): (&Settings, RunLengths),
    prior: &(impl FactoredPrior + Sync),
) -> Result<Tally, EvalError> {
    let per_view: Vec<Tally> = views
        .par_iter()
        .enumerate()
        .map(|(i, view)| {
            let mut rng = ChaCha8Rng::seed_from_u64(protocol.seed);
            rng.set_stream(2 * i as u64 + view.camera as u64);
            let detected = detect(view, corruption, &mut rng);
            let options = settings.options(view.camera, Search::Sequence);
            let annotations = &detected.annotations;
            let lengths = match lengths {
                RunLengths::Own => Lengths::Given(BoneLengths::new(view.true_lengths())?),
                RunLengths::Estimated => Lengths::Estimated { height: None },
            };
            let result = Request { annotations, lengths, options }
                .run(prior)
                .map(|outcome| outcome.reconstruction)
                .map_err(|e| e.with_path(view.label.clone()))?;
            let pred: Vec<_> = result.frames.iter().map(|f| f.chosen.pose).collect();
            let mut tally = Tally { score: Score::of_clip(&pred, &view.truth), ..Tally::default() };
            for ((f, swapped), separation) in result.frames.iter().zip(&detected.swapped).zip(&detected.separation) {
                for (k, apart) in separation.iter().enumerate() {
                    let (planted, found) = (swapped[2 * k], f.relabelled[2 * k]);
                    tally.planted += usize::from(planted);
                    tally.found += usize::from(found);
                    tally.right += usize::from(planted && found);
                    if planted && *apart >= SEPARATED_PX {
                        tally.planted_separated += 1;
                        tally.right_separated += usize::from(found);
                    }
                }
            }
            Ok(tally)
        })
        .collect::<Result<_, EvalError>>()?;
    let mut total = Tally::default();
    per_view.iter().for_each(|t| total.merge(t));
    Ok(total)
}

/// The tracks lifted as given: no relabelling, plain smoothing, confidence ignored.
const AS_GIVEN: TrackOptions =
    TrackOptions { relabel: false, robust: false, confidence_power: 0.0, ..TrackOptions::DEFAULT };

/// The track options tried on the validation subjects: each handling switched off in turn, and
/// the confidence's weight and threshold.
fn candidates() -> Vec<(&'static str, TrackOptions)> {
    let base = TrackOptions::DEFAULT;
    vec![
        ("as given (no relabelling, plain smoothing, confidence ignored)", AS_GIVEN),
        ("confidence-weighted smoothing only", TrackOptions { relabel: false, robust: false, ..base }),
        ("+ robust smoothing", TrackOptions { relabel: false, ..base }),
        ("+ relabelling (all: the defaults)", base),
        ("all, confidence ignored", TrackOptions { confidence_power: 0.0, ..base }),
        ("all, confidence to the power 1", TrackOptions { confidence_power: 1.0, ..base }),
        ("all, points below 0.3 dropped", TrackOptions { min_confidence: 0.3, ..base }),
        ("all, points below 0.5 dropped", TrackOptions { min_confidence: 0.5, ..base }),
    ]
}

fn mm(x: f64) -> String {
    format!("{x:.1}")
}

fn percent(x: f64) -> String {
    if x.is_nan() {
        "–".into()
    } else {
        format!("{:.1} %", 100.0 * x)
    }
}

/// The report (markdown) of `eval detector`.
pub fn report(protocol: &Protocol) -> Result<String, EvalError> {
    let start = Instant::now();
    let defaults = Settings::default();
    let mut out = String::from("# Detector-like input\n\n");
    out.push_str(
        "Generated by `eval detector` (`make eval`). Points as a 2D pose detector reports them: noise that \
         grows as the detector's confidence falls (c uniform on [0.6, 1], the noise's standard deviation \
         proportional to 1.1 − c), left/right inversions of a whole arm, a whole leg or one pair for 1–3 \
         frames, outliers 30–100 px off for 1–2 frames at confidence 0.1–0.6, and missing points. \
         Sequence mode, each clip's own bone lengths.\n\n",
    );
    // Validation: each subject held out from a prior trained on the other training subjects.
    let mut folds = Vec::new();
    for subject in VALIDATION_SUBJECTS {
        let prior = protocol.prior_without(subject)?;
        let views = make_views(&protocol.clips_of(subject)?, CameraKind::Orthographic, 0.0, protocol.seed);
        folds.push((prior, views));
    }
    let pooled = |corruption: &Corruption, tracks: TrackOptions| -> Result<Tally, EvalError> {
        let mut total = Tally::default();
        for (prior, views) in &folds {
            let settings = Settings { tracks, ..defaults };
            total.merge(&run(protocol, views, corruption, (&settings, RunLengths::Own), prior)?);
        }
        Ok(total)
    };
    writeln!(
        out,
        "## Choosing the track options (validation subjects {}, pooled)\n\n\
         | track options | detector-like MPJPE (mm) | signs | swaps: precision | recall | clicks (3 px) MPJPE |\n\
         |---|---:|---:|---:|---:|---:|",
        VALIDATION_SUBJECTS.join(", ")
    )
    .expect("string");
    for (name, tracks) in candidates() {
        let (detected, clicks) = (pooled(&HEADLINE, tracks)?, pooled(&CLICKS, tracks)?);
        let swaps = |t: &Tally, x: f64| if t.found == 0 && !tracks.relabel { "–".into() } else { percent(x) };
        writeln!(
            out,
            "| {name} | {} | {} | {} | {} | {} |",
            mm(detected.score.mean_mpjpe_root()),
            percent(detected.score.signs.accuracy()),
            swaps(&detected, detected.precision()),
            swaps(&detected, detected.recall()),
            mm(clicks.score.mean_mpjpe_root()),
        )
        .expect("string");
    }
    drop(folds);
    // The test subject, with the defaults, under each condition.
    let prior = protocol.train_prior(&protocol.train_subjects())?;
    let clips = protocol.clips_of(TEST_SUBJECT)?;
    let frames: usize = clips.iter().map(|c| c.frames.len()).sum();
    writeln!(
        out,
        "\n## Test subject {TEST_SUBJECT} ({} clips, {frames} frames), lift's defaults\n\n\
         Headline: {} px noise, swaps in {:.0} % of frames, {:.0} % of points missing, {:.0} % outliers. \
         \"× clicks\" is the MPJPE over that of the same clips clicked at 3 px with no errors, through the same \
         camera. Swap recall \"apart\" counts only swaps of pairs at least {SEPARATED_PX} px apart in the image \
         (closer ones change the clicks by less than the noise); \"swapped\" is the number of pair-frames \
         swapped.\n\n\
         | camera | input | track handling | MPJPE (mm) | × clicks | PA-MPJPE (mm) | signs | swapped | swaps: precision | recall | recall, apart |\n\
         |---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
        clips.len(),
        HEADLINE.noise_px,
        100.0 * HEADLINE.swap_rate,
        100.0 * HEADLINE.missing_rate,
        100.0 * HEADLINE.outlier_rate
    )
    .expect("string");
    let conditions: [(&str, Corruption); 7] = [
        ("clicks, 3 px", CLICKS),
        ("**detector-like (headline)**", HEADLINE),
        ("headline without outliers", Corruption { outlier_rate: 0.0, ..HEADLINE }),
        ("headline, swaps in 10 % of frames", Corruption { swap_rate: 0.1, ..HEADLINE }),
        ("headline at 3 px", Corruption { noise_px: 3.0, ..HEADLINE }),
        ("headline at 8 px", Corruption { noise_px: 8.0, ..HEADLINE }),
        ("headline, 20 % missing", Corruption { missing_rate: 0.2, ..HEADLINE }),
    ];
    // The clicks and the headline again with no lengths given, against these rows' own lengths.
    let mut no_lengths = String::new();
    // Every condition through the orthographic camera; the clicks and the headline through a pinhole.
    for (camera, shown) in [(CameraKind::Orthographic, conditions.len()), (CameraKind::Pinhole, 2)] {
        let views = make_views(&clips, camera, 0.0, protocol.seed);
        let test = |corruption: &Corruption, tracks: TrackOptions| {
            run(protocol, &views, corruption, (&Settings { tracks, ..defaults }, RunLengths::Own), &prior)
        };
        let reference = test(&CLICKS, TrackOptions::DEFAULT)?;
        for (name, corruption) in &conditions[..shown] {
            for (handling, tracks) in [("defaults", TrackOptions::DEFAULT), ("none", AS_GIVEN)] {
                let t = if *corruption == CLICKS && tracks == TrackOptions::DEFAULT {
                    reference
                } else {
                    test(corruption, tracks)?
                };
                if (*corruption == CLICKS || *corruption == HEADLINE) && tracks == TrackOptions::DEFAULT {
                    let estimated = run(protocol, &views, corruption, (&defaults, RunLengths::Estimated), &prior)?;
                    no_lengths += &no_lengths_row(camera, name.trim_matches('*'), &estimated, &t);
                }
                let swaps =
                    |x: f64| if corruption.swap_rate == 0.0 || !tracks.relabel { "–".into() } else { percent(x) };
                writeln!(
                    out,
                    "| {} | {name} | {handling} | {} | {:.2} | {} | {} | {} | {} | {} | {} |",
                    camera.name(),
                    mm(t.score.mean_mpjpe_root()),
                    t.score.mean_mpjpe_root() / reference.score.mean_mpjpe_root(),
                    mm(t.score.mean_mpjpe_procrustes()),
                    percent(t.score.signs.accuracy()),
                    t.planted,
                    swaps(t.precision()),
                    swaps(t.recall()),
                    swaps(t.recall_separated()),
                )
                .expect("string");
            }
        }
    }
    writeln!(
        out,
        "\n## No bone lengths given\n\nWhat a user with a detector and no tape measure gets: the lengths estimated on \
         each clip as `reconstruct` does without `--bone-lengths`, at the model's typical height (so the MPJPE counts \
         the person's size too; PA-MPJPE does not). \"× own lengths\" is the PA-MPJPE over that of the same input \
         lifted with the clip's own lengths (the rows above).\n\n\
         | camera | input | MPJPE (mm) | PA-MPJPE (mm) | × own lengths | signs |\n|---|---|---:|---:|---:|---:|\n{no_lengths}"
    )
    .expect("string");
    writeln!(out, "({:.0} s on this machine.)", start.elapsed().as_secs_f64()).expect("string");
    Ok(out)
}

/// A row of the no-lengths table: `estimated`'s figures and its PA-MPJPE over that of `own`.
fn no_lengths_row(camera: CameraKind, input: &str, estimated: &Tally, own: &Tally) -> String {
    format!(
        "| {} | {input} | {} | {} | {:.2} | {} |\n",
        camera.name(),
        mm(estimated.score.mean_mpjpe_root()),
        mm(estimated.score.mean_mpjpe_procrustes()),
        estimated.score.mean_mpjpe_procrustes() / own.score.mean_mpjpe_procrustes(),
        percent(estimated.score.signs.accuracy()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::CameraKind;
    use pointlight_skeleton::Pose;

    fn still_view(frames: usize) -> View {
        let points: [[f64; 3]; JOINT_COUNT] = std::array::from_fn(|j| [(j % 2) as f64 * 0.4, -(j as f64) * 0.1, 0.0]);
        let clicks: Vec<_> = (0..frames)
            .map(|_| std::array::from_fn(|j| [100.0 + 200.0 * points[j][0], 300.0 + 200.0 * points[j][1]]))
            .collect();
        View {
            label: "still".into(),
            camera: CameraKind::Orthographic,
            noise_px: 0.0,
            truth: vec![Pose::new(points); frames],
            clicks,
            true_scales: vec![200.0; frames],
            truth_in_scene: Vec::new(),
            up: [0.0, 1.0, 0.0],
        }
    }

    #[test]
    fn corruption_rates_come_out_as_asked() {
        let view = still_view(20_000);
        let corruption =
            Corruption { noise_px: 4.0, swap_rate: 0.05, missing_rate: 0.1, outlier_rate: 0.0, confidences: true };
        let detected = detect(&view, &corruption, &mut ChaCha8Rng::seed_from_u64(1));
        let n = view.clicks.len() as f64;
        let swapped_frames = detected.swapped.iter().filter(|s| s.iter().any(|x| *x)).count() as f64 / n;
        assert!((swapped_frames - 0.05).abs() < 0.01, "swapped share {swapped_frames}");
        let points: Vec<_> = detected.annotations.frames.iter().flat_map(|f| f.points).collect();
        let missing = points.iter().filter(|p| p.is_none()).count() as f64 / points.len() as f64;
        assert!((missing - 0.1).abs() < 0.01, "missing share {missing}");
        // Unswapped points: the noise's root mean square per coordinate, and confidences in range.
        let mut sum = 0.0;
        let mut count = 0;
        for ((f, swapped), clicks) in detected.annotations.frames.iter().zip(&detected.swapped).zip(&view.clicks) {
            for j in (0..JOINT_COUNT).filter(|j| !swapped[*j]) {
                if let Some(p) = f.points[j] {
                    assert!((CONFIDENCE_LOW..=1.0).contains(&p.confidence.unwrap()));
                    sum += (p.uv[0] - clicks[j][0]).powi(2) + (p.uv[1] - clicks[j][1]).powi(2);
                    count += 2;
                }
            }
        }
        let rms = (sum / count as f64).sqrt();
        assert!((rms - 4.0).abs() < 0.1, "noise rms {rms}");
    }

    #[test]
    fn noise_shape_constant_is_the_rms_of_its_shape() {
        // ∫ (1.1 − c)² dc over [0.6, 1] / 0.4, by the midpoint rule.
        let steps = 100_000;
        let mean_square: f64 = (0..steps)
            .map(|i| 1.1 - (CONFIDENCE_LOW + (1.0 - CONFIDENCE_LOW) * (i as f64 + 0.5) / steps as f64))
            .map(|x| x * x)
            .sum::<f64>()
            / steps as f64;
        assert!((mean_square.sqrt() - NOISE_SHAPE_RMS).abs() < 1e-9);
    }
}
