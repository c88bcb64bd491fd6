//! `train-prior`: from motion capture to the serialised pose prior.

use clap::{Parser, Subcommand};
use pointlight_cli::{exit_with, extract, fit, gmm};

#[derive(Parser)]
#[command(name = "train-prior", version, about = "Extract 12-joint poses from mocap and fit the pose prior")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Extract 12-joint poses (pose3d JSON) from a BVH file, an ASF/AMC pair or a folder of them.
    Extract(extract::Args),
    /// Fit the upper- and lower-body prior on mocap and write the versioned model file.
    Fit(fit::Args),
    /// Check a model file: checksum, feature fingerprint, layout, and (with --mocap) bit-for-bit retraining.
    CheckModel(fit::CheckArgs),
    /// Fit a Gaussian mixture to any CSV of vectors (for benchmarking the EM engine).
    Gmm(gmm::Args),
}

fn main() {
    pointlight_cli::clean_up_on_signals("train-prior");
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Extract(args) => extract::run(args),
        Command::Fit(args) => fit::run(args),
        Command::CheckModel(args) => fit::run_check(args),
        Command::Gmm(args) => gmm::run(args),
    };
    exit_with(result, "train-prior")
}
