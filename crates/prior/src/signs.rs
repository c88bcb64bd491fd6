//! The depth-sign model: from a short window of frames' 2D joints, each segment's chance of
//! pointing towards the camera (its end nearer than its start) in the window's middle frame.
//!
//! The GMMs score 3D poses one frame at a time; this scores the 2D evidence directly, with its
//! motion, learned from the same training takes seen through random cameras with click noise
//! (`camera`), so it also learns how each sign looks once projected. lift adds its log-odds to the
//! prior's terms, weighted.

use crate::camera::{add_noise, SyntheticCamera};
use crate::info::{SignFit, SignTraining};
use pointlight_mlp::{log_sigmoid, Mlp, MlpError};
use pointlight_skeleton::pose2d::Points2;
use pointlight_skeleton::{Pose, Segment, SEGMENT_COUNT};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub use crate::features::{window_inputs, SIGN_INPUTS, SIGN_WINDOW};

/// The frame rate the window's offsets count in (the evaluation's and most video's).
pub const SIGN_RATE_HZ: f64 = 30.0;
/// One training window: the world poses at the window's offsets.
pub type SignWindow = [Pose; SIGN_WINDOW.len()];
/// A segment's sign counts for accuracy when its depth extent exceeds this share of its length
/// (nearly flat segments have no meaningful sign): in the training accuracy here, and in every
/// evaluation of the signs (`pointlight-eval`'s `SIGN_DEPTH_SHARE`), so that the two agree.
pub const COUNTED_DEPTH_SHARE: f64 = 0.3;
/// Frames the network runs on at once: bounds the activations' memory on long clips.
const CHUNK_ROWS: usize = 1024;

/// The network's inputs for the frame `at` of a clip's `frames`: the window of frames `stride`
/// apart around it ([`SIGN_WINDOW`]; past the clip's ends, its first or last frame), as
/// [`window_inputs`] normalises them.
pub fn sign_inputs(frames: &[Points2], at: usize, stride: usize) -> [f64; SIGN_INPUTS] {
    let last = frames.len() as isize - 1;
    window_inputs(SIGN_WINDOW.map(|offset| &frames[(at as isize + offset * stride as isize).clamp(0, last) as usize]))
}

/// Frames between the window's frames in a clip at `fps`: its offsets are at [`SIGN_RATE_HZ`].
pub fn sign_stride(fps: f64) -> usize {
    (fps / SIGN_RATE_HZ).round().max(1.0) as usize
}

/// The trained network: [`SIGN_INPUTS`] inputs, one logit per segment (canonical order) of
/// "points towards the camera".
#[derive(Clone, Debug, PartialEq)]
pub struct SignModel {
    net: Mlp,
}

impl SignModel {
    /// Wraps a network; it must take [`SIGN_INPUTS`] values and give one logit per segment.
    pub(crate) fn new(net: Mlp) -> Result<SignModel, String> {
        if net.input_dim() != SIGN_INPUTS || net.output_dim() != SEGMENT_COUNT {
            return Err(format!(
                "the sign network maps {} values to {}; {SIGN_INPUTS} to {SEGMENT_COUNT} expected",
                net.input_dim(),
                net.output_dim()
            ));
        }
        Ok(SignModel { net })
    }

    /// The network.
    pub fn net(&self) -> &Mlp {
        &self.net
    }

    /// Per frame of a clip at `fps`, each segment's log-odds of pointing towards the camera
    /// (canonical order); [`sign_log_probability`] turns one into either sign's log-probability.
    pub fn logits(&self, frames: &[Points2], fps: f64) -> Vec<[f64; SEGMENT_COUNT]> {
        let stride = sign_stride(fps);
        let mut out = vec![[0.0; SEGMENT_COUNT]; frames.len()];
        let mut inputs = Vec::with_capacity(CHUNK_ROWS.min(frames.len()) * SIGN_INPUTS);
        for (start, out) in (0..frames.len()).step_by(CHUNK_ROWS).zip(out.chunks_mut(CHUNK_ROWS)) {
            inputs.clear();
            inputs.extend((start..start + out.len()).flat_map(|at| sign_inputs(frames, at, stride)));
            self.net.forward(&inputs, out.as_flattened_mut());
        }
        out
    }
}

