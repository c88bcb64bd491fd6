//! `eval studios`: validation across capture sources. Each source (a studio, a conversion of
//! CMU, a kind of motion) is held out whole in turn, its prior trained on every other source (the
//! test subject excluded as always), and its clips are lifted with the library's defaults, with
//! each learned or tuned part turned off, and by the raw-click oracle. A camera rolled on its side
//! (every click turned 90° about the image centre) is a condition of its own: the GMMs do not
//! see the image's orientation, a learned part may.

use crate::data::{Clip, CLIP_FRAMES};
use crate::harness::{
    evaluate, evaluate_without_lengths, make_views, CameraKind, LengthSource, Method, ScaleSource, Score, Settings,
    View, WithoutProportions,
};
use crate::lengths::{group_proportion_errors, proportion_error, GROUP_NAMES};
use crate::protocol::{EvalError, Protocol, TEST_SUBJECT};
use pointlight_lift::{ScaleOptions, Search};
use pointlight_skeleton::Pose;
use std::fmt::Write as _;
use std::time::Instant;

/// Click noise of this report, pixels.
pub const NOISE_PX: f64 = 3.0;
/// At most this many clips of a source are scored (spread evenly over its clips), so that a
/// source of long idle takes does not outweigh the others or the run time.
pub const MAX_CLIPS: usize = 60;

/// A capture source: a name and the rule that says which subjects are its.
pub struct Source {
    /// As the tables print it.
    pub name: &'static str,
    /// The first components of its trials' paths relative to the mocap folder.
    pub folders: &'static [&'static str],
    /// Subjects of those folders that are this source's (empty: every subject of the folders).
    pub subjects: &'static [&'static str],
}

/// The held-out sources of the shared data, as issue 26 names them.
pub const SOURCES: [Source; 6] = [
    Source { name: "CMU iClone", folders: &["cmu-cc-bvh"], subjects: &[] },
    Source { name: "CMU Daz", folders: &["cmu-daz-bvh"], subjects: &["008", "009", "010", "012", "014"] },
    Source {
        name: "CMU dance, martial arts",
        folders: &["cmu-daz-bvh"],
        subjects: &["salsa", "indian-dance", "martial-arts"],
    },
    Source { name: "ASF bodies", folders: &["cmu-asf-amc", "cmu-asf-bvh", "asf-amc"], subjects: &[] },
    Source { name: "ACCAD", folders: &["accad"], subjects: &[] },
    Source { name: "ReActIdle", folders: &["reactidle"], subjects: &[] },
];

impl Source {
    /// Whether a subject whose trials lie under `folder` is this source's.
    fn holds(&self, folder: &str, subject: &str) -> bool {
        self.folders.contains(&folder) && (self.subjects.is_empty() || self.subjects.contains(&subject))
    }

    /// The source's subjects in `protocol`, the test subject left out.
    pub fn subjects_in<'p>(&self, protocol: &'p Protocol) -> Vec<&'p str> {
        protocol
            .subjects
            .trials
            .iter()
            .filter(|(subject, trials)| {
                *subject != TEST_SUBJECT
                    && trials.iter().any(|t| self.holds(t.relative.split('/').next().unwrap_or_default(), subject))
            })
            .map(|(subject, _)| subject.as_str())
            .collect()
    }
}

/// The steadiness that [`Condition::ToggledSteadiness`] turns on where the defaults have none.
pub const TOGGLED_STEADINESS: f64 = 2.0;

/// The conditions of one held-out source, each lifted on the same views.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Condition {
    /// The library's settings.
    Defaults,
    /// `--sign-weight 0`.
    NoSignNetwork,
    /// The steadiness toggled: `--steadiness 0` where the defaults have one, else
    /// [`TOGGLED_STEADINESS`] (the default before this validation).
    ToggledSteadiness,
    /// The best of the 2048 candidates for the truth, on the raw clicks.
    Oracle,
    /// The defaults, with the camera rolled 90°.
    RolledDefaults,
    /// `--sign-weight 0`, with the camera rolled 90°.
    RolledNoSignNetwork,
    /// The defaults through a pinhole camera, its focal length given (`--focal`).
    Pinhole,
}

