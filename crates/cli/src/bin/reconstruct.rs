//! `reconstruct`: from 2D joint annotations to 3D poses, with the embedded prior as default.
//! `reconstruct import ...` converts detector output to pose2d;
//! `reconstruct export-bvh ...` and `reconstruct analyze ...` work on its pose3d output;
//! `reconstruct annotate ...` makes its pose2d input by clicking in a browser.

use clap::Parser;
use pointlight_cli::{analyze, annotate, exit_with, export_bvh, import, reconstruct};
use std::ffi::OsString;

/// The arguments after the subcommand, named "reconstruct <subcommand>" in usage messages.
fn subcommand_args(name: &str) -> impl Iterator<Item = OsString> {
    std::iter::once(OsString::from(format!("reconstruct {name}"))).chain(std::env::args_os().skip(2))
}

fn main() {
    pointlight_cli::clean_up_on_signals("reconstruct");
    let first = std::env::args_os().nth(1);
    match first.as_ref().and_then(|a| a.to_str()) {
        Some("export-bvh") => exit_with(
            export_bvh::run(export_bvh::Args::parse_from(subcommand_args("export-bvh"))),
            "reconstruct export-bvh",
        ),
        Some("analyze") => {
            exit_with(analyze::run(analyze::Args::parse_from(subcommand_args("analyze"))), "reconstruct analyze")
        }
        Some("annotate") => {
            exit_with(annotate::run(annotate::Args::parse_from(subcommand_args("annotate"))), "reconstruct annotate")
        }
        Some("import") => {
            exit_with(import::run(import::Args::parse_from(subcommand_args("import"))), "reconstruct import")
        }
        _ => exit_with(reconstruct::run(reconstruct::Args::parse()), "reconstruct"),
    }
}
