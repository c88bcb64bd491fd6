//! Left/right label swaps in detector output, found on the 2D tracks before lifting.
//!
//! A 2D detector sometimes reports a limb's left joints as the right ones for a few frames (an
//! "inversion" in Ronchi and Perona's taxonomy of keypoint errors). Such an excursion is short,
//! so a robust fit of each track ([`smooth_robust`]) follows the true joint through it, and in a
//! swapped frame the clicks fit that reference better with the labels exchanged back. Each group
//! of side pairs (the arms: shoulders, elbows, wrists; the legs: hips, knees, ankles) gets a hidden
//! state per frame, the set of its pairs whose labels are exchanged, and a Viterbi pass picks the
//! states: a robust (truncated) Gaussian cost of each relabelled point against the reference,
//! plus a cost for each frame spent swapped and for each change of state, so that a pair whose
//! two joints lie close together in the image keeps its labels.

use crate::geometry::Points2;
use crate::smooth::{smooth_robust, Robustness, Weights};
use crate::LiftError;
use pointlight_skeleton::JOINT_COUNT;

/// The left joint of each side pair of a group (its mirror is the next joint in canonical order).
const GROUPS: [[usize; 3]; 2] = [[0, 2, 4], [6, 8, 10]];

/// States of a group: the subsets of its three pairs whose labels are exchanged.
const STATES: usize = 8;

/// Standard deviation in frames of the reference fit: the track smoothing's default.
const REFERENCE_SIGMA: f64 = crate::DEFAULT_SMOOTHING;

/// A point's cost saturates this many residual scales away from the reference, so that one far
/// outlier cannot buy a swap of its pair.
const TRUNCATION: f64 = 6.0;

/// Cost of each frame with some pair of a group exchanged, in the units of the point cost
/// (squared residual scales / 2): swaps are rare.
const SWAPPED_FRAME_COST: f64 = 2.0;

/// Cost of each change of a group's state. The three costs were chosen on the validation subjects
/// for swap precision and recall together (about 90 % each there).
const SWITCH_COST: f64 = 3.0;

/// Joints whose labels were exchanged with their mirror's, per frame (both joints of each pair).
pub type Relabelled = [bool; JOINT_COUNT];

/// The label swaps of each frame of `frames` (pixels, NaN where unseen; `weights` 0 there, else
/// the point's weight in the fits), `numbers` the frame numbers.
pub fn find_swaps(frames: &[Points2], weights: &[Weights], numbers: &[u64]) -> Result<Vec<Relabelled>, LiftError> {
    let reference = smooth_robust(frames, weights, numbers, REFERENCE_SIGMA, Robustness::REFERENCE)?;
    let scale = reference.residual_scale;
    // An unseen point costs nothing in either labelling; a point given a label whose track has
    // no fit nearby (never seen there) costs the most, so that it is not moved there for free.
    let point_cost = |given: [f64; 2], expected: [f64; 2]| {
        if given[0].is_nan() {
            return 0.0;
        }
        let d2 = ((given[0] - expected[0]).powi(2) + (given[1] - expected[1]).powi(2)) / (scale * scale);
        0.5 * if d2.is_nan() { TRUNCATION * TRUNCATION } else { d2.min(TRUNCATION * TRUNCATION) }
    };
    let mut relabelled = vec![[false; JOINT_COUNT]; frames.len()];
    let mut back = vec![[0u8; STATES]; frames.len()];
    for group in GROUPS {
        let emission = |t: usize, state: usize| -> f64 {
            let (given, expected) = (&frames[t], &reference.points[t]);
            group
                .iter()
                .enumerate()
                .map(|(k, &left)| {
                    let (l, r) = if state >> k & 1 == 1 { (left + 1, left) } else { (left, left + 1) };
                    point_cost(given[l], expected[left]) + point_cost(given[r], expected[left + 1])
                })
                .sum()
        };
        let mut cost = [0.0; STATES];
        for (t, back) in back.iter_mut().enumerate() {
            let mut next = [0.0; STATES];
            for (state, (next, back)) in next.iter_mut().zip(back.iter_mut()).enumerate() {
                // Staying is tried first, so that a tie keeps the state.
                let (mut best, mut from) = (cost[state], state);
                for (previous, c) in cost.iter().enumerate() {
                    if c + SWITCH_COST < best {
                        (best, from) = (c + SWITCH_COST, previous);
                    }
                }
                let swapped = if state == 0 { 0.0 } else { SWAPPED_FRAME_COST };
                *next = best + swapped + emission(t, state);
                *back = from as u8;
            }
            if t == 0 {
                // The clip starts in any state at the cost of entering it.
                for (state, n) in next.iter_mut().enumerate() {
                    *n = emission(0, state) + if state == 0 { 0.0 } else { SWAPPED_FRAME_COST + SWITCH_COST };
                }
            }
            cost = next;
        }
        let mut state = (0..STATES).min_by(|&a, &b| cost[a].total_cmp(&cost[b])).unwrap_or(0);
        for t in (0..frames.len()).rev() {
            for (k, &left) in group.iter().enumerate() {
                if state >> k & 1 == 1 {
                    relabelled[t][left] = true;
                    relabelled[t][left + 1] = true;
                }
            }
            state = back[t][state] as usize;
        }
    }
    Ok(relabelled)
}