impl Condition {
    /// Every condition, in table order.
    pub const ALL: [Condition; 7] = [
        Condition::Defaults,
        Condition::NoSignNetwork,
        Condition::ToggledSteadiness,
        Condition::Oracle,
        Condition::RolledDefaults,
        Condition::RolledNoSignNetwork,
        Condition::Pinhole,
    ];

    fn heading(self) -> &'static str {
        match self {
            Condition::Defaults => "defaults",
            Condition::NoSignNetwork => "sign weight 0",
            Condition::ToggledSteadiness => "steadiness toggled",
            Condition::Oracle => "raw oracle",
            Condition::RolledDefaults => "rolled: defaults",
            Condition::RolledNoSignNetwork => "rolled: sign weight 0",
            Condition::Pinhole => "pinhole, --focal: defaults",
        }
    }

    fn rolled(self) -> bool {
        matches!(self, Condition::RolledDefaults | Condition::RolledNoSignNetwork)
    }

    fn method_and_settings(self, defaults: &Settings) -> (Method, Settings) {
        let sequence = Method::Lift(Search::Sequence);
        match self {
            Condition::Defaults | Condition::RolledDefaults | Condition::Pinhole => (sequence, *defaults),
            Condition::NoSignNetwork | Condition::RolledNoSignNetwork => {
                (sequence, Settings { sign_weight: 0.0, ..*defaults })
            }
            Condition::ToggledSteadiness => {
                let steadiness = if defaults.steadiness > 0.0 { 0.0 } else { TOGGLED_STEADINESS };
                (sequence, Settings { steadiness, ..*defaults })
            }
            Condition::Oracle => (Method::Oracle { smoothed: false }, *defaults),
        }
    }
}

/// The view as a camera rolled a quarter turn about its axis sees it: every click turned 90°
/// about the image centre of the frame's points, and the camera-frame truth turned with it.
pub fn rolled(view: &View) -> View {
    let turn_clicks = |clicks: &pointlight_prior::camera::Clicks| {
        let n = clicks.len() as f64;
        let centre = clicks.iter().fold([0.0, 0.0], |c, p| [c[0] + p[0] / n, c[1] + p[1] / n]);
        clicks.map(|[u, v]| [centre[0] - (v - centre[1]), centre[1] + (u - centre[0])])
    };
    // Image (u right, v down) turned by (du, dv) -> (-dv, du) is camera (x, y) -> (y, -x).
    let turn_truth = |pose: &Pose| Pose::new(pose.points.map(|[x, y, z]| [y, -x, z]));
    View {
        label: format!("{} rolled", view.label),
        clicks: view.clicks.iter().map(turn_clicks).collect(),
        truth: view.truth.iter().map(turn_truth).collect(),
        truth_in_scene: view.truth_in_scene.iter().map(turn_truth).collect(),
        up: {
            let [x, y, z] = view.up;
            [y, -x, z]
        },
        ..view.clone()
    }
}

/// At most [`MAX_CLIPS`] of `clips`, spread evenly.
pub(crate) fn spread(clips: Vec<Clip>, most: usize) -> Vec<Clip> {
    if clips.len() <= most {
        return clips;
    }
    let step = clips.len() as f64 / most as f64;
    (0..most).map(|i| clips[(i as f64 * step) as usize].clone()).collect()
}

/// One held-out source's scores, in [`Condition::ALL`] order.
pub struct SourceScores {
    /// The source's name.
    pub name: &'static str,
    /// Its subjects.
    pub subjects: usize,
    /// Clips scored.
    pub clips: usize,
    /// One score per condition.
    pub scores: Vec<Score>,
    /// Without lengths, one score and median proportion error per [`Unknown::ALL`].
    pub unknown: Vec<(Score, f64)>,
    /// Without lengths, the defaults' share error per proportion group: its mean, and the median
    /// of its absolute value.
    pub group_errors: Vec<(f64, f64)>,
}

