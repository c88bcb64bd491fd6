//! `eval signs`: where the sequence mode's depth signs go wrong, per held-out subject.
//!
//! For the test subject, each validation subject and each source of motion unlike the rest (dance,
//! martial arts; each prior trained without its subject), every
//! segment-frame that counts for sign accuracy is marked right or wrong, for the sequence mode and
//! for the oracle on the same tracks. The report gives the wrong share per segment, how many
//! segments are wrong together (one limb, or a depth reversal of much of the body), and the
//! longest stretches of one segment wrong, with the clip they are in.

use crate::harness::{make_views, predict, CameraKind, LengthSource, Method, ScaleSource, Settings, View};
use crate::metrics::{mark, marks, Mark, SIGN_DEPTH_SHARE};
use crate::protocol::{EvalError, Protocol, TEST_SUBJECT, TUNING_NOISE_PX, VALIDATION_SUBJECTS};
use crate::unlike::UNLIKE_SUBJECTS;
use pointlight_lift::Search;
use pointlight_skeleton::{Pose, Segment, SEGMENT_COUNT};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// Frames of uncounted signs that a stretch of wrong ones may cross and still be one stretch.
pub const STRETCH_GAP: usize = 3;

/// A run of frames in which one segment's sign is wrong wherever it is counted.
#[derive(Clone, Debug, PartialEq)]
pub struct Stretch {
    /// The segment whose sign is wrong.
    pub segment: Segment,
    /// First frame of the run (a wrong mark), counted from the clip's start.
    pub first: usize,
    /// Last frame of the run (a wrong mark).
    pub last: usize,
    /// Frames of the run in which the sign was counted and wrong.
    pub wrong: usize,
}

/// The stretches of wrong signs of one segment in a clip, given its mark per frame: a stretch
/// starts and ends on a wrong mark, and is broken by a right mark or by more than
/// [`STRETCH_GAP`] uncounted frames in a row.
pub fn stretches(segment: Segment, marks: &[Mark]) -> Vec<Stretch> {
    let mut out: Vec<Stretch> = Vec::new();
    let mut open: Option<Stretch> = None;
    for (t, mark) in marks.iter().enumerate() {
        match mark {
            Mark::Wrong => match &mut open {
                Some(s) if t - s.last <= STRETCH_GAP + 1 => {
                    s.last = t;
                    s.wrong += 1;
                }
                _ => {
                    out.extend(open.take());
                    open = Some(Stretch { segment, first: t, last: t, wrong: 1 });
                }
            },
            Mark::Right => out.extend(open.take()),
            Mark::Uncounted => {}
        }
    }
    out.extend(open);
    out
}

/// The CMU index's motion descriptions by trial stem (`005_04`), from every `cmu-index.csv`
/// beside the trials (columns: subject, trial, description, ...). None when there is no index.
pub fn motion_descriptions(protocol: &Protocol) -> Result<BTreeMap<String, String>, EvalError> {
    let mut folders: Vec<std::path::PathBuf> = protocol
        .subjects
        .trials
        .values()
        .flatten()
        .filter_map(|t| t.path.parent().and_then(Path::parent).map(Path::to_path_buf))
        .collect();
    folders.sort();
    folders.dedup();
    let mut out = BTreeMap::new();
    for index in folders.iter().map(|f| f.join("cmu-index.csv")).filter(|p| p.is_file()) {
        let bad = |e: csv::Error| EvalError::Data(crate::data::DataError::Input(format!("{}: {e}", index.display())));
        for record in csv::Reader::from_path(&index).map_err(bad)?.records() {
            let record = record.map_err(bad)?;
            let number = |i: usize| record.get(i).and_then(|v| v.trim().parse::<u32>().ok());
            if let (Some(subject), Some(trial), Some(text)) = (number(0), number(1), record.get(2)) {
                out.insert(format!("{subject:03}_{trial:02}"), text.to_owned());
            }
        }
    }
    Ok(out)
}