/// log p(sign) of one segment from its logit: `towards` the camera, or away.
pub fn sign_log_probability(logit: f64, towards: bool) -> f64 {
    log_sigmoid(if towards { logit } else { -logit })
}

/// Fits the sign network on `windows` (world frame), each seen through `views` fresh random
/// cameras per epoch (orthographic and pinhole alternately) with up to `max_noise_px` of click noise.
pub(crate) fn train_signs(
    windows: &[SignWindow],
    params: &SignTraining,
    seed: u64,
) -> Result<(SignModel, SignFit), MlpError> {
    let mut sizes = vec![SIGN_INPUTS];
    sizes.extend(std::iter::repeat_n(params.hidden, params.layers));
    sizes.push(SEGMENT_COUNT);
    let mut net = Mlp::new(&sizes, seed)?;
    let mlp_params = pointlight_mlp::TrainParams {
        epochs: params.epochs,
        batch: params.batch,
        learning_rate: params.learning_rate,
        decay: params.decay,
        seed,
    };
    let mut shares = Vec::new();
    let mut fill = |epoch: usize, inputs: &mut Vec<f64>, targets: &mut Vec<f64>| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (epoch as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let mut views = Views { inputs, targets, shares: &mut shares };
        views.fill(windows, params.views, params.max_noise_px, &mut rng);
    };
    let reports = pointlight_mlp::train(&mut net, &mlp_params, &mut fill, &mut |_| {})?;
    let (mut inputs, mut targets) = (Vec::new(), Vec::new());
    let mut views = Views { inputs: &mut inputs, targets: &mut targets, shares: &mut shares };
    views.fill(windows, 1, params.max_noise_px, &mut ChaCha8Rng::seed_from_u64(!seed));
    let mut logits = vec![0.0; targets.len()];
    net.forward(&inputs, &mut logits);
    let (mut right, mut counted) = (0usize, 0usize);
    for ((z, t), share) in logits.iter().zip(&targets).zip(&shares) {
        if *share > COUNTED_DEPTH_SHARE {
            counted += 1;
            right += usize::from((*z > 0.0) == (*t > 0.5));
        }
    }
    let fit = SignFit {
        final_loss: reports.last().map_or(f64::NAN, |r| r.mean_loss),
        accuracy: right as f64 / counted.max(1) as f64,
    };
    Ok((SignModel { net }, fit))
}

/// Training rows: the network's inputs, its targets (1 where the middle frame's segment points
/// towards the camera) and each segment's |Δz| / length, one row per window and view.
struct Views<'a> {
    inputs: &'a mut Vec<f64>,
    targets: &'a mut Vec<f64>,
    shares: &'a mut Vec<f64>,
}