/// How the rows without lengths find them, as `reconstruct` does when it is given none.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unknown {
    /// Estimated on the clip, at the model's typical height.
    Estimated,
    /// The same with the model's bodies hidden ([`WithoutProportions`]).
    WithoutProportions,
    /// Estimated on the clip at the true height (`--height`).
    AtHeight,
}

impl Unknown {
    /// Every row, in table order.
    pub const ALL: [Unknown; 3] = [Unknown::Estimated, Unknown::WithoutProportions, Unknown::AtHeight];
}

/// One held-out source, ready to score: its prior (trained without it) and its views.
struct HeldOutSource {
    name: &'static str,
    subjects: usize,
    prior: pointlight_prior::Prior,
    views: Vec<View>,
    pinhole_views: Vec<View>,
}

/// Each source held out in turn: a prior trained on every other, and views of its clips.
fn held_out_sources(protocol: &Protocol) -> Result<Vec<HeldOutSource>, EvalError> {
    let mut out = Vec::new();
    for source in &SOURCES {
        let held_out = source.subjects_in(protocol);
        if held_out.is_empty() {
            continue;
        }
        let train_on: Vec<&str> = protocol.train_subjects().into_iter().filter(|s| !held_out.contains(s)).collect();
        let prior = protocol.train_prior(&train_on)?;
        let mut clips = Vec::new();
        for subject in &held_out {
            clips.extend(protocol.clips_of(subject)?);
        }
        let clips = spread(clips, if protocol.quick { 6 } else { MAX_CLIPS });
        let views = make_views(&clips, CameraKind::Orthographic, NOISE_PX, protocol.seed);
        let pinhole_views = make_views(&clips, CameraKind::Pinhole, NOISE_PX, protocol.seed);
        out.push(HeldOutSource { name: source.name, subjects: held_out.len(), prior, views, pinhole_views });
    }
    Ok(out)
}

/// The sequence mode's score on a held-out source's views with `settings`, true lengths.
fn score(source: &HeldOutSource, views: &[View], method: Method, settings: &Settings) -> Result<Score, EvalError> {
    let mean = source.prior.bone_lengths().mean;
    Ok(evaluate(views, method, LengthSource::True, ScaleSource::Estimated, &mean, &source.prior, settings)?)
}

/// Holds each source out in turn and scores every condition on its clips.
pub fn scores(protocol: &Protocol, settings: &Settings) -> Result<Vec<SourceScores>, EvalError> {
    let mut out = Vec::new();
    for source in held_out_sources(protocol)? {
        let rolled_views: Vec<View> = source.views.iter().map(rolled).collect();
        let mut scores = Vec::new();
        for condition in Condition::ALL {
            let (method, condition_settings) = condition.method_and_settings(settings);
            let views = match condition {
                Condition::Pinhole => &source.pinhole_views,
                c if c.rolled() => &rolled_views,
                _ => &source.views,
            };
            scores.push(score(&source, views, method, &condition_settings)?);
        }
        let mut unknown = Vec::new();
        let mut group_errors = Vec::new();
        for row in Unknown::ALL {
            let (score, pairs) = match row {
                Unknown::Estimated => evaluate_without_lengths(&source.views, &source.prior, settings, false)?,
                Unknown::WithoutProportions => {
                    evaluate_without_lengths(&source.views, &WithoutProportions(&source.prior), settings, false)?
                }
                Unknown::AtHeight => evaluate_without_lengths(&source.views, &source.prior, settings, true)?,
            };
            if row == Unknown::Estimated {
                group_errors = group_proportion_errors(&pairs);
            }
            unknown.push((score, proportion_error(&pairs)));
        }
        let clips = source.views.len();
        out.push(SourceScores { name: source.name, subjects: source.subjects, clips, scores, unknown, group_errors });
    }
    Ok(out)
}

