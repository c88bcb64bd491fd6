//! Sports analysis of 3D joint motion, for coaches and biomechanists.
//!
//! From a pose3d sequence: Savitzky–Golay smoothed velocities and accelerations of every joint
//! ([`kinematics`]), joint and trunk angles ([`angles`]), a summary of peaks and ranges of
//! motion ([`summary`]), the proximal-to-distal timing of each limb and left-right symmetry
//! ([`coordination`]), steps and strides ([`gait`]), and with a body mass, segment energies and
//! limb work ([`energy`]).
//! [`report::write_report`] writes all of it to a folder, with a self-contained HTML page.
#![warn(missing_docs)]

pub mod angles;
pub mod coordination;
pub mod energy;
pub mod gait;
mod html;
pub mod kinematics;
pub mod report;
pub mod savgol;
pub mod summary;
mod svg;

pub use coordination::{Coordination, Limb};
pub use energy::Energetics;
pub use gait::Gait;
pub use kinematics::{Angle, Kinematics};
pub use report::{write_report, ReportError, REPORT_FILES};
pub use savgol::{SavGol, SavGolError, MAX_WINDOW};
pub use summary::Summary;

use pointlight_maths::vec3::{cross, norm};
use pointlight_skeleton::pose3d::Document;
use pointlight_skeleton::ranges::Bounds;
use pointlight_skeleton::Segment;

/// Everything computed from one sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct Analysis {
    /// The input frame numbers (pose3d `frame`), one per analysed frame.
    pub frame_numbers: Vec<u64>,
    /// Positions, derivatives and angles per frame.
    pub kinematics: Kinematics,
    /// Peak speeds and ranges of motion.
    pub summary: Summary,
    /// Peak sequencing and left-right symmetry.
    pub coordination: Coordination,
    /// Foot contacts and gait measures.
    pub gait: Gait,
    /// Segment energies and limb work, when a body mass was given.
    pub energetics: Option<Energetics>,
    /// Where `reconstruct` took the bone lengths from (its pose3d's `bone_lengths_source`); `None`
    /// for motion that was not reconstructed (motion capture).
    pub lengths_source: Option<String>,
    /// How `reconstruct` found the path along the camera's axis (its pose3d's `root_path`), when
    /// it placed the clip on a floor; the analysis is then in the floor's frame.
    pub root_path: Option<String>,
}

impl Analysis {
    /// For reconstructed motion: what its figures rest on, for the report's reader.
    pub fn reconstructed_note(&self) -> Option<String> {
        let source = self.lengths_source.as_deref()?;
        let sizes = if source == "given" {
            String::new()
        } else {
            format!(
                " Its bone lengths are {source}: distances, speeds, stride lengths and energies scale with them (reconstruct \
                 with --bone-lengths, or --height, for the person's own size)."
            )
        };
        let placement = match &self.root_path {
            Some(path) => format!(
                " Its travel towards or away from the camera is found from its {path}, and up is the floor's, found under \
                 the feet: a few centimetres' error in each is usual."
            ),
            None => " Each frame is placed at the camera's depth, so travel towards or away from the camera is missing \
                     from the speeds, and up is the camera's vertical."
                .to_string(),
        };
        Some(format!("Reconstructed from video.{sizes}{placement}"))
    }
}

/// What to compute.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// The Savitzky–Golay window and order.
    pub filter: SavGol,
    /// Body mass in kilograms; energies and work are computed only when it is given.
    pub body_mass_kg: Option<f64>,
}

/// Why a sequence could not be analysed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum AnalysisError {
    /// The filter does not fit the sequence.
    #[error(transparent)]
    Filter(#[from] SavGolError),
    /// The body mass is out of range.
    #[error("body mass {0}")]
    Mass(String),
    /// The frames are not evenly spaced ([`Document::to_sequence`]).
    #[error("{0}")]
    Spacing(String),
    /// The pose3d's `floor` is malformed.
    #[error("{0}")]
    Floor(String),
    /// A frame's `contacts` is not a list of `"left"` and `"right"`.
    #[error("frame {0}: {1}")]
    Contacts(u64, String),
    /// A segment of zero length, whose angles and directions are undefined.
    #[error("frame {frame}: segment {segment} has no length (its two joints coincide): angles need every segment")]
    Degenerate {
        /// The frame number.
        frame: u64,
        /// The segment's name.
        segment: &'static str,
    },
    /// The hip or shoulder line along the trunk: the body's frame, and every angle measured in
    /// it, is undefined.
    #[error("frame {frame}: the {line} lies along the trunk, so the body's frame and its angles are undefined")]
    AlongTrunk {
        /// The frame number.
        frame: u64,
        /// "hip line" or "shoulder line".
        line: &'static str,
    },
}

