//! Second-order refinement of a sequence's depth signs: motion keeps its velocity.
//!
//! The DP charges travel between consecutive frames only, so it cannot tell a segment that
//! swings through the image plane from one that touches it and turns back: both look the same in
//! 2D and travel the same. Only the first keeps its depth velocity. This pass adds the joints'
//! squared acceleration, weighted by `weight`, to the DP's objective and lowers the sum by block
//! coordinate descent: for each segment in turn, with every other sign held, a Viterbi over pairs
//! of consecutive signs finds that segment's best sign sequence exactly. Sweeps repeat until no
//! sign changes (at most [`MAX_SWEEPS`]); each step can only lower the objective.

use crate::pattern::SignPattern;
use crate::sequence::{path_cost, travel_of, TravelNorm, ALL_JOINTS};
use crate::{FrameCandidates, FrameScores};
use pointlight_skeleton::{Pose, Segment, JOINT_COUNT};

/// Sweeps over the eleven segments at most; in practice the signs settle after two.
pub const MAX_SWEEPS: usize = 3;

/// Sum over `joints` of the squared second difference of three consecutive root-relative poses.
pub fn acceleration(a: &Pose, b: &Pose, c: &Pose, joints: &[usize]) -> f64 {
    let mut sum = 0.0;
    for &j in joints {
        for k in 0..3 {
            let d = a.points[j][k] - 2.0 * b.points[j][k] + c.points[j][k];
            sum += d * d;
        }
    }
    sum
}

/// The refined objective: the DP's [`path_cost`] plus `weight` × the acceleration of every inner frame.
pub fn steady_cost(
    frames: &[FrameCandidates],
    scores: &[FrameScores],
    (alpha, norm, weight): (f64, TravelNorm, f64),
    path: &[SignPattern],
) -> f64 {
    let poses: Vec<Pose> = frames.iter().zip(path).map(|(f, c)| f.pose(*c)).collect();
    let accel: f64 = poses.windows(3).map(|w| acceleration(&w[0], &w[1], &w[2], &ALL_JOINTS)).sum();
    path_cost(frames, scores, alpha, norm, path) + weight * accel
}

/// Buffers of one segment's pass, allocated once per call.
struct Pass {
    poses: Vec<[Pose; 2]>,
    unary: Vec<[f64; 2]>,
    /// Best predecessor state (sign at t − 2, sign at t − 1) of each state (t − 1, t), as `2a + b`.
    back: Vec<[u8; 4]>,
    signs: Vec<usize>,
}

impl Pass {
    /// The best signs of `segment` with the rest of `path` held; returns whether any changed.
    /// Only the joints the segment's sign moves enter the sums: the others add the same to every
    /// choice and cannot change it.
    fn run(
        &mut self,
        frames: &[FrameCandidates],
        scores: &[FrameScores],
        (alpha, norm, weight): (f64, TravelNorm, f64),
        segment: Segment,
        path: &mut [SignPattern],
    ) -> bool {
        let n = path.len();
        let mut moves = [false; JOINT_COUNT];
        for t in 0..n {
            let options = [0, 1].map(|bit| path[t].with_sign(segment, bit));
            self.poses[t] = options.map(|c| frames[t].pose(c));
            self.unary[t] = options.map(|c| -alpha * scores[t].log_prior(c));
            for (j, m) in moves.iter_mut().enumerate() {
                *m |= self.poses[t][0].points[j] != self.poses[t][1].points[j];
            }
        }
        let mut joints = [0; JOINT_COUNT];
        let mut count = 0;
        for j in (0..JOINT_COUNT).filter(|&j| moves[j]) {
            joints[count] = j;
            count += 1;
        }
        let joints = &joints[..count];
        let (poses, unary) = (&self.poses, &self.unary);
        let moved = |t: usize, a: usize, b: usize| travel_of(&poses[t - 1][a], &poses[t][b], norm, joints);
        let bend = |t: usize, a: usize, b: usize, c: usize| {
            acceleration(&poses[t - 2][a], &poses[t - 1][b], &poses[t][c], joints)
        };
        // cost[2a + b]: the best objective of frames 0..=t with sign a at t − 1 and b at t.
        let mut cost = [0.0; 4];
        for (state, c) in cost.iter_mut().enumerate() {
            let (a, b) = (state >> 1, state & 1);
            *c = unary[0][a] + unary[1][b] + moved(1, a, b);
        }
        for (t, unary_t) in unary.iter().enumerate().skip(2) {
            let mut next = [f64::INFINITY; 4];
            for (state, slot) in next.iter_mut().enumerate() {
                let (b, c) = (state >> 1, state & 1);
                let (best, from) = [0, 1]
                    .map(|a| (cost[2 * a + b] + weight * bend(t, a, b, c), 2 * a + b))
                    .into_iter()
                    .fold((f64::INFINITY, 0), |best, x| if x.0 < best.0 { x } else { best });
                *slot = best + unary_t[c] + moved(t, b, c);
                self.back[t][state] = from as u8;
            }
            cost = next;
        }
        let mut state = (0..4).fold(0, |best, s| if cost[s] < cost[best] { s } else { best });
        for t in (1..n).rev() {
            self.signs[t] = state & 1;
            self.signs[t - 1] = state >> 1;
            if t >= 2 {
                state = usize::from(self.back[t][state]);
            }
        }
        let mut changed = false;
        for (config, &bit) in path.iter_mut().zip(&self.signs) {
            let refined = config.with_sign(segment, bit);
            changed |= refined != *config;
            *config = refined;
        }
        changed
    }
}

