//! `reconstruct`'s command line: clap subcommands beside the reconstruction as the default action,
//! help for each, and a misspelt subcommand named as one; `train-prior`'s subcommands likewise.

use std::path::Path;
use std::process::{Command, Output};

fn reconstruct(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_reconstruct")).args(args).current_dir(dir).output().unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

const SUBCOMMANDS: [&str; 4] = ["export-bvh", "analyze", "import", "annotate"];

#[test]
fn help_lists_the_subcommands_and_each_has_its_own() {
    let dir = tempfile::tempdir().unwrap();
    let help = reconstruct(&["--help"], dir.path());
    assert!(help.status.success());
    let help = text(&help.stdout);
    assert!(help.starts_with("Reconstruct 3D poses from 2D joint annotations\n"), "{help}");
    assert!(help.contains("Usage: reconstruct [OPTIONS] --output <OUTPUT> <ANNOTATIONS>\n       reconstruct <COMMAND>"));
    for name in SUBCOMMANDS {
        assert!(help.contains(&format!("\n  {name} ")), "{name} not listed in {help}");
        let usage = format!("Usage: reconstruct {name} [OPTIONS] ");
        for args in [vec!["help", name], vec![name, "--help"]] {
            let out = reconstruct(&args, dir.path());
            assert!(out.status.success(), "{args:?}: {}", text(&out.stderr));
            assert!(text(&out.stdout).contains(&usage), "{args:?}: {}", text(&out.stdout));
        }
    }
}

#[test]
fn a_misspelt_subcommand_is_named_with_the_closest_and_a_file_of_that_name_is_reconstructed() {
    let dir = tempfile::tempdir().unwrap();
    for (typo, meant) in [
        ("anotate", "annotate"),
        ("analyse", "analyze"),
        ("export-bhv", "export-bvh"),
        ("export", "export-bvh"),
        ("imprt", "import"),
    ] {
        let out = reconstruct(&[typo, "frames", "-o", "x.json"], dir.path());
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.starts_with(&format!("error: unrecognized subcommand '{typo}'")), "{stderr}");
        assert!(stderr.contains(&format!("a similar subcommand exists: '{meant}'")), "{stderr}");
        assert!(!dir.path().join("x.json").exists());
    }
    // Far from every subcommand: an input file that does not exist, named as such.
    let out = reconstruct(&["walk.json", "-o", "x.json"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("walk.json: No such file"), "{}", text(&out.stderr));
    // An existing file is the default action's input, whatever its name.
    let walk = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/pose2d/cmu-002-01-walk.pose2d.json");
    std::fs::copy(walk, dir.path().join("anotate")).unwrap();
    let out = reconstruct(&["anotate", "-o", "x.json", "-q"], dir.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(dir.path().join("x.json").is_file());
    // Usage errors exit 2, as before.
    for args in [&[][..], &["export-bvh"][..], &["analyze", "x.json", "-o", "r", "--window", "many"][..]] {
        assert_eq!(reconstruct(args, dir.path()).status.code(), Some(2), "{args:?}");
    }
}

#[test]
fn train_prior_suggests_its_subcommands_too() {
    let train = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_train-prior")).args(args).output().unwrap();
    let out = train(&["fitt", "data"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("a similar subcommand exists: 'fit'"), "{}", text(&out.stderr));
    let out = train(&["help", "check-model"]);
    assert!(out.status.success() && text(&out.stdout).contains("Usage: train-prior check-model"));
}

/// The step under way is shown on a terminal only: a log or a pipe gets the summary alone, with
/// no spinner frames or carriage returns in it.
#[test]
fn no_progress_lines_reach_a_stderr_that_is_not_a_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/walk.pose2d.json");
    let run = reconstruct(&[example.to_str().unwrap(), "-o", "walk.pose3d.json"], dir.path());
    let stderr = text(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(stderr.starts_with("reconstruct: wrote "), "{stderr}");
    assert!(!stderr.contains('\r') && !stderr.contains("scoring") && !stderr.contains("cleaning"), "{stderr}");
}
