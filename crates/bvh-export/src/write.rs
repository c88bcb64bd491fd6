//! The BVH text: HIERARCHY with the rest offsets, MOTION with one line of channels per frame.

use crate::rig::{RIG, RIG_JOINT_COUNT};
use crate::solve::Animation;
use std::io::{self, Write};

/// Length unit of the written file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Units {
    /// Centimetres: what most BVH tools (and the CMU conversions) expect.
    #[default]
    Centimetres,
    /// Metres, as the tracks are.
    Metres,
}

impl Units {
    /// File units per metre.
    pub fn per_metre(self) -> f64 {
        match self {
            Units::Centimetres => 100.0,
            Units::Metres => 1.0,
        }
    }
}

/// Decimal places of lengths and angles: 1e-6 cm or m, 1e-6 degree (under a micrometre at a
/// metre's reach), far below the 1 mm goal.
const DECIMALS: usize = 6;

/// Writes `animation` as BVH: y up, root channels "Xposition Yposition Zposition Zrotation
/// Xrotation Yrotation", joint channels "Zrotation Xrotation Yrotation", angles in degrees.
pub fn write_bvh(animation: &Animation, units: Units, out: &mut dyn Write) -> io::Result<()> {
    let k = units.per_metre();
    let vector = |v: [f64; 3]| format!("{:.DECIMALS$} {:.DECIMALS$} {:.DECIMALS$}", v[0] * k, v[1] * k, v[2] * k);
    writeln!(out, "HIERARCHY")?;
    write_joint(animation, 0, 0, &vector, out)?;
    writeln!(out, "MOTION")?;
    writeln!(out, "Frames: {}", animation.frame_count())?;
    writeln!(out, "Frame Time: {:.9}", 1.0 / animation.fps)?;
    let mut line = String::new();
    for f in 0..animation.frame_count() {
        line.clear();
        line.push_str(&vector(animation.root_positions[f]));
        for angles in animation.frame_rotations(f) {
            let [z, x, y] = angles.map(f64::to_degrees);
            line.push_str(&format!(" {z:.DECIMALS$} {x:.DECIMALS$} {y:.DECIMALS$}"));
        }
        writeln!(out, "{line}")?;
    }
    Ok(())
}

fn write_joint(
    animation: &Animation,
    index: usize,
    depth: usize,
    vector: &dyn Fn([f64; 3]) -> String,
    out: &mut dyn Write,
) -> io::Result<()> {
    let indent = "\t".repeat(depth);
    let joint = &RIG[index];
    let (keyword, channels) = match joint.parent {
        None => ("ROOT", "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"),
        Some(_) => ("JOINT", "CHANNELS 3 Zrotation Xrotation Yrotation"),
    };
    writeln!(out, "{indent}{keyword} {}", joint.name)?;
    writeln!(out, "{indent}{{")?;
    writeln!(out, "{indent}\tOFFSET {}", vector(animation.rest.offsets[index]))?;
    writeln!(out, "{indent}\t{channels}")?;
    for child in (index + 1..RIG_JOINT_COUNT).filter(|&c| RIG[c].parent == Some(index)) {
        write_joint(animation, child, depth + 1, vector, out)?;
    }
    if let Some(site) = animation.rest.end_sites[index] {
        writeln!(out, "{indent}\tEnd Site")?;
        writeln!(out, "{indent}\t{{")?;
        writeln!(out, "{indent}\t\tOFFSET {}", vector(site))?;
        writeln!(out, "{indent}\t}}")?;
    }
    writeln!(out, "{indent}}}")
}
