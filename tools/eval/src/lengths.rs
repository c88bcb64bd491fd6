//! `eval lengths`: reconstruction when the person's bone lengths are not known, on bodies unlike
//! the training rigs. The test subject's clips are re-proportioned before they are seen (each
//! segment scaled, joints recomputed along the chains from the mid-hip, so the motion is the
//! same), then lifted with the true lengths, the model's mean lengths (the default), the mean
//! scaled to the true height (`--height`), and lengths measured on the clip
//! ([`pointlight_lift::PreparedClip::measure_lengths`], as `--estimate-lengths`) at the model's typical height
//! or at the true one; then the true lengths against none given on each validation subject,
//! held out in turn.

use crate::data::Clip;
use crate::harness::{make_views, predict, CameraKind, Method, ScaleSource, Score, Settings, View};
use crate::protocol::{EvalError, Protocol, TEST_SUBJECT, VALIDATION_SUBJECTS};
use pointlight_lift::{
    BoneLengths, Lengths as RequestLengths, PreparedClip, Reconstruction, Request, Search, LENGTH_REFINE_ROUNDS,
};
use pointlight_maths::vec3;
use pointlight_prior::proportions::{GROUP_COUNT, PROPORTION_GROUPS};
use pointlight_prior::Prior;
use pointlight_skeleton::{Joint, Pose, Segment, SEGMENT_COUNT};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::time::Instant;

/// Click noise of this report, pixels (the condition).
pub const NOISE_PX: f64 = 3.0;

/// A body: a factor per segment, [`Segment`] order.
pub struct Body {
    /// Name in tables.
    pub name: &'static str,
    /// Factor on each segment's length.
    pub factors: [f64; SEGMENT_COUNT],
}

/// [`Segment`] order: shoulders, left upper arm, left forearm, right upper arm, right forearm,
/// hips, left thigh, left shin, right thigh, right shin, torso.
pub const BODIES: [Body; 5] = [
    Body { name: "as captured", factors: [1.0; SEGMENT_COUNT] },
    Body { name: "long limbs (×1.15)", factors: [1.0, 1.15, 1.15, 1.15, 1.15, 1.0, 1.15, 1.15, 1.15, 1.15, 1.0] },
    Body { name: "short limbs (×0.85)", factors: [1.0, 0.85, 0.85, 0.85, 0.85, 1.0, 0.85, 0.85, 0.85, 0.85, 1.0] },
    Body {
        name: "narrow shoulders and hips (×0.65)",
        factors: [0.65, 1.0, 1.0, 1.0, 1.0, 0.65, 1.0, 1.0, 1.0, 1.0, 1.0],
    },
    Body { name: "a child's (×0.6, torso ×0.7)", factors: [0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.7] },
];

/// `pose` with each segment's length multiplied by its factor: every joint keeps its segment's
/// direction from its (re-placed) parent; the mid-hip stays.
pub fn reproportion(pose: &Pose, factors: &[f64; SEGMENT_COUNT]) -> Pose {
    use Joint::*;
    let f = |s: Segment| factors[s.index()];
    let p = |j: Joint| pose.joint(j);
    let mut out = pose.points;
    let mid_hip = pose.mid_hip();
    let mid_shoulder = vec3::add(mid_hip, vec3::scale(vec3::sub(pose.mid_shoulder(), mid_hip), f(Segment::Torso)));
    let half =
        |a: Joint, centre: [f64; 3], factor: f64| vec3::add(centre, vec3::scale(vec3::sub(p(a), centre), factor));
    out[LeftHip.index()] = half(LeftHip, mid_hip, f(Segment::Hips));
    out[RightHip.index()] = half(RightHip, mid_hip, f(Segment::Hips));
    // The shoulders around the moved mid-shoulder, at their old offsets from the old one, scaled.
    let old_mid_shoulder = pose.mid_shoulder();
    for j in [LeftShoulder, RightShoulder] {
        let offset = vec3::scale(vec3::sub(p(j), old_mid_shoulder), f(Segment::Shoulders));
        out[j.index()] = vec3::add(mid_shoulder, offset);
    }
    for (parent, child, segment) in Segment::LIMB_CHAINS {
        let offset = vec3::scale(vec3::sub(p(child), p(parent)), f(segment));
        out[child.index()] = vec3::add(out[parent.index()], offset);
    }
    Pose::new(out)
}

