//! The `reconstruct export-bvh` command: a pose3d file to BVH character animation.

use crate::{check_output, output_failure, shown, Failure};
use pointlight_bvh_export::{export_bvh, ExportError, Placement, Units};
use pointlight_skeleton::{pose3d::Document, Joint};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
#[command(
    about = "Write a pose3d sequence as BVH animation (T-pose rig, y up, standing on the floor)",
    long_about = "Write a pose3d sequence as BVH animation: a T-pose rig whose bones are the sequence's median \
                  lengths, y up, root channels Xposition Yposition Zposition Zrotation Xrotation Yrotation, \
                  joints Zrotation Xrotation Yrotation. The clip is grounded by one rigid motion (the motion \
                  itself is kept): its mean trunk direction turned onto +y, its mean facing direction onto +z, \
                  its lowest ankle onto y = 0 and its first mid-hip over the origin. BVH bones have fixed \
                  lengths, so where the input's lengths vary the distance between the animation and the \
                  input is reported."
)]
pub struct Args {
    /// The pose3d JSON file (from `reconstruct` or `train-prior extract`).
    pub input: PathBuf,
    /// The BVH file to write (`-` for standard output).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Length unit of the BVH file.
    #[arg(long, value_enum, default_value = "cm")]
    pub units: UnitsArg,
    /// Keep the input's coordinates (the camera's, for `reconstruct`'s output: feet below the
    /// floor, the camera's tilt) instead of standing the body upright on y = 0 facing +z.
    #[arg(long)]
    pub no_ground: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum UnitsArg {
    Cm,
    M,
}

pub fn run(args: Args) -> Result<(), Failure> {
    check_output(&args.output, &[&args.input])?;
    let document = crate::read_pose3d(&args.input)?;
    let placement =
        placement(args.no_ground, &document).map_err(|m| Failure::input(format!("{}: {m}", args.input.display())))?;
    write_bvh_file(&document, &args.input, &args.output, args.units, placement)
}

/// The placement `--no-ground` (or `reconstruct --bvh-no-ground`) asks for
/// ([`Placement::of_pose3d`]).
pub fn placement(no_ground: bool, document: &Document) -> Result<Placement, String> {
    Placement::of_pose3d(document, no_ground)
}

/// Solves and writes the BVH of `document` (read from, or reconstructed for, `source`), and
/// reports how far the animation lands from the input. Shared by `export-bvh` and `reconstruct --bvh`.
pub fn write_bvh_file(
    document: &Document,
    source: &Path,
    output: &Path,
    units: UnitsArg,
    placement: Placement,
) -> Result<(), Failure> {
    let units = match units {
        UnitsArg::Cm => Units::Centimetres,
        UnitsArg::M => Units::Metres,
    };
    let sequence = document.to_sequence().map_err(|e| Failure::input(format!("{}: {e}", source.display())))?;
    let exported = export_bvh(&sequence, output, units, placement).map_err(|e| match e {
        ExportError::Pose(p) => {
            Failure::input(format!("{}, frame {}: {}", source.display(), document.frames[p.frame].frame, p.message))
        }
        ExportError::Empty => Failure::input(format!("{}: {e}", source.display())),
        ExportError::Write { path, source } => output_failure(&path, source),
    })?;
    let residual = exported.residual;
    let worst_joint = Joint::ALL[(0..Joint::ALL.len())
        .max_by(|&a, &b| residual.per_joint_max[a].total_cmp(&residual.per_joint_max[b]))
        .unwrap_or(0)];
    eprintln!(
        "wrote {}: {} frames; forward kinematics vs input: max {:.3} mm ({}, frame {}), rms {:.3} mm",
        shown(output),
        document.frames.len(),
        residual.max * 1e3,
        worst_joint.name(),
        document.frames[residual.worst_frame].frame,
        residual.rms * 1e3
    );
    match (exported.grounding, placement) {
        (Some(grounding), Placement::OnFloor(_)) => eprintln!(
            "grounded: on the floor reconstruct found under the feet (now y = 0; the mean trunk leans {:.1}° from \
             its up), facing +z (--no-ground keeps the input's coordinates)",
            grounding.lean_degrees
        ),
        (Some(grounding), _) => eprintln!(
            "grounded: stood upright (the mean trunk leaned {:.1}°), facing +z, lowest ankle on y = 0 \
             (--no-ground keeps the input's coordinates)",
            grounding.lean_degrees
        ),
        (None, _) => {}
    }
    if residual.max > 1e-3 {
        eprintln!(
            "note: the input's bone lengths vary from frame to frame; BVH bones cannot, hence the residual above"
        );
    }
    eprintln!("{}", blender_hint(units, sequence.fps, document.frames.len()));
    Ok(())
}

/// How to import the file in Blender so that the figure is its size and plays at its speed: the
/// importer's defaults (scale 1, the scene's 24 fps) make a centimetre file a giant and a 30 fps
/// clip slow, and "Update Scene Duration" only ever lengthens the scene's 250 frames.
fn blender_hint(units: Units, fps: f64, frames: usize) -> String {
    let scale = match units {
        Units::Centimetres => "Scale 0.01 (the file is in centimetres)",
        Units::Metres => "Scale 1 (the file is in metres)",
    };
    format!(
        "next: in Blender, File > Import > Motion Capture (.bvh) with {scale} and \"Update Scene FPS\" ticked \
         ({fps} fps), then set the scene's End frame to {frames}"
    )
}