/// The trial stem of a clip label (`005_04@240` → `005_04`).
fn stem(label: &str) -> &str {
    label.split('@').next().unwrap_or(label)
}

/// `pose` with limb `segment`'s depth extent reversed, the joints below it carried along: the
/// other sign of that segment, exactly as the candidates make it under an orthographic camera.
pub fn flipped(pose: &Pose, segment: Segment) -> Option<Pose> {
    let (_, child, _) = Segment::LIMB_CHAINS.iter().find(|(_, _, s)| *s == segment)?;
    let dz = pose.segment_vector(segment)[2];
    let mut moved = vec![*child];
    for (parent, below, _) in Segment::LIMB_CHAINS {
        if moved.contains(&parent) {
            moved.push(below);
        }
    }
    let mut out = *pose;
    for joint in moved {
        out.points[joint.index()][2] -= 2.0 * dz;
    }
    Some(out)
}

/// A view's label and its marks per frame: the sequence mode's, then the oracle's.
type ViewMarks = (String, Vec<[Mark; SEGMENT_COUNT]>, Vec<[Mark; SEGMENT_COUNT]>);

/// One subject's marks: per view, per frame, the sequence mode's and the oracle's; and of the
/// sequence mode's wrong limb signs, how many the prior alone would have set right (the other
/// sign of that segment, the rest of the pose as chosen, scores higher).
struct Marked {
    subject: String,
    views: Vec<ViewMarks>,
    wrong_limbs: usize,
    prior_prefers_truth: usize,
    network: Option<NetworkTally>,
}

/// The sign network alone on a subject's views: its accuracy on fresh views of its own training
/// poses (from the model card), and per camera (orthographic, pinhole) the counted segment-frames,
/// those whose logit has the true sign, and those wrong with a logit beyond ±[`CONFIDENT_LOGIT`].
struct NetworkTally {
    training_accuracy: f64,
    cameras: [[usize; 3]; 2],
}

/// A logit this far from 0 (odds of e² ≈ 7 to 1) is a confident answer.
const CONFIDENT_LOGIT: f64 = 2.0;

/// The network's answers on `views` against their truth: counted, right, confidently wrong.
fn network_tally(model: &pointlight_prior::SignModel, views: &[View]) -> [usize; 3] {
    let mut out = [0; 3];
    for view in views {
        for (logits, truth) in model.logits(&view.clicks, crate::data::CLIP_FPS).iter().zip(&view.truth) {
            for segment in Segment::ALL {
                // A positive logit says "towards the camera", as a positive Δz does.
                let z = logits[segment.index()];
                match mark(z, truth, segment) {
                    Mark::Uncounted => {}
                    Mark::Right => out[..2].iter_mut().for_each(|n| *n += 1),
                    Mark::Wrong => {
                        out[0] += 1;
                        out[2] += usize::from(z.abs() > CONFIDENT_LOGIT);
                    }
                }
            }
        }
    }
    out
}

/// How many of a frame's counted segments are wrong together, as the report groups them.
const TOGETHER: [(&str, usize, usize); 4] =
    [("1", 1, 1), ("2", 2, 2), ("3–4", 3, 4), ("5 or more (much of the body reversed)", 5, SEGMENT_COUNT)];

/// Longest stretches listed per subject.
const LISTED_STRETCHES: usize = 8;

