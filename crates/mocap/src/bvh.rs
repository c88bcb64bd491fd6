//! BVH reader: a validating scan of the text, bvh_anim for the numbers, then forward kinematics.
//!
//! bvh_anim panics on some malformed hierarchies, misreads others silently (a leaf joint
//! without `End Site`, a `{` on the joint's line), reports 0-based lines, and does not tie a
//! frame to its line. So the file is first scanned here: the hierarchy grammar, the MOTION
//! header and the number of values on every frame line are checked with 1-based line numbers.
//! Only then does bvh_anim parse the values (behind `catch_unwind`), and its joint tree is
//! compared with the scanned one before it is trusted.

use crate::{Anchor, MocapError, NamedTracks};
use bvh_anim::{Bvh, ChannelType};
use pointlight_maths::mat3::{apply, axis_rotation, mul, Mat3, IDENTITY};
use pointlight_skeleton::ranges::FPS;
use std::cell::Cell;
use std::panic::{self, AssertUnwindSafe};
use std::path::Path;
use std::sync::Once;

/// Reads a BVH file's text into the world position of every joint, then of every End Site (named
/// [`end_site_name`] of its joint, so that a joint map can name a wrist that a rig has only as
/// the end of its forearm), per frame, in file units and axes.
pub fn read_bvh(text: &str, path: &Path) -> Result<NamedTracks, MocapError> {
    let err = |line: Option<usize>, message: String| MocapError::syntax(message).at_line(path, line);
    let layout = scan(text).map_err(|(line, mut message)| {
        // A file cut mid-line shows up as a malformed last line: say so.
        if line == text.lines().count() && !text.ends_with('\n') && !message.contains("truncated") {
            message.push_str(" (the file ends on this line: truncated?)");
        }
        err(Some(line), message)
    })?;
    let bvh = parse_quietly(text).map_err(|(line, message)| err(line, message))?;
    let rig = Rig::from_bvh(&bvh, &layout).map_err(|(line, message)| err(Some(line), message))?;

    let frames = layout.frame_lines.len();
    let tracks = rig.joints.len() + rig.end_sites.len();
    let mut positions = Vec::with_capacity(frames * tracks);
    let mut rotations = vec![IDENTITY; rig.joints.len()];
    for (frame, values) in bvh.frames().enumerate() {
        let values = values.as_slice();
        if let Some(channel) = values.iter().position(|v| !v.is_finite()) {
            let message = format!(
                "frame {frame}: value {} (a channel of joint {}) is not a finite number within ±3.4e38 (32-bit)",
                channel + 1,
                layout.joints[rig.joint_of_channel(channel)].name
            );
            return Err(MocapError::value(message).at_line(path, Some(layout.frame_lines[frame])));
        }
        rig.pose(values, &mut rotations, &mut positions);
    }
    let end_site_names: Vec<String> =
        rig.end_sites.iter().map(|site| end_site_name(&layout.joints[site.joint].name)).collect();
    let mut names: Vec<String> = layout.joints.into_iter().map(|j| j.name).collect();
    names.extend(end_site_names);
    let root_offset = rig.joints.first().filter(|root| root.translates()).map(|root| root.offset);
    Ok(NamedTracks {
        names,
        anchor: Anchor::BoneStart,
        fps: 1.0 / layout.frame_time,
        metres_per_unit: None,
        positions,
        root_offset: root_offset.filter(|offset| offset.iter().any(|&v| v != 0.0)),
    })
}

/// The track name of the End Site of `joint`: `forearm.L/End Site`.
pub fn end_site_name(joint: &str) -> String {
    format!("{joint}/End Site")
}

/// A channel: which value of the frame, and what it does.
#[derive(Clone, Copy, Debug)]
enum Dof {
    Translate { axis: usize, value: usize },
    Rotate { axis: usize, value: usize },
}

struct RigJoint {
    parent: Option<usize>,
    offset: [f64; 3],
    dofs: Vec<Dof>,
}

impl RigJoint {
    fn translates(&self) -> bool {
        self.dofs.iter().any(|d| matches!(d, Dof::Translate { .. }))
    }
}

/// A joint's End Site: a fixed offset in the joint's frame.
struct EndSite {
    joint: usize,
    offset: [f64; 3],
}