/// The clips with the body's proportions.
fn reshape(clips: &[Clip], body: &Body) -> Vec<Clip> {
    clips
        .iter()
        .map(|c| Clip {
            label: c.label.clone(),
            frames: c.frames.iter().map(|p| reproportion(p, &body.factors)).collect(),
        })
        .collect()
}

/// Where a row's lengths come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Lengths {
    True,
    Mean,
    MeanTimesHeight,
    Measured,
    MeasuredSoft,
    Estimated,
    EstimatedAtHeight,
}

impl Lengths {
    const ALL: [Lengths; 7] = [
        Lengths::True,
        Lengths::Mean,
        Lengths::MeanTimesHeight,
        Lengths::Measured,
        Lengths::MeasuredSoft,
        Lengths::Estimated,
        Lengths::EstimatedAtHeight,
    ];

    fn name(self) -> &'static str {
        match self {
            Lengths::True => "true",
            Lengths::Mean => "model's mean (the previous default)",
            Lengths::MeanTimesHeight => "mean × true height",
            Lengths::Measured => "quantiles of the clip (the previous `--estimate-lengths`)",
            Lengths::MeasuredSoft => "quantiles, expected depths",
            Lengths::Estimated => "**no lengths given** (quantiles, expected depths, refined with the signs)",
            Lengths::EstimatedAtHeight => "no lengths given, `--height` true",
        }
    }

    /// The lengths used on `view`, the poses lifted with them, and whether a width was raised to
    /// its floor (estimated lengths only).
    fn lift(
        self,
        view: &View,
        mean: &BoneLengths,
        prior: &Prior,
        settings: &Settings,
    ) -> Result<(BoneLengths, Vec<Pose>, bool), EvalError> {
        let truth = BoneLengths::new(view.true_lengths())?;
        let options = settings.options(view.camera, Search::Sequence);
        let annotations = view.annotations();
        let poses = |r: Reconstruction| r.frames.into_iter().map(|f| f.chosen.pose).collect::<Vec<Pose>>();
        // As `reconstruct` without lengths (at `height` metres when given).
        let estimated = |height: Option<f64>| -> Result<(BoneLengths, Vec<Pose>, bool), EvalError> {
            let request = Request { annotations: &annotations, lengths: RequestLengths::Estimated { height }, options };
            let outcome = request.run(prior)?;
            Ok((outcome.lengths, poses(outcome.reconstruction), outcome.raised.iter().any(|r| *r)))
        };
        let typical = mean.implied_height();
        let used = match self {
            Lengths::True => truth,
            Lengths::Mean => *mean,
            Lengths::MeanTimesHeight => mean.scaled_to_height(truth.implied_height())?,
            Lengths::Measured => {
                let measured =
                    PreparedClip::new(&annotations, &options)?.measure_lengths(prior, mean, &options, typical)?;
                let raised = measured.raised.iter().any(|r| *r);
                return Ok((measured.lengths, lift_with(view, &measured.lengths, prior, settings)?, raised));
            }
            Lengths::MeasuredSoft => {
                // The measure with its expected depths, not refined with the signs.
                let clip = PreparedClip::new(&annotations, &options)?;
                let (solved, measured) =
                    clip.solve_measuring_lengths(prior, mean, &options, (typical, 0), &mut |_| {})?;
                let raised = measured.raised.iter().any(|r| *r);
                return Ok((measured.lengths, poses(clip.result(&solved, &options)?), raised));
            }
            Lengths::Estimated => return estimated(None),
            Lengths::EstimatedAtHeight => return estimated(Some(truth.implied_height())),
        };
        Ok((used, lift_with(view, &used, prior, settings)?, false))
    }
}

/// Sequence-mode poses of `view` lifted with `lengths` taken as known.
fn lift_with(view: &View, lengths: &BoneLengths, prior: &Prior, settings: &Settings) -> Result<Vec<Pose>, EvalError> {
    Ok(predict(view, Method::Lift(Search::Sequence), lengths, ScaleSource::Estimated, prior, settings)?)
}

/// Relative errors of one length in the sensitivity table.
const SENSITIVITY_ERRORS: [f64; 4] = [-0.03, 0.01, 0.03, 0.05];

