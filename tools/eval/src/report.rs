//! `eval run`'s report: tables of scores, the tuning, the ablations and the coverage folds, and
//! the prose around them.

use crate::data::{Clip, CLIP_FPS, CLIP_FRAMES};
use crate::export::{score_baseline, MLP_TRAINING};
use crate::harness::{evaluate, CameraKind, LengthSource, Method, ScaleSource, Settings};
use crate::protocol::{
    io, test_views, EvalError, Protocol, NOISE_PX, TEST_SUBJECT, TUNING_NOISE_PX, VALIDATION_SUBJECTS,
};
use crate::table::{markdown, Row};
use crate::tuning::{
    mode_name, score_true_lengths, segments_name, setting_values, travel_name, tune, MODE_GRID, SEGMENTS_GRID, START,
};
use pointlight_lift::{ScaleMode, ScaleOptions, Search};
use pointlight_prior::Prior;
use std::fmt::Write;
use std::path::Path;
use std::time::Instant;

/// The (method, lengths, scale) rows of every condition, in table order.
const ROWS: [(Method, LengthSource, ScaleSource); 12] = [
    (Method::Oracle { smoothed: false }, LengthSource::True, ScaleSource::Estimated),
    (Method::Oracle { smoothed: true }, LengthSource::True, ScaleSource::Estimated),
    (Method::Lift(Search::Sequence), LengthSource::True, ScaleSource::Estimated),
    (Method::Lift(Search::Single), LengthSource::True, ScaleSource::Estimated),
    (Method::Oracle { smoothed: true }, LengthSource::Height, ScaleSource::Estimated),
    (Method::Lift(Search::Sequence), LengthSource::Height, ScaleSource::Estimated),
    (Method::Lift(Search::Single), LengthSource::Height, ScaleSource::Estimated),
    (Method::Lift(Search::Sequence), LengthSource::Mean, ScaleSource::Estimated),
    (Method::Oracle { smoothed: false }, LengthSource::True, ScaleSource::True),
    (Method::Oracle { smoothed: true }, LengthSource::True, ScaleSource::True),
    (Method::Lift(Search::Sequence), LengthSource::True, ScaleSource::True),
    (Method::ZeroDepth, LengthSource::True, ScaleSource::Estimated),
];

/// How the numbers below are made (the head of `docs/eval.md`).
const INTRO: &str = include_str!("../assets/intro.md");

/// The whole held-out evaluation as markdown: tuning on the validation subjects (unless `fixed`
/// settings are given), then every method on the test subject, then one-change ablations.
/// `mlp_dir` holds the baseline's predictions for the files `export` wrote (rows skipped if absent).
pub fn run(protocol: &Protocol, fixed: Option<Settings>, mlp_dir: Option<&Path>) -> Result<String, EvalError> {
    let start = Instant::now();
    let mut doc = String::from(INTRO);
    let (settings, tuning_table, other_travel) = match fixed {
        Some(s) => (s, None, Vec::new()),
        None => {
            let t = tune(protocol)?;
            (t.settings, Some(t.table), t.other_travel)
        }
    };
    let prior = protocol.train_prior(&protocol.train_subjects())?;
    let clips = protocol.clips_of(TEST_SUBJECT)?;
    let mut rows = condition_rows(protocol, &clips, &prior, &settings)?;
    let mut missing_mlp = Vec::new();
    if let Some(dir) = mlp_dir {
        let (mlp_rows, missing) = score_baseline(protocol, &clips, dir)?;
        rows.extend(mlp_rows);
        missing_mlp = missing;
        // Each baseline row next to the other rows of its condition.
        rows.sort_by(|a, b| a.camera.cmp(&b.camera).then(a.noise_px.total_cmp(&b.noise_px)));
    }
    let headline: Vec<Row> = rows.iter().filter(|r| r.noise_px == TUNING_NOISE_PX).cloned().collect();
    let _ = writeln!(doc, "## Headline: {TUNING_NOISE_PX} px click noise\n\n{}", markdown(&headline));
    let _ = writeln!(doc, "## All conditions\n\n{}", markdown(&rows));
    if !missing_mlp.is_empty() {
        let _ = writeln!(doc, "Learned baseline rows missing (no predictions file): {}\n", missing_mlp.join(", "));
    }
    if let Some(dir) = mlp_dir {
        doc.push_str(&mlp_training(dir)?);
    }
    let _ = writeln!(
        doc,
        "## One change at a time (test subject, orthographic, {TUNING_NOISE_PX} px, sequence mode, true lengths)\n"
    );
    doc.push_str(&ablations(protocol, &clips, &prior, &settings, &other_travel)?);
    let _ = writeln!(doc, "\n## Where the gap to the oracle comes from (orthographic, {TUNING_NOISE_PX} px, sequence mode, true lengths)\n");
    doc.push_str(&coverage(protocol, &settings)?);
    doc.push_str(&settings_section(&settings, tuning_table.as_deref()));
    let _ = writeln!(
        doc,
        "Test subject {TEST_SUBJECT}: {} clips of {CLIP_FRAMES} frames at {CLIP_FPS} fps; seed {}; prior K = {}; {}; run time {:.0} s.",
        clips.len(),
        protocol.seed,
        protocol.train_params().components,
        if protocol.quick { "QUICK run (few clips, small prior)" } else { "full run" },
        start.elapsed().as_secs_f64()
    );
    Ok(doc)
}

