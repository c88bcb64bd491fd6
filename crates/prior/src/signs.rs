//! The depth-sign model: from one frame's 2D joints, each segment's chance of pointing towards
//! the camera (its end nearer than its start).
//!
//! The GMMs score 3D poses; this scores the 2D evidence directly, learned from the same training
//! poses seen through random cameras with click noise (`camera`), so it also learns how each
//! sign looks once projected. lift adds its log-odds to the prior's terms, weighted.

use crate::camera::{add_noise, Camera};
use crate::info::{SignFit, SignTraining};
use pointlight_mlp::{log_sigmoid, Mlp, MlpError};
use pointlight_skeleton::pose2d::Points2;
use pointlight_skeleton::{Joint, Pose, Segment, JOINT_COUNT, SEGMENT_COUNT};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Inputs of the network: the 12 joints' normalised image offsets (u, v per joint).
pub const SIGN_INPUTS: usize = 2 * JOINT_COUNT;
/// A segment's sign counts in the training accuracy when its depth extent exceeds this share of
/// its length (nearly flat segments have no meaningful sign).
const COUNTED_DEPTH_SHARE: f64 = 0.3;
/// Frames the network runs on at once: bounds the activations' memory on long clips.
const CHUNK_ROWS: usize = 1024;

/// The network's inputs for one frame: each joint's image offset (pixels, v down) from the
/// mid-hip, over the offsets' root-mean-square size, so that neither image position nor scale
/// matters. A frame of coincident or non-finite points gives zeros (no evidence).
pub fn sign_inputs(points: &Points2) -> [f64; SIGN_INPUTS] {
    let (l, r) = (points[Joint::LeftHip.index()], points[Joint::RightHip.index()]);
    let centre = [(l[0] + r[0]) / 2.0, (l[1] + r[1]) / 2.0];
    let offsets = points.map(|p| [p[0] - centre[0], p[1] - centre[1]]);
    let size = (offsets.iter().map(|o| o[0] * o[0] + o[1] * o[1]).sum::<f64>() / JOINT_COUNT as f64).sqrt();
    if !(size.is_finite() && size > 0.0) {
        return [0.0; SIGN_INPUTS];
    }
    let mut out = [0.0; SIGN_INPUTS];
    for (o, v) in out.iter_mut().zip(offsets.as_flattened()) {
        *o = v / size;
    }
    out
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

    /// Per frame, each segment's log-odds of pointing towards the camera (canonical order);
    /// [`sign_log_probability`] turns one into either sign's log-probability.
    pub fn logits(&self, frames: &[Points2]) -> Vec<[f64; SEGMENT_COUNT]> {
        let mut out = vec![[0.0; SEGMENT_COUNT]; frames.len()];
        let mut inputs = Vec::with_capacity(CHUNK_ROWS.min(frames.len()) * SIGN_INPUTS);
        for (frames, out) in frames.chunks(CHUNK_ROWS).zip(out.chunks_mut(CHUNK_ROWS)) {
            inputs.clear();
            inputs.extend(frames.iter().flat_map(sign_inputs));
            self.net.forward(&inputs, out.as_flattened_mut());
        }
        out
    }
}

/// log p(sign) of one segment from its logit: `towards` the camera, or away.
pub fn sign_log_probability(logit: f64, towards: bool) -> f64 {
    log_sigmoid(if towards { logit } else { -logit })
}

/// Fits the sign network on `poses` (world frame), each seen through `views` fresh random cameras
/// per epoch (orthographic and pinhole alternately) with up to `max_noise_px` of click noise.
pub(crate) fn train_signs(poses: &[Pose], params: &SignTraining, seed: u64) -> Result<(SignModel, SignFit), MlpError> {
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
        views.fill(poses, params.views, params.max_noise_px, &mut rng);
    };
    let reports = pointlight_mlp::train(&mut net, &mlp_params, &mut fill, &mut |_| {})?;
    let (mut inputs, mut targets) = (Vec::new(), Vec::new());
    let mut views = Views { inputs: &mut inputs, targets: &mut targets, shares: &mut shares };
    views.fill(poses, 1, params.max_noise_px, &mut ChaCha8Rng::seed_from_u64(!seed));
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

/// Training rows: the network's inputs, its targets (1 where the segment points towards the
/// camera) and each segment's |Δz| / length, one row per pose and view.
struct Views<'a> {
    inputs: &'a mut Vec<f64>,
    targets: &'a mut Vec<f64>,
    shares: &'a mut Vec<f64>,
}

