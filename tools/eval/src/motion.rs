//! `eval motion`: the body's path through the scene and its feet, on held-out clips whose truth
//! keeps its root motion. The test subject's clips and those of three subjects with walks (each
//! held out of its prior) are seen through both cameras with click noise, reconstructed as `reconstruct` does by default (lengths estimated on the clip), and
//! placed ([`pointlight_motion::place`]): the root's path alone, then with the planted feet held.
//! Against the unplaced output (orthographic: no depth travel; pinhole: the scale's depth) and
//! the truth: foot skate during the truth's contacts, contact precision and recall, the root
//! path's error after one rigid alignment, the heading (travel against facing) on clips that
//! travel, the range of hip height, and the root-relative MPJPE.

use crate::harness::{make_views, CameraKind, Settings, View};
use crate::metrics::{align, mpjpe_root};
use crate::protocol::{EvalError, Protocol, TEST_SUBJECT};
use pointlight_lift::{Lengths, Request, Search};
use pointlight_maths::vec3::{add, cross, dot, norm, normalized, reject, sub};
use pointlight_motion::{ankle_speeds, contacts_in_scene, ContactRules, Floor};
use pointlight_skeleton::{Point3, Pose};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::time::Instant;

/// Click noise of this report, pixels.
pub const NOISE_PX: f64 = 3.0;

/// A travelling clip counts as a walk when its truth's mid-hip moves along the floor slower than
/// this on average, metres per second: people change from walking to running near 2 m/s. (The
/// truth's contacts cannot tell: a walk's push-off lifts both ankles off the floor for a few
/// frames, as a run's flight does.)
pub const WALK_MAX_SPEED: f64 = 2.0;

/// A clip counts for the heading when its truth's mid-hip ends this far (metres) from its start.
pub const TRAVELLING_M: f64 = 1.0;

/// The truth's contacts: the rules `reconstruct` had when this report began (an ankle within
/// 0.08 m of the floor), kept fixed so that a change of `reconstruct`'s own rules is measured
/// against the same truth.
pub const TRUTH_CONTACTS: ContactRules =
    ContactRules { max_height: 0.08, max_speed: 0.9, fill_gap_s: 0.1, min_contact_s: 0.1 };

/// The held-out subjects: the test subject (no clip of its walks is long enough for the other
/// reports), a CMU walker on another rig, ACCAD's everyday motion and an acted walk.
pub const SUBJECTS: [&str; 4] = [TEST_SUBJECT, "008", "Female1", "zombie"];

/// Clips of at least this many frames (2 s) count, so that the test subject's walks do.
pub const MIN_FRAMES: usize = 60;

/// At most this many clips of a subject, spread evenly.
pub const MAX_CLIPS: usize = 40;

/// A contacting ankle this near the output's floor (metres) is on it.
pub const ON_FLOOR_M: f64 = 0.02;

/// The three outputs compared.
const VARIANTS: [&str; 3] = ["unplaced", "root path", "root path, feet held"];

/// Sums over clips of one output's measures.
#[derive(Clone, Debug, Default)]
struct Sums {
    clips: usize,
    /// Clips that could not be placed (kept unplaced), by reason.
    failed: Vec<String>,
    skate: f64,
    truth_skate: f64,
    contact_frames: usize,
    hits: usize,
    found: usize,
    on_floor: usize,
    floor_frames: usize,
    path_error: f64,
    path_frames: usize,
    travelled: f64,
    heading_error: f64,
    headings: usize,
    walk_heading_error: f64,
    walk_headings: usize,
    hip_range: f64,
    truth_hip_range: f64,
    mpjpe: f64,
    frames: usize,
}

/// One output of one clip, in the scene, with its up and its contacts if it has any.
struct Output {
    poses: Vec<Pose>,
    up: Point3,
    contacts: Option<Vec<[bool; 2]>>,
    floor: Option<Floor>,
}

fn mid_hips(poses: &[Pose]) -> Vec<Point3> {
    poses.iter().map(Pose::mid_hip).collect()
}

/// The clip's mean facing along the floor ([`pointlight_motion::facing`] of each frame), unit.
fn facing(poses: &[Pose], up: Point3) -> Option<Point3> {
    normalized(poses.iter().fold([0.0; 3], |s, p| add(s, pointlight_motion::facing(p, up))))
}

