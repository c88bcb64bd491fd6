//! BVH export of 12-joint pose sequences, for character animation tools (Blender, MotionBuilder, ...).
//!
//! [`solve`] turns each frame into joint rotations on a fixed T-pose rig (see [`rig`]) whose
//! offsets are the sequence's median bone lengths; [`write_bvh`] prints the file. BVH offsets
//! are fixed, so forward kinematics reproduces the tracked joints exactly only when the bone
//! lengths are constant (as in `reconstruct`'s output); otherwise the [`Residual`] says how
//! far it lands. [`Grounding`] stands a clip on the floor first (one rigid motion for the whole
//! clip). [`export_bvh`] does all of it in one call.
#![warn(missing_docs)]

pub mod ground;
pub mod rig;
pub mod rotation;
mod solve;
mod write;

pub use ground::Grounding;
pub use rig::{RestPose, RigJoint, RIG, RIG_JOINT_COUNT};
pub use solve::{solve, solve_with_rest, Animation, Residual, SolveError};
pub use write::{write_bvh, Units};

use pointlight_fileio::write_atomic;
use pointlight_skeleton::pose3d::Floor;
use pointlight_skeleton::Sequence;
use std::path::{Path, PathBuf};

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The sequence has no frames.
    #[error("nothing to export: the sequence has no frames")]
    Empty,
    /// A frame's pose has no orientation to solve.
    #[error(transparent)]
    Pose(#[from] SolveError),
    /// The BVH file could not be written.
    #[error("{}: {source}", path.display())]
    Write {
        /// The output file.
        path: PathBuf,
        /// The failure.
        source: std::io::Error,
    },
}

/// Where the exported clip stands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Placement {
    /// On the floor, upright, facing +z ([`Grounding`]): what animators expect.
    Grounded,
    /// On a floor already found, upright on it, facing +z.
    OnFloor(Floor),
    /// In the input's own coordinates (for `reconstruct`'s output, the camera's).
    AsGiven,
}

impl Placement {
    /// Where `document` stands: as given with `as_given`, else on the floor `reconstruct` found
    /// (its `floor`), else stood on its lowest ankle. A `floor` that is not `{"up": [x, y, z]
    /// (unit), "height": h}` with finite numbers is an error naming the field.
    pub fn of_pose3d(document: &pointlight_skeleton::pose3d::Document, as_given: bool) -> Result<Placement, String> {
        if as_given {
            return Ok(Placement::AsGiven);
        }
        Ok(match document.floor()? {
            Some(floor) => Placement::OnFloor(floor),
            None => Placement::Grounded,
        })
    }
}

/// What an export did: how far forward kinematics lands from the (placed) tracked joints, and
/// the grounding applied, if any.
#[derive(Clone, Debug, PartialEq)]
pub struct Exported {
    /// How far forward kinematics lands from the tracked joints.
    pub residual: Residual,
    /// The rigid motion that grounded the clip; `None` when placed as given.
    pub grounding: Option<Grounding>,
}

/// Places `sequence`, solves it and writes it to `path` (atomically) as BVH in `units`. This is
/// the one call behind `reconstruct --bvh` and `reconstruct export-bvh`.
pub fn export_bvh(
    sequence: &Sequence,
    path: &Path,
    units: Units,
    placement: Placement,
) -> Result<Exported, ExportError> {
    if sequence.frames.is_empty() {
        return Err(ExportError::Empty);
    }
    let grounding = match placement {
        Placement::Grounded => Some(Grounding::of(sequence)),
        Placement::OnFloor(floor) => Some(Grounding::on_floor(sequence, &floor)),
        Placement::AsGiven => None,
    };
    let placed = grounding.map(|g| g.grounded(sequence));
    let sequence = placed.as_ref().unwrap_or(sequence);
    let animation = solve(sequence)?;
    write_atomic(path, |out| write_bvh(&animation, units, out))
        .map_err(|source| ExportError::Write { path: path.to_owned(), source })?;
    Ok(Exported { residual: animation.residual(sequence), grounding })
}