fn mark_subject(protocol: &Protocol, subject: &str, settings: &Settings) -> Result<Option<Marked>, EvalError> {
    let clips = protocol.clips_of(subject)?;
    if clips.is_empty() {
        return Ok(None);
    }
    let prior = protocol.prior_without(subject)?;
    let mean = prior.bone_lengths().mean;
    let views = make_views(&clips, CameraKind::Orthographic, TUNING_NOISE_PX, protocol.seed);
    let mark_view = |view: &View| -> Result<_, EvalError> {
        let lengths = LengthSource::True.lengths(view, &mean)?;
        let [ours, oracle] = [Method::Lift(Search::Sequence), Method::Oracle { smoothed: true }]
            .map(|m| predict(view, m, &lengths, ScaleSource::Estimated, &prior, settings));
        let (ours, oracle) = (ours?, oracle?);
        let mark_all = |pred: &[Pose]| pred.iter().zip(&view.truth).map(|(p, t)| marks(p, t)).collect::<Vec<_>>();
        let (ours_marks, oracle_marks) = (mark_all(&ours), mark_all(&oracle));
        let (mut wrong, mut prefers) = (0, 0);
        for (pose, frame) in ours.iter().zip(&ours_marks) {
            for (_, _, segment) in Segment::LIMB_CHAINS {
                if let (Mark::Wrong, Some(other)) = (frame[segment.index()], flipped(pose, segment)) {
                    wrong += 1;
                    prefers +=
                        usize::from(prior.log_prior(&other.root_relative()) > prior.log_prior(&pose.root_relative()));
                }
            }
        }
        Ok((view.label.clone(), ours_marks, oracle_marks, wrong, prefers))
    };
    let marked = views.par_iter().map(mark_view).collect::<Result<Vec<_>, _>>()?;
    let network = prior.signs().map(|model| NetworkTally {
        training_accuracy: prior.info().sign_fit.map_or(f64::NAN, |f| f.accuracy),
        cameras: [
            network_tally(model, &views),
            network_tally(model, &make_views(&clips, CameraKind::Pinhole, TUNING_NOISE_PX, protocol.seed)),
        ],
    });
    Ok(Some(Marked {
        network,
        subject: subject.to_owned(),
        wrong_limbs: marked.iter().map(|m| m.3).sum(),
        prior_prefers_truth: marked.iter().map(|m| m.4).sum(),
        views: marked.into_iter().map(|(label, ours, oracle, _, _)| (label, ours, oracle)).collect(),
    }))
}

fn percent(part: usize, whole: usize) -> String {
    if whole == 0 {
        "—".into()
    } else {
        format!("{:.1}%", 100.0 * part as f64 / whole as f64)
    }
}

/// Per segment, over `views`: signs counted, wrong in the sequence mode, wrong in the oracle.
fn tally<'a>(views: impl IntoIterator<Item = &'a ViewMarks>) -> [[usize; 3]; SEGMENT_COUNT] {
    let mut out = [[0; 3]; SEGMENT_COUNT];
    for (_, ours, oracle) in views {
        for (a, b) in ours.iter().zip(oracle) {
            for s in 0..SEGMENT_COUNT {
                if a[s] != Mark::Uncounted {
                    out[s][0] += 1;
                    out[s][1] += usize::from(a[s] == Mark::Wrong);
                    out[s][2] += usize::from(b[s] == Mark::Wrong);
                }
            }
        }
    }
    out
}

/// A tally's three counts summed over the segments.
fn total(tally: &[[usize; 3]; SEGMENT_COUNT]) -> [usize; 3] {
    tally.iter().fold([0; 3], |a, b| [a[0] + b[0], a[1] + b[1], a[2] + b[2]])
}

/// A table's header with a column per subject, right-aligned.
fn subject_header(doc: &mut String, first: &str, marked: &[Marked]) {
    let _ = write!(doc, "| {first} |");
    for m in marked {
        let _ = write!(doc, " {} |", m.subject);
    }
    *doc += "\n|---|";
    *doc += &"---:|".repeat(marked.len());
}

/// Wrong segment-frames of the sequence mode, by how many segments of the frame are wrong.
fn together(m: &Marked) -> [usize; TOGETHER.len()] {
    let mut out = [0; TOGETHER.len()];
    for (_, ours, _) in &m.views {
        for frame in ours {
            let wrong = frame.iter().filter(|&&k| k == Mark::Wrong).count();
            if let Some(i) = TOGETHER.iter().position(|&(_, lo, hi)| (lo..=hi).contains(&wrong)) {
                out[i] += wrong;
            }
        }
    }
    out
}