/// Segments whose length is made wrong in the sensitivity table (a pair's two sides together).
const SENSITIVITY_GROUPS: [(&str, &[Segment]); 5] = [
    ("upper arms", &[Segment::LeftUpperArm, Segment::RightUpperArm]),
    ("forearms", &[Segment::LeftForearm, Segment::RightForearm]),
    ("thighs", &[Segment::LeftThigh, Segment::RightThigh]),
    ("shoulders", &[Segment::Shoulders]),
    ("torso", &[Segment::Torso]),
];

/// Mean MPJPE (root-aligned) and PA-MPJPE of `views` lifted frame by frame with `lengths_of` each.
fn single_frame(
    views: &[View],
    lengths_of: impl Fn(&View) -> Result<BoneLengths, EvalError> + Sync,
    prior: &Prior,
    settings: &Settings,
) -> Result<(f64, f64), EvalError> {
    let scores: Vec<Score> = views
        .par_iter()
        .map(|view| -> Result<Score, EvalError> {
            let lengths = lengths_of(view)?;
            let poses = predict(view, Method::Lift(Search::Single), &lengths, ScaleSource::Estimated, prior, settings)?;
            Ok(Score::of_clip(&poses, &view.truth))
        })
        .collect::<Result<_, _>>()?;
    let mut score = Score::default();
    scores.iter().for_each(|s| score.merge(s));
    Ok((score.mean_mpjpe_root(), score.mean_mpjpe_procrustes()))
}

/// PA-MPJPE of `views` lifted with each view's true lengths, the `group`'s multiplied by `factor`.
fn pa_with_error(
    views: &[View],
    group: &[Segment],
    factor: f64,
    prior: &Prior,
    settings: &Settings,
) -> Result<f64, EvalError> {
    let scores: Vec<Score> = views
        .par_iter()
        .map(|view| -> Result<Score, EvalError> {
            let mut lengths = view.true_lengths();
            group.iter().for_each(|s| lengths[s.index()] *= factor);
            let poses = lift_with(view, &BoneLengths::new(lengths)?, prior, settings)?;
            Ok(Score::of_clip(&poses, &view.truth))
        })
        .collect::<Result<_, _>>()?;
    let mut score = Score::default();
    scores.iter().for_each(|s| score.merge(s));
    Ok(score.mean_mpjpe_procrustes())
}

/// Each segment's share of the sum of the lengths.
fn shares(lengths: &BoneLengths) -> [f64; SEGMENT_COUNT] {
    let sum: f64 = lengths.0.iter().sum();
    lengths.0.map(|l| l / sum)
}

/// Median over segments and views of |p̂ / p − 1|, p a segment's share of the sum of the lengths.
pub(crate) fn proportion_error(pairs: &[(BoneLengths, BoneLengths)]) -> f64 {
    let mut errors: Vec<f64> = pairs
        .iter()
        .flat_map(|(got, truth)| {
            let (g, t) = (shares(got), shares(truth));
            (0..SEGMENT_COUNT).map(move |i| (g[i] / t[i] - 1.0).abs())
        })
        .collect();
    errors.sort_by(f64::total_cmp);
    errors.get(errors.len() / 2).copied().unwrap_or(f64::NAN)
}

/// The names of the proportion groups ([`PROPORTION_GROUPS`]: a pair's two sides together) in tables.
pub(crate) const GROUP_NAMES: [&str; GROUP_COUNT] =
    ["shoulders", "upper arms", "forearms", "hips", "thighs", "shins", "torso"];

/// Per group of [`PROPORTION_GROUPS`], the mean over views and the group's segments of p̂ / p − 1
/// (p a segment's share of the sum of the lengths) and the median of its absolute value.
pub(crate) fn group_proportion_errors(pairs: &[(BoneLengths, BoneLengths)]) -> Vec<(f64, f64)> {
    PROPORTION_GROUPS
        .iter()
        .map(|group| {
            let mut errors: Vec<f64> = pairs
                .iter()
                .flat_map(|(got, truth)| {
                    let (g, t) = (shares(got), shares(truth));
                    group.iter().map(move |s| g[s.index()] / t[s.index()] - 1.0)
                })
                .collect();
            let mean = errors.iter().sum::<f64>() / errors.len() as f64;
            errors.iter_mut().for_each(|e| *e = e.abs());
            errors.sort_by(f64::total_cmp);
            (mean, errors[errors.len() / 2])
        })
        .collect()
}