/// The skeleton as forward kinematics needs it; joints in file order, so parents come first.
struct Rig {
    joints: Vec<RigJoint>,
    end_sites: Vec<EndSite>,
}

impl Rig {
    /// Takes offsets and channels from bvh_anim, after checking that its joint tree is the scanned one.
    fn from_bvh(bvh: &Bvh, layout: &Layout) -> Result<Rig, (usize, String)> {
        let parsed: Vec<_> = bvh.joints().collect();
        if parsed.len() != layout.joints.len() {
            return Err((
                layout.joints.first().map_or(1, |j| j.line),
                format!(
                    "bvh_anim reads {} joints in this hierarchy, the file declares {}",
                    parsed.len(),
                    layout.joints.len()
                ),
            ));
        }
        let mut joints = Vec::with_capacity(parsed.len());
        let mut end_sites = Vec::new();
        for (i, (joint, scanned)) in parsed.iter().zip(&layout.joints).enumerate() {
            let data = joint.data();
            if data.parent_index() != scanned.parent || data.channels().len() != scanned.channels {
                return Err((scanned.line, format!("bvh_anim misreads the hierarchy at joint {}", scanned.name)));
            }
            let offset = data.offset();
            let offset = [f64::from(offset.x), f64::from(offset.y), f64::from(offset.z)];
            if !offset.iter().all(|v| v.is_finite()) {
                return Err((scanned.offset_line, format!("OFFSET of joint {} is not finite", scanned.name)));
            }
            let dofs: Vec<Dof> = data
                .channels()
                .iter()
                .map(|c| {
                    let value = c.motion_index();
                    match c.channel_type() {
                        ChannelType::PositionX => Dof::Translate { axis: 0, value },
                        ChannelType::PositionY => Dof::Translate { axis: 1, value },
                        ChannelType::PositionZ => Dof::Translate { axis: 2, value },
                        ChannelType::RotationX => Dof::Rotate { axis: 0, value },
                        ChannelType::RotationY => Dof::Rotate { axis: 1, value },
                        ChannelType::RotationZ => Dof::Rotate { axis: 2, value },
                    }
                })
                .collect();
            debug_assert!(scanned.parent.is_none_or(|p| p < i));
            if let Some(site) = data.end_site() {
                let offset = [f64::from(site.x), f64::from(site.y), f64::from(site.z)];
                if !offset.iter().all(|v| v.is_finite()) {
                    return Err((scanned.line, format!("End Site OFFSET of joint {} is not finite", scanned.name)));
                }
                end_sites.push(EndSite { joint: i, offset });
            }
            joints.push(RigJoint {
                parent: scanned.parent,
                offset: translation_base(scanned.parent.is_none(), offset, &dofs),
                dofs,
            });
        }
        Ok(Rig { joints, end_sites })
    }

    fn joint_of_channel(&self, channel: usize) -> usize {
        self.joints
            .iter()
            .position(|j| {
                j.dofs
                    .iter()
                    .any(|d| matches!(*d, Dof::Translate { value, .. } | Dof::Rotate { value, .. } if value == channel))
            })
            .unwrap_or(0)
    }

    /// Appends the world position of every joint, then of every End Site, for one frame.
    ///
    /// Local translation = base + position channels (see [`translation_base`]); local rotation = the channel rotations
    /// multiplied in file order (intrinsic); world = parent world ∘ local.
    fn pose(&self, values: &[f32], rotations: &mut [Mat3], positions: &mut Vec<[f64; 3]>) {
        let base = positions.len();
        for (i, joint) in self.joints.iter().enumerate() {
            let mut translation = joint.offset;
            let mut rotation = IDENTITY;
            for dof in &joint.dofs {
                match *dof {
                    Dof::Translate { axis, value } => translation[axis] += f64::from(values[value]),
                    Dof::Rotate { axis, value } => {
                        rotation = mul(&rotation, &axis_rotation(axis, f64::from(values[value]).to_radians()))
                    }
                }
            }
            let (world_rotation, world_position) = match joint.parent {
                None => (rotation, translation),
                Some(p) => {
                    let parent_rotation = &rotations[p];
                    let origin = positions[base + p];
                    let moved = apply(parent_rotation, translation);
                    (
                        mul(parent_rotation, &rotation),
                        [origin[0] + moved[0], origin[1] + moved[1], origin[2] + moved[2]],
                    )
                }
            };
            rotations[i] = world_rotation;
            positions.push(world_position);
        }
        for site in &self.end_sites {
            let origin = positions[base + site.joint];
            let moved = apply(&rotations[site.joint], site.offset);
            positions.push([origin[0] + moved[0], origin[1] + moved[1], origin[2] + moved[2]]);
        }
    }
}

