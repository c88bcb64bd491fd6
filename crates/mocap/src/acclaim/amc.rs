//! AMC (Acclaim Motion Capture) parser: per-frame dof values for an ASF skeleton.

use std::collections::HashMap;
use std::path::Path;

use super::asf::{AngleUnit, Skeleton};
use super::lines::{finite, last_line, significant_lines};
use crate::MocapError;

/// Upper bound on positions (frames × (bones + 1)) one file may produce: a frame
/// line of a few bytes costs a whole pose, so a forged file must not be able to
/// demand gigabytes. Real CMU trials stay below a million.
pub const MAX_POSITIONS: usize = 50_000_000;

/// The motion of an AMC file, laid out for [`Skeleton`]'s channels.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    /// Values per frame: [`Skeleton::channel_count`].
    pub channels: usize,
    /// Frames read.
    pub frames: usize,
    /// Frame number of the first frame as written (CMU files start at 1).
    pub first_frame: u64,
    /// Line of each frame's number, to point at a frame in later errors.
    pub lines: Vec<usize>,
    /// `values[frame * channels + channel]`, frame-major; rotations in radians,
    /// translations in file units. A bone without a line in a frame has zero motion.
    pub values: Vec<f64>,
}

impl Motion {
    /// The channel values of frame `index` (0-based).
    pub fn frame(&self, index: usize) -> &[f64] {
        &self.values[index * self.channels..(index + 1) * self.channels]
    }
}

/// Parses an AMC file against its skeleton. Frame numbers must count up by one.
///
/// `:DEGREES` or `:RADIANS` sets the angle unit (default: the ASF's). Under
/// `:FULLY-SPECIFIED` every frame must list every bone that has dofs, which also
/// catches a file cut off at a line boundary; otherwise a missing bone has zero motion.
pub fn parse_amc(text: &str, path: &Path, skeleton: &Skeleton) -> Result<Motion, MocapError> {
    let error = |line: usize, message: String| MocapError::syntax(message).at_line(path, Some(line));
    let channels = skeleton.channel_count();
    // Index 0 is the root, then 1 + bone index; each with (first channel, dof count).
    let mut slots = vec![(0, skeleton.root.order.len())];
    slots.extend(skeleton.channel_offsets().into_iter().zip(skeleton.bones.iter().map(|b| b.dofs.len())));
    let mut index: HashMap<&str, usize> =
        skeleton.bones.iter().enumerate().map(|(i, b)| (b.name.as_str(), 1 + i)).collect();
    index.insert("root", 0);
    let names = |slot: usize| if slot == 0 { "root" } else { skeleton.bones[slot - 1].name.as_str() };
    let stride = skeleton.bones.len() + 1;

    let mut angle = skeleton.angle_unit;
    let mut fully_specified = false;
    let mut first_frame = None;
    let mut frame: Option<(u64, usize)> = None; // (frame number, line of the number)
    let mut present = vec![false; stride];
    let mut frames = 0usize;
    let mut values: Vec<f64> = Vec::new();
    let mut lines = Vec::new();

    // Under :FULLY-SPECIFIED, no bone with dofs may be missing from the frame just finished.
    let check_complete = |present: &[bool], frame: Option<(u64, usize)>, fully_specified: bool| {
        let (Some((number, line)), true) = (frame, fully_specified) else { return Ok(()) };
        match (0..stride).find(|&slot| !present[slot] && slots[slot].1 > 0) {
            Some(slot) => Err(error(
                line,
                format!("frame {number} has no line for '{}' (file is :FULLY-SPECIFIED; truncated?)", names(slot)),
            )),
            None => Ok(()),
        }
    };

    for line in significant_lines(text) {
        let mut tokens = line.text.split_whitespace();
        let head = tokens.next().unwrap_or_default();
        if let Some(keyword) = head.strip_prefix(':') {
            if frame.is_some() {
                return Err(error(line.number, format!("'{head}' after the first frame")));
            }
            match keyword.to_ascii_uppercase().as_str() {
                "FULLY-SPECIFIED" => fully_specified = true,
                "DEGREES" => angle = AngleUnit::Degrees,
                "RADIANS" => angle = AngleUnit::Radians,
                _ => {}
            }
            continue;
        }
        let slot = index.get(head).copied();
        let lone = line.text.len() == head.len();
        if let (None, true, Ok(number)) = (slot, lone, head.parse::<u64>()) {
            check_complete(&present, frame, fully_specified)?;
            if let Some((previous, _)) = frame {
                if previous.checked_add(1) != Some(number) {
                    let message = format!("frame {number} follows frame {previous}: frames must count up by one");
                    return Err(MocapError::value(message).at_line(path, Some(line.number)));
                }
            }
            if (frames + 1).saturating_mul(stride) > MAX_POSITIONS {
                let message = format!("more than {MAX_POSITIONS} positions: motion too large");
                return Err(MocapError::value(message).at_line(path, Some(line.number)));
            }
            first_frame.get_or_insert(number);
            frame = Some((number, line.number));
            present.fill(false);
            frames += 1;
            lines.push(line.number);
            values.resize(frames * channels, 0.0);
            continue;
        }
        let slot = slot.ok_or_else(|| error(line.number, format!("unknown bone '{head}' (not in the ASF)")))?;
        let Some((number, _)) = frame else {
            return Err(error(line.number, format!("line for '{head}' before the first frame number")));
        };
        if std::mem::replace(&mut present[slot], true) {
            return Err(error(line.number, format!("'{head}' appears twice in frame {number}")));
        }
        let (first, count) = slots[slot];
        let dofs = if slot == 0 { &skeleton.root.order } else { &skeleton.bones[slot - 1].dofs };
        let given = tokens.clone().count();
        if given != count {
            return Err(error(line.number, format!("'{head}' has {count} dofs but the line gives {given} values")));
        }
        let start = (frames - 1) * channels + first;
        for ((token, dof), value) in tokens.zip(dofs).zip(&mut values[start..start + count]) {
            let read = finite(token, &format!("frame {number}, '{head}'"), path, line.number)?;
            *value = if dof.is_rotation() { angle.to_radians(read) } else { read };
        }
    }
    check_complete(&present, frame, fully_specified)?;
    let first_frame = first_frame.ok_or_else(|| error(last_line(text), "no frames (reached end of file)".into()))?;
    Ok(Motion { channels, frames, first_frame, lines, values })
}
