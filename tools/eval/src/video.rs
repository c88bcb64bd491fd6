//! `eval video`: the whole path from video, against 3D truth. Held-out clips (the subjects of
//! `eval motion`, each held out of its prior) are rendered in headless Blender as a figure of
//! shaded capsules (`scripts/render_figure.py`) through the same random cameras as the other
//! reports, both kinds; MediaPipe Pose finds the joints in the frames (`pointlight_detect`), and
//! `reconstruct`'s defaults lift them. Reported beside the same clips through clean clicks with
//! 3 px of noise: the detector's 2D error against the projected truth, its left/right swaps, and
//! the MPJPE and signs of both.

use crate::harness::{make_views, CameraKind, Score, Settings, View};
use crate::protocol::{io, EvalError, Protocol};
use pointlight_lift::{Lengths, Request, Search};
use pointlight_prior::camera::IMAGE_SIZE;
use pointlight_skeleton::pose2d::{self, Point};
use pointlight_skeleton::{Pose, JOINT_COUNT};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Click noise of the clean-click runs, pixels.
pub const NOISE_PX: f64 = 3.0;

/// Clips of each held-out subject, spread evenly over its clips.
pub const CLIPS_PER_SUBJECT: usize = 2;

/// Frames of a clip at most (4 s): rendering costs about a second a frame.
pub const MAX_FRAMES: usize = 120;

/// Frames are rendered at this percentage of the views' image size; the detections are scaled back.
pub const RENDER_PERCENT: u32 = 50;

/// Joints below this detector confidence are missing, as `reconstruct detect` leaves them.
pub const MIN_CONFIDENCE: f64 = 0.5;

/// Radii of the PCK, pixels (at the views' full image size).
pub const PCK_PX: [f64; 2] = [5.0, 10.0];

/// What the report runs besides the mocap.
#[derive(Clone, Debug)]
pub struct Tools {
    /// The Python interpreter with MediaPipe Pose.
    pub python: PathBuf,
    /// Blender.
    pub blender: PathBuf,
    /// The folder to render into (kept); a temporary one otherwise.
    pub keep: Option<PathBuf>,
}

/// The detector's 2D against the projected truth, summed over frames.
#[derive(Clone, Copy, Debug, Default)]
struct TwoD {
    joints: usize,
    found: usize,
    error_px: f64,
    within: [usize; 2],
    pairs: usize,
    swapped: usize,
}

impl TwoD {
    fn add(&mut self, other: &TwoD) {
        self.joints += other.joints;
        self.found += other.found;
        self.error_px += other.error_px;
        self.pairs += other.pairs;
        self.swapped += other.swapped;
        for (a, b) in self.within.iter_mut().zip(other.within) {
            *a += b;
        }
    }

    /// Each detected joint's distance from its projection; a left/right pair, both found, is
    /// swapped when the crossed assignment is nearer than the labelled one.
    fn of(detected: &pose2d::Document, truth: &[[[f64; 2]; JOINT_COUNT]]) -> TwoD {
        let mut t = TwoD::default();
        let distance = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
        for (frame, projected) in detected.frames.iter().zip(truth) {
            for (point, truth) in frame.points.iter().zip(projected) {
                t.joints += 1;
                if let Some(p) = point {
                    let d = distance(p.uv, *truth);
                    t.found += 1;
                    t.error_px += d;
                    for (w, radius) in t.within.iter_mut().zip(PCK_PX) {
                        *w += usize::from(d <= radius);
                    }
                }
            }
            for left in (0..JOINT_COUNT).step_by(2) {
                if let (Some(l), Some(r)) = (frame.points[left], frame.points[left + 1]) {
                    let (tl, tr) = (projected[left], projected[left + 1]);
                    t.pairs += 1;
                    let kept = distance(l.uv, tl) + distance(r.uv, tr);
                    t.swapped += usize::from(distance(l.uv, tr) + distance(r.uv, tl) < kept);
                }
            }
        }
        t
    }
}