/// The sign weights and steadiness values of `eval studios --sweep signs`.
pub const SWEEP_SIGN_WEIGHTS: [f64; 6] = [0.0, 0.1, 0.15, 0.25, 0.35, 0.5];
/// See [`SWEEP_SIGN_WEIGHTS`].
pub const SWEEP_STEADINESS: [f64; 4] = [0.0, 0.5, 1.0, 1.5];
/// The α values of `eval studios --sweep tracks`.
pub const SWEEP_ALPHA: [f64; 5] = [0.0025, 0.005, 0.01, 0.02, 0.04];
/// The track smoothing σ values (frames) of `eval studios --sweep tracks`.
pub const SWEEP_SMOOTHING: [f64; 4] = [1.0, 2.0, 3.0, 4.0];
/// The scale quantiles of `eval studios --sweep pinhole-scale`.
pub const SWEEP_SCALE_QUANTILE: [f64; 5] = [0.05, 0.1, 0.15, 0.2, 0.3];
/// The scale windows (frames) of `eval studios --sweep pinhole-scale`.
pub const SWEEP_SCALE_WINDOW: [f64; 3] = [9.0, 15.0, 31.0];

/// The proportion weights of `eval studios --sweep proportions`.
pub const SWEEP_PROPORTION_WEIGHTS: [f64; 3] = [0.0, 0.1, 0.3];
/// Whether the true height is given (1) or not (0), the second axis of `--sweep proportions`.
pub const SWEEP_HEIGHT_GIVEN: [f64; 2] = [0.0, 1.0];

/// Which two settings `eval studios --sweep` varies, the others at the library's defaults.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Grid {
    /// Sign weight × steadiness.
    Signs,
    /// α × track smoothing σ.
    Tracks,
    /// The scale estimate's quantile × window, through the pinhole camera (focal length given).
    PinholeScale,
    /// The proportion prior's weight × whether the height is given, no lengths given: scored by
    /// PA-MPJPE without the height, by MPJPE with it.
    Proportions,
}

impl Grid {
    fn headings(self) -> [&'static str; 2] {
        match self {
            Grid::Signs => ["sign weight", "steadiness"],
            Grid::Tracks => ["α", "smoothing σ"],
            Grid::PinholeScale => ["scale quantile", "scale window"],
            Grid::Proportions => ["proportion weight", "height given"],
        }
    }

    fn cells(self, defaults: Settings) -> Vec<([f64; 2], Settings)> {
        let (first, second): (&[f64], &[f64]) = match self {
            Grid::Signs => (&SWEEP_SIGN_WEIGHTS, &SWEEP_STEADINESS),
            Grid::Tracks => (&SWEEP_ALPHA, &SWEEP_SMOOTHING),
            Grid::PinholeScale => (&SWEEP_SCALE_QUANTILE, &SWEEP_SCALE_WINDOW),
            Grid::Proportions => (&SWEEP_PROPORTION_WEIGHTS, &SWEEP_HEIGHT_GIVEN),
        };
        let cell = |a: f64, b: f64| match self {
            Grid::Signs => Settings { sign_weight: a, steadiness: b, ..defaults },
            Grid::Tracks => Settings { alpha: a, smoothing: b, ..defaults },
            Grid::PinholeScale => {
                Settings { scale: ScaleOptions { quantile: a, window: b as usize, ..defaults.scale }, ..defaults }
            }
            Grid::Proportions => Settings { proportion_weight: a, ..defaults },
        };
        first.iter().flat_map(|&a| second.iter().map(move |&b| ([a, b], cell(a, b)))).collect()
    }

    /// The views a grid is scored on.
    fn views(self, source: &HeldOutSource) -> &[View] {
        match self {
            Grid::Signs | Grid::Tracks | Grid::Proportions => &source.views,
            Grid::PinholeScale => &source.pinhole_views,
        }
    }
}