impl Views<'_> {
    /// Replaces the rows with `views` projections of every window (one still camera for the
    /// window), orthographic and pinhole cameras alternately, with up to `max_noise_px` of click
    /// noise.
    fn fill(&mut self, windows: &[SignWindow], views: usize, max_noise_px: f64, rng: &mut ChaCha8Rng) {
        self.inputs.clear();
        self.targets.clear();
        self.shares.clear();
        let middle = SIGN_WINDOW.len() / 2;
        for view in 0..views {
            for window in windows {
                let camera = if view % 2 == 0 {
                    SyntheticCamera::random_orthographic(rng, window)
                } else {
                    SyntheticCamera::random_pinhole(rng, window)
                };
                let sigma = rng.gen_range(0.0..=max_noise_px);
                let clicks = window.map(|pose| {
                    let mut clicks = camera.project(&pose);
                    add_noise(&mut clicks, sigma, rng);
                    clicks
                });
                self.inputs.extend(window_inputs(clicks.each_ref()));
                let truth = camera.truth(&window[middle]);
                for segment in Segment::ALL {
                    let dz = truth.segment_vector(segment)[2];
                    self.targets.push(f64::from(dz > 0.0));
                    self.shares.push(dz.abs() / truth.segment_length(segment));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::tests::dyadic_pose;
    use pointlight_skeleton::{Joint, JOINT_COUNT};

    /// A clip whose frame `n` is a fixed figure moved by `n` pixels along u.
    fn clip(frames: usize) -> Vec<Points2> {
        (0..frames).map(|n| std::array::from_fn(|j| [10.0 * j as f64 + 3.0 + n as f64, (j * j) as f64 - 7.0])).collect()
    }

    #[test]
    fn inputs_ignore_where_the_person_is_and_how_large_but_not_the_motion() {
        let frames = clip(20);
        let moved: Vec<Points2> = frames.iter().map(|f| f.map(|p| [2.5 * p[0] + 100.0, 2.5 * p[1] - 40.0])).collect();
        let (a, b) = (sign_inputs(&frames, 10, 2), sign_inputs(&moved, 10, 2));
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-12);
        }
        // The middle frame has unit root-mean-square offset from its mid-hip.
        let middle = &a[2 * 2 * JOINT_COUNT..3 * 2 * JOINT_COUNT];
        let mean_square: f64 = middle.chunks(2).map(|o| o[0] * o[0] + o[1] * o[1]).sum::<f64>() / JOINT_COUNT as f64;
        assert!((mean_square - 1.0).abs() < 1e-12);
        // The figure moves 1 px a frame: the first window frame, 8 frames back, is 8 px to the left.
        let p = &frames[10];
        let (l, r) = (p[Joint::LeftHip.index()], p[Joint::RightHip.index()]);
        let hip = [(l[0] + r[0]) / 2.0, (l[1] + r[1]) / 2.0];
        let size = (p.iter().map(|q| (q[0] - hip[0]).powi(2) + (q[1] - hip[1]).powi(2)).sum::<f64>() / 12.0).sqrt();
        // Turned with the torso upright: (du, dv) -> (-dy du + dx dv, -dx du - dy dv).
        let shoulders = [
            (p[Joint::LeftShoulder.index()][0] + p[Joint::RightShoulder.index()][0]) / 2.0 - hip[0],
            (p[Joint::LeftShoulder.index()][1] + p[Joint::RightShoulder.index()][1]) / 2.0 - hip[1],
        ];
        let length = shoulders[0].hypot(shoulders[1]);
        let (dx, dy) = (shoulders[0] / length, shoulders[1] / length);
        assert!((a[0] - (middle[0] + 8.0 * dy / size)).abs() < 1e-12);
        assert!((a[1] - (middle[1] + 8.0 * dx / size)).abs() < 1e-12);
        let still = [[5.0, 5.0]; JOINT_COUNT];
        assert_eq!(sign_inputs(&[still], 0, 1), [0.0; SIGN_INPUTS]);
        assert_eq!(sign_inputs(&[[[f64::NAN, 0.0]; JOINT_COUNT]], 0, 1), [0.0; SIGN_INPUTS]);
    }

    #[test]
    fn inputs_do_not_see_the_cameras_roll_and_an_upright_figure_is_not_turned() {
        let frames = clip(20);
        let plain = sign_inputs(&frames, 10, 2);
        for angle in [0.3_f64, 1.0, std::f64::consts::FRAC_PI_2, 2.5, -2.0] {
            let (c, s) = (angle.cos(), angle.sin());
            let turned: Vec<Points2> =
                frames.iter().map(|f| f.map(|[u, v]| [c * u - s * v + 50.0, s * u + c * v - 20.0])).collect();
            for (x, y) in plain.iter().zip(&sign_inputs(&turned, 10, 2)) {
                assert!((x - y).abs() < 1e-9, "rolled by {angle}: {x} vs {y}");
            }
        }
        // A figure whose torso already points up the image (v down) keeps its offsets.
        let mut upright = [[0.0; 2]; JOINT_COUNT];
        for (j, p) in upright.iter_mut().enumerate() {
            *p = [(j % 2) as f64 * 20.0 - 10.0 + j as f64, 100.0 - 5.0 * j as f64];
        }
        for j in [Joint::LeftShoulder, Joint::RightShoulder] {
            upright[j.index()][1] = -80.0;
        }
        for j in [Joint::LeftHip, Joint::RightHip] {
            upright[j.index()] = [if j == Joint::LeftHip { 8.0 } else { -8.0 }, 0.0];
        }
        upright[Joint::LeftShoulder.index()][0] = 30.0;
        upright[Joint::RightShoulder.index()][0] = -30.0;
        let inputs = window_inputs([&upright; SIGN_WINDOW.len()]);
        let size = (upright.iter().map(|p| p[0] * p[0] + p[1] * p[1]).sum::<f64>() / 12.0).sqrt();
        for (o, p) in inputs.chunks(2).zip(upright.iter().cycle()) {
            assert!((o[0] - p[0] / size).abs() < 1e-12 && (o[1] - p[1] / size).abs() < 1e-12);
        }
    }

    #[test]
    fn the_window_steps_by_the_stride_and_stops_at_the_clips_ends() {
        let frames = clip(12);
        let by_hand = |at: [usize; 5]| window_inputs(at.map(|n| &frames[n]));
        assert_eq!(sign_inputs(&frames, 5, 1), by_hand([1, 3, 5, 7, 9]));
        assert_eq!(sign_inputs(&frames, 1, 1), by_hand([0, 0, 1, 3, 5]));
        assert_eq!(sign_inputs(&frames, 6, 2), by_hand([0, 2, 6, 10, 11]));
        assert_eq!((sign_stride(30.0), sign_stride(60.0), sign_stride(120.0), sign_stride(10.0)), (1, 2, 4, 1));
    }

    #[test]
    fn a_network_of_the_wrong_shape_is_refused() {
        assert!(SignModel::new(Mlp::new(&[SIGN_INPUTS, 4, SEGMENT_COUNT], 1).unwrap()).is_ok());
        assert!(SignModel::new(Mlp::new(&[SIGN_INPUTS + 1, 4, SEGMENT_COUNT], 1).unwrap()).is_err());
        assert!(SignModel::new(Mlp::new(&[SIGN_INPUTS, 4, 3], 1).unwrap()).is_err());
    }

    /// A window of poses of one still figure.
    fn still(variant: u32) -> SignWindow {
        [dyadic_pose(variant); SIGN_WINDOW.len()]
    }

    #[test]
    fn targets_are_the_signs_of_the_middle_frames_segments_in_the_camera_frame() {
        let windows = [still(1)];
        let (mut inputs, mut targets, mut shares) = (Vec::new(), Vec::new(), Vec::new());
        let mut views = Views { inputs: &mut inputs, targets: &mut targets, shares: &mut shares };
        views.fill(&windows, 2, 0.0, &mut ChaCha8Rng::seed_from_u64(3));
        assert_eq!(
            (inputs.len(), targets.len(), shares.len()),
            (2 * SIGN_INPUTS, 2 * SEGMENT_COUNT, 2 * SEGMENT_COUNT)
        );
        // The same draws again, by hand: an orthographic camera, then a pinhole one.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for view in 0..2 {
            let camera = if view == 0 {
                SyntheticCamera::random_orthographic(&mut rng, &windows[0])
            } else {
                SyntheticCamera::random_pinhole(&mut rng, &windows[0])
            };
            let _sigma: f64 = rng.gen_range(0.0..=0.0);
            let pose = windows[0][2];
            let truth = camera.truth(&pose);
            for segment in Segment::ALL {
                let dz = truth.segment_vector(segment)[2];
                let row = view * SEGMENT_COUNT + segment.index();
                assert_eq!(targets[row], f64::from(dz > 0.0));
                assert!((shares[row] - dz.abs() / truth.segment_length(segment)).abs() < 1e-12);
            }
            let clicks = camera.project(&pose);
            let expected = window_inputs([&clicks; SIGN_WINDOW.len()]);
            assert_eq!(&inputs[view * SIGN_INPUTS..(view + 1) * SIGN_INPUTS], &expected[..]);
        }
    }

    #[test]
    fn training_learns_the_signs_of_the_poses_it_saw() {
        let windows: Vec<SignWindow> = (0..6).map(still).collect();
        let params = SignTraining {
            hidden: 32,
            epochs: 30,
            views: 8,
            batch: 32,
            learning_rate: 3e-3,
            ..SignTraining::default()
        };
        let untrained = train_signs(&windows, &SignTraining { epochs: 0, ..params.clone() }, 5).unwrap().1;
        let (model, fit) = train_signs(&windows, &params, 5).unwrap();
        assert!(fit.accuracy > 0.9 && fit.accuracy > untrained.accuracy + 0.2, "{fit:?} vs {untrained:?}");
        assert_eq!(train_signs(&windows, &params, 5).unwrap().0, model, "the same seed gives the same bits");
    }
}
