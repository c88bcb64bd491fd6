//! Shared plumbing of the pointlight binaries: flag structs per subcommand and the
//! mapping from errors to exit codes. No maths lives here.

pub mod analyze;
pub mod annotate;
pub mod export_bvh;
pub mod extract;
pub mod fit;
pub mod gmm;
pub mod import;
pub mod reconstruct;

use std::fmt::Display;

/// Why a command failed, and the exit code it maps to.
#[derive(Debug)]
pub struct Failure {
    pub code: i32,
    pub message: String,
}

impl Failure {
    /// Bad input from the user (a file, a flag, a value): exit code 2.
    pub fn input(error: impl Display) -> Failure {
        Failure { code: 2, message: error.to_string() }
    }

    /// Anything else (an I/O error writing output, an internal fault): exit code 1.
    pub fn other(error: impl Display) -> Failure {
        Failure { code: 1, message: error.to_string() }
    }
}

/// Runs a command body, prints its error and exits with its code.
pub fn exit_with(result: Result<(), Failure>, program: &str) -> ! {
    match result {
        Ok(()) => std::process::exit(0),
        Err(failure) => {
            eprintln!("{program}: error: {}", failure.message);
            std::process::exit(failure.code)
        }
    }
}
