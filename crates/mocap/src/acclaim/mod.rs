//! ASF/AMC (Acclaim) skeleton and motion reader with forward kinematics.
//!
//! Written to the Acclaim spec: the ASF gives the skeleton (units, root, bones with
//! direction, length, `axis` and dofs, hierarchy), the AMC gives per-frame dof
//! values, and [`Skeleton::forward_kinematics`] turns them into world positions of
//! every bone's far end. For bone b with axis rotation C and motion rotation M (its
//! dof rotations, first listed applied first), `Q_b = Q_parent · C · M · C⁻¹` and
//! `end_b = end_parent + Q_b · (direction · length)`; the root is a bone whose axis
//! is its `orientation` and whose end is `position` plus its translation channels.
//! Positions keep the file's units and axes; the rotations are proper, so the
//! world stays right-handed (no reflection).

mod amc;
mod asf;
mod kinematics;
mod lines;

use std::path::Path;

pub use amc::{parse_amc, Motion, MAX_POSITIONS};
pub use asf::{parse_asf, AngleUnit, Axis, AxisOrder, Bone, Dof, Root, Skeleton};

use crate::{Anchor, MocapError, NamedTracks};

/// Frame rate when no file states one: CMU captures at 120 fps, and the one
/// non-CMU sample (endorphin) fits it too (a stride takes 1.1 s at 120 fps).
pub const AMC_DEFAULT_FPS: f64 = 120.0;

/// Metres per inch: the base unit of CMU/VICON files.
pub const INCH: f64 = 0.0254;
/// Metres per centimetre: the base unit of endorphin files.
pub const CENTIMETRE: f64 = 0.01;

/// Reads an ASF skeleton and an AMC motion into tracks named `root` and after each
/// bone, holding the bone's far end (`lhumerus` = elbow) in file units and axes.
///
/// Frame rate: [`frame_rate`]. Units: [`metres_per_unit`].
pub fn read_asf_amc(
    asf_text: &str,
    asf_path: &Path,
    amc_text: &str,
    amc_path: &Path,
) -> Result<NamedTracks, MocapError> {
    let skeleton = parse_asf(asf_text, asf_path)?;
    let motion = parse_amc(amc_text, amc_path, &skeleton)?;
    let positions = skeleton.forward_kinematics(&motion);
    // Finite inputs can still overflow (a length of 1e308 plus a translation).
    let stride = skeleton.bones.len() + 1;
    if let Some(bad) = positions.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
        let frame = bad / stride;
        let message = format!("frame {}: positions overflow (values too large)", motion.first_frame + frame as u64);
        return Err(MocapError::value(message).at_line(amc_path, Some(motion.lines[frame])));
    }
    let mut names = Vec::with_capacity(skeleton.bones.len() + 1);
    names.push("root".to_owned());
    names.extend(skeleton.bones.iter().map(|b| b.name.clone()));
    Ok(NamedTracks {
        names,
        anchor: Anchor::BoneEnd,
        fps: frame_rate(&skeleton, asf_text, amc_text),
        metres_per_unit: Some(metres_per_unit(&skeleton)),
        positions,
        root_offset: None,
    })
}

/// Metres per file unit. `:units length` says how many file units make one base
/// unit, but not which base unit: CMU/VICON files count in inches (`length 0.45`:
/// metres = value / 0.45 × 0.0254), endorphin files in centimetres (`length 0.01`:
/// metres = value / 0.01 × 0.01, i.e. the file is in metres). The base unit is the
/// one, inch or centimetre, that makes the rest pose's size (the largest side of its
/// bounding box: stature, or arm span in a T-pose) closest to 1.7 m; inches win ties.
pub fn metres_per_unit(skeleton: &Skeleton) -> f64 {
    let size = rest_size(skeleton);
    let misfit = |base: f64| (size / skeleton.length_unit * base / 1.7).ln().abs();
    let base = if misfit(CENTIMETRE) < misfit(INCH) { CENTIMETRE } else { INCH };
    base / skeleton.length_unit
}

/// Largest side of the rest pose's bounding box, file units.
fn rest_size(skeleton: &Skeleton) -> f64 {
    let pose = skeleton.rest_pose();
    (0..3)
        .map(|axis| {
            let (low, high) =
                pose.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p[axis]), hi.max(p[axis])));
            high - low
        })
        .fold(0.0, f64::max)
}

/// Frames per second. AMC has no field for it, so a rate written in the ASF
/// `:documentation` or in a `#` comment of either file wins (a line naming `fps`,
/// `frame rate`, `framerate`, `frames per second` or `samples per second`, and the
/// number nearest to it, as in `# 60 fps` or `frame rate: 60`); otherwise [`AMC_DEFAULT_FPS`].
pub fn frame_rate(skeleton: &Skeleton, asf_text: &str, amc_text: &str) -> f64 {
    skeleton
        .documentation
        .iter()
        .map(String::as_str)
        .chain(lines::comments(asf_text))
        .chain(lines::comments(amc_text))
        .find_map(stated_rate)
        .unwrap_or(AMC_DEFAULT_FPS)
}

/// The frame rate a line of prose states, if any.
fn stated_rate(text: &str) -> Option<f64> {
    const KEYWORDS: [&str; 5] = ["frames per second", "samples per second", "frame rate", "framerate", "fps"];
    let lower = text.to_ascii_lowercase();
    let (start, end) = KEYWORDS.iter().find_map(|k| lower.find(k).map(|at| (at, at + k.len())))?;
    let gap = |&(from, to, _): &(usize, usize, f64)| {
        if from >= end {
            from - end
        } else {
            start.saturating_sub(to)
        }
    };
    let nearest = numbers(&lower).into_iter().filter(|n| n.0 >= end || n.1 <= start).min_by_key(gap);
    nearest.map(|(_, _, value)| value).filter(|v| v.is_finite() && *v > 0.0)
}

/// Decimal numbers in `text` with their byte ranges.
fn numbers(text: &str) -> Vec<(usize, usize, f64)> {
    let mut found = Vec::new();
    let mut rest = text;
    while let Some(at) = rest.find(|c: char| c.is_ascii_digit()) {
        let run = rest[at..].find(|c: char| !(c.is_ascii_digit() || c == '.')).map_or(rest.len(), |n| at + n);
        if let Ok(value) = rest[at..run].trim_end_matches('.').parse::<f64>() {
            let offset = text.len() - rest.len();
            found.push((offset + at, offset + run, value));
        }
        rest = &rest[run..];
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stated_rates() {
        assert_eq!(stated_rate("Frame rate: 60"), Some(60.0));
        assert_eq!(stated_rate("captured at 30 fps"), Some(30.0));
        assert_eq!(stated_rate("30fps, 2 subjects"), Some(30.0));
        assert_eq!(stated_rate("samples per second 119.88"), Some(119.88));
        assert_eq!(stated_rate("version 1.10, 343 frames"), None);
        assert_eq!(stated_rate("fps unknown"), None);
    }
}