/// One subject's (or all) sums for one camera.
#[derive(Clone, Debug, Default)]
struct Sums {
    clips: usize,
    two_d: TwoD,
    detected: Score,
    clicked: Score,
}

impl Sums {
    /// Adds one view: its 2D, and the scores of its detections and of its clicks.
    fn add(&mut self, two_d: &TwoD, detected: &Score, clicked: &Score) {
        self.two_d.add(two_d);
        self.detected.merge(detected);
        self.clicked.merge(clicked);
        self.clips += 1;
    }

    fn merge(&mut self, other: &Sums) {
        self.two_d.add(&other.two_d);
        self.detected.merge(&other.detected);
        self.clicked.merge(&other.clicked);
        self.clips += other.clips;
    }
}

/// Renders `view`'s truth in the scene (its camera's frame is Blender's world) into `dir`.
pub(crate) fn render(view: &View, dir: &Path, tools: &Tools) -> Result<(), EvalError> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let camera = match view.camera {
        // An orthographic camera sees along −z from far behind the figure; its scale gives the
        // metres across the image.
        CameraKind::Orthographic => serde_json::json!({
            "kind": "orthographic", "location": [0.0, 0.0, 50.0], "rotation": [1.0, 0.0, 0.0, 0.0],
            "ortho_scale": IMAGE_SIZE[0] / view.true_scales[0],
        }),
        CameraKind::Pinhole => serde_json::json!({
            "kind": "pinhole", "location": [0.0, 0.0, 0.0], "rotation": [1.0, 0.0, 0.0, 0.0],
            "focal_px": pointlight_prior::camera::FOCAL_PX,
        }),
    };
    let frames: Vec<Vec<[f64; 3]>> = view.truth_in_scene.iter().map(|p| p.points.to_vec()).collect();
    let scene = serde_json::json!({
        "width": IMAGE_SIZE[0], "height": IMAGE_SIZE[1], "percent": RENDER_PERCENT, "up": view.up,
        "camera": camera, "frames": frames,
    });
    let (scene_path, frames_dir) = (dir.join("scene.json"), dir.join("frames"));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/render_figure.py");
    // A kept folder whose frames came from the same scene and script is not rendered again.
    let scene = scene.to_string();
    let stamp = format!("{scene}\n{}", std::fs::read_to_string(&script).map_err(io(&script))?);
    let stamp_path = dir.join("rendered.stamp");
    let count = |dir: &Path| std::fs::read_dir(dir).map(|d| d.count()).unwrap_or(0);
    if std::fs::read_to_string(&stamp_path).is_ok_and(|s| s == stamp) && count(&frames_dir) == view.truth_in_scene.len()
    {
        return Ok(());
    }
    let _ = std::fs::remove_dir_all(&frames_dir);
    std::fs::write(&scene_path, &scene).map_err(io(&scene_path))?;
    let output = Command::new(&tools.blender)
        .args(["-b", "--factory-startup", "-noaudio", "--python-exit-code", "1", "--python"])
        .arg(&script)
        .arg("--")
        .arg(&scene_path)
        .arg(&frames_dir)
        .output()
        .map_err(io(&tools.blender))?;
    let rendered = count(&frames_dir);
    if !output.status.success() || rendered != view.truth_in_scene.len() {
        let tail = String::from_utf8_lossy(&output.stderr).lines().rev().take(5).collect::<Vec<_>>().join(" | ");
        let message = format!("Blender rendered {rendered} of {} frames: {tail}", view.truth_in_scene.len());
        return Err(EvalError::Io { path: frames_dir, source: std::io::Error::other(message) });
    }
    std::fs::write(&stamp_path, stamp).map_err(io(&stamp_path))
}

