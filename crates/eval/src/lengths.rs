//! `eval lengths`: reconstruction when the person's bone lengths are not known, on bodies unlike
//! the training rigs. The test subject's clips are re-proportioned before they are seen (each
//! segment scaled, joints recomputed along the chains from the mid-hip, so the motion is the
//! same), then lifted with the true lengths, the model's mean lengths (the default), the mean
//! scaled to the true height (`--height`), and lengths measured on the clip
//! ([`pointlight_lift::lengths_from_clip`], as `--estimate-lengths`) at the model's typical height
//! or at the true one.

use crate::data::Clip;
use crate::harness::{make_views, predict, CameraKind, Method, ScaleSource, Score, Settings, View};
use crate::protocol::{EvalError, Protocol, TEST_SUBJECT};
use pointlight_lift::{lengths_from_clip, BoneLengths, Search};
use pointlight_skeleton::{vec3, Joint, Pose, Segment, SEGMENT_COUNT};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::time::Instant;

/// Click noise of this report, pixels (the condition).
pub const NOISE_PX: f64 = 3.0;

/// A body: a factor per segment, [`Segment`] order.
pub struct Body {
    pub name: &'static str,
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
    let chains = [
        (LeftShoulder, LeftElbow, Segment::LeftUpperArm),
        (LeftElbow, LeftWrist, Segment::LeftForearm),
        (RightShoulder, RightElbow, Segment::RightUpperArm),
        (RightElbow, RightWrist, Segment::RightForearm),
        (LeftHip, LeftKnee, Segment::LeftThigh),
        (LeftKnee, LeftAnkle, Segment::LeftShin),
        (RightHip, RightKnee, Segment::RightThigh),
        (RightKnee, RightAnkle, Segment::RightShin),
    ];
    for (parent, child, segment) in chains {
        let offset = vec3::scale(vec3::sub(p(child), p(parent)), f(segment));
        out[child.index()] = vec3::add(out[parent.index()], offset);
    }
    Pose::new(out)
}

/// Where a row's lengths come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Lengths {
    True,
    Mean,
    MeanTimesHeight,
    Measured,
    MeasuredAtHeight,
}

impl Lengths {
    const ALL: [Lengths; 5] =
        [Lengths::True, Lengths::Mean, Lengths::MeanTimesHeight, Lengths::Measured, Lengths::MeasuredAtHeight];

    fn name(self) -> &'static str {
        match self {
            Lengths::True => "true",
            Lengths::Mean => "model's mean (the default)",
            Lengths::MeanTimesHeight => "mean × true height (`--height`)",
            Lengths::Measured => "measured on the clip, typical height",
            Lengths::MeasuredAtHeight => "measured on the clip, true height",
        }
    }

    fn of(self, view: &View, mean: &BoneLengths, settings: &Settings) -> Result<BoneLengths, EvalError> {
        let truth = BoneLengths::new(view.true_lengths())?;
        // What `reconstruct --estimate-lengths` measures on the same clicks.
        let measured = |height: f64| -> Result<BoneLengths, EvalError> {
            let options = settings.options(view.camera, Search::Sequence);
            Ok(lengths_from_clip(&view.annotations(), mean, &options, height)?.lengths)
        };
        Ok(match self {
            Lengths::True => truth,
            Lengths::Mean => *mean,
            Lengths::MeanTimesHeight => mean.scaled_to_height(truth.implied_height())?,
            Lengths::Measured => measured(mean.implied_height())?,
            Lengths::MeasuredAtHeight => measured(truth.implied_height())?,
        })
    }
}

