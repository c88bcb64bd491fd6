//! The `reconstruct` command: flags → a [`pointlight_lift::Request`] → pose3d JSON or CSV.

use crate::{beside, check_output, output_failure, refuse_one_file, shell_word, shown, Failure};
use clap::ValueEnum;
use pointlight_lift::{
    sequence::TravelNorm, BoneLengths, Camera, Lengths, Options, Request, ScaleMode, ScaleOptions, ScaleSegments,
    Search, TrackOptions, DEFAULT_ALPHA, DEFAULT_PROPORTION_WEIGHT, DEFAULT_SCALE_QUANTILE, DEFAULT_SCALE_WINDOW,
    DEFAULT_SIGN_WEIGHT, DEFAULT_SMOOTHING, DEFAULT_STEADINESS, DEFAULT_TRAVEL,
};
use pointlight_prior::Prior;
use pointlight_skeleton::pose2d;
use std::path::{Path, PathBuf};

#[derive(clap::Parser, Debug)]
#[command(name = "reconstruct", version, about = "Reconstruct 3D poses from 2D joint annotations")]
pub struct Args {
    /// Annotations (pose2d JSON: 12 joints per frame, pixels, u right, v down; `null` for a joint
    /// not seen, reconstructed from neighbouring frames or the prior and flagged `inferred`).
    pub annotations: PathBuf,
    /// Output file: pose3d JSON (camera coordinates in metres, mid-hip at z = 0), or CSV with --csv
    /// or a name ending in .csv; `-` for standard output.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Prior model file [default: the released model built into this binary].
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Segment lengths (JSON: {"version": 1, "lengths": {"torso": 0.52, ...}}, metres).
    #[arg(long, conflicts_with = "height")]
    pub bone_lengths: Option<PathBuf>,
    /// Standing height in metres (0.5 to 2.5): the lengths estimated on the clip, or the model's
    /// mean ones, are scaled to it (otherwise the model's typical adult size).
    #[arg(long, value_parser = |s: &str| pointlight_lift::HEIGHT.parse(s))]
    pub height: Option<f64>,
    /// Use the model's mean body instead of estimating the person's lengths on the clip (what a
    /// single frame gets, which cannot show every segment side-on).
    #[arg(long, conflicts_with = "bone_lengths")]
    pub mean_lengths: bool,
    /// Only estimate the lengths and write them to -o as a bone-lengths file, to reuse with
    /// --bone-lengths on other clips of the same person.
    #[arg(long, conflicts_with_all = ["bone_lengths", "mean_lengths", "single", "csv", "bvh"])]
    pub estimate_lengths_only: bool,
    /// Solve each frame alone instead of the whole sequence together.
    #[arg(long)]
    pub single: bool,
    /// List the K best configurations of each frame (by the prior plus the sign network's evidence)
    /// with their log-priors.
    #[arg(long, value_name = "K", default_value_t = 0)]
    pub top_k: usize,
    /// Weight of −log-prior against joint travel (m² with --travel squared, metres with distance)
    /// in the sequence cost (0 to 1000).
    #[arg(long, default_value_t = DEFAULT_ALPHA, value_parser = |s: &str| pointlight_lift::ALPHA.parse(s))]
    pub alpha: f64,
    /// Weight of the joints' squared acceleration in the sequence path's refinement, which keeps a
    /// limb swinging through the image plane on its course (0 to 1000; 0: the DP's path alone).
    #[arg(long, default_value_t = DEFAULT_STEADINESS, value_parser = |s: &str| pointlight_lift::STEADINESS.parse(s))]
    pub steadiness: f64,
    /// Weight of the model's depth-sign network, a second opinion on each segment's depth sign
    /// from the 2D joints, against the pose prior (0 to 100; 0: the prior alone).
    #[arg(long, default_value_t = DEFAULT_SIGN_WEIGHT, value_parser = |s: &str| pointlight_lift::SIGN_WEIGHT.parse(s))]
    pub sign_weight: f64,
    /// Weight of the model's body proportions (learned from the bodies of its training data)
    /// against the clip's evidence when the lengths are estimated (0 to 1000; 0: the clip alone).
    #[arg(long, default_value_t = DEFAULT_PROPORTION_WEIGHT, value_parser = |s: &str| pointlight_lift::PROPORTION_WEIGHT.parse(s))]
    pub proportion_weight: f64,
    /// How a joint's move between frames is charged: squared distance or distance (re-tune
    /// --alpha when changing it).
    #[arg(long, value_enum, default_value_t = TravelArg::of(DEFAULT_TRAVEL))]
    pub travel: TravelArg,
    /// Shorthand for --scale frame.
    #[arg(long, conflicts_with = "scale")]
    pub per_frame_scale: bool,
    /// Image scale estimate: one per sequence, one per frame, or per frame then smoothed (see the
    /// lift README).
    #[arg(long, value_enum, default_value_t = ScaleArg::of(ScaleOptions::default().mode))]
    pub scale: ScaleArg,
    /// Segments whose image lengths bound the scale: all, the limbs and hips, or the limbs only.
    #[arg(long, value_enum, default_value_t = SegmentsArg::of(ScaleOptions::default().segments))]
    pub scale_segments: SegmentsArg,
    /// Quantile of the feasible scales taken as the scale (0 to 1; 1 = the largest).
    #[arg(long, default_value_t = DEFAULT_SCALE_QUANTILE, value_parser = |s: &str| pointlight_lift::SCALE_QUANTILE.parse(s))]
    pub scale_quantile: f64,
    /// Window in frames of --scale smooth (1 to 108,000).
    #[arg(long, default_value_t = DEFAULT_SCALE_WINDOW, value_parser = parse_scale_window)]
    pub scale_window: usize,
    /// Standard deviation in frames of the temporal smoothing of the clicks before lifting (sequence
    /// search only; 0 = none, at most 100).
    #[arg(long, value_name = "FRAMES", default_value_t = DEFAULT_SMOOTHING,
          value_parser = |s: &str| pointlight_lift::SMOOTHING.parse(s))]
    pub smoothing: f64,
    /// Keep the left/right labels as given: do not look for a detector's label swaps in the tracks
    /// (sequence search).
    #[arg(long)]
    pub keep_labels: bool,
    /// Detector points with a confidence below this (0 to 1) are treated as not seen.
    #[arg(long, value_name = "C", default_value_t = TrackOptions::DEFAULT.min_confidence, value_parser = |s: &str| pointlight_lift::CONFIDENCE.parse(s))]
    pub min_confidence: f64,
    /// Focal length in pixels (1 to 1,000,000): use a pinhole camera instead of orthographic projection.
    #[arg(long, value_name = "PX", value_parser = |s: &str| pointlight_lift::FOCAL.parse(s))]
    pub focal: Option<f64>,
    /// Write CSV (frame,joint,x_m,y_m,z_m,inferred,relabelled,contact) instead of pose3d JSON (implied by an output ending in .csv).
    #[arg(long)]
    pub csv: bool,
    /// Also write the reconstruction as BVH character animation (see `reconstruct export-bvh`).
    #[arg(long, value_name = "OUT.bvh")]
    pub bvh: Option<PathBuf>,
    /// Print nothing on success (the summary line goes to stderr otherwise).
    #[arg(short, long)]
    pub quiet: bool,
    /// Length unit of the --bvh file.
    #[arg(long, value_enum, default_value = "cm", requires = "bvh")]
    pub bvh_units: crate::export_bvh::UnitsArg,
    /// Keep the --bvh file in camera coordinates instead of standing it on the floor (see
    /// `reconstruct export-bvh --no-ground`).
    #[arg(long, requires = "bvh")]
    pub bvh_no_ground: bool,
    /// Keep each frame's pose about its mid-hip with only the image-plane part of its travel:
    /// no path along the camera's axis, no floor, no contacts, feet not held.
    #[arg(long)]
    pub unplaced: bool,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ScaleArg {
    Sequence,
    Frame,
    Smooth,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum TravelArg {
    Squared,
    Distance,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum SegmentsArg {
    All,
    Rigid,
    Limbs,
}

impl ScaleArg {
    fn of(mode: ScaleMode) -> ScaleArg {
        match mode {
            ScaleMode::Sequence => ScaleArg::Sequence,
            ScaleMode::Frame => ScaleArg::Frame,
            ScaleMode::Smooth => ScaleArg::Smooth,
        }
    }

    fn mode(self) -> ScaleMode {
        match self {
            ScaleArg::Sequence => ScaleMode::Sequence,
            ScaleArg::Frame => ScaleMode::Frame,
            ScaleArg::Smooth => ScaleMode::Smooth,
        }
    }
}

impl TravelArg {
    fn of(norm: TravelNorm) -> TravelArg {
        match norm {
            TravelNorm::SquaredDistance => TravelArg::Squared,
            TravelNorm::Distance => TravelArg::Distance,
        }
    }

    fn norm(self) -> TravelNorm {
        match self {
            TravelArg::Squared => TravelNorm::SquaredDistance,
            TravelArg::Distance => TravelNorm::Distance,
        }
    }
}

impl SegmentsArg {
    fn of(segments: ScaleSegments) -> SegmentsArg {
        match segments {
            ScaleSegments::All => SegmentsArg::All,
            ScaleSegments::Rigid => SegmentsArg::Rigid,
            ScaleSegments::Limbs => SegmentsArg::Limbs,
        }
    }

    fn segments(self) -> ScaleSegments {
        match self {
            SegmentsArg::All => ScaleSegments::All,
            SegmentsArg::Rigid => ScaleSegments::Rigid,
            SegmentsArg::Limbs => ScaleSegments::Limbs,
        }
    }
}

/// The flag's spelling of a value, which clap shows as the default in `--help`.
macro_rules! display_as_flag_value {
    ($($t:ty),*) => {$(
        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                let value = self.to_possible_value().expect("no value is skipped");
                f.write_str(value.get_name())
            }
        }
    )*};
}
display_as_flag_value!(ScaleArg, TravelArg, SegmentsArg);