/// The detector on `dir`'s frames, its points scaled back to the view's image size.
fn detect(dir: &Path, tools: &Tools) -> Result<pose2d::Document, EvalError> {
    let input = dir.join("frames");
    let failed =
        |e: &dyn std::fmt::Display| EvalError::Io { path: input.clone(), source: std::io::Error::other(e.to_string()) };
    let frames = pointlight_detect::Frames::of(&input).map_err(|e| failed(&e))?;
    let request = pointlight_detect::Request {
        frames,
        input: input.clone(),
        every: 1,
        python: tools.python.clone(),
        min_confidence: MIN_CONFIDENCE,
        fps: Some(crate::data::CLIP_FPS),
        person: None,
    };
    let detected = pointlight_detect::detect(&request, &mut |_, _| {}).map_err(|e| failed(&e))?;
    let mut document = detected.document;
    let factor = 100.0 / f64::from(RENDER_PERCENT);
    for point in document.frames.iter_mut().flat_map(|f| f.points.iter_mut()).flatten() {
        point.uv = point.uv.map(|v| v * factor);
    }
    document.image_size = Some(IMAGE_SIZE);
    Ok(document)
}

/// `reconstruct`'s defaults on `annotations` (lengths estimated), scored against `view`'s truth.
fn lift(annotations: &pose2d::Document, view: &View, prior: &pointlight_prior::Prior) -> Result<Score, EvalError> {
    let options = Settings::default().options(view.camera, Search::Sequence);
    let request = Request { annotations, lengths: Lengths::Estimated { height: None }, options };
    // Frames at the ends where the detector found nobody are left out: score the others.
    let frames = request.run(prior)?.reconstruction.frames;
    let (poses, truth): (Vec<Pose>, Vec<Pose>) =
        frames.iter().map(|f| (f.chosen.pose, view.truth[f.frame as usize])).unzip();
    Ok(Score::of_clip(&poses, &truth))
}

fn row(doc: &mut String, name: &str, joints: &str, s: &Sums) {
    let t = &s.two_d;
    let share = |n: usize, of: usize| 100.0 * n as f64 / of.max(1) as f64;
    let (d, c) = (&s.detected, &s.clicked);

    let _ = writeln!(
        doc,
        "| {name} | {joints} | {} | {} | {:.1} | {:.1} % | {:.1} % | {:.1} % | {:.1} % | {:.1} | {:.1} | {:.2}× | {:.1} | {:.1} | {:.1} % | {:.1} % |",
        s.clips,
        d.frames,
        t.error_px / t.found.max(1) as f64,
        share(t.within[0], t.joints),
        share(t.within[1], t.joints),
        share(t.joints - t.found, t.joints),
        share(t.swapped, t.pairs),
        d.mean_mpjpe_root(),
        c.mean_mpjpe_root(),
        d.mean_mpjpe_root() / c.mean_mpjpe_root(),
        d.mean_mpjpe_procrustes(),
        c.mean_mpjpe_procrustes(),
        100.0 * d.signs.accuracy(),
        100.0 * c.signs.accuracy(),
    );
}

/// MediaPipe's joints moved onto motion capture's joint centres, as `eval video` measures it. A detector learns its joints
/// from people marked by hand on photographs, and they sit elsewhere than the centres the prior
/// learned from: MediaPipe's hips lower, its ankles higher. Each joint moves along the image line
/// from its reference joint ([`REFERENCE`]) by a share of that line, one share per left/right
/// pair, fitted by least squares on the rendered views.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointCentres {
    /// Shares for the shoulders, elbows, wrists, hips, knees and ankles.
    pub shares: [f64; JOINT_COUNT / 2],
}

/// Each joint's reference: shoulders and hips along the trunk (the same side's hip and
/// shoulder), elbows from the shoulders, wrists from the elbows, knees from the hips, ankles from
/// the knees.
pub const REFERENCE: [usize; JOINT_COUNT] = [6, 7, 0, 1, 2, 3, 0, 1, 6, 7, 8, 9];

impl JointCentres {
    /// Moves each joint whose reference was found; a joint without one stays.
    pub fn apply(&self, points: &mut [Option<Point>; JOINT_COUNT]) {
        let found = *points;
        for (j, point) in points.iter_mut().enumerate() {
            if let (Some(p), Some(r)) = (point.as_mut(), found[REFERENCE[j]]) {
                let share = self.shares[j / 2];
                p.uv = [p.uv[0] + share * (p.uv[0] - r.uv[0]), p.uv[1] + share * (p.uv[1] - r.uv[1])];
            }
        }
    }