/// Every (method, lengths, scale) row of every camera and noise level, on the test clips.
fn condition_rows(
    protocol: &Protocol,
    clips: &[Clip],
    prior: &Prior,
    settings: &Settings,
) -> Result<Vec<Row>, EvalError> {
    let mean = prior.bone_lengths().mean;
    let mut rows = Vec::new();
    for camera in [CameraKind::Orthographic, CameraKind::Pinhole] {
        for noise in NOISE_PX {
            let views = test_views(protocol, clips, camera, noise);
            for (method, lengths, scale) in ROWS {
                let score = evaluate(&views, method, lengths, scale, &mean, prior, settings)?;
                rows.push(Row {
                    camera,
                    noise_px: noise,
                    method: method.name().into(),
                    lengths: lengths.name().into(),
                    scale: scale.name().into(),
                    score,
                });
            }
        }
    }
    Ok(rows)
}

/// The baselines' training summary from `dir`, as a section (nothing when the file is absent).
fn mlp_training(dir: &Path) -> Result<String, EvalError> {
    let path = dir.join(MLP_TRAINING);
    if !path.exists() {
        return Ok(String::new());
    }
    let summary = std::fs::read_to_string(&path).map_err(io(&path))?;
    Ok(format!("## Learned baselines: training\n\n{}\n\n", summary.trim_end()))
}

/// The chosen settings in words, and the validation grid when they were tuned.
fn settings_section(settings: &Settings, tuning_table: Option<&str>) -> String {
    let [smoothing, segments, mode, quantile, window, travel, alpha, steadiness, sign_weight] =
        setting_values(settings);
    let mut out = format!(
        "\n## Settings\n\nChosen on subjects {} (each held out in turn from a prior trained on the other training subjects; 003's trials are shorter than a clip): track smoothing σ = {smoothing} frames, \
         scale from {segments} segments, scale mode = {mode}, scale quantile = {quantile}, scale window = {window}, travel = {travel}, α = {alpha}, steadiness = {steadiness}, sign model weight = {sign_weight}.\n\n",
        VALIDATION_SUBJECTS.join(", "),
    );
    if let Some(t) = tuning_table {
        let _ = writeln!(out, "<details><summary>Validation grid</summary>\n\n{t}\n</details>\n");
    }
    out
}

/// Sequence-mode MPJPE when one setting departs from the chosen ones (the gain of each choice),
/// and the search's starting point (the previous evaluation's settings).
fn ablations(
    protocol: &Protocol,
    clips: &[Clip],
    prior: &Prior,
    chosen: &Settings,
    other_travel: &[Settings],
) -> Result<String, EvalError> {
    let views = test_views(protocol, clips, CameraKind::Orthographic, TUNING_NOISE_PX);
    let mut out = String::from("| variant | MPJPE root (mm) | PA-MPJPE (mm) | sign accuracy | accel error (mm/frame²) |\n|---|---:|---:|---:|---:|\n");
    for (name, settings) in ablation_variants(chosen, other_travel) {
        let s = score_true_lengths(&views, Method::Lift(Search::Sequence), prior, &settings)?;
        let _ = writeln!(
            out,
            "| {name} | {:.1} | {:.1} | {:.1}% | {:.2} |",
            s.mean_mpjpe_root(),
            s.mean_mpjpe_procrustes(),
            100.0 * s.signs.accuracy(),
            s.mean_accel()
        );
    }
    Ok(out)
}