/// The proportion prior of `prior`: its bodies, and each group's mean share of the groups' summed
/// lengths with its spread.
fn bodies_table(prior: &Prior) -> String {
    let Some(bodies) = prior.bone_lengths().proportions.as_ref() else {
        return "\n## The bodies of the training data\n\nToo few distinct bodies for a proportion prior.\n".into();
    };
    let lengths = bodies.mean.map(f64::exp);
    let total: f64 = lengths.iter().sum();
    let mut doc = format!(
        "\n## The bodies of the training data\n\nThe proportion prior of the model trained without the test \
         subject: {} distinct bodies (each subject's median lengths; subjects on one rig's lengths, to {:.0} %, are \
         one body), a Gaussian over the seven groups' log-lengths free in overall size, {:.0} % of spread added to \
         each. Mean share of the groups' summed lengths, and the spread of each group's log-length:\n\n\
         | group | mean share | spread |\n|---|---:|---:|\n",
        bodies.bodies,
        100.0 * pointlight_prior::proportions::SAME_BODY_SHARE,
        100.0 * pointlight_prior::proportions::LOG_SPREAD_FLOOR,
    );
    for (g, name) in GROUP_NAMES.iter().enumerate() {
        let _ = writeln!(doc, "| {name} | {:.3} | {:.3} |", lengths[g] / total, bodies.covariance[g][g].sqrt());
    }
    doc
}

/// The validation subjects' table: each held out in turn from the other training subjects, every
/// body and camera, PA-MPJPE with the true lengths and with none given, and the clips whose widths
/// were raised. The settings of the length estimate were chosen on these.
fn validation(protocol: &Protocol, settings: &Settings) -> Result<String, EvalError> {
    let mut doc = String::from(
        "\n## The validation subjects\n\nEach held out in turn from a prior trained on the other training \
         subjects (the test subject excluded), the same bodies, cameras and noise: PA-MPJPE (mm) with the true \
         lengths and with none given. The length estimate's settings were chosen on these.\n\n\
         | subject | body | camera | true lengths | no lengths given | ratio | widths raised |\n\
         |---|---|---|---:|---:|---:|---:|\n",
    );
    for subject in VALIDATION_SUBJECTS {
        let clips = protocol.clips_of(subject)?;
        if clips.is_empty() {
            continue;
        }
        let prior = protocol.prior_without(subject)?;
        let mean = BoneLengths::new(prior.bone_lengths().mean)?;
        for body in &BODIES {
            let reshaped = reshape(&clips, body);
            for camera in [CameraKind::Orthographic, CameraKind::Pinhole] {
                let views = make_views(&reshaped, camera, NOISE_PX, protocol.seed);
                let results: Vec<(Score, Score, bool)> = views
                    .par_iter()
                    .map(|view| -> Result<_, EvalError> {
                        let (_, truth, _) = Lengths::True.lift(view, &mean, &prior, settings)?;
                        let (_, estimated, raised) = Lengths::Estimated.lift(view, &mean, &prior, settings)?;
                        Ok((Score::of_clip(&truth, &view.truth), Score::of_clip(&estimated, &view.truth), raised))
                    })
                    .collect::<Result<_, _>>()?;
                let (mut truth, mut estimated) = (Score::default(), Score::default());
                results.iter().for_each(|(t, e, _)| {
                    truth.merge(t);
                    estimated.merge(e);
                });
                let (t, e) = (truth.mean_mpjpe_procrustes(), estimated.mean_mpjpe_procrustes());
                let raised = results.iter().filter(|r| r.2).count();
                let _ = writeln!(
                    doc,
                    "| {subject} | {} | {} | {t:.1} | {e:.1} | {:.2} | {raised} of {} |",
                    body.name,
                    camera.name(),
                    e / t,
                    views.len()
                );
            }
        }
    }
    Ok(doc)
}