/// What a joint's position channels are added to. A root's channels move it from its OFFSET
/// (the Character Creator rig puts the hip height there and animates around it); a child's
/// channels are its whole local translation along their axes and replace the OFFSET there, as
/// Maya, MotionBuilder and Blender's importer read files whose every joint has 6 channels.
fn translation_base(is_root: bool, offset: [f64; 3], dofs: &[Dof]) -> [f64; 3] {
    let mut base = offset;
    if !is_root {
        for dof in dofs {
            if let Dof::Translate { axis, .. } = *dof {
                base[axis] = 0.0;
            }
        }
    }
    base
}

/// Runs bvh_anim with its panics caught and their messages kept off stderr.
fn parse_quietly(text: &str) -> Result<Bvh, (Option<usize>, String)> {
    thread_local! {
        static QUIET: Cell<bool> = const { Cell::new(false) };
    }
    static HOOK: Once = Once::new();
    // One process-wide hook that defers to the previous one except on a thread inside bvh_anim:
    // swapping hooks per call would race between the reader threads of `extract_tree`.
    HOOK.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if !QUIET.with(Cell::get) {
                previous(info)
            }
        }));
    });
    QUIET.with(|q| q.set(true));
    let result = panic::catch_unwind(AssertUnwindSafe(|| bvh_anim::from_bytes(text.as_bytes())));
    QUIET.with(|q| q.set(false));
    match result {
        Ok(Ok(bvh)) => Ok(bvh),
        // bvh_anim numbers lines from 0, and says its number in the message too.
        Ok(Err(e)) => {
            let said = match e.line() {
                Some(l) => e.to_string().replacen(&format!(": {l}: "), ": ", 1),
                None => e.to_string(),
            };
            Err((e.line().map(|l| l + 1), format!("malformed BVH: {said}")))
        }
        Err(_) => Err((None, "malformed BVH hierarchy (the BVH parser gave up)".to_string())),
    }
}

/// A joint as declared in the file.
struct ScannedJoint {
    name: String,
    parent: Option<usize>,
    /// Line of its ROOT/JOINT keyword.
    line: usize,
    offset_line: usize,
    channels: usize,
    /// Whether it holds a JOINT or an End Site: bvh_anim misreads a leaf with neither.
    ends: bool,
}

/// What the validating scan learns: the joint tree, the frame time and the line of every frame.
struct Layout {
    joints: Vec<ScannedJoint>,
    frame_time: f64,
    frame_lines: Vec<usize>,
}

type ScanError = (usize, String);

/// What an open `{` belongs to.
#[derive(Clone, Copy, PartialEq)]
enum Block {
    Joint(usize),
    EndSite,
}

/// Checks the whole file's structure, naming the 1-based line of the first fault.
fn scan(text: &str) -> Result<Layout, ScanError> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim())).filter(|(_, l)| !l.is_empty());
    let last_line = text.lines().count().max(1);
    let truncated = |what: &str| (last_line, format!("file ends {what} (truncated?)"));

    match lines.next() {
        Some((_, "HIERARCHY")) => {}
        Some((n, other)) => return Err((n, format!("expected HIERARCHY, found {:?}", clip(other)))),
        None => return Err((1, "empty file: expected HIERARCHY".into())),
    }
    let (joints, channels) = scan_hierarchy(&mut lines, &truncated)?;
    let (frame_count, frame_time) = scan_motion_header(&mut lines, channels, &truncated)?;
    let frame_lines = scan_frames(lines, text.len(), frame_count, channels, &truncated)?;
    Ok(Layout { joints, frame_time, frame_lines })
}

/// A file's non-blank lines, trimmed, with their 1-based numbers.
type Lines<'a> = dyn Iterator<Item = (usize, &'a str)> + 'a;