impl Views<'_> {
    /// Replaces the rows with `views` projections of every pose, orthographic and pinhole cameras
    /// alternately, with up to `max_noise_px` of click noise.
    fn fill(&mut self, poses: &[Pose], views: usize, max_noise_px: f64, rng: &mut ChaCha8Rng) {
        self.inputs.clear();
        self.targets.clear();
        self.shares.clear();
        for view in 0..views {
            for pose in poses {
                let clip = std::slice::from_ref(pose);
                let camera = if view % 2 == 0 {
                    Camera::random_orthographic(rng, clip)
                } else {
                    Camera::random_pinhole(rng, clip)
                };
                let mut clicks = camera.project(pose);
                add_noise(&mut clicks, rng.gen_range(0.0..=max_noise_px), rng);
                self.inputs.extend(sign_inputs(&clicks));
                let truth = camera.truth(pose);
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

    #[test]
    fn inputs_ignore_where_the_person_is_and_how_large() {
        let points: Points2 = std::array::from_fn(|j| [10.0 * j as f64 + 3.0, (j * j) as f64 - 7.0]);
        let moved: Points2 = points.map(|p| [2.5 * p[0] + 100.0, 2.5 * p[1] - 40.0]);
        let (a, b) = (sign_inputs(&points), sign_inputs(&moved));
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-12);
        }
        // Unit root-mean-square offset from the mid-hip.
        let mean_square: f64 = a.chunks(2).map(|o| o[0] * o[0] + o[1] * o[1]).sum::<f64>() / JOINT_COUNT as f64;
        assert!((mean_square - 1.0).abs() < 1e-12);
        assert_eq!(sign_inputs(&[[5.0, 5.0]; JOINT_COUNT]), [0.0; SIGN_INPUTS]);
        assert_eq!(sign_inputs(&[[f64::NAN, 0.0]; JOINT_COUNT]), [0.0; SIGN_INPUTS]);
    }

    #[test]
    fn a_network_of_the_wrong_shape_is_refused() {
        assert!(SignModel::new(Mlp::new(&[SIGN_INPUTS, 4, SEGMENT_COUNT], 1).unwrap()).is_ok());
        assert!(SignModel::new(Mlp::new(&[SIGN_INPUTS + 1, 4, SEGMENT_COUNT], 1).unwrap()).is_err());
        assert!(SignModel::new(Mlp::new(&[SIGN_INPUTS, 4, 3], 1).unwrap()).is_err());
    }

    #[test]
    fn targets_are_the_signs_of_the_segments_depth_in_the_camera_frame() {
        let poses = [dyadic_pose(1)];
        let (mut inputs, mut targets, mut shares) = (Vec::new(), Vec::new(), Vec::new());
        let mut views = Views { inputs: &mut inputs, targets: &mut targets, shares: &mut shares };
        views.fill(&poses, 2, 0.0, &mut ChaCha8Rng::seed_from_u64(3));
        assert_eq!(
            (inputs.len(), targets.len(), shares.len()),
            (2 * SIGN_INPUTS, 2 * SEGMENT_COUNT, 2 * SEGMENT_COUNT)
        );
        // The same draws again, by hand: an orthographic camera, then a pinhole one.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for (view, camera) in [0, 1].into_iter().map(|v| {
            let camera = if v == 0 {
                Camera::random_orthographic(&mut rng, &poses)
            } else {
                Camera::random_pinhole(&mut rng, &poses)
            };
            let mut clicks = camera.project(&poses[0]);
            add_noise(&mut clicks, rng.gen_range(0.0..=0.0), &mut rng);
            (v, camera)
        }) {
            let truth = camera.truth(&poses[0]);
            for segment in Segment::ALL {
                let dz = truth.segment_vector(segment)[2];
                let row = view * SEGMENT_COUNT + segment.index();
                assert_eq!(targets[row], f64::from(dz > 0.0));
                assert!((shares[row] - dz.abs() / truth.segment_length(segment)).abs() < 1e-12);
            }
            let expected = sign_inputs(&camera.project(&poses[0]));
            assert_eq!(&inputs[view * SIGN_INPUTS..(view + 1) * SIGN_INPUTS], &expected[..]);
        }
    }

    #[test]
    fn training_learns_the_signs_of_the_poses_it_saw() {
        let poses: Vec<Pose> = (0..6).map(dyadic_pose).collect();
        let params = SignTraining {
            hidden: 32,
            epochs: 30,
            views: 8,
            batch: 32,
            learning_rate: 3e-3,
            ..SignTraining::default()
        };
        let untrained = train_signs(&poses, &SignTraining { epochs: 0, ..params.clone() }, 5).unwrap().1;
        let (model, fit) = train_signs(&poses, &params, 5).unwrap();
        assert!(fit.accuracy > 0.9 && fit.accuracy > untrained.accuracy + 0.2, "{fit:?} vs {untrained:?}");
        assert_eq!(train_signs(&poses, &params, 5).unwrap().0, model, "the same seed gives the same bits");
    }
}