    /// The shares that bring `detected` points nearest `truth` (least squares per pair, summed
    /// over frames in order), from frames of detections and the true image points.
    pub fn fit<'a>(
        frames: impl IntoIterator<Item = (&'a [Option<Point>; JOINT_COUNT], &'a [[f64; 2]; JOINT_COUNT])>,
    ) -> JointCentres {
        let (mut along, mut length) = ([0.0; JOINT_COUNT / 2], [0.0; JOINT_COUNT / 2]);
        for (detected, truth) in frames {
            for j in 0..JOINT_COUNT {
                if let (Some(p), Some(r)) = (detected[j], detected[REFERENCE[j]]) {
                    let line = [p.uv[0] - r.uv[0], p.uv[1] - r.uv[1]];
                    let off = [truth[j][0] - p.uv[0], truth[j][1] - p.uv[1]];
                    along[j / 2] += line[0] * off[0] + line[1] * off[1];
                    length[j / 2] += line[0] * line[0] + line[1] * line[1];
                }
            }
        }
        JointCentres { shares: std::array::from_fn(|k| if length[k] > 0.0 { along[k] / length[k] } else { 0.0 }) }
    }
}

/// One rendered view: its clean and noisy views, and MediaPipe's own joints on its frames.
struct Rendered {
    subject: usize,
    camera: CameraKind,
    clean: View,
    noisy: View,
    detected: pose2d::Document,
}

/// The shares of [`JointCentres`] fitted on `views`.
fn fit_centres<'a>(views: impl Iterator<Item = &'a Rendered>) -> JointCentres {
    JointCentres::fit(views.flat_map(|r| r.detected.frames.iter().map(|f| &f.points).zip(&r.clean.clicks)))
}

/// `detected` with its joints moved by `centres`.
fn moved(detected: &pose2d::Document, centres: &JointCentres) -> pose2d::Document {
    let mut out = detected.clone();
    for frame in &mut out.frames {
        centres.apply(&mut frame.points);
    }
    out
}