/// The report's markdown.
pub fn report(protocol: &Protocol) -> Result<String, EvalError> {
    let start = Instant::now();
    let settings = Settings::default();
    let mut marked = Vec::new();
    for subject in std::iter::once(TEST_SUBJECT).chain(VALIDATION_SUBJECTS).chain(UNLIKE_SUBJECTS) {
        marked.extend(mark_subject(protocol, subject, &settings)?);
    }
    let mut doc = format!(
        "# Which depth signs go wrong\n\n\
         Generated by `eval signs` (part of `make eval`). Each subject is held out: its prior is trained on the other \
         training subjects. The test subject, the validation subjects, then the motion unlike the rest \
         (`docs/eval-unlike.md`). Orthographic camera, {TUNING_NOISE_PX} px of click noise, true bone lengths, estimated \
         scale, sequence mode with the library's settings, against the oracle (best of 2048) on the same smoothed \
         tracks. A segment's sign counts where its true |Δz| exceeds {SIGN_DEPTH_SHARE} of its length.\n\n"
    );
    by_segment(&mut doc, &marked);
    wrong_together(&mut doc, &marked);
    prior_preference(&mut doc, &marked);
    network_alone(&mut doc, &marked);
    let motions = motion_descriptions(protocol)?;
    let motion = |label: &str| motions.get(stem(label)).map_or("—", String::as_str).to_owned();
    worst_trials(&mut doc, &marked, &motion);
    longest_stretches(&mut doc, &marked, &motion);
    let _ = writeln!(doc, "\nRun time {:.0} s.", start.elapsed().as_secs_f64());
    Ok(doc)
}

/// Wrong signs per segment and subject, the sequence mode's against the oracle's.
fn by_segment(doc: &mut String, marked: &[Marked]) {
    *doc += "## Wrong signs by segment (sequence mode / oracle)\n\n";
    subject_header(doc, "segment", marked);
    let tallies: Vec<_> = marked.iter().map(|m| tally(&m.views)).collect();
    for s in Segment::ALL {
        let _ = write!(doc, "\n| {} |", s.name());
        for t in &tallies {
            let [counted, ours, oracle] = t[s.index()];
            let _ = write!(doc, " {} / {} |", percent(ours, counted), percent(oracle, counted));
        }
    }
    *doc += "\n| **all** |";
    for t in &tallies {
        let [counted, ours, oracle] = total(t);
        let _ = write!(doc, " **{}** / {} |", percent(ours, counted), percent(oracle, counted));
    }
}

/// The sequence mode's wrong segment-frames by how many of their frame's segments are wrong.
fn wrong_together(doc: &mut String, marked: &[Marked]) {
    *doc += "\n\n## How many segments are wrong together\n\nShare of the sequence mode's wrong segment-frames that \
             are in frames with this many wrong segments.\n\n";
    subject_header(doc, "wrong in the frame", marked);
    let groups: Vec<_> = marked.iter().map(together).collect();
    for (i, (name, _, _)) in TOGETHER.iter().enumerate() {
        let _ = write!(doc, "\n| {name} |");
        for g in &groups {
            let _ = write!(doc, " {} |", percent(g[i], g.iter().sum()));
        }
    }
}

/// Of the wrong limb signs, the share the prior alone would have set right.
fn prior_preference(doc: &mut String, marked: &[Marked]) {
    *doc += "\n\n## Is it the prior?\n\nOf the sequence mode's wrong limb signs (arms and legs), the share that the \
             prior alone would set right: the other sign of that segment, with the rest of the pose as chosen, has the \
             higher log-prior. A small share means the prior itself prefers the wrong sign, and the path only follows \
             it.\n\n| subject | wrong limb segment-frames | the prior prefers the true sign |\n|---|---:|---:|";
    for m in marked {
        let _ =
            write!(doc, "\n| {} | {} | {} |", m.subject, m.wrong_limbs, percent(m.prior_prefers_truth, m.wrong_limbs));
    }
}

