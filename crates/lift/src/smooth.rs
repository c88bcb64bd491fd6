//! Temporal smoothing of the click tracks before lifting.
//!
//! Near d = L·s the depth |Δz| = sqrt(L² − (d/s)²) has an unbounded derivative, so a few pixels of
//! click noise on a short segment move its depth (and the frame's feasible scale) a lot. In a
//! video the tracks are smooth, so each coordinate is replaced by a Gaussian-weighted local
//! quadratic fit over neighbouring frames (Savitzky–Golay with Gaussian weights). A local
//! quadratic keeps peaks of the motion (it reproduces any quadratic track exactly, also at the
//! ends and across gaps in the frame numbers), where a plain moving average would flatten them.
//!
//! Points may weigh differently (a detector's confidence), and [`smooth_robust`] lowers the weight
//! of points far off their track, so that a detector's one-frame outlier does not drag the track.

use crate::geometry::Points2;
use crate::LiftError;
use pointlight_skeleton::JOINT_COUNT;
use rayon::prelude::*;

/// Window half-width in standard deviations: weights beyond 3σ are below 1.2 % of the peak.
const HALF_WIDTH_SIGMAS: f64 = 3.0;

/// Per-point weights of the track fits, canonical joint order: 0 for a point not seen.
pub type Weights = [f64; JOINT_COUNT];

/// Weights below this share of a full point are left out of a fit, so that a nearly rejected
/// point cannot raise a fit's degree and leave it ill-conditioned.
const MIN_WEIGHT: f64 = 1e-3;

/// How hard [`smooth_robust`] rejects points off their track.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robustness {
    /// Points further off their fit than this many residual scales are rejected.
    pub tuning: f64,
    /// Half-width in frames of the window whose median residual of the same joint is the point's
    /// residual scale (never below the clip's); 0 = the clip's alone. A local scale follows the
    /// motion: where a joint moves fast, its fit misses the peaks by more than the noise.
    pub local_frames: usize,
}

impl Robustness {
    /// For smoothing: against each point's local scale, so that clean tracks of fast motion keep
    /// their peaks (chosen on the validation subjects, docs/eval-detector.md).
    pub const SMOOTHING: Robustness = Robustness { tuning: 5.0, local_frames: 10 };
    /// For a reference that short excursions (swaps, outliers) must not pull: strict, against
    /// the clip's scale (chosen with the swap costs, [`crate::swaps`]).
    pub const REFERENCE: Robustness = Robustness { tuning: 3.5, local_frames: 0 };
}

/// Most rounds of rejection and refitting in [`smooth_robust`] (they stop when no verdict changes).
const ROBUST_ROUNDS: usize = 5;

/// Median of the length of a 2D standard normal vector (Rayleigh): turns a median residual into
/// a per-coordinate standard deviation.
const RAYLEIGH_MEDIAN: f64 = 1.177_410_022_515_474_7;

/// Floor of the residual scale in pixels: careful clicks are off by about this much, so exact
/// (synthetic) clicks of fast motion, whose fits miss by a little, do not make every miss an outlier.
const MIN_RESIDUAL_PX: f64 = 2.0;

/// Smoothed copies of `frames`. `numbers` are the frame numbers (gaps are weighted by their real
/// time distance); `sigma` is the Gaussian's standard deviation in frames, 0 = no smoothing.
pub fn smooth_tracks(frames: &[Points2], numbers: &[u64], sigma: f64) -> Result<Vec<Points2>, LiftError> {
    smooth_seen(frames, &vec![[true; JOINT_COUNT]; frames.len()], numbers, sigma)
}

