//! The `extract` command: motion capture (a BVH file, an ASF/AMC pair, or a folder or zip of
//! them) to pose3d JSON. The work is in `pointlight-mocap`; this maps flags and errors.

use crate::{check_output, check_output_folder, output_failure, refuse_overwriting, Failure};
use pointlight_fileio::{write_atomic, STDOUT};
use pointlight_mocap::{
    extract_tree, is_zip, parse_fps, parse_units, read_motion_file, Axis, ExtractOptions, FrameRates, JointMap,
    TreeReport,
};
use pointlight_skeleton::{pose3d::Document, Sequence};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// A .bvh file, an .amc file, or a folder or .zip to search (recursively) for both.
    pub input: PathBuf,
    /// The ASF skeleton of an AMC file (default: the ASF beside it named by its subject prefix, or the only one).
    #[arg(long)]
    pub asf: Option<PathBuf>,
    /// Output pose3d file (default, or `-`: standard output); for a folder or zip input, the folder to mirror it into.
    #[arg(long, short)]
    pub output: Option<PathBuf>,
    /// Length units of the file: m, cm, mm, in, or metres per unit (default: ASF's own, or detected from body size).
    #[arg(long, value_parser = parse_units)]
    pub units: Option<f64>,
    /// The file's up axis: x, y, z, -x, -y or -z (default: detected from the spine).
    #[arg(long, allow_hyphen_values = true)]
    pub up: Option<Axis>,
    /// JSON object naming the source joint of each of the 12 joints (default: detect the rig).
    #[arg(long)]
    pub joint_map: Option<PathBuf>,
    /// Frames per second, overriding the files' own (for headers that lie).
    #[arg(long, value_parser = parse_fps)]
    pub fps: Option<f64>,
    /// For a folder or zip: frame-rate rules, lines of `<glob> <fps>` matched on paths relative to the input.
    #[arg(long, value_name = "FILE", conflicts_with = "fps")]
    pub frame_rates: Option<PathBuf>,
    /// No progress bar and no summary.
    #[arg(long, short)]
    pub quiet: bool,
}

impl Args {
    /// Every file the command reads: an output may be none of them.
    fn inputs(&self) -> Vec<&Path> {
        [Some(self.input.as_path()), self.asf.as_deref(), self.joint_map.as_deref(), self.frame_rates.as_deref()]
            .into_iter()
            .flatten()
            .collect()
    }
}

/// The pose3d file of each extracted file under `out_dir`: its relative path with the extension
/// `.pose3d.json`, or, where two files of a folder differ only in their extension
/// (`walk_01.bvh`, `walk_01.amc`), with theirs kept (`walk_01.bvh.pose3d.json`).
fn targets(out_dir: &Path, relatives: &[&str]) -> Vec<PathBuf> {
    let plain = |relative: &str| Path::new(relative).with_extension("pose3d.json");
    let mut counts: std::collections::BTreeMap<PathBuf, usize> = std::collections::BTreeMap::new();
    for relative in relatives {
        *counts.entry(plain(relative)).or_default() += 1;
    }
    relatives
        .iter()
        .map(|relative| match counts[&plain(relative)] {
            1 => out_dir.join(plain(relative)),
            _ => out_dir.join(format!("{relative}.pose3d.json")),
        })
        .collect()
}

pub fn run(args: Args) -> Result<(), Failure> {
    let joint_map = args.joint_map.as_deref().map(JointMap::read).transpose()?;
    let options = ExtractOptions { units: args.units, up: args.up, joint_map, fps: args.fps };
    if args.input.is_dir() || is_zip(&args.input) {
        extract_folder(&args, &options)
    } else if args.frame_rates.is_some() {
        Err(Failure::input("--frame-rates is for a folder or zip: give one file its rate with --fps"))
    } else {
        extract_file(&args, &options)
    }
}

fn extract_file(args: &Args, options: &ExtractOptions) -> Result<(), Failure> {
    let output = args.output.as_deref().unwrap_or(Path::new(STDOUT));
    check_output(output, &args.inputs())?;
    let sequence = read_motion_file(&args.input, args.asf.as_deref(), options)?;
    write_pose3d(output, &sequence)?;
    if !args.quiet {
        eprintln!("{}: {} frames at {} fps", args.input.display(), sequence.frames.len(), sequence.fps);
    }
    Ok(())
}

