//! `eval`: the held-out evaluation of pointlight (flags only; the protocol lives in the library).

use clap::{Parser, Subcommand, ValueEnum};
use pointlight_eval::data::DataError;
use pointlight_eval::harness::Settings;
use pointlight_eval::protocol::{EvalError, Protocol, DEFAULT_SEED, TEST_SUBJECT};
use pointlight_eval::{example, export, report, table, tuning};
use pointlight_fileio::write_atomic;
use pointlight_lift::sequence::TravelNorm;
use pointlight_lift::{ScaleMode, ScaleOptions, ScaleSegments, TrackOptions, DEFAULT_SCALE_WINDOW};
use pointlight_mocap::{FrameRates, PathGlobs};
use pointlight_prior::Weighting;
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "eval",
    version,
    about = "Leave-one-subject-out evaluation of pointlight on synthetic views of real mocap"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The mocap and the seed: what every command that reads the mocap takes.
#[derive(clap::Args)]
struct Mocap {
    /// The shared mocap folder.
    #[arg(long, default_value = "../shared/data")]
    mocap: PathBuf,
    /// Frame rates of the files whose headers are wrong (as `train-prior fit --frame-rates`).
    #[arg(long, default_value = "models/frame-rates.txt")]
    frame_rates: PathBuf,
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
}

#[derive(clap::Args)]
struct Common {
    #[command(flatten)]
    data: Mocap,
    /// Few clips and a small prior: a smoke test in well under a minute.
    #[arg(long)]
    quick: bool,
    /// Components of the upper and lower GMMs [default: the released model's].
    #[arg(long)]
    components: Option<usize>,
    /// Cap on the seconds one take counts in training (with --subject-seconds: the weighting
    /// instead of the released model's).
    #[arg(long, value_name = "SECONDS")]
    take_seconds: Option<f64>,
    /// Cap on the seconds one subject counts in training.
    #[arg(long, value_name = "SECONDS")]
    subject_seconds: Option<f64>,
    /// Only files matching this glob (relative to the mocap folder; repeatable) make the prior's
    /// bone-length statistics, as `train-prior fit --lengths-from` [default: every file].
    #[arg(long, value_name = "GLOB")]
    lengths_from: Vec<String>,
    /// Count every second of motion the same (no caps), instead of the released weighting.
    #[arg(long, conflicts_with_all = ["take_seconds", "subject_seconds"])]
    uncapped: bool,
}