/// Exchanges the entries of each relabelled pair.
pub fn undo_swaps<T>(values: &mut [T; JOINT_COUNT], relabelled: &Relabelled) {
    for left in (0..JOINT_COUNT).step_by(2) {
        if relabelled[left] {
            values.swap(left, left + 1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_distr::{Distribution, Normal};

    /// A walking-like clip: each joint on its own smooth path, left and right joints apart.
    fn clip(frames: usize) -> Vec<Points2> {
        (0..frames)
            .map(|t| {
                let t = t as f64 / 30.0;
                std::array::from_fn(|j| {
                    let side = if j % 2 == 0 { -1.0 } else { 1.0 };
                    let phase = side * std::f64::consts::FRAC_PI_2 + j as f64;
                    [
                        400.0 + side * 40.0 + 60.0 * (5.0 * t + phase).sin(),
                        200.0 + 30.0 * j as f64 + 10.0 * (3.0 * t).cos(),
                    ]
                })
            })
            .collect()
    }

    #[test]
    fn planted_swaps_are_found_and_clean_tracks_are_left_alone() {
        let truth = clip(300);
        let numbers: Vec<u64> = (0..300).collect();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let normal = Normal::new(0.0, 3.0).unwrap();
        let mut noisy: Vec<Points2> =
            truth.iter().map(|f| f.map(|p| [p[0] + normal.sample(&mut rng), p[1] + normal.sample(&mut rng)])).collect();
        let weights = vec![[1.0; JOINT_COUNT]; noisy.len()];
        let clean = find_swaps(&noisy, &weights, &numbers).unwrap();
        assert!(clean.iter().all(|r| r.iter().all(|x| !x)), "no swaps in clean tracks");
        // Plant swaps: wrists for 2 frames, a whole leg for 3, a knee pair for 1.
        let mut planted = vec![[false; JOINT_COUNT]; noisy.len()];
        for (start, len, pairs) in [(40, 2, vec![4]), (120, 3, vec![6, 8, 10]), (200, 1, vec![8])] {
            for frame in &mut planted[start..start + len] {
                for &left in &pairs {
                    frame[left] = true;
                    frame[left + 1] = true;
                }
            }
        }
        for (frame, swap) in noisy.iter_mut().zip(&planted) {
            undo_swaps(frame, swap);
        }
        // A far outlier on one joint is not a swap.
        noisy[250][4][0] += 150.0 * if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
        let found = find_swaps(&noisy, &weights, &numbers).unwrap();
        assert_eq!(found, planted);
    }

    #[test]
    fn undoing_twice_restores_the_labels() {
        let mut values: [usize; JOINT_COUNT] = std::array::from_fn(|j| j);
        let mut swap = [false; JOINT_COUNT];
        swap[4] = true;
        swap[5] = true;
        undo_swaps(&mut values, &swap);
        assert_eq!(values[4..6], [5, 4]);
        undo_swaps(&mut values, &swap);
        assert_eq!(values, std::array::from_fn(|j| j));
    }
}