/// A folder or a zip archive, mirrored into the output folder.
fn extract_folder(args: &Args, options: &ExtractOptions) -> Result<(), Failure> {
    if args.asf.is_some() {
        return Err(Failure::input(
            "--asf is for a single AMC file: in a folder or zip, each AMC is paired with the ASF beside it",
        ));
    }
    let out_dir = args.output.as_deref().ok_or_else(|| {
        Failure::input(format!(
            "{} holds many files: give --output <folder> for their pose3d files",
            args.input.display()
        ))
    })?;
    check_output_folder(out_dir, &[], &args.inputs())?;
    let frame_rates = args.frame_rates.as_deref().map(FrameRates::read).transpose()?;
    let bar = crate::spinner(args.quiet, "{spinner} {pos} files read  {elapsed}  {msg}");
    let report = extract_tree(&args.input, options, &frame_rates.unwrap_or_default(), &|relative| {
        bar.inc(1);
        bar.set_message(crate::for_terminal(relative).into_owned());
    });
    bar.finish_and_clear();

    let relatives: Vec<&str> = report.extracted.iter().map(|f| f.relative.as_str()).collect();
    // Zip member names were checked not to climb out (no `..`, not absolute).
    let targets = targets(out_dir, &relatives);
    let inputs = args.inputs();
    for target in &targets {
        refuse_overwriting(target, &inputs)?;
    }
    for (file, target) in report.extracted.iter().zip(&targets) {
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent).map_err(|e| output_failure(parent, e))?;
        }
        write_pose3d(target, &file.sequence)?;
    }
    if !args.quiet {
        eprintln!("{}", crate::for_terminal(&summary(&args.input, out_dir, &report)));
    }
    match (report.extracted.len(), report.skipped.len()) {
        (_, 0) if !report.extracted.is_empty() => Ok(()),
        (0, 0) => Err(Failure::input(format!("no .bvh or .amc files under {}", args.input.display()))),
        (read, skipped) => Err(Failure::input(format!(
            "{skipped} of {} motion files under {} could not be read{}:\n  {}",
            read + skipped,
            args.input.display(),
            if read > 0 { format!(" (the other {read} are written to {})", out_dir.display()) } else { String::new() },
            report.skipped.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n  ")
        ))),
    }
}

fn summary(input: &Path, out_dir: &Path, report: &TreeReport) -> String {
    let frames: usize = report.extracted.iter().map(|f| f.sequence.frames.len()).sum();
    let mut text = format!(
        "extracted {} files ({frames} frames) from {} into {}",
        report.extracted.len(),
        input.display(),
        out_dir.display()
    );
    let overridden = report.extracted.iter().filter(|f| f.fps_overridden).count();
    if overridden > 0 {
        text.push_str(&format!("; {overridden} files had their frame rate overridden"));
    }
    if !report.skipped.is_empty() {
        text.push_str(&format!(", skipped {} (listed below)", report.skipped.len()));
    }
    if let Some(note) = crate::walked_once_note(&report.walked_once) {
        text.push_str(&format!("\n{note}"));
    }
    text
}

fn write_pose3d(path: &Path, sequence: &Sequence) -> Result<(), Failure> {
    write_atomic(path, |w| Document::from_sequence(sequence).write_json(w)).map_err(|e| output_failure(path, e))
}

#[cfg(test)]
mod tests {
    use super::targets;
    use std::path::{Path, PathBuf};

    #[test]
    fn files_differing_only_in_extension_get_outputs_of_their_own() {
        let out = Path::new("out");
        let got = targets(out, &["a/walk_01.bvh", "a/walk_01.amc", "a/run.bvh", "b/walk_01.bvh"]);
        let want =
            ["a/walk_01.bvh.pose3d.json", "a/walk_01.amc.pose3d.json", "a/run.pose3d.json", "b/walk_01.pose3d.json"];
        assert_eq!(got, want.map(|w| out.join(w)).to_vec() as Vec<PathBuf>);
    }
}
