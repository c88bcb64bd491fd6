//! The `reconstruct` command. (Placeholder: its owner replaces this module.)

use crate::Failure;

#[derive(clap::Parser, Debug)]
#[command(name = "reconstruct", version, about = "Reconstruct 3D poses from 2D joint annotations")]
pub struct Args {}

pub fn run(_args: Args) -> Result<(), Failure> {
    Err(Failure::other("reconstruct is not implemented yet"))
}