/// [`smooth_tracks`] for tracks with holes: each joint's fit uses only the frames where `seen`
/// marks it, and is evaluated at those frames; unseen points are returned as given. A joint seen
/// in every frame of a window gets exactly the [`smooth_tracks`] value.
pub fn smooth_seen(
    frames: &[Points2],
    seen: &[[bool; JOINT_COUNT]],
    numbers: &[u64],
    sigma: f64,
) -> Result<Vec<Points2>, LiftError> {
    let weights: Vec<Weights> = seen.iter().map(|s| s.map(|seen| if seen { 1.0 } else { 0.0 })).collect();
    smooth_weighted(frames, &weights, numbers, sigma)
}

/// [`smooth_seen`] with each point weighted in its neighbours' fits (0 = not seen).
pub fn smooth_weighted(
    frames: &[Points2],
    weights: &[Weights],
    numbers: &[u64],
    sigma: f64,
) -> Result<Vec<Points2>, LiftError> {
    check_sigma(sigma)?;
    let mut out = frames.to_vec();
    if sigma > 0.0 {
        fit_tracks(frames, weights, numbers, sigma, Evaluate::Seen, None, &mut out);
    }
    Ok(out)
}

/// Tracks fitted by [`smooth_robust`].
#[derive(Clone, Debug, PartialEq)]
pub struct RobustFit {
    /// The fit at every frame whose window holds a point of the joint; elsewhere as given.
    pub points: Vec<Points2>,
    /// The clicks' residual standard deviation per coordinate, pixels (robust: from the median).
    pub residual_scale: f64,
    /// The weights of the last fit: the given ones, 0 for the points rejected.
    pub weights: Vec<Weights>,
}

/// [`smooth_weighted`] made robust: a point further off its track's fit than `robustness.tuning`
/// residual scales is rejected (weight 0, its fitted value then comes from its neighbours), and
/// the windows around every point whose verdict changed are fitted again, until no verdict
/// changes (at most `ROBUST_ROUNDS` times). The scales come from the plain fit. Hard rejection
/// keeps clean tracks exactly as [`smooth_weighted`] fits them, and costs a refit only where
/// something was rejected. The fit is evaluated at every frame near a seen point, also where the
/// joint itself is unseen.
pub fn smooth_robust(
    frames: &[Points2],
    weights: &[Weights],
    numbers: &[u64],
    sigma: f64,
    robustness: Robustness,
) -> Result<RobustFit, LiftError> {
    check_sigma(sigma)?;
    let mut fit = RobustFit { points: frames.to_vec(), residual_scale: MIN_RESIDUAL_PX, weights: weights.to_vec() };
    if sigma == 0.0 {
        return Ok(fit);
    }
    fit_tracks(frames, weights, numbers, sigma, Evaluate::All, None, &mut fit.points);
    let residual: Vec<Weights> = frames
        .iter()
        .zip(&fit.points)
        .zip(weights)
        .map(|((given, fitted), w)| {
            std::array::from_fn(|j| if w[j] > 0.0 { distance(given[j], fitted[j]) } else { f64::NAN })
        })
        .collect();
    let mut pooled: Vec<f64> = residual.iter().flatten().copied().filter(|r| !r.is_nan()).collect();
    fit.residual_scale = (median(&mut pooled) / RAYLEIGH_MEDIAN).max(MIN_RESIDUAL_PX);
    let limits: Vec<Weights> = (0..frames.len())
        .into_par_iter()
        .map_init(Vec::new, |local, t| {
            std::array::from_fn(|j| {
                let mut scale = fit.residual_scale;
                if robustness.local_frames > 0 {
                    let (lo, hi) = (
                        t.saturating_sub(robustness.local_frames),
                        (t + robustness.local_frames + 1).min(frames.len()),
                    );
                    local.clear();
                    local.extend(residual[lo..hi].iter().map(|r| r[j]).filter(|r| !r.is_nan()));
                    scale = scale.max(median(local) / RAYLEIGH_MEDIAN);
                }
                robustness.tuning * scale
            })
        })
        .collect();
    let half_width = HALF_WIDTH_SIGMAS * sigma;
    let mut dirty = vec![[false; JOINT_COUNT]; frames.len()];
    for _ in 0..ROBUST_ROUNDS {
        dirty.iter_mut().for_each(|d| *d = [false; JOINT_COUNT]);
        let mut changed = false;
        for t in 0..frames.len() {
            for j in (0..JOINT_COUNT).filter(|&j| weights[t][j] > 0.0) {
                let rejected = distance(frames[t][j], fit.points[t][j]) > limits[t][j];
                if rejected == (fit.weights[t][j] == 0.0) {
                    continue;
                }
                changed = true;
                fit.weights[t][j] = if rejected { 0.0 } else { weights[t][j] };
                // Every window holding frame t.
                let near = |n: &usize| (numbers[*n] as f64 - numbers[t] as f64).abs() <= half_width;
                for n in (0..t).rev().take_while(near).chain((t..frames.len()).take_while(near)) {
                    dirty[n][j] = true;
                }
            }
        }
        if !changed {
            break;
        }
        fit_tracks(frames, &fit.weights, numbers, sigma, Evaluate::All, Some(&dirty), &mut fit.points);
    }
    Ok(fit)
}