/// The angle (degrees, −180 to 180) from the facing to the direction of travel.
fn heading(poses: &[Pose], up: Point3) -> Option<f64> {
    let travel = normalized(reject(sub(poses.last()?.mid_hip(), poses.first()?.mid_hip()), up))?;
    let face = facing(poses, up)?;
    Some(dot(cross(face, travel), up).atan2(dot(face, travel)).to_degrees())
}

fn hip_range(poses: &[Pose], up: Point3) -> f64 {
    let h: Vec<f64> = poses.iter().map(|p| dot(up, p.mid_hip())).collect();
    h.iter().copied().fold(f64::NEG_INFINITY, f64::max) - h.iter().copied().fold(f64::INFINITY, f64::min)
}

impl Sums {
    fn add(&mut self, view: &View, truth_contacts: &[[bool; 2]], output: &Output) {
        let fps = crate::data::CLIP_FPS;
        let truth = &view.truth_in_scene;
        self.clips += 1;
        let speeds = ankle_speeds(&output.poses, output.up, fps);
        let truth_speeds = ankle_speeds(truth, view.up, fps);
        for ((c, v), tv) in truth_contacts.iter().zip(&speeds).zip(&truth_speeds) {
            for foot in (0..2).filter(|f| c[*f]) {
                self.skate += v[foot];
                self.truth_skate += tv[foot];
                self.contact_frames += 1;
            }
        }
        if let Some(floor) = &output.floor {
            for (pose, c) in output.poses.iter().zip(truth_contacts).filter(|(_, c)| c[0] || c[1]) {
                let ankles = pointlight_motion::ankles(pose);
                let lowest =
                    (0..2).filter(|f| c[*f]).map(|f| floor.height_of(ankles[f]).abs()).fold(f64::INFINITY, f64::min);
                self.floor_frames += 1;
                self.on_floor += usize::from(lowest <= ON_FLOOR_M);
            }
        }
        if let Some(found) = &output.contacts {
            for (c, t) in found.iter().zip(truth_contacts) {
                for foot in 0..2 {
                    self.found += usize::from(c[foot]);
                    self.hits += usize::from(c[foot] && t[foot]);
                }
            }
        }
        let (path, truth_path) = (mid_hips(&output.poses), mid_hips(truth));
        let aligned = align(&path, &truth_path, false);
        self.path_error += aligned.iter().zip(&truth_path).map(|(a, b)| norm(sub(*a, *b))).sum::<f64>();
        self.path_frames += path.len();
        let travelled: f64 = truth_path.windows(2).map(|w| norm(reject(sub(w[1], w[0]), view.up))).sum();
        self.travelled += travelled;
        let walking = travelled / (truth_path.len().max(2) - 1) as f64 * fps < WALK_MAX_SPEED;
        let net = norm(reject(sub(truth_path[truth_path.len() - 1], truth_path[0]), view.up));
        if let (true, Some(got), Some(want)) =
            (net >= TRAVELLING_M, heading(&output.poses, output.up), heading(truth, view.up))
        {
            let d = (got - want + 540.0).rem_euclid(360.0) - 180.0;
            self.heading_error += d.abs();
            self.headings += 1;
            if walking {
                self.walk_heading_error += d.abs();
                self.walk_headings += 1;
            }
        }
        self.hip_range += hip_range(&output.poses, output.up);
        self.truth_hip_range += hip_range(truth, view.up);
        self.mpjpe += output.poses.iter().zip(&view.truth).map(|(p, t)| mpjpe_root(p, t)).sum::<f64>();
        self.frames += output.poses.len();
    }

    fn merge(&mut self, other: &Sums) {
        self.clips += other.clips;
        self.failed.extend(other.failed.iter().cloned());
        self.skate += other.skate;
        self.truth_skate += other.truth_skate;
        self.contact_frames += other.contact_frames;
        self.hits += other.hits;
        self.on_floor += other.on_floor;
        self.floor_frames += other.floor_frames;
        self.found += other.found;
        self.path_error += other.path_error;
        self.path_frames += other.path_frames;
        self.travelled += other.travelled;
        self.heading_error += other.heading_error;
        self.headings += other.headings;
        self.walk_heading_error += other.walk_heading_error;
        self.walk_headings += other.walk_headings;
        self.hip_range += other.hip_range;
        self.truth_hip_range += other.truth_hip_range;
        self.mpjpe += other.mpjpe;
        self.frames += other.frames;
    }
}