/// The most joints a hierarchy may declare. The richest rigs (fingers, face) have a few hundred;
/// bvh_anim's lookup of each joint's parent is linear in the joints before it, so a forged file of
/// 200,000 joints took over a minute.
pub const MAX_JOINTS: usize = 2048;

/// The joint tree up to the `}` that closes the root, and the number of channels it declares.
fn scan_hierarchy(
    lines: &mut Lines<'_>,
    truncated: &dyn Fn(&str) -> ScanError,
) -> Result<(Vec<ScannedJoint>, usize), ScanError> {
    let mut joints: Vec<ScannedJoint> = Vec::new();
    let mut channels = 0usize;
    let mut stack: Vec<Block> = Vec::new();
    let mut pending: Option<Block> = None;
    loop {
        let Some((n, line)) = lines.next() else {
            return Err(truncated("inside the HIERARCHY section"));
        };
        let mut tokens = line.split_ascii_whitespace();
        let keyword = tokens.next().unwrap_or_default();
        if pending.is_some() && keyword != "{" {
            return Err((n, format!("expected '{{' on the line after the joint name, found {:?}", clip(line))));
        }
        match keyword {
            "ROOT" | "JOINT" => {
                if keyword == "ROOT" && !joints.is_empty() {
                    return Err((n, "a second ROOT: only one skeleton per file is supported".into()));
                }
                if joints.len() == MAX_JOINTS {
                    return Err((n, format!("more than {MAX_JOINTS} joints: no skeleton has so many")));
                }
                let parent = match stack.last() {
                    None if keyword == "ROOT" => None,
                    Some(Block::Joint(p)) if keyword == "JOINT" => Some(*p),
                    Some(Block::EndSite) => return Err((n, "JOINT inside an End Site".into())),
                    _ => return Err((n, format!("{keyword} outside the ROOT joint"))),
                };
                let name = tokens.next().ok_or((n, format!("{keyword} without a name")))?;
                if tokens.next().is_some() {
                    return Err((n, format!("unexpected text after joint name {name:?} (put '{{' on its own line)")));
                }
                // A joint map names joints; two of one name could not be told apart.
                if let Some(twin) = joints.iter().find(|j| j.name == name) {
                    return Err((n, format!("joint {name} is declared twice (first on line {})", twin.line)));
                }
                if let Some(p) = parent {
                    joints[p].ends = true;
                }
                joints.push(ScannedJoint {
                    name: name.to_string(),
                    parent,
                    line: n,
                    offset_line: 0,
                    channels: 0,
                    ends: false,
                });
                pending = Some(Block::Joint(joints.len() - 1));
            }
            "End" => {
                if tokens.next() != Some("Site") || tokens.next().is_some() {
                    return Err((n, format!("expected \"End Site\", found {:?}", clip(line))));
                }
                let Some(Block::Joint(j)) = stack.last() else {
                    return Err((n, "End Site outside a joint".into()));
                };
                joints[*j].ends = true;
                pending = Some(Block::EndSite);
            }
            "{" => match pending.take() {
                Some(block) => stack.push(block),
                None => return Err((n, "'{' without a ROOT, JOINT or End Site before it".into())),
            },
            "}" => {
                match stack.pop() {
                    Some(Block::Joint(j)) if joints[j].offset_line == 0 => {
                        return Err((joints[j].line, format!("joint {} has no OFFSET", joints[j].name)))
                    }
                    Some(Block::Joint(j)) if !joints[j].ends => {
                        return Err((
                            joints[j].line,
                            format!(
                                "joint {} holds neither a JOINT nor an End Site, and bvh_anim (which reads \
                                 the numbers) misreads such a leaf: give it an End Site with an OFFSET",
                                joints[j].name
                            ),
                        ))
                    }
                    Some(_) => {}
                    None => return Err((n, "'}' without a matching '{'".into())),
                }
                if stack.is_empty() {
                    break;
                }
            }
            "OFFSET" => {
                let values: Vec<&str> = tokens.collect();
                if values.len() != 3 || values.iter().any(|v| !v.parse::<f64>().is_ok_and(f64::is_finite)) {
                    return Err((n, format!("OFFSET needs 3 finite numbers, found {:?}", clip(line))));
                }
                if let Some(Block::Joint(j)) = stack.last() {
                    if std::mem::replace(&mut joints[*j].offset_line, n) != 0 {
                        return Err((n, format!("second OFFSET for joint {}", joints[*j].name)));
                    }
                } else if stack.is_empty() {
                    return Err((n, "OFFSET outside a joint".into()));
                }
            }
            "CHANNELS" => {
                let Some(Block::Joint(j)) = stack.last() else {
                    return Err((n, "CHANNELS outside a joint".into()));
                };
                let count: usize = tokens
                    .next()
                    .and_then(|t| t.parse().ok())
                    .ok_or((n, "CHANNELS needs a channel count".to_string()))?;
                let names: Vec<&str> = tokens.collect();
                if names.len() != count {
                    return Err((n, format!("CHANNELS declares {count} channels but names {}", names.len())));
                }
                if let Some(bad) = names.iter().find(|c| !CHANNEL_NAMES.contains(c)) {
                    return Err((n, format!("unknown channel {bad:?} (expected X/Y/Z position or rotation)")));
                }
                if let Some(twice) = names.iter().enumerate().find_map(|(i, c)| names[..i].contains(c).then_some(c)) {
                    return Err((n, format!("channel {twice} is named twice: each moves the joint once")));
                }
                if joints[*j].channels != 0 {
                    return Err((n, format!("second CHANNELS line for joint {}", joints[*j].name)));
                }
                joints[*j].channels = count;
                channels += count;
            }
            "MOTION" => return Err((n, "MOTION before the hierarchy is closed (missing '}')".into())),
            other => return Err((n, format!("unexpected {:?} in the HIERARCHY section", clip(other)))),
        }
    }

    Ok((joints, channels))
}