/// `eval studios --sweep`: every cell of a grid on every held-out source (one prior per source,
/// trained once), MPJPE per source (PA-MPJPE for the proportions without the height), pooled,
/// and the worst source's excess over that source's best cell of the grid (of the same height
/// given or not, for the proportions).
pub fn sweep(protocol: &Protocol, grid: Grid) -> Result<String, EvalError> {
    let start = Instant::now();
    let sources = held_out_sources(protocol)?;
    let cells = grid.cells(Settings::default());
    let sequence = Method::Lift(Search::Sequence);
    let mut table: Vec<Vec<Score>> = Vec::new();
    for ([_, height], settings) in &cells {
        let row: Result<Vec<Score>, EvalError> = sources
            .iter()
            .map(|source| match grid {
                Grid::Proportions => {
                    Ok(evaluate_without_lengths(grid.views(source), &source.prior, settings, *height > 0.0)?.0)
                }
                _ => score(source, grid.views(source), sequence, settings),
            })
            .collect();
        table.push(row?);
    }
    // Without lengths or height, the overall size is unknown: PA-MPJPE.
    let error = |[_, height]: [f64; 2], s: &Score| match grid {
        Grid::Proportions if height == 0.0 => s.mean_mpjpe_procrustes(),
        _ => s.mean_mpjpe_root(),
    };
    // Cells compared with each other: all of a grid, or the proportions' at one height setting.
    let peers = |a: [f64; 2], b: [f64; 2]| grid != Grid::Proportions || a[1] == b[1];
    let best = |cell: [f64; 2], source: usize| {
        let rows = cells.iter().zip(&table).filter(|((c, _), _)| peers(*c, cell));
        rows.map(|((c, _), row)| error(*c, &row[source])).fold(f64::INFINITY, f64::min)
    };
    let [first, second] = grid.headings();
    let mut doc = format!("| {first} | {second} |");
    for source in &sources {
        let _ = write!(doc, " {} |", source.name);
    }
    doc.push_str(" pooled | worst excess |\n|---:|---:|");
    doc.push_str(&"---:|".repeat(sources.len() + 2));
    doc.push('\n');
    for ((cell, _), row) in cells.iter().zip(&table) {
        let [a, b] = *cell;
        let _ = write!(doc, "| {a} | {b} |");
        let mut pooled = Score::default();
        for s in row {
            pooled.merge(s);
            let _ = write!(doc, " {:.1} / {:.1}% |", error(*cell, s), 100.0 * s.signs.accuracy());
        }
        let worst = row.iter().enumerate().map(|(i, s)| error(*cell, s) - best(*cell, i)).fold(0.0, f64::max);
        let _ = writeln!(doc, " {:.2} | {worst:.2} |", error(*cell, &pooled));
    }
    let _ = writeln!(doc, "\nSeed {}; run time {:.0} s.", protocol.seed, start.elapsed().as_secs_f64());
    Ok(doc)
}

/// The report (markdown) of `eval studios`.
pub fn report(protocol: &Protocol) -> Result<String, EvalError> {
    let start = Instant::now();
    let rows = scores(protocol, &Settings::default())?;
    Ok(format_report(&rows, protocol.seed, start.elapsed().as_secs_f64()))
}

