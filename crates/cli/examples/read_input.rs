//! Reads one input with one of pointlight's readers and exits: `scripts/reader-memory.py` runs it
//! under `/usr/bin/time -v` to measure each reader's peak memory against its input's size.
//!
//! Usage: `read_input <reader> <path> [<second path>]`, the reader one of bvh, asf-amc (the AMC,
//! then its ASF), pose2d, pose3d, openpose (a file or folder), coco, mediapipe, model,
//! frame-rates, joint-map, bone-lengths, gmm-csv, session (the output, then the image folder).
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use pointlight_annotate::{Session, Source};
use pointlight_mocap::{read_motion_file, ExtractOptions, FrameRates, JointMap};
use pointlight_skeleton::{pose2d, pose3d};

fn read(reader: &str, path: &Path, second: Option<&Path>) -> Result<(), String> {
    let s = |e: &dyn std::fmt::Display| e.to_string();
    match reader {
        "bvh" => read_motion_file(path, None, &ExtractOptions::default()).map(drop).map_err(|e| s(&e)),
        "asf-amc" => read_motion_file(path, second, &ExtractOptions::default()).map(drop).map_err(|e| s(&e)),
        "pose2d" => pose2d::Document::read(path).map(drop).map_err(|e| s(&e)),
        "pose3d" => pose3d::Document::read(path).map(drop).map_err(|e| s(&e)),
        "openpose" => pointlight_import::openpose::read(path, None).map(drop).map_err(|e| s(&e)),
        "coco" => pointlight_import::coco::read(path).map(drop).map_err(|e| s(&e)),
        "mediapipe" => pointlight_import::mediapipe::read(path, Some([640.0, 480.0])).map(drop).map_err(|e| s(&e)),
        "model" => pointlight_prior::Prior::load(path).map(drop).map_err(|e| s(&e)),
        "frame-rates" => FrameRates::read(path).map(drop).map_err(|e| s(&e)),
        "joint-map" => JointMap::read(path).map(drop).map_err(|e| s(&e)),
        "bone-lengths" => pointlight_lift::BoneLengths::read(path).map(drop).map_err(|e| s(&e)),
        "gmm-csv" => pointlight_gmm::csv::read_vectors(path).map(drop).map_err(|e| s(&e)),
        "session" => {
            let folder = second.ok_or("session needs the image folder too")?;
            let source = Source::open(folder).map_err(|e| s(&e))?;
            Session::open(&source, path, None, None).map(drop).map_err(|e| s(&e))
        }
        other => Err(format!("no reader {other:?}")),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(reader), Some(path)) = (args.first(), args.get(1)) else {
        eprintln!("usage: read_input <reader> <path> [<second path>]");
        return ExitCode::from(2);
    };
    let second = args.get(2).map(PathBuf::from);
    match read(reader, Path::new(path), second.as_deref()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("read_input: {message}");
            ExitCode::from(2)
        }
    }
}