/// The report (markdown).
pub fn report(protocol: &Protocol, tools: &Tools) -> Result<String, EvalError> {
    let start = Instant::now();
    let subjects: &[&str] = if protocol.quick { &crate::motion::SUBJECTS[..1] } else { &crate::motion::SUBJECTS };
    let per_subject = if protocol.quick { 1 } else { CLIPS_PER_SUBJECT };
    let temporary = tempfile::tempdir().map_err(|source| EvalError::Io { path: std::env::temp_dir(), source })?;
    let root = tools.keep.clone().unwrap_or_else(|| temporary.path().to_path_buf());
    let mut doc = format!(
        "# From video to 3D\n\nGenerated by `eval video` (`make eval-video`). Held out of its prior in turn: {}; {per_subject} \
         clip(s) of each (spread evenly, at most {MAX_FRAMES} frames), each seen through a random camera of each kind (the \
         cameras of the other reports) and rendered by Blender's Workbench engine as a figure of shaded capsules \
         (`scripts/render_figure.py`) at {RENDER_PERCENT} % of {}×{} px. MediaPipe Pose (the `mediapipe` 0.10.21 wheel, \
         tracking mode, joints below confidence {MIN_CONFIDENCE} missing) finds the joints; `reconstruct`'s defaults \
         (lengths estimated on the clip) lift them. `MediaPipe's joints`: as the detector places them; `joint centres`: \
         moved onto mocap's joint centres (`JointCentres`), with shares fitted on the other subjects' views (both \
         cameras), each subject held out in turn. Beside them, the same clips through clean clicks with {NOISE_PX} px of \
         noise. 2D error: the mean distance of a found joint from its projection, pixels at the full size; PCK: the share \
         of all joints found within {} and {} px; missing: not found, or below the confidence; swaps: left/right pairs, \
         both found, nearer their crossed projections than their own. Frames at a clip's start or end where the \
         detector found nobody are left out by `reconstruct` and not scored (`frames`: those lifted). MPJPE \
         root-aligned, PA after a similarity alignment per frame, both in mm.\n\n",
        subjects.join(", "),
        IMAGE_SIZE[0],
        IMAGE_SIZE[1],
        PCK_PX[0],
        PCK_PX[1],
    );
    let mut priors = Vec::new();
    let mut rendered = Vec::new();
    for (s, subject) in subjects.iter().enumerate() {
        let clips: Vec<crate::data::Clip> = crate::studios::spread(protocol.clips_of(subject)?, per_subject)
            .into_iter()
            .map(|mut c| {
                c.frames.truncate(MAX_FRAMES);
                c
            })
            .collect();
        priors.push(protocol.prior_without(subject)?);
        for camera in [CameraKind::Orthographic, CameraKind::Pinhole] {
            let (clean, noisy) =
                (make_views(&clips, camera, 0.0, protocol.seed), make_views(&clips, camera, NOISE_PX, protocol.seed));
            for (i, (clean, noisy)) in clean.into_iter().zip(noisy).enumerate() {
                let dir = root.join(format!("{}-{subject}-{i}", camera.name()));
                render(&clean, &dir, tools)?;
                let detected = detect(&dir, tools)?;
                for (name, document) in [("detected", &detected), ("projected", &clean.annotations())] {
                    let path = dir.join(format!("{name}.pose2d.json"));
                    pointlight_fileio::write_atomic(&path, |w| document.write_json(w))
                        .map_err(|source| EvalError::Io { path, source })?;
                }
                rendered.push(Rendered { subject: s, camera, clean, noisy, detected });
            }
        }
    }
    let on_every_view = fit_centres(rendered.iter());
    for camera in [CameraKind::Orthographic, CameraKind::Pinhole] {
        let _ = writeln!(
            doc,
            "## {}\n\n| held out | joints | clips | frames | 2D error (px) | PCK@{} | PCK@{} | missing | swaps | MPJPE detected | \
             MPJPE clicked | detected / clicked | PA detected | PA clicked | signs detected | signs clicked |\n\
             |---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
            camera.name(),
            PCK_PX[0],
            PCK_PX[1],
        );
        let mut pooled = [Sums::default(), Sums::default()];
        let mut rows = Vec::new();
        for (s, subject) in subjects.iter().enumerate() {
            let centres = fit_centres(rendered.iter().filter(|r| r.subject != s));
            let mut sums = [Sums::default(), Sums::default()];
            for r in rendered.iter().filter(|r| r.subject == s && r.camera == camera) {
                let clicked = lift(&r.noisy.annotations(), &r.noisy, &priors[s])?;
                for (sum, detected) in sums.iter_mut().zip([r.detected.clone(), moved(&r.detected, &centres)]) {
                    let lifted = lift(&detected, &r.clean, &priors[s])?;
                    sum.add(&TwoD::of(&detected, &r.clean.clicks), &lifted, &clicked);
                }
            }
            for (p, s) in pooled.iter_mut().zip(&sums) {
                p.merge(s);
            }
            rows.push((*subject, sums));
        }
        rows.push(("all", pooled));
        for (name, sums) in &rows {
            for (joints, s) in JOINTS.iter().zip(sums) {
                row(&mut doc, name, joints, s);
            }
        }
        doc.push('\n');
    }
    let _ = writeln!(
        doc,
        "Shares fitted on every view (not applied by `reconstruct detect`: see above): {}.\n\nTook {:.0} s.",
        on_every_view.shares.map(|x| format!("{x:.4}")).join(", "),
        start.elapsed().as_secs_f64()
    );
    Ok(doc)
}

/// The two detected variants of each row.
const JOINTS: [&str; 2] = ["MediaPipe's", "joint centres"];

#[cfg(test)]
mod tests {
    use super::*;
    use pointlight_skeleton::pose2d::{Frame, Point};