impl Common {
    fn weighting(&self) -> Weighting {
        Weighting::from_flags(self.take_seconds, self.subject_seconds, self.uncapped)
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum Mode {
    Sequence,
    Frame,
    Smooth,
}

#[derive(Clone, Copy, ValueEnum)]
enum Segments {
    All,
    Rigid,
    Limbs,
}

#[derive(Clone, Copy, ValueEnum)]
enum Travel {
    Distance,
    Squared,
}

#[derive(Subcommand)]
enum Command {
    /// Tune on the validation subject, evaluate on subject 002, print the markdown report.
    Run {
        #[command(flatten)]
        common: Common,
        /// Also write the report here.
        #[arg(long)]
        output: Option<PathBuf>,
        /// Folder of the learned baselines' predictions (pred-test-*.csv, pred-temporal-test-*.csv) and training summary.
        #[arg(long)]
        mlp_dir: Option<PathBuf>,
        /// Skip tuning and use these settings (all must be given; the smooth scale mode's window is lift's default).
        #[arg(long, requires_all = ["scale_quantile", "scale_mode", "scale_segments", "smoothing", "travel", "steadiness", "sign_weight"])]
        alpha: Option<f64>,
        #[arg(long)]
        scale_quantile: Option<f64>,
        #[arg(long, value_enum)]
        scale_mode: Option<Mode>,
        #[arg(long, value_enum)]
        scale_segments: Option<Segments>,
        /// σ of the track smoothing, frames.
        #[arg(long)]
        smoothing: Option<f64>,
        #[arg(long, value_enum)]
        travel: Option<Travel>,
        /// Weight of the acceleration in the sequence path's refinement.
        #[arg(long)]
        steadiness: Option<f64>,
        /// Weight of the prior's sign model.
        #[arg(long)]
        sign_weight: Option<f64>,
    },
    /// Joints hidden from the clicks (at random or in runs): errors of the reconstructed hidden
    /// joints and of all joints, sequence and single-frame search, on subject 002.
    Missing {
        #[command(flatten)]
        common: Common,
        /// Also write the report here (e.g. docs/eval-missing.md).
        #[arg(long)]
        output: Option<PathBuf>,
    },
    /// Detector-like 2D input (noise by confidence, left/right swaps, outliers, dropouts): the track
    /// options chosen on the validation subjects, then every condition on subject 002.
    Detector {
        #[command(flatten)]
        common: Common,
        /// Also write the report here (e.g. docs/eval-detector.md).
        #[arg(long)]
        output: Option<PathBuf>,
    },
    /// Bone lengths not given: re-proportioned bodies, lifted with true, mean and measured lengths.
    Lengths {
        #[command(flatten)]
        common: Common,
        /// Also write the report here (e.g. docs/eval-lengths.md).
        #[arg(long)]
        output: Option<PathBuf>,
    },
    /// Where the sequence mode's depth signs go wrong: by segment, and the longest wrong stretches,
    /// for the test subject and each validation subject held out.
    Signs {
        #[command(flatten)]
        common: Common,
        /// Also write the report here (e.g. docs/eval-signs.md).
        #[arg(long)]
        output: Option<PathBuf>,
    },
    /// The body's path through the scene and its feet: contacts, foot skate, the root's path and
    /// heading, unplaced against placed, on the test subject's clips through both cameras.
    Motion {
        #[command(flatten)]
        common: Common,
        /// Also write the report here (e.g. docs/eval-motion.md).
        #[arg(long)]
        output: Option<PathBuf>,
    },
    /// From video to 3D: held-out clips rendered in Blender, MediaPipe Pose on the frames, then
    /// `reconstruct`'s defaults, beside the same clips through clean clicks (`make eval-video`).
    Video {
        #[command(flatten)]
        common: Common,
        /// Also write the report here (e.g. docs/eval-video.md).
        #[arg(long)]
        output: Option<PathBuf>,
        /// The Python interpreter with the `mediapipe` package.
        #[arg(long, default_value = "python3")]
        python: PathBuf,
        /// Blender.
        #[arg(long, default_value = "blender")]
        blender: PathBuf,
        /// Render into this folder and keep it (a temporary one otherwise).
        #[arg(long)]
        keep: Option<PathBuf>,
    },
    /// Motion unlike the training data: each dance and martial-arts source held out in turn, the
    /// sequence mode against the raw-click and the smoothed-track oracle.
    Unlike {
        #[command(flatten)]
        common: Common,
        /// Also write the report here (e.g. docs/eval-unlike.md).
        #[arg(long)]
        output: Option<PathBuf>,
    },
    /// Across capture sources: each studio or kind of motion held out whole in turn, the
    /// defaults against each part turned off, the raw-click oracle and a camera rolled 90°.
    Studios {
        #[command(flatten)]
        common: Common,
        /// Also write the report here (e.g. docs/eval-studios.md).
        #[arg(long)]
        output: Option<PathBuf>,
        /// Instead, every cell of a grid of settings on every held-out source: `signs` (sign weight
        /// × steadiness, the default), `tracks` (α × track smoothing σ) or `pinhole-scale` (the scale
        /// estimate's quantile × window, through the pinhole camera).
        #[arg(long, value_enum, num_args = 0..=1, default_missing_value = "signs")]
        sweep: Option<pointlight_eval::studios::Grid>,
    },
    /// Only the validation search (smoothing, scale, α; one at a time).
    Tune {
        #[command(flatten)]
        common: Common,
    },
    /// Write training and test 2D–3D pairs (CSV) for the learned baseline.
    Export {
        #[command(flatten)]
        common: Common,
        #[arg(long)]
        out: PathBuf,
    },
    /// Score the learned baseline's predictions (files written next to the exported pairs).
    ScorePredictions {
        #[command(flatten)]
        common: Common,
        #[arg(long)]
        dir: PathBuf,
    },
    /// Score a reconstruction (pose3d) against its truth (pose3d), e.g. the shipped example.
    Compare { truth: PathBuf, reconstruction: PathBuf },
    /// Write the shipped example (subject 002's walk, orthographic, 2 px noise) and its truth.
    MakeExample {
        #[command(flatten)]
        data: Mocap,
        #[arg(long, default_value = "examples")]
        out: PathBuf,
        /// Also render `walk.webm` (needs Blender, and a Python with OpenCV: the mediapipe wheel's).
        #[arg(long)]
        video: bool,
        /// The Python interpreter with OpenCV.
        #[arg(long, default_value = "python3")]
        python: PathBuf,
        /// Blender.
        #[arg(long, default_value = "blender")]
        blender: PathBuf,
    },
}

fn main() {
    if let Err(e) = pointlight_fileio::remove_temp_files_on_signals() {
        eprintln!("eval: warning: an interrupted run may leave temporary files: {e}");
    }
    let cli = Cli::parse();
    if let Err(e) = execute(cli.command) {
        eprintln!("eval: error: {e}");
        std::process::exit(if e.is_input() { 2 } else { 1 });
    }
}

/// Prints a report and, when asked, writes it to a file too.
fn print_and_write(report: &str, output: Option<PathBuf>) -> Result<(), EvalError> {
    println!("{report}");
    match output {
        Some(path) => {
            write_atomic(&path, |w| w.write_all(report.as_bytes())).map_err(|source| EvalError::Io { path, source })
        }
        None => Ok(()),
    }
}

fn read_frame_rates(path: &Path) -> Result<FrameRates, EvalError> {
    FrameRates::read(path).map_err(|e| EvalError::Data(DataError::Input(e.to_string())))
}

fn execute(command: Command) -> Result<(), EvalError> {
    let load = |c: &Common| {
        let rates = read_frame_rates(&c.data.frame_rates)?;
        let lengths_from = PathGlobs::new(c.lengths_from.clone())
            .map_err(|e| EvalError::Data(DataError::Input(format!("--lengths-from: {e}"))))?;
        Protocol::load(&c.data.mocap, &rates, c.data.seed, c.quick).map(|p| Protocol {
            components: c.components,
            weighting: Some(c.weighting()),
            lengths_from,
            ..p
        })
    };
    match command {
        Command::Run {
            common,
            output,
            mlp_dir,
            alpha,
            scale_quantile,
            scale_mode,
            scale_segments,
            smoothing,
            travel,
            steadiness,
            sign_weight,
        } => {
            let fixed =
                match (alpha, scale_quantile, scale_mode, scale_segments, smoothing, (travel, steadiness, sign_weight))
                {
                    (
                        Some(alpha),
                        Some(quantile),
                        Some(mode),
                        Some(segments),
                        Some(smoothing),
                        (Some(travel), Some(steadiness), Some(sign_weight)),
                    ) => {
                        let mode = match mode {
                            Mode::Sequence => ScaleMode::Sequence,
                            Mode::Frame => ScaleMode::Frame,
                            Mode::Smooth => ScaleMode::Smooth,
                        };
                        let segments = match segments {
                            Segments::All => ScaleSegments::All,
                            Segments::Rigid => ScaleSegments::Rigid,
                            Segments::Limbs => ScaleSegments::Limbs,
                        };
                        let scale = ScaleOptions { mode, quantile, window: DEFAULT_SCALE_WINDOW, segments };
                        let travel = match travel {
                            Travel::Distance => TravelNorm::Distance,
                            Travel::Squared => TravelNorm::SquaredDistance,
                        };
                        Some(Settings {
                            alpha,
                            scale,
                            smoothing,
                            travel,
                            steadiness,
                            sign_weight,
                            proportion_weight: pointlight_lift::DEFAULT_PROPORTION_WEIGHT,
                            tracks: TrackOptions::DEFAULT,
                        })
                    }
                    _ => None,
                };
            let report = report::run(&load(&common)?, fixed, mlp_dir.as_deref())?;
            println!("{report}");
            if let Some(path) = output {
                let text = report::with_kept_notes(&report, std::fs::read_to_string(&path).ok().as_deref());
                write_atomic(&path, |w| w.write_all(text.as_bytes()))
                    .map_err(|source| EvalError::Io { path, source })?;
            }
        }
        Command::Missing { common, output } => {
            print_and_write(&pointlight_eval::missing::report(&load(&common)?)?, output)?
        }
        Command::Detector { common, output } => {
            print_and_write(&pointlight_eval::detector::report(&load(&common)?)?, output)?
        }
        Command::Lengths { common, output } => {
            print_and_write(&pointlight_eval::lengths::report(&load(&common)?)?, output)?
        }
        Command::Motion { common, output } => {
            print_and_write(&pointlight_eval::motion::report(&load(&common)?)?, output)?
        }
        Command::Video { common, output, python, blender, keep } => {
            let tools = pointlight_eval::video::Tools { python, blender, keep };
            print_and_write(&pointlight_eval::video::report(&load(&common)?, &tools)?, output)?
        }
        Command::Unlike { common, output } => {
            print_and_write(&pointlight_eval::unlike::report(&load(&common)?)?, output)?
        }
        Command::Studios { common, output, sweep } => {
            let protocol = load(&common)?;
            let report = match sweep {
                Some(grid) => pointlight_eval::studios::sweep(&protocol, grid)?,
                None => pointlight_eval::studios::report(&protocol)?,
            };
            print_and_write(&report, output)?
        }
        Command::Signs { common, output } => {
            print_and_write(&pointlight_eval::signs::report(&load(&common)?)?, output)?
        }
        Command::Tune { common } => {
            let tuning = tuning::tune(&load(&common)?)?;
            println!("{}\nchosen: {:?}", tuning.table, tuning.settings);
        }
        Command::Export { common, out } => {
            for path in export::export(&load(&common)?, &out)? {
                eprintln!("eval: wrote {}", path.display());
            }
        }
        Command::ScorePredictions { common, dir } => {
            let p = load(&common)?;
            let (rows, missing) = export::score_baseline(&p, &p.clips_of(TEST_SUBJECT)?, &dir)?;
            print!("{}", table::markdown(&rows));
            for m in missing {
                eprintln!("eval: no predictions file {m}");
            }
        }
        Command::Compare { truth, reconstruction } => {
            let s = example::compare(&truth, &reconstruction)?;
            println!(
                "frames {}, MPJPE root {:.1} mm, PA-MPJPE {:.1} mm, sign accuracy {:.1}%, accel error {:.2} mm/frame²",
                s.frames,
                s.mean_mpjpe_root(),
                s.mean_mpjpe_procrustes(),
                100.0 * s.signs.accuracy(),
                s.mean_accel()
            );
        }
        Command::MakeExample { data, out, video, python, blender } => {
            let rates = read_frame_rates(&data.frame_rates)?;
            let subjects = Protocol::load(&data.mocap, &rates, data.seed, false)?.subjects;
            for path in example::make_example(&subjects, data.seed, &out)? {
                eprintln!("eval: wrote {}", path.display());
            }
            if video {
                let tools = pointlight_eval::video::Tools { python, blender, keep: None };
                eprintln!("eval: wrote {}", example::make_video(&subjects, data.seed, &out, &tools)?.display());
            }
        }
    }
    Ok(())
}
