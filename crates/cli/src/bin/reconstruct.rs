//! `reconstruct`: from 2D joint annotations to 3D poses, with the embedded prior as default.
//! `reconstruct export-bvh ...` and `reconstruct analyze ...` work on its pose3d output.

use clap::Parser;
use pointlight_cli::{analyze, exit_with, export_bvh, reconstruct};

fn main() {
    let first = std::env::args_os().nth(1);
    match first.as_ref().and_then(|a| a.to_str()) {
        Some("export-bvh") => exit_with(export_bvh::run(export_bvh::Args::parse_from(std::env::args_os().skip(1))), "reconstruct export-bvh"),
        Some("analyze") => exit_with(analyze::run(analyze::Args::parse_from(std::env::args_os().skip(1))), "reconstruct analyze"),
        _ => exit_with(reconstruct::run(reconstruct::Args::parse()), "reconstruct"),
    }
}