/// The sign network's own answers per subject, against its accuracy on its training poses.
fn network_alone(doc: &mut String, marked: &[Marked]) {
    let _ = write!(
        doc,
        "\n\n## The sign network alone\n\nThe sign of each logit of the subject's prior's network (trained without \
         the subject), on the same orthographic views and on pinhole views of the same clips, against its accuracy on \
         fresh views of its own training poses (the model card's). Confidently wrong: the wrong sign with odds \
         beyond e^{CONFIDENT_LOGIT} to 1 (at the library's sign weight w, a logit z favours its sign by w·z nats \
         of log-prior: by more than {:.0} here).\n\n| subject | training views | orthographic | confidently wrong | pinhole | confidently wrong \
         |\n|---|---:|---:|---:|---:|---:|",
        pointlight_lift::DEFAULT_SIGN_WEIGHT * CONFIDENT_LOGIT
    );
    for m in marked {
        let Some(net) = &m.network else { continue };
        let _ = write!(doc, "\n| {} | {:.1}% |", m.subject, 100.0 * net.training_accuracy);
        for [counted, right, confident] in net.cameras {
            let _ = write!(doc, " {} | {} |", percent(right, counted), percent(confident, counted));
        }
    }
}

/// Per subject, the trials with the largest share of wrong signs, with their motion.
fn worst_trials(doc: &mut String, marked: &[Marked], motion: &dyn Fn(&str) -> String) {
    *doc += "\n\n## The motions with the most wrong signs\n\nPer subject, the five trials with the largest share of \
             wrong signs in the sequence mode (the oracle's in brackets), with the CMU index's description.\n";
    for m in marked {
        let mut trials: BTreeMap<&str, Vec<&ViewMarks>> = BTreeMap::new();
        for view in &m.views {
            trials.entry(stem(&view.0)).or_default().push(view);
        }
        let mut ranked: Vec<(&str, [usize; 3])> =
            trials.into_iter().map(|(trial, views)| (trial, total(&tally(views)))).filter(|(_, t)| t[0] > 0).collect();
        ranked.sort_by(|a, b| (b.1[1] * a.1[0]).cmp(&(a.1[1] * b.1[0])).then(a.0.cmp(b.0)));
        let _ = write!(
            doc,
            "\n### {}\n\n| trial | motion | wrong signs (oracle) | counted |\n|---|---|---:|---:|",
            m.subject
        );
        for (trial, [counted, ours, oracle]) in ranked.iter().take(5) {
            let _ = write!(
                doc,
                "\n| {trial} | {} | {} ({}) | {counted} |",
                motion(trial),
                percent(*ours, *counted),
                percent(*oracle, *counted)
            );
        }
        *doc += "\n";
    }
}