/// The check of a smoothing σ, for these functions' callers and [`crate::Options::validate`].
pub(crate) fn check_sigma(sigma: f64) -> Result<(), LiftError> {
    crate::SMOOTHING.check(sigma).map(|_| ()).map_err(|m| LiftError::parameter(format!("the track smoothing {m}")))
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The median of `values` (reordered), 0 for none.
fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let middle = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(middle, f64::total_cmp);
    *m
}

/// Where [`fit_tracks`] writes the fit.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Evaluate {
    /// At the points of positive weight.
    Seen,
    /// At every frame whose window holds a point of positive weight.
    All,
}

/// Writes each joint's local quadratic fit into `out` where `evaluate` says (and `only`, when
/// given, marks); where a window holds no point of the joint, the given point. Other entries stay.
fn fit_tracks(
    frames: &[Points2],
    weights: &[Weights],
    numbers: &[u64],
    sigma: f64,
    evaluate: Evaluate,
    only: Option<&[[bool; JOINT_COUNT]]>,
    out: &mut [Points2],
) {
    // Frames in parallel (each writes only its own entry); the offsets (σ units) and Gaussian
    // weights of a frame's window are shared by its joints.
    out.par_iter_mut().enumerate().for_each_init(
        || (Vec::new(), Vec::new()),
        |(offsets, gauss), (i, out)| {
            let centre = numbers[i];
            let offset = |j: usize| (numbers[j] as f64 - centre as f64) / sigma;
            let lo = (0..i).rev().take_while(|&j| -offset(j) <= HALF_WIDTH_SIGMAS).last().unwrap_or(i);
            let hi = (i + 1..numbers.len()).take_while(|&j| offset(j) <= HALF_WIDTH_SIGMAS).last().unwrap_or(i);
            offsets.clear();
            offsets.extend((lo..=hi).map(offset));
            gauss.clear();
            gauss.extend(offsets.iter().map(|x| (-0.5 * x * x).exp()));
            for joint in 0..JOINT_COUNT {
                if evaluate == Evaluate::Seen && weights[i][joint] < MIN_WEIGHT || only.is_some_and(|o| !o[i][joint]) {
                    continue;
                }
                let mut moments = Moments::default();
                for ((n, x), g) in (lo..=hi).zip(offsets.iter()).zip(gauss.iter()) {
                    let w = weights[n][joint];
                    if w >= MIN_WEIGHT {
                        moments.add(*x, g * w, frames[n][joint]);
                    }
                }
                out[joint] = if moments.points > 0 { moments.fit() } else { frames[i][joint] };
            }
        },
    );
}