/// The prior in `model`, or the released one built into this binary.
pub fn load_prior(model: Option<&Path>) -> Result<Prior, Failure> {
    match model {
        Some(path) => Prior::load(path),
        None => Ok(Prior::released()),
    }
    .map_err(Failure::input)
}

/// Whether the output is CSV: `--csv`, or an output named `*.csv`; `--csv` into `*.json` is refused.
fn writes_csv(output: &Path, csv: bool) -> Result<bool, Failure> {
    let extension = output.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    match extension.as_deref() {
        Some("csv") => Ok(true),
        Some("json") if csv => {
            Err(Failure::input(format!("--csv writes CSV, but the output {} names a JSON file", output.display())))
        }
        _ => Ok(csv),
    }
}

/// The most candidates `--top-k` lists over a whole clip: each takes about 1 KB of output and
/// 3 KB of memory, so this keeps the output far under the 512 MiB that its readers take (2,048
/// candidates a frame reached that at 330 frames, with 6.4 GB of memory at 1,000).
pub const MAX_LISTED_CANDIDATES: usize = 100_000;

pub fn run(args: Args) -> Result<(), Failure> {
    let csv = if args.estimate_lengths_only {
        if writes_csv(&args.output, false)? {
            return Err(Failure::input(format!(
                "--estimate-lengths-only writes a JSON lengths file, but the output {} names a CSV file",
                args.output.display()
            )));
        }
        false
    } else {
        writes_csv(&args.output, args.csv)?
    };
    let inputs: Vec<&Path> = [Some(args.annotations.as_path()), args.bone_lengths.as_deref(), args.model.as_deref()]
        .into_iter()
        .flatten()
        .collect();
    check_output(&args.output, &inputs)?;
    if let Some(bvh) = &args.bvh {
        check_output(bvh, &inputs)?;
        refuse_one_file("--bvh", bvh, &args.output)?;
    }
    let prior = load_prior(args.model.as_deref())?;
    if args.top_k > pointlight_lift::SIGN_PATTERNS {
        return Err(Failure::input(format!("--top-k must be at most {}", pointlight_lift::SIGN_PATTERNS)));
    }
    let mode = if args.per_frame_scale { ScaleMode::Frame } else { args.scale.mode() };
    let segments = args.scale_segments.segments();
    let options = Options {
        camera: args.focal.map_or(Camera::Orthographic, |focal| Camera::Pinhole { focal }),
        scale: ScaleOptions { mode, quantile: args.scale_quantile, window: args.scale_window, segments },
        alpha: args.alpha,
        travel: args.travel.norm(),
        steadiness: args.steadiness,
        sign_weight: args.sign_weight,
        proportion_weight: args.proportion_weight,
        search: if args.single { Search::Single } else { Search::Sequence },
        smoothing: args.smoothing,
        top_k: args.top_k,
        tracks: TrackOptions {
            relabel: !args.keep_labels,
            min_confidence: args.min_confidence,
            ..TrackOptions::DEFAULT
        },
    };
    let annotations = pose2d::Document::read(&args.annotations).map_err(|e| match what_else(&args.annotations) {
        Some(hint) => Failure::from(e).with_hint(&hint),
        None => Failure::from(e),
    })?;
    let listed = args.top_k.saturating_mul(annotations.frames.len());
    if listed > MAX_LISTED_CANDIDATES {
        return Err(Failure::input(format!(
            "--top-k {} over the {} frames of {} lists {listed} candidates, more than the {MAX_LISTED_CANDIDATES} \
             whose output analyze and export-bvh read back: give --top-k {} or less on this clip",
            args.top_k,
            annotations.frames.len(),
            args.annotations.display(),
            (MAX_LISTED_CANDIDATES / annotations.frames.len().max(1)).max(1)
        )));
    }
    let lengths = match &args.bone_lengths {
        Some(path) => Lengths::Given(BoneLengths::read(path)?),
        None if args.estimate_lengths_only => Lengths::Measured { height: args.height },
        None if args.mean_lengths => Lengths::Mean { height: args.height },
        None => Lengths::Estimated { height: args.height },
    };
    // Faults found in a frame are faults of the annotation file, and so are those of measuring
    // the lengths on it; the rest are about flags.
    let measuring = matches!(lengths, Lengths::Estimated { .. } | Lengths::Measured { .. });
    // A long clip takes seconds: the step under way is shown on a terminal.
    let bar = crate::spinner(args.quiet, "{spinner} [{elapsed}] {msg}");
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    let outcome = Request { annotations: &annotations, lengths, options }
        .run_reporting(&prior, &mut |stage| bar.set_message(stage.to_string()))
        .map_err(|e| Failure::from(if e.frame.is_some() || measuring { e.with_path(&args.annotations) } else { e }));
    bar.finish_and_clear();
    let mut outcome = outcome?;
    if !args.unplaced && !args.estimate_lengths_only {
        outcome.place(options.camera, true);
    }
    let from_model = pointlight_lift::segment_names(outcome.from_model);
    if !from_model.is_empty() {
        let how = if outcome.unmeasured_from_prior {
            "the model's body proportions given the segments measured"
        } else {
            "the model's mean body's proportions"
        };
        eprintln!(
            "reconstruct: never seen whole, or never at {:.0} % of its length, so taken from {how}: {}",
            100.0 * pointlight_lift::SHOWN_SHARE,
            from_model.join(", ")
        );
    }
    if !outcome.left_out.is_empty() {
        let runs: Vec<String> = outcome.left_out.iter().map(|[a, b]| format!("{a}–{b}")).collect();
        eprintln!(
            "reconstruct: frames at the clip's start or end hold no joint (nobody found) and are left out: {}",
            runs.join(", ")
        );
    }
    let raised = pointlight_lift::segment_names(outcome.raised);
    if !raised.is_empty() {
        eprintln!(
            "reconstruct: never seen facing the camera, so raised to {} of the model's proportion: {}",
            pointlight_lift::WIDTH_FLOOR,
            raised.join(", ")
        );
    }
    if args.estimate_lengths_only {
        pointlight_fileio::write_atomic(&args.output, |w| writeln!(w, "{}", outcome.lengths.to_json()))
            .map_err(|e| output_failure(&args.output, e))?;
        if !args.quiet {
            let frames = outcome.reconstruction.frames.len();
            let few =
                if frames < 2 { " (one frame: a segment turned from the camera there measures short)" } else { "" };
            let tall = outcome.lengths.implied_height();
            let size = match args.height {
                Some(_) => format!("scaled to {tall:.2} m tall (--height)"),
                None => format!("scaled to the model's typical height, {tall:.2} m (--height sets it)"),
            };
            eprintln!(
                "reconstruct: wrote {}: bone lengths measured on {frames} frame(s){few}, {size}",
                shown(&args.output)
            );
        }
        return Ok(());
    }
    let (result, source) = (&outcome.reconstruction, outcome.lengths_used.describe());
    let document = outcome.to_pose3d();
    let written = if csv {
        pointlight_fileio::write_atomic(&args.output, |w| result.write_csv(w))
    } else {
        pointlight_fileio::write_atomic(&args.output, |w| document.write_json(w))
    };
    written.map_err(|e| output_failure(&args.output, e))?;
    // The BVH after the main output, so that a failure of either leaves neither.
    if let Some(bvh) = &args.bvh {
        let placement = crate::export_bvh::placement(args.bvh_no_ground, &document).map_err(Failure::input)?;
        if let Err(failure) =
            crate::export_bvh::write_bvh_file(&document, &args.annotations, bvh, args.bvh_units, placement)
        {
            let _ = pointlight_fileio::remove_output(&args.output);
            return Err(failure);
        }
    }
    if !args.quiet {
        eprintln!("{}", summary(result, outcome.fps_given, &source, &args.output));
        if let Some(why) = &outcome.not_placed {
            eprintln!("reconstruct: not placed in the scene (each pose about its mid-hip, no floor): {why}");
        }
        if let Some(next) = next_commands(&args.output, csv, args.bvh.is_some()) {
            eprintln!("{next}");
        }
    }
    Ok(())
}