/// Per subject, the longest stretches of one segment's sign wrong.
fn longest_stretches(doc: &mut String, marked: &[Marked], motion: &dyn Fn(&str) -> String) {
    let _ = write!(
        doc,
        "\n## The longest stretches\n\nA stretch: one segment wrong wherever its sign counts, across at most \
         {STRETCH_GAP} uncounted frames. Frames within the {}-frame clip; \"oracle wrong\" counts the oracle's wrong \
         signs of that segment in the same frames.\n",
        crate::data::CLIP_FRAMES
    );
    for m in marked {
        let mut all: Vec<(&str, Stretch, usize)> = Vec::new();
        for (label, ours, oracle) in &m.views {
            for s in Segment::ALL {
                let column: Vec<Mark> = ours.iter().map(|f| f[s.index()]).collect();
                for st in stretches(s, &column) {
                    let oracle_wrong =
                        oracle[st.first..=st.last].iter().filter(|f| f[s.index()] == Mark::Wrong).count();
                    all.push((label, st, oracle_wrong));
                }
            }
        }
        let wrong_total: usize = all.iter().map(|(_, s, _)| s.wrong).sum();
        all.sort_by(|a, b| b.1.wrong.cmp(&a.1.wrong).then(a.0.cmp(b.0)).then(a.1.first.cmp(&b.1.first)));
        let long = all.iter().filter(|(_, s, _)| s.wrong >= 10).map(|(_, s, _)| s.wrong).sum::<usize>();
        let _ = write!(
            doc,
            "\n### {}\n\n{} stretches, {} wrong segment-frames; {} of them in stretches of 10 or more wrong \
             frames.\n\n| clip | motion | segment | frames | wrong frames | oracle wrong |\n|---|---|---|---|---:|---:|",
            m.subject,
            all.len(),
            wrong_total,
            percent(long, wrong_total)
        );
        for (label, s, oracle_wrong) in all.iter().take(LISTED_STRETCHES) {
            let _ = write!(
                doc,
                "\n| {label} | {} | {} | {}–{} | {} | {oracle_wrong} |",
                motion(label),
                s.segment.name(),
                s.first,
                s.last,
                s.wrong
            );
        }
        *doc += "\n";
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Mark::*;

    #[test]
    fn stretches_cross_short_gaps_and_break_on_a_right_sign() {
        let m = [
            Wrong, Uncounted, Uncounted, Wrong, Right, Wrong, Wrong, Uncounted, Uncounted, Uncounted, Uncounted, Wrong,
        ];
        let got = stretches(Segment::Torso, &m);
        let spans: Vec<(usize, usize, usize)> = got.iter().map(|s| (s.first, s.last, s.wrong)).collect();
        // 0–3 crosses two uncounted frames; the right sign at 4 ends it; 5–6, then four uncounted
        // frames (more than STRETCH_GAP) before 11.
        assert_eq!(spans, vec![(0, 3, 2), (5, 6, 2), (11, 11, 1)]);
    }

    #[test]
    fn a_flipped_limb_reverses_its_depth_and_carries_the_joints_below() {
        use pointlight_skeleton::Joint::*;
        let mut points = [[0.0; 3]; 12];
        for (j, p) in points.iter_mut().enumerate() {
            *p = [0.1 * j as f64, 0.05 * j as f64, 0.03 * (j as f64).sin()];
        }
        let pose = Pose::new(points);
        let out = flipped(&pose, Segment::LeftUpperArm).unwrap();
        let dz = pose.segment_vector(Segment::LeftUpperArm)[2];
        assert!((out.segment_vector(Segment::LeftUpperArm)[2] + dz).abs() < 1e-15);
        // The forearm keeps its own vector: the wrist moved with the elbow.
        let (a, b) = (out.segment_vector(Segment::LeftForearm), pose.segment_vector(Segment::LeftForearm));
        assert!((0..3).all(|k| (a[k] - b[k]).abs() < 1e-15), "{a:?} against {b:?}");
        for j in [LeftShoulder, RightShoulder, RightElbow, RightWrist, LeftHip, LeftKnee, RightAnkle] {
            assert_eq!(out.joint(j), pose.joint(j), "{j:?} does not hang from the left upper arm");
        }
        // Lengths are kept; a non-limb segment has no such flip here.
        assert!((out.segment_length(Segment::LeftUpperArm) - pose.segment_length(Segment::LeftUpperArm)).abs() < 1e-12);
        assert!(flipped(&pose, Segment::Torso).is_none());
    }

    #[test]
    fn a_clip_label_names_its_trial() {
        assert_eq!(stem("005_04@240"), "005_04");
        assert_eq!(stem("walk"), "walk");
    }

    #[test]
    fn stretches_of_a_clip_without_wrong_signs_are_none() {
        assert!(stretches(Segment::Hips, &[Right, Uncounted, Right]).is_empty());
        assert!(stretches(Segment::Hips, &[]).is_empty());
    }
}