/// The chosen settings, the start of the search, and each one-setting departure, named.
fn ablation_variants(chosen: &Settings, other_travel: &[Settings]) -> Vec<(String, Settings)> {
    let mut variants: Vec<(String, Settings)> = vec![("chosen".into(), *chosen)];
    if *chosen != START {
        variants.push(("start of the search (previous settings)".into(), START));
    }
    for smoothing in [0.0, chosen.smoothing / 2.0, chosen.smoothing * 2.0] {
        if smoothing != chosen.smoothing && (smoothing != 0.0 || chosen.smoothing != 0.0) {
            variants.push((format!("smoothing σ = {smoothing}"), Settings { smoothing, ..*chosen }));
        }
    }
    for segments in SEGMENTS_GRID {
        if segments != chosen.scale.segments {
            variants.push((
                format!("scale from {} segments", segments_name(segments)),
                Settings { scale: ScaleOptions { segments, ..chosen.scale }, ..*chosen },
            ));
        }
    }
    for mode in MODE_GRID {
        if mode != chosen.scale.mode {
            variants.push((
                format!("scale mode {}", mode_name(mode)),
                Settings { scale: ScaleOptions { mode, ..chosen.scale }, ..*chosen },
            ));
        }
    }
    // The per-frame mode takes each frame's maximum: it has no quantile to vary.
    for quantile in [0.9, 1.0] {
        if quantile != chosen.scale.quantile && chosen.scale.mode != ScaleMode::Frame {
            variants.push((
                format!("scale quantile {quantile}"),
                Settings { scale: ScaleOptions { quantile, ..chosen.scale }, ..*chosen },
            ));
        }
    }
    for alpha in [0.0, chosen.alpha * 0.2, chosen.alpha * 5.0] {
        if alpha != chosen.alpha {
            variants.push((format!("α = {alpha}"), Settings { alpha, ..*chosen }));
        }
    }
    for steadiness in [0.0, chosen.steadiness * 0.25, chosen.steadiness * 4.0] {
        if steadiness != chosen.steadiness {
            variants.push((format!("steadiness {steadiness}"), Settings { steadiness, ..*chosen }));
        }
    }
    for sign_weight in [0.0, chosen.sign_weight * 0.5, chosen.sign_weight * 2.0] {
        if sign_weight != chosen.sign_weight {
            variants.push((format!("sign model weight {sign_weight}"), Settings { sign_weight, ..*chosen }));
        }
    }
    for other in other_travel {
        variants.push((
            format!("travel {}, α = {} (its best on validation)", travel_name(other.travel), other.alpha),
            *other,
        ));
    }
    variants
}

/// The sequence mode against the oracle when each validation subject is held out in turn (prior
/// trained on the other training subjects; the test subject is not used), and on the test subject
/// with a prior that has seen it. The last row is NOT a held-out result: it shows how much of the
/// gap is the prior not covering the held-out subject's kind of motion.
fn coverage(protocol: &Protocol, settings: &Settings) -> Result<String, EvalError> {
    let all: Vec<&str> = protocol.subjects.trials.keys().map(String::as_str).collect();
    let mut folds: Vec<(String, Vec<&str>, &str)> =
        vec![("held out (the tables above)".into(), protocol.train_subjects(), TEST_SUBJECT)];
    for v in VALIDATION_SUBJECTS {
        let rest: Vec<&str> = protocol.train_subjects().into_iter().filter(|s| *s != v).collect();
        folds.push(("held out (training subject)".into(), rest, v));
    }
    folds.push(("**in-sample**: the test subject is also in the training data".into(), all, TEST_SUBJECT));
    let mut out = String::from(
        "| prior | test subject | trained on | sequence MPJPE (mm) | oracle MPJPE (mm) | ratio | sequence sign accuracy | oracle sign accuracy |\n\
         |---|---|---|---:|---:|---:|---:|---:|\n",
    );
    for (label, train_on, subject) in folds {
        let clips = protocol.clips_of(subject)?;
        if clips.is_empty() {
            continue;
        }
        let prior = protocol.train_prior(&train_on)?;
        let views = test_views(protocol, &clips, CameraKind::Orthographic, TUNING_NOISE_PX);
        let [ours, oracle] = [Method::Lift(Search::Sequence), Method::Oracle { smoothed: true }]
            .map(|m| score_true_lengths(&views, m, &prior, settings));
        let (ours, oracle) = (ours?, oracle?);
        let _ = writeln!(
            out,
            "| {label} | {subject} | {} | {:.1} | {:.1} | {:.2} | {:.1}% | {:.1}% |",
            train_on.join(", "),
            ours.mean_mpjpe_root(),
            oracle.mean_mpjpe_root(),
            ours.mean_mpjpe_root() / oracle.mean_mpjpe_root(),
            100.0 * ours.signs.accuracy(),
            100.0 * oracle.signs.accuracy()
        );
    }
    Ok(out)
}

/// The line after which `docs/eval.md` holds hand-written notes that `eval run` keeps.
pub const NOTES_MARKER: &str = "<!-- notes: everything below is kept by `eval run` -->";

/// The new report followed by the notes of the previous one (the marker line and what follows it).
pub fn with_kept_notes(report: &str, previous: Option<&str>) -> String {
    let notes = previous.and_then(|p| p.find(NOTES_MARKER).map(|i| &p[i..])).unwrap_or(NOTES_MARKER);
    format!("{}\n\n{}\n", report.trim_end(), notes.trim_end())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn notes_after_the_marker_survive_a_new_report() {
        let old = format!("# old table\n\n{NOTES_MARKER}\n\nWhy the scale matters.\n");
        let new = with_kept_notes("# new table\n", Some(&old));
        assert_eq!(new, format!("# new table\n\n{NOTES_MARKER}\n\nWhy the scale matters.\n"));
        assert_eq!(with_kept_notes("# t", None), format!("# t\n\n{NOTES_MARKER}\n"));
    }
}
