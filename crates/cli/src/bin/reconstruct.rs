//! `reconstruct`: from 2D joint annotations to 3D poses, with the embedded prior as default.
//! `reconstruct import ...` converts detector output to pose2d, `reconstruct detect ...` runs a
//! detector on a video;
//! `reconstruct export-bvh ...` and `reconstruct analyze ...` work on its pose3d output;
//! `reconstruct annotate ...` makes its pose2d input by clicking in a browser.

use pointlight_cli::{analyze, annotate, detect, exit_with, export_bvh, import, reconstruct};
use pointlight_cli::{ReconstructCommand as Command, ReconstructRun};

fn main() {
    pointlight_cli::clean_up_on_signals("reconstruct");
    let run = pointlight_cli::parse_reconstruct(std::env::args_os().collect()).unwrap_or_else(|e| e.exit());
    match run {
        ReconstructRun::Reconstruct(args) => exit_with(reconstruct::run(args), "reconstruct"),
        ReconstructRun::Command(Command::ExportBvh(args)) => exit_with(export_bvh::run(args), "reconstruct export-bvh"),
        ReconstructRun::Command(Command::Analyze(args)) => exit_with(analyze::run(args), "reconstruct analyze"),
        ReconstructRun::Command(Command::Import(args)) => exit_with(import::run(args), "reconstruct import"),
        ReconstructRun::Command(Command::Detect(args)) => exit_with(detect::run(args), "reconstruct detect"),
        ReconstructRun::Command(Command::Annotate(args)) => exit_with(annotate::run(args), "reconstruct annotate"),
    }
}