/// The tables of [`report`]: MPJPE and signs per source and condition, the pooled row, the worst
/// source, and each part's effect (turning it off minus the defaults: negative means the part
/// makes that source worse).
pub fn format_report(rows: &[SourceScores], seed: u64, seconds: f64) -> String {
    let mut doc = format!(
        "# Across capture sources\n\n\
         Generated by `eval studios` (part of `make eval`). Each source is held out whole in turn: its prior is \
         trained on every other source (test subject {TEST_SUBJECT} excluded as always). Up to {MAX_CLIPS} of its \
         {CLIP_FRAMES}-frame clips, spread evenly, are seen through random orthographic cameras with {NOISE_PX} px \
         of click noise and lifted with their own bone lengths and estimated scale, in sequence mode. `rolled` \
         turns every click 90° about the image centre (a camera on its side); `pinhole` sees the same clips through \
         a pinhole camera 3–6 m away whose focal length `reconstruct` is told. Cells: MPJPE after root alignment \
         (mm) / share of depth signs right.\n\n| held out | subjects | clips |"
    );
    for condition in Condition::ALL {
        let _ = write!(doc, " {} |", condition.heading());
    }
    doc.push_str(" defaults / oracle |\n|---|---:|---:|");
    doc.push_str(&"---:|".repeat(Condition::ALL.len() + 1));
    doc.push('\n');
    let cell = |s: &Score| format!("{:.1} / {:.1}%", s.mean_mpjpe_root(), 100.0 * s.signs.accuracy());
    let mut pooled = vec![Score::default(); Condition::ALL.len()];
    for row in rows {
        let _ = write!(doc, "| {} | {} | {} |", row.name, row.subjects, row.clips);
        for (p, s) in pooled.iter_mut().zip(&row.scores) {
            p.merge(s);
            let _ = write!(doc, " {} |", cell(s));
        }
        let _ = writeln!(doc, " {:.2} |", ratio(&row.scores));
    }
    let clips: usize = rows.iter().map(|r| r.clips).sum();
    let _ = write!(doc, "| **pooled** | | {clips} |");
    for s in &pooled {
        let _ = write!(doc, " {} |", cell(s));
    }
    let _ = writeln!(doc, " {:.2} |", ratio(&pooled));
    if let Some(worst) = rows.iter().max_by(|a, b| ratio(&a.scores).total_cmp(&ratio(&b.scores))) {
        let _ = writeln!(
            doc,
            "\nWorst source against its oracle: {} at {:.2}× (pooled {:.2}×).",
            worst.name,
            ratio(&worst.scores),
            ratio(&pooled)
        );
    }
    let pinhole_below = rows.iter().filter(|r| r.scores[6].mean_mpjpe_root() < r.scores[3].mean_mpjpe_root()).count();
    let _ = writeln!(
        doc,
        "Pinhole with its focal length below the orthographic raw-click oracle on {pinhole_below} of {} sources \
         (pooled {:.1} against {:.1} mm).",
        rows.len(),
        pooled[6].mean_mpjpe_root(),
        pooled[3].mean_mpjpe_root()
    );
    doc.push_str(
        "\nWhat each part gains, per source: MPJPE with the part toggled minus with the defaults (mm; negative: \
         the defaults are worse there), and the same for the share of signs right (points) and the acceleration \
         error. The sign network is toggled off; the steadiness off where the defaults have one, else on at \
         2.\n\n\
         | held out | sign network (mm) | (signs) | steadiness (mm) | (signs) | (acceleration error, mm/frame²) \
         | sign network, rolled (mm) | (signs) |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let gain = |off: &Score, on: &Score| {
        (off.mean_mpjpe_root() - on.mean_mpjpe_root(), 100.0 * (on.signs.accuracy() - off.signs.accuracy()))
    };
    let named = rows.iter().map(|r| (r.name, r.scores.as_slice())).chain([("**pooled**", pooled.as_slice())]);
    for (name, s) in named {
        let (network, network_signs) = gain(&s[1], &s[0]);
        let (steady, steady_signs) = gain(&s[2], &s[0]);
        let (rolled, rolled_signs) = gain(&s[5], &s[4]);
        let steady_accel = s[2].mean_accel() - s[0].mean_accel();
        let _ = writeln!(
            doc,
            "| {name} | {network:+.1} | {network_signs:+.1} | {steady:+.1} | {steady_signs:+.1} | {steady_accel:+.2} \
             | {rolled:+.1} | {rolled_signs:+.1} |"
        );
    }
    without_lengths_table(&mut doc, rows);
    let _ = writeln!(doc, "\nSeed {seed}; run time {seconds:.0} s.");
    doc
}