/// What a file that is not pose2d is instead, and the command that takes it: `None` when it
/// looks like none of them (the reader's own error then says what is wrong).
fn what_else(path: &Path) -> Option<String> {
    let file = shell_word(path);
    let extension = path.extension()?.to_string_lossy().to_ascii_lowercase();
    let name = path.file_name()?.to_string_lossy().to_ascii_lowercase();
    if ["png", "jpg", "jpeg"].contains(&extension.as_str()) {
        let folder = path.parent().filter(|p| !p.as_os_str().is_empty()).map_or(".".into(), shell_word);
        return Some(format!(
            "this is an image, not clicks: click its joints with `reconstruct annotate {folder} -o clicks.pose2d.json`, then reconstruct that file"
        ));
    }
    if ["mp4", "m4v", "webm", "ogv", "mov", "avi", "mkv"].contains(&extension.as_str()) {
        return Some(format!(
            "this is a video, not clicks: click its joints with `reconstruct annotate {file} -o clicks.pose2d.json`, then reconstruct that file"
        ));
    }
    if name.ends_with(".pose3d.json") || pointlight_skeleton::pose3d::Document::read(path).is_ok() {
        return Some(format!(
            "this is a pose3d file (3D poses, what reconstruct writes): `reconstruct analyze {file} -o report` or `reconstruct export-bvh {file} -o motion.bvh` take it"
        ));
    }
    None
}

