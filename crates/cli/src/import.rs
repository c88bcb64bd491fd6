//! The `reconstruct import` command: a detector's output to a pose2d annotation file.

use crate::{check_output, output_failure, shown, Failure};
use clap::ValueEnum;
use pointlight_import::{Format, OpenPoseModel, Options, Person};
use pointlight_skeleton::ranges::{FPS, IMAGE_SIZE};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
#[command(
    about = "Convert OpenPose, COCO keypoint or MediaPipe Pose detections to pose2d annotations (one person, 12 joints, with confidences)"
)]
pub struct Args {
    /// The detector that wrote the input.
    #[arg(long, value_enum)]
    pub from: FromArg,
    /// OpenPose: a folder of *_keypoints.json files or one such file; COCO: a results or dataset
    /// JSON file; MediaPipe: a JSON or CSV file of landmarks.
    pub input: PathBuf,
    /// The pose2d JSON file to write (`-` for standard output).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Joints below this confidence become missing (null) [default: 0.1 for OpenPose, 0 otherwise].
    #[arg(long, value_name = "C")]
    pub min_confidence: Option<f64>,
    /// Which detection to keep in each frame: N (0-based, the detector's order), or `largest`:
    /// the largest in the first frame with anyone, then tracked by box overlap.
    #[arg(long, value_name = "N|largest", default_value = "largest", value_parser = parse_person)]
    pub person: Person,
    /// Frame rate to record, 0.1 to 10,000 (overrides the file's).
    #[arg(long, value_parser = |s: &str| FPS.parse(s))]
    pub fps: Option<f64>,
    /// Image width and height in pixels, 1 to 100,000 (needed for MediaPipe's normalised landmarks
    /// unless the file gives them; overrides the file's).
    #[arg(long, num_args = 2, value_names = ["W", "H"], value_parser = |s: &str| IMAGE_SIZE.parse(s))]
    pub image_size: Option<Vec<f64>>,
    /// OpenPose body model [default: from the keypoint count, 25 or 18].
    #[arg(long, value_enum)]
    pub model: Option<ModelArg>,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum FromArg {
    Openpose,
    Coco,
    Mediapipe,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ModelArg {
    Body25,
    Coco18,
}

fn parse_person(s: &str) -> Result<Person, String> {
    match s {
        "largest" => Ok(Person::Largest),
        n => n
            .parse()
            .map(Person::Index)
            .map_err(|_| format!("expected a person index (0, 1, ...) or `largest`, got {n:?}")),
    }
}

pub fn run(args: Args) -> Result<(), Failure> {
    check_output(&args.output, &[&args.input])?;
    let format = match (args.from, args.model) {
        (FromArg::Openpose, model) => Format::OpenPose(model.map(|m| match m {
            ModelArg::Body25 => OpenPoseModel::Body25,
            ModelArg::Coco18 => OpenPoseModel::Coco18,
        })),
        (_, Some(_)) => return Err(Failure::input("--model applies to --from openpose only")),
        (FromArg::Coco, None) => Format::Coco,
        (FromArg::Mediapipe, None) => Format::MediaPipe,
    };
    let options = Options {
        min_confidence: args.min_confidence,
        person: args.person,
        fps: args.fps,
        image_size: args.image_size.map(|s| [s[0], s[1]]),
    };
    let imported = pointlight_import::import(format, &args.input, &options)?;
    pointlight_fileio::write_atomic(&args.output, |w| imported.document.write_json(w))
        .map_err(|e| output_failure(&args.output, e))?;
    let min = args.min_confidence.unwrap_or(format.default_min_confidence());
    eprintln!(
        "wrote {}: {} frames, {} without the chosen person, {} joints below confidence {min}",
        shown(&args.output),
        imported.document.frames.len(),
        imported.empty_frames,
        imported.dropped_points
    );
    Ok(())
}