/// The table of the rows without lengths against the defaults with the true lengths.
fn without_lengths_table(doc: &mut String, rows: &[SourceScores]) {
    doc.push_str(
        "\n## Without lengths\n\nThe same orthographic views lifted as `reconstruct` does when given no lengths: \
         estimated on the clip at the model's typical height (the defaults), the same with the model's bodies \
         hidden (no proportion prior: a segment never measured takes the mean body's share, and the refinement \
         has no proportion penalty), and at the true height (`--height`). Cells: PA-MPJPE (mm) / median \
         proportion error (|p̂ / p − 1| over segments and clips, p a segment's share of the eleven lengths); \
         ratios to the defaults with the true lengths (PA-MPJPE; MPJPE for `--height`).\n\n\
         | held out | true lengths: PA-MPJPE | no lengths | / true | no proportion prior | / true | `--height`: \
         MPJPE | / true |\n|---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let mut pooled_true = Score::default();
    let mut pooled: Vec<(Score, Vec<f64>)> = vec![(Score::default(), Vec::new()); Unknown::ALL.len()];
    let mut line = |name: &str, truth: &Score, unknown: &[(Score, f64)]| {
        let pa = |s: &Score| s.mean_mpjpe_procrustes();
        let [estimated, hidden, height] = [0, 1, 2].map(|i| &unknown[i]);
        let _ = writeln!(
            doc,
            "| {name} | {:.1} | {:.1} / {:.1}% | {:.2} | {:.1} / {:.1}% | {:.2} | {:.1} | {:.2} |",
            pa(truth),
            pa(&estimated.0),
            100.0 * estimated.1,
            pa(&estimated.0) / pa(truth),
            pa(&hidden.0),
            100.0 * hidden.1,
            pa(&hidden.0) / pa(truth),
            height.0.mean_mpjpe_root(),
            height.0.mean_mpjpe_root() / truth.mean_mpjpe_root(),
        );
    };
    for row in rows {
        line(row.name, &row.scores[0], &row.unknown);
        pooled_true.merge(&row.scores[0]);
        for ((p, errors), (s, e)) in pooled.iter_mut().zip(&row.unknown) {
            p.merge(s);
            errors.push(*e);
        }
    }
    // The pooled proportion error: the median of the sources' medians.
    let pooled: Vec<(Score, f64)> = pooled
        .into_iter()
        .map(|(s, mut e)| {
            e.sort_by(f64::total_cmp);
            (s, e.get(e.len() / 2).copied().unwrap_or(f64::NAN))
        })
        .collect();
    line("**pooled** (proportion error: median of the sources')", &pooled_true, &pooled);
    doc.push_str(
        "\nEach group's share error without lengths (the defaults), per source: the mean over clips and the \
         group's segments of p̂ / p − 1, then the median of its absolute value (%). A bias shared by every source \
         belongs to the estimator, not to the bodies.\n\n| held out |",
    );
    for name in GROUP_NAMES {
        let _ = write!(doc, " {name} |");
    }
    doc.push_str("\n|---|");
    doc.push_str(&"---:|".repeat(GROUP_NAMES.len()));
    doc.push('\n');
    for row in rows {
        let _ = write!(doc, "| {} |", row.name);
        for (mean, median) in &row.group_errors {
            let _ = write!(doc, " {:+.1} / {:.1} |", 100.0 * mean, 100.0 * median);
        }
        doc.push('\n');
    }
}

/// The defaults' MPJPE over the raw-click oracle's.
fn ratio(scores: &[Score]) -> f64 {
    scores[0].mean_mpjpe_root() / scores[3].mean_mpjpe_root()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::CameraKind;

    #[test]
    fn rolling_turns_clicks_and_truth_together() {
        let truth = Pose::new(std::array::from_fn(|j| [j as f64 * 0.1, 1.0 - j as f64 * 0.05, 0.02 * j as f64]));
        // An orthographic camera at 100 px per metre, v down, centred on (320, 240).
        let clicks: pointlight_prior::camera::Clicks =
            truth.points.map(|[x, y, _]| [320.0 + 100.0 * x, 240.0 - 100.0 * y]);
        let view = View {
            label: "a".into(),
            camera: CameraKind::Orthographic,
            noise_px: 0.0,
            truth: vec![truth],
            clicks: vec![clicks],
            true_scales: vec![100.0],
            truth_in_scene: Vec::new(),
            up: [0.0, 1.0, 0.0],
        };
        let turned = rolled(&view);
        // The turned clicks are still the orthographic image of the turned truth, up to a shift.
        let (t, c) = (&turned.truth[0], &turned.clicks[0]);
        let image = |j: usize| [100.0 * t.points[j][0], -100.0 * t.points[j][1]];
        let shift = [c[0][0] - image(0)[0], c[0][1] - image(0)[1]];
        for (j, click) in c.iter().enumerate() {
            let want = [image(j)[0] + shift[0], image(j)[1] + shift[1]];
            assert!((click[0] - want[0]).abs() < 1e-9 && (click[1] - want[1]).abs() < 1e-9, "joint {j}");
            assert_eq!(t.points[j][2], truth.points[j][2], "depth is kept");
        }
        // A quarter turn: the first segment's image direction is turned by 90°.
        let d0 = [clicks[1][0] - clicks[0][0], clicks[1][1] - clicks[0][1]];
        let d1 = [c[1][0] - c[0][0], c[1][1] - c[0][1]];
        assert!((d0[0] * d1[0] + d0[1] * d1[1]).abs() < 1e-9);
    }

    #[test]
    fn each_grid_varies_its_two_settings_and_keeps_the_rest() {
        let defaults = Settings::default();
        let signs = Grid::Signs.cells(defaults);
        let tracks = Grid::Tracks.cells(defaults);
        assert_eq!(signs.len(), SWEEP_SIGN_WEIGHTS.len() * SWEEP_STEADINESS.len());
        assert_eq!(tracks.len(), SWEEP_ALPHA.len() * SWEEP_SMOOTHING.len());
        for ([w, s], cell) in signs {
            assert_eq!(cell, Settings { sign_weight: w, steadiness: s, ..defaults });
        }
        for ([a, s], cell) in tracks {
            assert_eq!(cell, Settings { alpha: a, smoothing: s, ..defaults });
        }
        let scale = Grid::PinholeScale.cells(defaults);
        assert_eq!(scale.len(), SWEEP_SCALE_QUANTILE.len() * SWEEP_SCALE_WINDOW.len());
        for ([q, w], cell) in scale {
            let expected = ScaleOptions { quantile: q, window: w as usize, ..defaults.scale };
            assert_eq!(cell, Settings { scale: expected, ..defaults });
        }
        assert!(SWEEP_SCALE_QUANTILE.contains(&defaults.scale.quantile));
        assert!(SWEEP_SCALE_WINDOW.contains(&(defaults.scale.window as f64)));
        // The defaults are a cell of each grid, so each sweep's table holds them.
        assert!(SWEEP_ALPHA.contains(&defaults.alpha) && SWEEP_SMOOTHING.contains(&defaults.smoothing));
        assert!(SWEEP_SIGN_WEIGHTS.contains(&defaults.sign_weight) && SWEEP_STEADINESS.contains(&defaults.steadiness));
    }

    #[test]
    fn sources_split_one_folder_by_subject() {
        let daz = &SOURCES[1];
        assert!(daz.holds("cmu-daz-bvh", "008") && !daz.holds("cmu-daz-bvh", "salsa") && !daz.holds("accad", "008"));
        assert!(SOURCES[4].holds("accad", "Male2"));
    }
}
