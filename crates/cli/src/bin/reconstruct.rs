//! `reconstruct`: from 2D joint annotations to 3D poses, with the embedded prior as default.

use clap::Parser;
use pointlight_cli::{exit_with, reconstruct};

fn main() {
    let args = reconstruct::Args::parse();
    exit_with(reconstruct::run(args), "reconstruct")
}
