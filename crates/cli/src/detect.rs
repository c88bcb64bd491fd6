//! The `reconstruct detect` command: a pose detector over a video or a folder of images, to a
//! pose2d annotation file.

use crate::{check_output, output_failure, shown, Failure};
use pointlight_detect::{DetectError, Detected, Request};
use pointlight_skeleton::ranges::FPS;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
#[command(
    about = "Find the 12 joints in every frame of a video or image folder with MediaPipe Pose (one person, with confidences), to pose2d annotations"
)]
pub struct Args {
    /// A video file (anything OpenCV decodes: mp4, avi, webm, ...) or a folder of images (png,
    /// jpg, ...: its frames in file-name order).
    pub input: PathBuf,
    /// The pose2d JSON file to write (`-` for standard output).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Detect on every N-th frame only (1 to 1,000); the frames keep their numbers.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=1000))]
    pub every: u16,
    /// Joints below this detector confidence become missing (0 to 1).
    #[arg(long, value_name = "C", default_value_t = 0.5, value_parser = |s: &str| pointlight_lift::CONFIDENCE.parse(s))]
    pub min_confidence: f64,
    /// Frame rate to record, 0.1 to 10,000 (a video's own otherwise; a folder has none).
    #[arg(long, value_parser = |s: &str| FPS.parse(s))]
    pub fps: Option<f64>,
    /// The Python interpreter that has the `mediapipe` package.
    #[arg(long, default_value = "python3")]
    pub python: PathBuf,
    /// Follow the person at this pixel (x,y, as the picture's pixels count from its top left)
    /// where they first appear, and no one else; without it, the largest person of the first
    /// frame that shows anyone.
    #[arg(long, value_name = "X,Y", value_parser = parse_pixel)]
    pub person: Option<[f64; 2]>,
    /// No progress display, and nothing printed on success.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Runs `request` with its progress on a terminal (unless `quiet`). A failure is the user's to
/// fix (an input, an install, a broken model: exit 2) unless the detector crashed (exit 1).
pub(crate) fn detect_showing_progress(request: &Request, quiet: bool) -> Result<Detected, Failure> {
    let bar = crate::spinner(quiet, "{spinner} [{elapsed}] detecting: frame {pos} of {len}");
    let detected = pointlight_detect::detect(request, &mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();
    detected.map_err(|e| match e {
        DetectError::Input(e) => Failure::from(e),
        crashed @ DetectError::Crashed { .. } => Failure::other(crashed),
        other => Failure::input(other),
    })
}

pub fn run(args: Args) -> Result<(), Failure> {
    check_output(&args.output, &[&args.input])?;
    let request = Request {
        frames: pointlight_detect::Frames::of(&args.input)?,
        input: args.input.clone(),
        every: usize::from(args.every),
        python: args.python.clone(),
        min_confidence: args.min_confidence,
        fps: args.fps,
        person: args.person,
    };
    let detected = detect_showing_progress(&request, args.quiet)?;
    pointlight_fileio::write_atomic(&args.output, |w| detected.document.write_json(w))
        .map_err(|e| output_failure(&args.output, e))?;
    if !args.quiet {
        eprintln!(
            "wrote {}: {} frames detected, {} without a person, joints below confidence {} left out",
            shown(&args.output),
            detected.frames,
            detected.empty_frames,
            args.min_confidence
        );
    }
    Ok(())
}

/// `X,Y`: a pixel, two finite numbers at least 0 (the picture's size is checked on its first frame).
pub(crate) fn parse_pixel(text: &str) -> Result<[f64; 2], String> {
    let number = |part: &str| part.trim().parse::<f64>().ok().filter(|v| v.is_finite() && *v >= 0.0);
    match text.split_once(',').map(|(x, y)| (number(x), number(y))) {
        Some((Some(x), Some(y))) => Ok([x, y]),
        _ => Err(format!("{text:?} is not a pixel X,Y (two numbers of at least 0, such as 640,360)")),
    }
}