/// The `MOTION`, `Frames:` and `Frame Time:` lines: the declared frame count and the frame time.
fn scan_motion_header(
    lines: &mut Lines<'_>,
    channels: usize,
    truncated: &dyn Fn(&str) -> ScanError,
) -> Result<(usize, f64), ScanError> {
    match lines.next() {
        Some((_, "MOTION")) => {}
        Some((n, other)) => return Err((n, format!("expected MOTION after the hierarchy, found {:?}", clip(other)))),
        None => return Err(truncated("before the MOTION section")),
    }
    let frame_count = header_value(lines.next(), "Frames:", truncated)?;
    let frame_count: usize = frame_count
        .1
        .parse()
        .map_err(|_| (frame_count.0, format!("Frames: needs a whole number, found {:?}", clip(frame_count.1))))?;
    let (time_line, frame_time) = header_value(lines.next(), "Frame Time:", truncated)?;
    let frame_time = frame_time
        .parse::<f64>()
        .ok()
        .filter(|t| FPS.contains(1.0 / t))
        .map(|t| snap_frame_time(t, frame_time))
        .ok_or_else(|| {
            let m = format!("{} to {} s ({FPS})", 1.0 / FPS.max, 1.0 / FPS.min);
            (time_line, format!("Frame Time: needs {m}, found {:?}", clip(frame_time)))
        })?;
    if channels == 0 {
        return Err((time_line, "the hierarchy has no channels, so there is no motion to read".into()));
    }

    Ok((frame_count, frame_time))
}

/// The line of every frame, each with one value per channel, as many as `Frames:` declares.
fn scan_frames<'a>(
    lines: impl Iterator<Item = (usize, &'a str)>,
    text_len: usize,
    frame_count: usize,
    channels: usize,
    truncated: &dyn Fn(&str) -> ScanError,
) -> Result<Vec<usize>, ScanError> {
    // A frame line holds at least one character and one separator per channel: the file's length
    // bounds the frames it can hold, whatever `Frames:` claims.
    let mut frame_lines = Vec::with_capacity(frame_count.min(text_len / (2 * channels)));
    for (n, line) in lines {
        let values = line.split_ascii_whitespace().count();
        if frame_lines.len() == frame_count {
            return Err((n, format!("more frame lines than the {frame_count} declared by Frames:")));
        }
        if values != channels {
            return Err((
                n,
                format!("frame {} has {values} values, expected {channels} (one per channel)", frame_lines.len()),
            ));
        }
        frame_lines.push(n);
    }
    if frame_lines.len() < frame_count {
        return Err(truncated(&format!("after {} of the {frame_count} frames declared by Frames:", frame_lines.len())));
    }
    Ok(frame_lines)
}