    fn document(frames: Vec<[Option<[f64; 2]>; JOINT_COUNT]>) -> pose2d::Document {
        let frames = frames
            .into_iter()
            .enumerate()
            .map(|(n, points)| Frame::new(n as u64, points.map(|p| p.map(|uv| Point { uv, confidence: Some(0.9) }))))
            .collect();
        pose2d::Document { image_size: Some(IMAGE_SIZE), fps: Some(30.0), frames }
    }

    /// A figure whose detected hips sit 10 % of the trunk too low and ankles 5 % of the shin too
    /// high: the fit finds those shares (the reference is the detected joint, so the share is
    /// the move over the detected line), and applying them puts every joint on the truth.
    #[test]
    fn joint_centres_fit_recovers_known_shares_and_moves_joints_onto_the_truth() {
        let truth: [[f64; 2]; JOINT_COUNT] = [
            [100.0, 100.0],
            [120.0, 100.0],
            [80.0, 150.0],
            [140.0, 150.0],
            [75.0, 200.0],
            [145.0, 200.0],
            [100.0, 200.0],
            [120.0, 200.0],
            [98.0, 280.0],
            [122.0, 280.0],
            [98.0, 360.0],
            [122.0, 360.0],
        ];
        let mut detected = truth.map(|uv| Some(Point { uv, confidence: Some(0.9) }));
        // Hips 10 px down (the trunk is 100 px), ankles 4 px up (the shin is 80 px).
        for j in [6, 7] {
            detected[j].as_mut().unwrap().uv[1] += 10.0;
        }
        for j in [10, 11] {
            detected[j].as_mut().unwrap().uv[1] -= 4.0;
        }
        let (a, b) = (detected, truth);
        let fitted = JointCentres::fit([(&a, &b)]);
        // Hip: the detected line from the shoulder is 110 px long; it must shrink by 10.
        assert!((fitted.shares[3] + 10.0 / 110.0).abs() < 1e-12, "{:?}", fitted.shares);
        assert!((fitted.shares[5] - 4.0 / 76.0).abs() < 1e-12, "{:?}", fitted.shares);
        assert_eq!(fitted.shares[..3], [0.0; 3], "the upper body is where it should be");
        let mut moved = detected;
        fitted.apply(&mut moved);
        for j in [6, 7, 10, 11] {
            let p = moved[j].unwrap().uv;
            assert!((p[0] - truth[j][0]).abs() < 1e-9 && (p[1] - truth[j][1]).abs() < 1e-9, "joint {j}: {p:?}");
        }
        let mut kept = detected;
        kept[0] = None;
        fitted.apply(&mut kept);
        assert_eq!(kept[0], None);
        assert_eq!(kept[2], detected[2], "an elbow without its shoulder stays");
    }

    /// Against a count by hand: one frame exact, one with the knees exchanged and a wrist 7 px
    /// off and one missing.
    #[test]
    fn errors_pck_and_swaps_are_counted_as_defined() {
        let truth: [[f64; 2]; JOINT_COUNT] = std::array::from_fn(|j| [100.0 * j as f64, 50.0 * (j % 2) as f64]);
        let exact = truth.map(Some);
        let mut off = exact;
        off.swap(8, 9);
        off[4] = Some([truth[4][0] + 7.0, truth[4][1]]);
        off[5] = None;
        let t = TwoD::of(&document(vec![exact, off]), &[truth, truth]);
        assert_eq!((t.joints, t.found), (24, 23));
        // The knees are 100 px apart and the half-plane 50: each is sqrt(100² + 50²) off.
        let knee = 100f64.hypot(50.0);
        assert!((t.error_px - (7.0 + 2.0 * knee)).abs() < 1e-9, "{}", t.error_px);
        assert_eq!(t.within, [12 + 8, 12 + 9]);
        // Pairs with both found: 6 in the first frame, 5 in the second (the wrists lack one).
        assert_eq!((t.pairs, t.swapped), (11, 1));
    }
}