/// The sequence search's path: the DP's ([`crate::sequence::best_path`]), refined by
/// [`refine_path`] with the options' steadiness.
pub fn sequence_path(frames: &[FrameCandidates], scores: &[FrameScores], options: &crate::Options) -> Vec<SignPattern> {
    let mut path = crate::sequence::best_path(frames, scores, options.alpha, options.travel);
    refine_path(frames, scores, (options.alpha, options.travel, options.steadiness), &mut path);
    path
}

/// Lowers [`steady_cost`] of `path` by sweeps of exact one-segment steps (see the module docs).
/// Paths of fewer than three frames have no acceleration and are left as they are.
pub fn refine_path(
    frames: &[FrameCandidates],
    scores: &[FrameScores],
    objective: (f64, TravelNorm, f64),
    path: &mut [SignPattern],
) {
    let n = path.len();
    if n < 3 || objective.2 == 0.0 {
        return;
    }
    let zero = Pose::new([[0.0; 3]; JOINT_COUNT]);
    let mut pass =
        Pass { poses: vec![[zero; 2]; n], unary: vec![[0.0; 2]; n], back: vec![[0; 4]; n], signs: vec![0; n] };
    for _ in 0..MAX_SWEEPS {
        let mut changed = false;
        for segment in Segment::ALL {
            changed |= pass.run(frames, scores, objective, segment, path);
        }
        if !changed {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sequence::tests::swinging_clip;
    use crate::Camera;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn acceleration_is_the_squared_second_difference() {
        let line = |x: f64| Pose::new([[x, 2.0 * x, -x]; JOINT_COUNT]);
        assert_eq!(acceleration(&line(0.0), &line(1.0), &line(2.0), &ALL_JOINTS), 0.0, "constant velocity");
        // Only the z of one joint bends: (0.1 − 2·0 + 0.1)² = 0.04.
        let (a, b, mut c) = (line(0.0), line(0.0), line(0.0));
        let mut a2 = a;
        a2.points[3][2] = 0.1;
        c.points[3][2] = 0.1;
        assert!((acceleration(&a2, &b, &c, &ALL_JOINTS) - 0.04).abs() < 1e-15);
        assert_eq!(acceleration(&a2, &b, &c, &[0, 1, 2, 4]), 0.0, "joint 3 left out");
    }

    /// One segment's pass finds the best of all 2ⁿ sign sequences of that segment with the rest
    /// held, by the objective evaluated directly.
    #[test]
    fn one_segment_pass_equals_brute_force_over_its_signs() {
        let n = 7;
        for (camera, seed) in [(Camera::Orthographic, 3), (Camera::Pinhole { focal: 900.0 }, 11)] {
            let (frames, scores) = swinging_clip(n, 0.3, camera, seed);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let start: Vec<SignPattern> = (0..n).map(|_| SignPattern::from_index(rng.gen_range(0..2048))).collect();
            for segment in [Segment::RightForearm, Segment::LeftShin, Segment::Torso] {
                for objective in [(0.05, TravelNorm::SquaredDistance, 2.0), (0.05, TravelNorm::Distance, 0.5)] {
                    let brute = (0..1usize << n)
                        .map(|bits| {
                            let path: Vec<SignPattern> =
                                start.iter().enumerate().map(|(t, c)| c.with_sign(segment, (bits >> t) & 1)).collect();
                            (steady_cost(&frames, &scores, objective, &path), path)
                        })
                        .min_by(|a, b| a.0.total_cmp(&b.0))
                        .unwrap();
                    let mut path = start.clone();
                    let zero = Pose::new([[0.0; 3]; JOINT_COUNT]);
                    let mut pass = Pass {
                        poses: vec![[zero; 2]; n],
                        unary: vec![[0.0; 2]; n],
                        back: vec![[0; 4]; n],
                        signs: vec![0; n],
                    };
                    pass.run(&frames, &scores, objective, segment, &mut path);
                    let got = steady_cost(&frames, &scores, objective, &path);
                    assert!((got - brute.0).abs() < 1e-9 * brute.0.abs().max(1.0), "{segment:?}: {got} vs {}", brute.0);
                }
            }
        }
    }

    #[test]
    fn refinement_never_raises_the_objective_and_a_zero_weight_keeps_the_path() {
        let (frames, scores) = swinging_clip(40, 0.3, Camera::Orthographic, 5);
        let dp = crate::sequence::best_path(&frames, &scores, 0.05, TravelNorm::SquaredDistance);
        let mut kept = dp.clone();
        refine_path(&frames, &scores, (0.05, TravelNorm::SquaredDistance, 0.0), &mut kept);
        assert_eq!(kept, dp);
        let mut changed = 0;
        for weight in [0.5, 2.0, 8.0] {
            let objective = (0.05, TravelNorm::SquaredDistance, weight);
            let mut refined = dp.clone();
            refine_path(&frames, &scores, objective, &mut refined);
            changed += refined.iter().zip(&dp).filter(|(a, b)| a != b).count();
            let (before, after) =
                (steady_cost(&frames, &scores, objective, &dp), steady_cost(&frames, &scores, objective, &refined));
            assert!(after <= before + 1e-9, "weight {weight}: {after} > {before}");
        }
        assert!(changed > 0, "the acceleration moved no frame's signs: the test would not see a wrong step");
    }
}