/// The shortest segment the angles are computed on: a micrometre.
pub const MIN_SEGMENT_M: f64 = 1e-6;

/// The least sine of the angle between the hip or shoulder line and the trunk (0.06°): below
/// it the body's frame is numerically undefined.
pub const MIN_ACROSS_SINE: f64 = 1e-3;

/// A file name of a joint, limb, angle or signal as a person reads it: "left_wrist" → "left wrist",
/// "x_factor" → "X-factor". The files keep the names; the page and the messages use these.
pub fn readable(name: &str) -> String {
    name.replace("x_factor", "X-factor").replace('_', " ")
}

/// Body masses that `--mass` takes: a newborn to beyond the heaviest athletes.
pub const BODY_MASS: Bounds = Bounds { min: 1.0, max: 1000.0, unit: "kg" };

/// Each frame's `[left, right]` feet on the ground, when the document's frames say so
/// (`reconstruct` writes `contacts` on a clip it placed); `None` when no frame does.
fn contacts(document: &Document) -> Result<Option<Vec<[bool; 2]>>, AnalysisError> {
    if !document.frames.iter().any(|f| f.extra.contains_key("contacts")) {
        return Ok(None);
    }
    let feet = |f: &pointlight_skeleton::pose3d::Frame| match f.contacts() {
        Ok(Some(down)) => Ok(down),
        Ok(None) => Err(AnalysisError::Contacts(
            f.frame,
            "contacts must be a list of \"left\" and \"right\", got nothing".into(),
        )),
        Err(message) => Err(AnalysisError::Contacts(f.frame, message)),
    };
    document.frames.iter().map(feet).collect::<Result<Vec<_>, _>>().map(Some)
}

/// Analyses a pose3d document (world or camera frame: both are y up, which the potential
/// energy relies on).
pub fn analyze(document: &Document, options: Options) -> Result<Analysis, AnalysisError> {
    if let Some(mass) = options.body_mass_kg {
        BODY_MASS.check(mass).map_err(AnalysisError::Mass)?;
    }
    for frame in &document.frames {
        if let Some(segment) = Segment::ALL
            .iter()
            .find(|s| frame.pose.segment_length(**s).is_nan() || frame.pose.segment_length(**s) < MIN_SEGMENT_M)
        {
            return Err(AnalysisError::Degenerate { frame: frame.frame, segment: segment.name() });
        }
        let trunk = frame.pose.segment_vector(Segment::Torso);
        for (line, segment) in [("hip line", Segment::Hips), ("shoulder line", Segment::Shoulders)] {
            let across = frame.pose.segment_vector(segment);
            let sine = norm(cross(across, trunk)) / (norm(across) * norm(trunk));
            if sine.is_nan() || sine < MIN_ACROSS_SINE {
                return Err(AnalysisError::AlongTrunk { frame: frame.frame, line });
            }
        }
    }
    let mut sequence = document.to_sequence().map_err(AnalysisError::Spacing)?;
    // On a floor `reconstruct` found, heights and leans are the floor's, not the camera's.
    if let Some(floor) = document.floor().map_err(AnalysisError::Floor)? {
        let level = pointlight_maths::mat3::rotation_onto(floor.up, angles::UP);
        for pose in &mut sequence.frames {
            *pose = pointlight_skeleton::Pose::new(pose.points.map(|p| pointlight_maths::mat3::apply(&level, p)));
        }
    }
    let kinematics = Kinematics::compute(&sequence, options.filter)?;
    let frame_numbers: Vec<u64> = document.frames.iter().map(|f| f.frame).collect();
    let summary = summary::summarize(&kinematics);
    let coordination = coordination::coordination(&kinematics, &frame_numbers);
    let gait = gait::gait_with(&kinematics, contacts(document)?.as_deref());
    let energetics = options.body_mass_kg.map(|mass| energy::energetics(&kinematics, mass));
    let text = |key: &str| document.extra.get(key).and_then(|v| v.as_str()).map(str::to_string);
    let (lengths_source, root_path) = (text("bone_lengths_source"), text("root_path"));
    Ok(Analysis { frame_numbers, kinematics, gait, summary, coordination, energetics, lengths_source, root_path })
}
