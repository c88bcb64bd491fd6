//! The common output of every motion-capture parser.

/// Where a track sits on its bone, which decides what a joint name means.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// BVH: a track is its joint's origin, the start of the bone named after it (`lfemur` is the hip).
    BoneStart,
    /// ASF/AMC: a track is its bone's far end (`lfemur` is the knee).
    BoneEnd,
}

/// World positions of every named joint of a source rig, frame by frame.
///
/// Positions are in the source file's units and axes: converting them is the
/// job of the normalisation step, not of the parser. An ASF/AMC track is named after
/// its bone and holds the bone's far end (so `lhumerus` is the elbow); the root is `root`.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedTracks {
    /// Joint (BVH) or bone-end (ASF) names, as written in the file.
    pub names: Vec<String>,
    /// Whether a track is its joint's origin (BVH) or its bone's far end (ASF/AMC).
    pub anchor: Anchor,
    /// Frames per second, as the file says.
    pub fps: f64,
    /// Metres per file unit where the format defines it (ASF `:units length`);
    /// `None` asks normalisation to detect the units from the body's size (BVH).
    pub metres_per_unit: Option<f64>,
    /// `positions[frame * names.len() + joint]`: frame-major, contiguous.
    pub positions: Vec<[f64; 3]>,
    /// A BVH root's non-zero OFFSET, which `positions` add to its position channels. Some
    /// exporters (MotionBuilder's, ACCAD's files) repeat the first frame's position there while the
    /// channels already hold absolute positions, as Blender's importer reads them; normalisation
    /// tells the two apart by where the floor comes out ([`crate::to_sequence`]).
    pub root_offset: Option<[f64; 3]>,
}

impl NamedTracks {
    /// Frames of the tracks.
    pub fn frame_count(&self) -> usize {
        if self.names.is_empty() {
            0
        } else {
            self.positions.len() / self.names.len()
        }
    }

    /// Position of track `joint` (index into `names`) in `frame`, file units.
    pub fn position(&self, frame: usize, joint: usize) -> [f64; 3] {
        self.positions[frame * self.names.len() + joint]
    }
}