/// Exporters print the frame time rounded (`0.016667`); when a whole frame rate lies within that
/// rounding, the frame time is taken to be exactly its inverse, so 60 fps reads as 60, not 59.9988.
fn snap_frame_time(seconds: f64, written: &str) -> f64 {
    let decimals = written.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    let half_ulp = 0.5 * 10f64.powi(-decimals);
    let rate = (1.0 / seconds).round();
    if rate >= 1.0 && (1.0 / rate - seconds).abs() <= half_ulp * (1.0 + 1e-9) {
        1.0 / rate
    } else {
        seconds
    }
}

const CHANNEL_NAMES: [&str; 6] = ["Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"];

/// The value after a `Frames:` / `Frame Time:` label, with any whitespace between the words.
fn header_value<'a>(
    line: Option<(usize, &'a str)>,
    label: &str,
    truncated: &dyn Fn(&str) -> ScanError,
) -> Result<(usize, &'a str), ScanError> {
    let (n, line) = line.ok_or_else(|| truncated(&format!("before the {label} line")))?;
    let mut tokens = line.split_ascii_whitespace();
    let labelled = label.split(' ').all(|word| tokens.next() == Some(word));
    match (labelled, tokens.next(), tokens.next()) {
        (true, Some(value), None) => Ok((n, value)),
        _ => Err((n, format!("expected \"{label} <value>\", found {:?}", clip(line)))),
    }
}

/// Keeps messages short when a whole frame line is at fault.
fn clip(s: &str) -> String {
    match s.char_indices().nth(60) {
        Some((i, _)) => format!("{}...", &s[..i]),
        None => s.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::{parse_quietly, read_bvh, snap_frame_time, MAX_JOINTS};
    use std::path::Path;

    /// A ROOT with `n` child joints, each with an End Site, and one frame of zeros.
    fn wide(n: usize) -> String {
        let mut text = String::from("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n");
        for i in 0..n {
            text.push_str(&format!("JOINT J{i}\n{{\nOFFSET 0 1 0\nCHANNELS 0\nEnd Site\n{{\nOFFSET 0 1 0\n}}\n}}\n"));
        }
        text.push_str("}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n");
        text
    }

    #[test]
    fn a_hierarchy_of_more_joints_than_any_skeleton_is_refused_at_the_first_too_many() {
        assert!(read_bvh(&wide(MAX_JOINTS - 1), Path::new("w.bvh")).is_ok());
        let message = read_bvh(&wide(MAX_JOINTS), Path::new("w.bvh")).unwrap_err().to_string();
        // The root's 5 lines, then 9 a joint: the JOINT line of the one too many.
        let line = 5 + 9 * (MAX_JOINTS - 1) + 1;
        assert!(message.contains(&format!("w.bvh:{line}:")) && message.contains("more than 2048 joints"), "{message}");
    }

    #[test]
    fn bvh_anim_panics_become_errors() {
        // A second HIERARCHY keyword makes bvh_anim panic ("Unexpected hierarchy"); the scan
        // rejects it before, so the guard is exercised here directly.
        let (line, message) = parse_quietly("HIERARCHY\nHIERARCHY\n").unwrap_err();
        assert_eq!(line, None);
        assert!(message.contains("gave up"), "{message}");
        // The thread is no longer quiet afterwards, and a good file still parses.
        assert!(parse_quietly("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n5\n").is_ok());
    }

    #[test]
    fn rounded_frame_times_snap_to_whole_rates_only_within_their_rounding() {
        assert_eq!(1.0 / snap_frame_time(0.016667, "0.016667"), 60.0);
        assert_eq!(1.0 / snap_frame_time(0.0083333, "0.0083333"), 120.0);
        assert_eq!(1.0 / snap_frame_time(0.033333, "0.033333"), 30.0);
        // 0.0167 is 59.88 fps: 60 fps would be written 0.0167 too, so it snaps; 0.01670 claims more digits.
        assert_eq!(1.0 / snap_frame_time(0.0167, "0.0167"), 60.0);
        assert_eq!(snap_frame_time(0.0167, "0.016700"), 0.0167);
        assert_eq!(snap_frame_time(0.04, "0.04"), 1.0 / 25.0);
        assert_eq!(snap_frame_time(2.5, "2.5"), 2.5);
    }
}