/// Weighted sums of a local least-squares polynomial fit in the offsets x (σ units).
#[derive(Default)]
struct Moments {
    /// Σ g x^p for p = 0..4: the normal matrix is M_kl = powers[k + l].
    powers: [f64; 5],
    /// Σ g x^k y, per coordinate.
    b: [[f64; 2]; 3],
    points: usize,
}

impl Moments {
    fn add(&mut self, x: f64, g: f64, y: [f64; 2]) {
        let x2 = x * x;
        let gx = [g, g * x, g * x2, g * x2 * x, g * x2 * x2];
        for (s, v) in self.powers.iter_mut().zip(gx) {
            *s += v;
        }
        for (b, v) in self.b.iter_mut().zip(&gx[..3]) {
            b[0] += v * y[0];
            b[1] += v * y[1];
        }
        self.points += 1;
    }

    /// The fit's value at offset 0, of degree min(2, points − 1): with M a = e0, Σ_k a_k b_k.
    fn fit(&self) -> [f64; 2] {
        let n = self.points.min(3);
        let m = std::array::from_fn(|k| std::array::from_fn(|l| self.powers[k + l]));
        let a = solve(m, n);
        let value = |c: usize| (0..n).map(|k| a[k] * self.b[k][c]).sum();
        [value(0), value(1)]
    }
}