/// Each output of one view, and the truth's contacts; a clip that cannot be placed keeps its
/// unplaced output, with the reason.
fn outputs(view: &View, prior: &pointlight_prior::Prior) -> Result<[Sums; 3], EvalError> {
    let fps = crate::data::CLIP_FPS;
    let annotations = view.annotations();
    let options = Settings::default().options(view.camera, Search::Sequence);
    let request = Request { annotations: &annotations, lengths: Lengths::Estimated { height: None }, options };
    let outcome = request.run(prior)?;
    let poses: Vec<Pose> = outcome.reconstruction.frames.iter().map(|f| f.chosen.pose).collect();
    // Unplaced through a pinhole, each frame's mid-hip at the scale's depth.
    let unplaced: Vec<Pose> = match outcome.reconstruction.root_depths(options.camera) {
        None => poses.clone(),
        Some(depths) => {
            poses.iter().zip(depths).map(|(p, z)| Pose::new(p.points.map(|q| [q[0], q[1], q[2] + z]))).collect()
        }
    };
    let trunk_up = pointlight_motion::mean_trunk(&poses).unwrap_or([0.0, 1.0, 0.0]);
    let truth_contacts = contacts_in_scene(&view.truth_in_scene, view.up, fps, &TRUTH_CONTACTS);
    let mut sums: [Sums; 3] = Default::default();
    let as_unplaced = Output { poses: unplaced, up: trunk_up, contacts: None, floor: None };
    sums[0].add(view, &truth_contacts, &as_unplaced);
    for (variant, lock_feet) in [(1, false), (2, true)] {
        // What `reconstruct` does by default (with the feet held), or its path alone.
        let mut placed = outcome.clone();
        placed.place(options.camera, lock_feet);
        match (&placed.reconstruction.scene, &placed.not_placed) {
            (Some(scene), _) => {
                let output = Output {
                    poses: placed.reconstruction.frames.iter().map(|f| f.chosen.pose).collect(),
                    up: scene.floor.up,
                    contacts: Some(scene.contacts.clone()),
                    floor: Some(scene.floor),
                };
                sums[variant].add(view, &truth_contacts, &output);
            }
            (None, why) => {
                sums[variant].failed.push(format!("{}: {}", view.label, why.as_deref().unwrap_or("not placed")));
                sums[variant].add(view, &truth_contacts, &as_unplaced);
            }
        }
    }
    Ok(sums)
}

/// One table row per output: its measures summed over `sums`.
fn rows(doc: &mut String, subject: &str, clips: usize, total: &[Sums; 3]) {
    for (name, s) in VARIANTS.iter().zip(total) {
        let per_contact = |x: f64| x / s.contact_frames.max(1) as f64;
        let contacts = if s.found == 0 {
            "— | —".to_string()
        } else {
            let recall = 100.0 * s.hits as f64 / s.contact_frames.max(1) as f64;
            format!("{:.1}% | {recall:.1}%", 100.0 * s.hits as f64 / s.found as f64)
        };
        let path = s.path_error / s.path_frames.max(1) as f64;
        let on_floor = if s.floor_frames == 0 {
            "—".to_string()
        } else {
            format!("{:.1}%", 100.0 * s.on_floor as f64 / s.floor_frames as f64)
        };
        let mean_of =
            |sum: f64, n: usize| if n == 0 { "—".to_string() } else { format!("{:.1} ({n})", sum / n as f64) };
        let heading = mean_of(s.heading_error, s.headings);
        let walk_heading = mean_of(s.walk_heading_error, s.walk_headings);
        let _ = writeln!(
            doc,
            "| {subject} | {clips} | {name} | {:.3} | {:.3} | {:.2} | {contacts} | {on_floor} | {:.0} | {:.1}% | {heading} | {walk_heading} | {:.0} | {:.0} | {:.1} | {} |",
            per_contact(s.skate),
            per_contact(s.truth_skate),
            s.skate / s.truth_skate,
            1000.0 * path,
            100.0 * path * s.clips as f64 / s.travelled,
            1000.0 * s.hip_range / s.clips.max(1) as f64,
            1000.0 * s.truth_hip_range / s.clips.max(1) as f64,
            1000.0 * s.mpjpe / s.frames.max(1) as f64,
            s.failed.len(),
        );
    }
}