/// The commands that take the pose3d further, with names made from its own: `None` when there
/// is no pose3d file to name (CSV, standard output, a device).
pub fn next_commands(output: &Path, csv: bool, bvh_written: bool) -> Option<String> {
    // A name that is not UTF-8 cannot be printed as a command to paste.
    output.file_name()?.to_str()?;
    // `/dev/stdout` is a file when standard output goes to one: no pose3d to name beside it.
    let descriptor = ["/dev", "/proc"].iter().any(|d| output.starts_with(d));
    if csv || descriptor || !std::fs::metadata(output).is_ok_and(|m| m.is_file()) {
        return None;
    }
    let pose3d = shell_word(output);
    let mut next =
        vec![format!("reconstruct analyze {pose3d} -o {}", shell_word(&beside(output, ".pose3d.json", "-report")))];
    if !bvh_written {
        next.push(format!(
            "reconstruct export-bvh {pose3d} -o {}",
            shell_word(&beside(output, ".pose3d.json", ".bvh"))
        ));
    }
    Some(format!("next: {}", next.join("   |   ")))
}

fn parse_scale_window(s: &str) -> Result<usize, String> {
    let window: usize = s.trim().parse().map_err(|_| format!("{s:?} is not a whole number of frames"))?;
    pointlight_lift::SCALE_WINDOW.check(window as f64)?;
    Ok(window)
}

