//! The `reconstruct analyze` command: a pose3d file to a sports-analysis report folder.

use crate::{check_output_folder, output_failure, Failure};
use pointlight_analysis::{
    analyze, write_report, AnalysisError, Options, SavGol, SavGolError, BODY_MASS, REPORT_FILES,
};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
#[command(
    about = "Kinematics, coordination and (with --mass) energy of a pose3d sequence, as JSON, tables and an HTML report"
)]
pub struct Args {
    /// The pose3d JSON file (from `reconstruct` or `train-prior extract`).
    pub input: PathBuf,
    /// The report folder: created, or replacing an earlier report there (a folder holding other
    /// files is refused).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Body mass in kilograms (1 to 1000): adds segment energies and limb work.
    #[arg(long, value_parser = |s: &str| BODY_MASS.parse(s))]
    pub mass: Option<f64>,
    /// Savitzky-Golay window length in frames (odd, 3 to 1001).
    #[arg(long, default_value_t = 11)]
    pub window: usize,
    /// Savitzky-Golay polynomial order (at least 2, below the window).
    #[arg(long, default_value_t = 3)]
    pub order: usize,
}

pub fn run(args: Args) -> Result<(), Failure> {
    check_output_folder(&args.output, &REPORT_FILES, &[&args.input])?;
    let document = crate::read_pose3d(&args.input)?;
    let filter = SavGol::new(args.window, args.order).map_err(|e| Failure::input(format!("--window, --order: {e}")))?;
    let analysis = analyze(&document, Options { filter, body_mass_kg: args.mass }).map_err(|e| match e {
        AnalysisError::Mass(_) => Failure::input(format!("--mass: {e}")),
        AnalysisError::Filter(SavGolError::TooShort { frames, .. }) => {
            Failure::input(format!("{}: {e}; {}", args.input.display(), shorter_window(frames, args.order)))
        }
        AnalysisError::Filter(_)
        | AnalysisError::Spacing(_)
        | AnalysisError::Floor(_)
        | AnalysisError::Contacts(..)
        | AnalysisError::Degenerate { .. }
        | AnalysisError::AlongTrunk { .. } => Failure::input(format!("{}: {e}", args.input.display())),
    })?;
    let source = args.input.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let written = write_report(&analysis, &args.output, &source).map_err(|e| output_failure(&e.path, e.source))?;
    for path in written {
        eprintln!("wrote {}", path.display());
    }
    let page = args.output.join(pointlight_analysis::report::HTML_FILE);
    eprintln!("next: open {} in a browser", page.display());
    Ok(())
}

/// What to try when a clip of `frames` is shorter than the window: the widest odd window it
/// holds, with an order below it.
fn shorter_window(frames: usize, order: usize) -> String {
    let window = if frames % 2 == 1 { frames } else { frames.saturating_sub(1) };
    if window < 3 {
        return "a clip needs at least 3 frames".to_string();
    }
    let order_flag = if order >= window { format!(" --order {}", window - 1) } else { String::new() };
    format!("try --window {window}{order_flag} (odd, at most the clip's frames)")
}
