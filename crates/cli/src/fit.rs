//! The `fit` command. (Placeholder: its owner replaces this module.)

use crate::Failure;

#[derive(clap::Args, Debug)]
pub struct Args {}

pub fn run(_args: Args) -> Result<(), Failure> {
    Err(Failure::other("fit is not implemented yet"))
}