/// Median over segments and views of |p̂ / p − 1|, p a segment's share of the sum of the lengths.
fn proportion_error(pairs: &[(BoneLengths, BoneLengths)]) -> f64 {
    let share = |b: &BoneLengths| {
        let sum: f64 = b.0.iter().sum();
        b.0.map(|l| l / sum)
    };
    let mut errors: Vec<f64> = pairs
        .iter()
        .flat_map(|(got, truth)| {
            let (g, t) = (share(got), share(truth));
            (0..SEGMENT_COUNT).map(move |i| (g[i] / t[i] - 1.0).abs())
        })
        .collect();
    errors.sort_by(f64::total_cmp);
    errors.get(errors.len() / 2).copied().unwrap_or(f64::NAN)
}

/// The report (markdown) of `eval lengths`.
pub fn report(protocol: &Protocol) -> Result<String, EvalError> {
    let start = Instant::now();
    let prior = protocol.train_prior(&protocol.train_subjects())?;
    let mean = BoneLengths::new(prior.bone_lengths().mean)?;
    let settings = Settings::default();
    let clips = protocol.clips_of(TEST_SUBJECT)?;
    let mut doc = String::new();
    let _ = writeln!(
        doc,
        "# Unknown bodies\n\nGenerated by `eval lengths`. Test subject {TEST_SUBJECT} (prior trained on the other \
         subjects), its {} clips re-proportioned before they are seen: each segment's length multiplied by the \
         body's factor and the joints recomputed along the chains from the mid-hip, so the motion stays. \
         Sequence mode, lift's default settings, estimated scale, {NOISE_PX} px click noise. `measured` lengths \
         come from `pointlight_lift::lengths_from_clip`, as `reconstruct --estimate-lengths` (the {} quantile of each segment's image length over \
         the frames at the estimated scale, left and right averaged, {} rounds, scaled to a height; orthographic \
         tracks: no depth correction through a pinhole). Proportion error: median over segments and clips of \
         |p̂ / p − 1|, p a segment's share of the eleven lengths' sum.\n",
        clips.len(),
        pointlight_lift::LENGTH_QUANTILE,
        pointlight_lift::LENGTH_ROUNDS,
    );
    let _ = writeln!(
        doc,
        "| body | camera | lengths | MPJPE root (mm) | PA-MPJPE (mm) | sign accuracy | PA-MPJPE / true lengths' | proportion error |\n\
         |---|---|---|---:|---:|---:|---:|---:|"
    );
    for body in &BODIES {
        let reshaped: Vec<Clip> = clips
            .iter()
            .map(|c| Clip {
                label: c.label.clone(),
                frames: c.frames.iter().map(|p| reproportion(p, &body.factors)).collect(),
            })
            .collect();
        for camera in [CameraKind::Orthographic, CameraKind::Pinhole] {
            let views = make_views(&reshaped, camera, NOISE_PX, protocol.seed);
            let mut true_pa = f64::NAN;
            for lengths in Lengths::ALL {
                let results: Vec<(Score, (BoneLengths, BoneLengths))> = views
                    .par_iter()
                    .map(|view| -> Result<_, EvalError> {
                        let used = lengths.of(view, &mean, &settings)?;
                        let poses = predict(
                            view,
                            Method::Lift(Search::Sequence),
                            &used,
                            ScaleSource::Estimated,
                            &prior,
                            &settings,
                        )?;
                        Ok((Score::of_clip(&poses, &view.truth), (used, BoneLengths::new(view.true_lengths())?)))
                    })
                    .collect::<Result<_, _>>()?;
                let mut score = Score::default();
                results.iter().for_each(|(s, _)| score.merge(s));
                let pairs: Vec<_> = results.into_iter().map(|(_, p)| p).collect();
                let pa = score.mean_mpjpe_procrustes();
                if lengths == Lengths::True {
                    true_pa = pa;
                }
                let _ = writeln!(
                    doc,
                    "| {} | {} | {} | {:.1} | {:.1} | {:.1}% | {:.2} | {} |",
                    body.name,
                    camera.name(),
                    lengths.name(),
                    score.mean_mpjpe_root(),
                    pa,
                    100.0 * score.signs.accuracy(),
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