/// The report (markdown) of `eval motion`.
pub fn report(protocol: &Protocol) -> Result<String, EvalError> {
    let start = Instant::now();
    let subjects: &[&str] = if protocol.quick { &SUBJECTS[..2] } else { &SUBJECTS };
    let mut held_out = Vec::new();
    for subject in subjects {
        let clips = crate::studios::spread(protocol.clips_of_at_least(subject, MIN_FRAMES)?, MAX_CLIPS);
        held_out.push((*subject, clips, protocol.prior_without(subject)?));
    }
    let mut doc = format!(
        "# The body's path and its feet\n\n\
         Generated by `eval motion` (part of `make eval`). Held out of its prior in turn: {}; up to {MAX_CLIPS} clips \
         of each (2 to 4 s, spread evenly), each seen through a random camera of each kind with {NOISE_PX} px of click \
         noise, reconstructed with `reconstruct`'s defaults (lengths estimated on the clip), then placed in the scene: \
         `unplaced` is what `reconstruct` writes (orthographic: no travel along the camera's axis; pinhole: the \
         scale's depth), `root path` adds the path found from the planted feet, `feet held` also holds each planted \
         ankle on the floor. The truth keeps its root motion. Contacts are found on the truth the same way \
         (`contacts_in_scene`, at the mocap's own up) but at fixed rules (an ankle within {truth_height} m of the \
         floor; `reconstruct`'s own are {own_height} m, chosen on this report). Skate: the mean speed of an ankle along the floor during the \
         truth's contacts. On the floor: the frames with a true contact where the lowest contacting ankle is within \
         {ON_FLOOR_M} m of the output's floor. Path: the mid-hip's mean distance from the truth's after one rigid alignment of the whole \
         path, and as a share of the distance the truth travels. Heading: the angle from facing to travel against \
         the truth's, on the clips (count in brackets) whose mid-hip ends at least {TRAVELLING_M} m from where it \
         starts; on walks, those of them whose truth moves slower than {WALK_MAX_SPEED} m/s on average. Hip range: the mid-hip's height range along the output's up (unplaced: the mean trunk's), against \
         the truth's.\n\n",
        subjects.join(", "),
        truth_height = TRUTH_CONTACTS.max_height,
        own_height = ContactRules::default().max_height,
    );
    for camera in [CameraKind::Orthographic, CameraKind::Pinhole] {
        let _ = writeln!(
            doc,
            "## {}\n\n| held out | clips | output | skate (m/s) | truth's skate (m/s) | skate / truth's | contact precision | \
             contact recall | on the floor | path error (mm) | path error / travelled | heading error (°) | on walks (°) | hip range (mm) | \
             truth's hip range (mm) | MPJPE root (mm) | not placed |\n|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
            camera.name()
        );
        let mut pooled: [Sums; 3] = Default::default();
        let mut failures = Vec::new();
        let mut clips = 0;
        for (subject, subject_clips, prior) in &held_out {
            let views = make_views(subject_clips, camera, NOISE_PX, protocol.seed);
            let per_view: Vec<[Sums; 3]> =
                views.par_iter().map(|v| outputs(v, prior)).collect::<Result<_, EvalError>>()?;
            let mut total: [Sums; 3] = Default::default();
            for sums in &per_view {
                for (t, s) in total.iter_mut().zip(sums) {
                    t.merge(s);
                }
            }
            rows(&mut doc, subject, views.len(), &total);
            for (name, s) in VARIANTS.iter().zip(&total) {
                failures.extend(s.failed.iter().map(|f| format!("{name}: {f}")));
            }
            for (p, s) in pooled.iter_mut().zip(&total) {
                p.merge(s);
            }
            clips += views.len();
        }
        rows(&mut doc, "all", clips, &pooled);
        for f in &failures {
            let _ = writeln!(doc, "\n- not placed, kept unplaced: {f}");
        }
        doc.push('\n');
    }
    let _ = writeln!(doc, "Run time {:.0} s.", start.elapsed().as_secs_f64());
    Ok(doc)
}