/// Solves the leading n × n block of `m` (symmetric positive definite) against e0 by Gaussian
/// elimination with partial pivoting; unused entries of the result are 0.
fn solve(mut m: [[f64; 3]; 3], n: usize) -> [f64; 3] {
    let mut b = [1.0, 0.0, 0.0];
    for col in 0..n {
        let pivot = (col..n).max_by(|&r, &s| m[r][col].abs().total_cmp(&m[s][col].abs())).expect("n ≥ 1");
        m.swap(col, pivot);
        b.swap(col, pivot);
        let (pivot_row, pivot_b) = (m[col], b[col]);
        for (row, rb) in m[col + 1..n].iter_mut().zip(&mut b[col + 1..n]) {
            let f = row[col] / pivot_row[col];
            for (x, p) in row[col..n].iter_mut().zip(&pivot_row[col..n]) {
                *x -= f * p;
            }
            *rb -= f * pivot_b;
        }
    }
    let mut a = [0.0; 3];
    for row in (0..n).rev() {
        let tail: f64 = (row + 1..n).map(|k| m[row][k] * a[k]).sum();
        a[row] = (b[row] - tail) / m[row][row];
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn track(numbers: &[u64], f: impl Fn(usize, f64) -> f64) -> Vec<Points2> {
        numbers.iter().map(|&t| std::array::from_fn(|j| [f(2 * j, t as f64), f(2 * j + 1, t as f64)])).collect()
    }

    #[test]
    fn quadratic_tracks_are_reproduced_exactly_also_at_the_ends_and_across_gaps() {
        let numbers: Vec<u64> = (0..40).chain(45..60).chain([70, 71]).collect();
        let f =
            |c: usize, t: f64| 300.0 + c as f64 * 7.0 - (c as f64 - 11.0) * 0.8 * t + 0.03 * (c as f64 + 1.0) * t * t;
        let frames = track(&numbers, f);
        for sigma in [0.7, 2.0, 5.0] {
            let smoothed = smooth_tracks(&frames, &numbers, sigma).unwrap();
            for (a, b) in smoothed.iter().zip(&frames) {
                for (p, q) in a.iter().zip(b) {
                    assert!((p[0] - q[0]).abs() < 1e-8 && (p[1] - q[1]).abs() < 1e-8, "σ {sigma}: {p:?} vs {q:?}");
                }
            }
        }
    }

    #[test]
    fn holes_in_a_joint_act_like_gaps_in_its_frame_numbers() {
        let numbers: Vec<u64> = (0..50).collect();
        let frames = track(&numbers, |c, t| (0.1 * t + c as f64).sin() * 40.0 + c as f64);
        let seen: Vec<[bool; JOINT_COUNT]> = numbers
            .iter()
            .map(|&t| std::array::from_fn(|j| !(t as usize * (j + 3)).is_multiple_of(7) || j == 5))
            .collect();
        let smoothed = smooth_seen(&frames, &seen, &numbers, 2.0).unwrap();
        for j in 0..JOINT_COUNT {
            // Reference: the joint's seen frames alone, smoothed as a track with gaps.
            let kept: Vec<usize> = (0..numbers.len()).filter(|&n| seen[n][j]).collect();
            let sub: Vec<Points2> = kept.iter().map(|&n| frames[n]).collect();
            let sub_numbers: Vec<u64> = kept.iter().map(|&n| numbers[n]).collect();
            let reference = smooth_tracks(&sub, &sub_numbers, 2.0).unwrap();
            for (r, &n) in reference.iter().zip(&kept) {
                assert!(
                    (r[j][0] - smoothed[n][j][0]).abs() < 1e-9 && (r[j][1] - smoothed[n][j][1]).abs() < 1e-9,
                    "joint {j} frame {n}"
                );
            }
            for n in (0..numbers.len()).filter(|&n| !seen[n][j]) {
                assert_eq!(smoothed[n][j], frames[n][j], "unseen points are left as given");
            }
        }
        // Joint 5 is seen everywhere: exactly the plain smoother.
        let plain = smooth_tracks(&frames, &numbers, 2.0).unwrap();
        assert!(plain.iter().zip(&smoothed).all(|(a, b)| a[5] == b[5]));
    }

    #[test]
    fn noise_on_a_still_track_shrinks_like_an_average_over_the_window() {
        let numbers: Vec<u64> = (0..400).collect();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let frames: Vec<Points2> =
            numbers.iter().map(|_| std::array::from_fn(|_| [rng.gen_range(-1.0..1.0), 0.0])).collect();
        let variance = |v: &[Points2]| v[20..380].iter().map(|p| p[0][0] * p[0][0]).sum::<f64>() / 360.0;
        let smoothed = smooth_tracks(&frames, &numbers, 4.0).unwrap();
        // Raw variance 1/3; a Gaussian window of σ = 4 averages about 2√π·4 ≈ 14 frames (a quadratic
        // fit keeps somewhat more): the variance must fall well below a fifth.
        assert!(variance(&smoothed) < variance(&frames) / 5.0, "{} vs {}", variance(&smoothed), variance(&frames));
    }

    #[test]
    fn zero_sigma_is_the_identity_and_bad_sigmas_are_rejected() {
        let numbers = [3, 4, 9];
        let frames = track(&numbers, |c, t| (c as f64 * t).sin());
        assert_eq!(smooth_tracks(&frames, &numbers, 0.0).unwrap(), frames);
        // Isolated frames (further apart than 3σ) keep their clicks.
        let lone = smooth_tracks(&frames, &numbers, 0.3).unwrap();
        assert_eq!(lone, frames);
        assert!(smooth_tracks(&frames, &numbers, -1.0).is_err());
        assert!(smooth_tracks(&frames, &numbers, f64::NAN).is_err());
    }

    /// The value at 0 of the least-squares quadratic through (x, y) with weights g, by the 3 × 3
    /// normal equations solved with Cramer's rule.
    fn cramer_quadratic_at_zero(x: &[f64], g: &[f64], y: &[f64]) -> f64 {
        let s = |k: i32| x.iter().zip(g).map(|(x, g)| g * x.powi(k)).sum::<f64>();
        let t = |k: i32| x.iter().zip(g).zip(y).map(|((x, g), y)| g * x.powi(k) * y).sum::<f64>();
        let det = |m: [[f64; 3]; 3]| {
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        };
        let m = [[s(0), s(1), s(2)], [s(1), s(2), s(3)], [s(2), s(3), s(4)]];
        let mut m0 = m;
        for (row, k) in m0.iter_mut().zip(0..) {
            row[0] = t(k);
        }
        det(m0) / det(m)
    }

    #[test]
    fn filter_matches_a_brute_force_least_squares_fit() {
        // Fit value at 0 of a weighted quadratic through 7 points, by the 3 × 3 normal equations
        // solved with Cramer's rule, against the filter.
        let x = [-2.5, -1.5, -0.5, 0.0, 0.7, 1.9, 2.6];
        let y = [1.0, -2.0, 0.5, 3.0, 2.2, -1.0, 4.0];
        let mut moments = Moments::default();
        for (x, y) in x.iter().zip(&y) {
            moments.add(*x, (-0.5 * x * x).exp(), [*y, -*y]);
        }
        let g: Vec<f64> = x.iter().map(|x: &f64| (-0.5 * x * x).exp()).collect();
        let expected = cramer_quadratic_at_zero(&x, &g, &y);
        let got = moments.fit();
        assert!((got[0] - expected).abs() < 1e-10 && (got[1] + expected).abs() < 1e-10, "{got:?} vs {expected}");
    }

    #[test]
    fn robust_fit_rejects_a_far_point_and_leaves_clean_tracks_as_the_plain_fit() {
        let numbers: Vec<u64> = (0..120).collect();
        let truth = track(&numbers, |c, t| 300.0 + 40.0 * (0.05 * t + c as f64).sin() + c as f64);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let noisy: Vec<Points2> = truth
            .iter()
            .map(|f| f.map(|p| [p[0] + rng.gen_range(-2.0..2.0), p[1] + rng.gen_range(-2.0..2.0)]))
            .collect();
        let weights = vec![[1.0; JOINT_COUNT]; noisy.len()];
        for robustness in [Robustness::SMOOTHING, Robustness::REFERENCE] {
            let clean = smooth_robust(&noisy, &weights, &numbers, 3.0, robustness).unwrap();
            assert_eq!(clean.points, smooth_weighted(&noisy, &weights, &numbers, 3.0).unwrap(), "nothing rejected");
            assert!(clean.weights.iter().flatten().all(|w| *w == 1.0));
            let mut hit = noisy.clone();
            hit[60][4][0] += 80.0;
            let plain = smooth_weighted(&hit, &weights, &numbers, 3.0).unwrap();
            let robust = smooth_robust(&hit, &weights, &numbers, 3.0, robustness).unwrap();
            assert_eq!(robust.weights[60][4], 0.0, "the far point is rejected");
            assert_eq!(robust.weights.iter().flatten().filter(|w| **w == 0.0).count(), 1, "and only it");
            assert!((plain[60][4][0] - truth[60][4][0]).abs() > 10.0, "the plain fit is dragged");
            for t in 50..70 {
                assert!((robust.points[t][4][0] - clean.points[t][4][0]).abs() < 1.5, "frame {t}");
            }
        }
    }

    #[test]
    fn weighted_fit_matches_a_brute_force_weighted_least_squares_fit() {
        // The weighted quadratic through 6 points by the normal equations solved with Cramer's rule.
        let x = [-2.0, -1.1, -0.3, 0.4, 1.2, 2.5];
        let y = [2.0, -1.0, 0.5, 1.0, 3.2, -2.0];
        let w = [0.2, 1.0, 0.7, 0.05, 0.9, 0.4];
        let mut moments = Moments::default();
        for ((x, y), w) in x.iter().zip(&y).zip(&w) {
            moments.add(*x, w * (-0.5 * x * x).exp(), [*y, 0.0]);
        }
        let g: Vec<f64> = x.iter().zip(&w).map(|(x, w): (&f64, &f64)| w * (-0.5 * x * x).exp()).collect();
        let expected = cramer_quadratic_at_zero(&x, &g, &y);
        assert!((moments.fit()[0] - expected).abs() < 1e-10, "{:?} vs {expected}", moments.fit());
    }
}