/// The report (markdown) of `eval lengths`.
pub fn report(protocol: &Protocol) -> Result<String, EvalError> {
    let start = Instant::now();
    let prior = protocol.train_prior(&protocol.train_subjects())?;
    let mean = BoneLengths::new(prior.bone_lengths().mean)?;
    let settings = Settings::default();
    let clips = protocol.clips_of(TEST_SUBJECT)?;
    let captured = make_views(&clips, CameraKind::Orthographic, NOISE_PX, protocol.seed);
    let sensitivity_base = pa_with_error(&captured, &[], 1.0, &prior, &settings)?;
    let sensitivity: Vec<(&str, Vec<f64>)> = SENSITIVITY_GROUPS
        .iter()
        .map(|(name, group)| -> Result<_, EvalError> {
            let row = SENSITIVITY_ERRORS
                .iter()
                .map(|e| pa_with_error(&captured, group, 1.0 + e, &prior, &settings))
                .collect::<Result<Vec<f64>, _>>()?;
            Ok((*name, row))
        })
        .collect::<Result<_, _>>()?;
    let mut single = String::new();
    let _ = writeln!(
        single,
        "\n## Single frames\n\nOne image cannot show every segment side-on, so a single frame takes the model's \
         mean proportions, at `--height`. Each frame of the same views lifted alone (`--single`), orthographic.\n\n\
         | body | lengths | MPJPE root (mm) | PA-MPJPE (mm) | PA-MPJPE / true lengths' |\n|---|---|---:|---:|---:|"
    );
    for body in &BODIES {
        let reshaped = reshape(&clips, body);
        let views = make_views(&reshaped, CameraKind::Orthographic, NOISE_PX, protocol.seed);
        let truth = |v: &View| Ok(BoneLengths::new(v.true_lengths())?);
        let (true_root, true_pa) = single_frame(&views, truth, &prior, &settings)?;
        let at_height = |v: &View| Ok(mean.scaled_to_height(BoneLengths::new(v.true_lengths())?.implied_height())?);
        let (root, pa) = single_frame(&views, at_height, &prior, &settings)?;
        let _ = writeln!(single, "| {} | true | {true_root:.1} | {true_pa:.1} | 1.00 |", body.name);
        let _ = writeln!(single, "| {} | mean × true height | {root:.1} | {pa:.1} | {:.2} |", body.name, pa / true_pa);
    }
    let mut doc = String::new();
    let _ = writeln!(
        doc,
        "# Unknown bodies\n\nGenerated by `eval lengths`. Test subject {TEST_SUBJECT} (prior trained on the other \
         subjects), its {} clips re-proportioned before they are seen: each segment's length multiplied by the \
         body's factor and the joints recomputed along the chains from the mid-hip, so the motion stays. \
         Sequence mode, lift's default settings, estimated scale, {NOISE_PX} px click noise.\n\n\
         Lengths: `true` and the model's mean are taken as known. The other rows are the steps of \
         `reconstruct` without lengths: the {} quantile of each segment's image length over the frames at the \
         estimated scale, left and right averaged, a width under {} of its share at the other segments' size \
         raised to that, {} rounds, at the model's typical height \
         (`PreparedClip::measure_lengths`); the same lengths with each depth the one expected when a \
         length is known to within {:.0} % (`FrameCandidates::with_spread`), and through a pinhole measured \
         again with each segment at its depth in the clip solved at the first measure; then {} round(s) of refinement with \
         the signs (the path's cost at lengths near those: the shoulders' and hips' widths together over a \
         wide range, then a coordinate search over the seven left-right groups; the path solved again at the \
         best). The last row is the same at the true height (`--height`). \
         Proportion error: median over segments and clips of |p̂ / p − 1|, p a segment's share of the eleven \
         lengths' sum. Ratios are to the true lengths' row of the same body and camera.\n",
        clips.len(),
        pointlight_lift::LENGTH_QUANTILE,
        pointlight_lift::WIDTH_FLOOR,
        pointlight_lift::LENGTH_ROUNDS,
        100.0 * pointlight_lift::LENGTH_SPREAD,
        LENGTH_REFINE_ROUNDS,
    );
    let _ = writeln!(
        doc,
        "| body | camera | lengths | MPJPE root (mm) | PA-MPJPE (mm) | sign accuracy | MPJPE / true lengths' | \
         PA-MPJPE / true lengths' | proportion error |\n|---|---|---|---:|---:|---:|---:|---:|---:|"
    );
    let mut by_segment = Vec::new();
    for body in &BODIES {
        let reshaped = reshape(&clips, body);
        for camera in [CameraKind::Orthographic, CameraKind::Pinhole] {
            let views = make_views(&reshaped, camera, NOISE_PX, protocol.seed);
            let (mut true_root, mut true_pa) = (f64::NAN, f64::NAN);
            for lengths in Lengths::ALL {
                let results: Vec<(Score, (BoneLengths, BoneLengths), bool)> = views
                    .par_iter()
                    .map(|view| -> Result<_, EvalError> {
                        let (used, poses, raised) = lengths.lift(view, &mean, &prior, &settings)?;
                        let truth = BoneLengths::new(view.true_lengths())?;
                        Ok((Score::of_clip(&poses, &view.truth), (used, truth), raised))
                    })
                    .collect::<Result<_, _>>()?;
                let mut score = Score::default();
                results.iter().for_each(|(s, _, _)| score.merge(s));
                let raised = results.iter().filter(|r| r.2).count();
                let pairs: Vec<_> = results.into_iter().map(|(_, p, _)| p).collect();
                if lengths == Lengths::Estimated {
                    by_segment.push((body.name, camera, group_proportion_errors(&pairs), raised, views.len()));
                }
                let (root, pa) = (score.mean_mpjpe_root(), score.mean_mpjpe_procrustes());
                if lengths == Lengths::True {
                    (true_root, true_pa) = (root, pa);
                }
                let _ = writeln!(
                    doc,
                    "| {} | {} | {} | {root:.1} | {pa:.1} | {:.1}% | {:.2} | {:.2} | {} |",
                    body.name,
                    camera.name(),
                    lengths.name(),
                    100.0 * score.signs.accuracy(),
                    root / true_root,
                    pa / true_pa,
                    if lengths == Lengths::True {
                        "—".to_string()
                    } else {
                        format!("{:.1}%", 100.0 * proportion_error(&pairs))
                    }
                );
            }
        }
    }
    let _ = writeln!(
        doc,
        "\n## Proportions by segment\n\nThe **no lengths given** rows: per segment, the mean of p̂ / p − 1 over \
         the clips (the bias), and in brackets the median of its absolute value; and the clips in which a width \
         was measured under its floor and raised to it.\n"
    );
    let names: Vec<&str> = GROUP_NAMES.to_vec();
    let _ = writeln!(
        doc,
        "| body | camera | {} | widths raised |\n|---|---|{}---:|",
        names.join(" | "),
        "---:|".repeat(names.len())
    );
    for (body, camera, errors, raised, clips) in by_segment {
        let cells: Vec<String> =
            errors.iter().map(|(mean, median)| format!("{:+.1}% ({:.1}%)", 100.0 * mean, 100.0 * median)).collect();
        let _ = writeln!(doc, "| {body} | {} | {} | {raised} of {clips} |", camera.name(), cells.join(" | "));
    }
    let _ = writeln!(
        doc,
        "\n## Sensitivity to one length\n\nThe body as captured, orthographic, the true lengths but one \
         (a pair's two sides together) made wrong by a share of it: PA-MPJPE (mm), against {:.1} mm with every \
         length true.\n",
        sensitivity_base
    );
    let header: Vec<String> = SENSITIVITY_ERRORS.iter().map(|e| format!("{:+.0} %", 100.0 * e)).collect();
    let _ = writeln!(doc, "| segment | {} |\n|---|{}", header.join(" | "), "---:|".repeat(header.len()));
    for (name, row) in sensitivity {
        let cells: Vec<String> = row.iter().map(|pa| format!("{pa:.1}")).collect();
        let _ = writeln!(doc, "| {name} | {} |", cells.join(" | "));
    }
    doc.push_str(&single);
    doc.push_str(&validation(protocol, &settings)?);
    doc.push_str(&bodies_table(&prior));
    let _ = writeln!(doc, "\nSeed {}; run time {:.0} s.", protocol.seed, start.elapsed().as_secs_f64());
    Ok(doc)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproportioning_scales_every_segment_and_keeps_directions() {
        let pose = Pose::new(std::array::from_fn(|j| {
            let j = j as f64;
            [0.1 * j - 0.3 * (j % 2.0), 1.5 - 0.11 * j, 0.05 * (j * 1.7).sin()]
        }));
        let factors = [0.7, 1.1, 1.2, 0.9, 0.8, 0.6, 1.3, 1.05, 0.95, 1.15, 0.85];
        let out = reproportion(&pose, &factors);
        assert_eq!(out.mid_hip(), pose.mid_hip());
        for s in Segment::ALL {
            let (a, b) = (pose.segment_vector(s), out.segment_vector(s));
            for k in 0..3 {
                assert!((b[k] - a[k] * factors[s.index()]).abs() < 1e-12, "{}", s.name());
            }
        }
        let same = reproportion(&pose, &[1.0; SEGMENT_COUNT]);
        for (a, b) in same.points.iter().zip(&pose.points) {
            assert!((0..3).all(|k| (a[k] - b[k]).abs() < 1e-12));
        }
    }
}