/// The one line printed on success: what was made, from what, and what was corrected or inferred
/// (each said only when it happened, in words that say what it means for the result).
pub fn summary(result: &pointlight_lift::Reconstruction, fps_given: bool, lengths: &str, output: &Path) -> String {
    // Each flag's total, and the frames with any.
    let count = |flags: &dyn Fn(&pointlight_lift::FrameResult) -> usize| -> (usize, usize) {
        let per_frame: Vec<usize> = result.frames.iter().map(flags).collect();
        (per_frame.iter().sum(), per_frame.iter().filter(|n| **n > 0).count())
    };
    let set = |flags: &[bool]| flags.iter().filter(|x| **x).count();
    let plural = |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    let (inferred, inferred_frames) = count(&|f| set(&f.inferred));
    let (relabelled, relabelled_frames) = count(&|f| set(&f.relabelled));
    let clamped: usize = result.frames.iter().map(|f| f.clamped).sum();
    let (fixed, fixed_frames) = count(&|f| set(&f.fixed));
    let fps = if fps_given { "from the file" } else { "assumed: the file has no fps" };
    let mut notes = Vec::new();
    if inferred > 0 {
        notes.push(format!(
            "{} not seen, placed from the neighbouring frames or the prior, in {}",
            plural(inferred, "joint", "joints"),
            plural(inferred_frames, "frame", "frames")
        ));
    }
    if relabelled > 0 {
        notes.push(format!(
            "{} given the other side's name and swapped back, in {}",
            plural(relabelled, "joint", "joints"),
            plural(relabelled_frames, "frame", "frames")
        ));
    }
    if fixed > 0 {
        notes.push(format!(
            "{} kept as the file's depth_signs fix them, in {}",
            plural(fixed, "depth sign", "depth signs"),
            plural(fixed_frames, "frame", "frames")
        ));
    }
    if clamped > 0 {
        notes.push(format!(
            "{} drawn longer than the bone allows (a click off, or a length too short), laid in the image plane",
            plural(clamped, "segment", "segments")
        ));
    }
    if let Some(scene) = &result.scene {
        let on_ground = scene.contacts.iter().filter(|c| c[0] || c[1]).count();
        let (pitch, roll) = scene.camera_pitch_roll;
        notes.push(format!(
            "placed on a floor found under the feet (a foot down in {} of {}, the camera pitched {pitch:.0}° and \
             rolled {roll:.0}° to it; path along the camera's axis from the {}; --unplaced keeps it out)",
            on_ground,
            plural(result.frames.len(), "frame", "frames"),
            scene.path.name()
        ));
    }
    let notes: String = notes.iter().map(|n| format!("; {n}")).collect();
    format!(
        "reconstruct: wrote {}: {} at {} fps ({fps}); bone lengths: {lengths}{notes}",
        output.display(),
        plural(result.frames.len(), "frame", "frames"),
        result.fps,
    )
}
