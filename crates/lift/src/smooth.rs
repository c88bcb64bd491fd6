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

/// Window half-width in standard deviations: weights beyond 3σ are below 1.2 % of the peak.
const HALF_WIDTH_SIGMAS: f64 = 3.0;

/// Per-point weights of the track fits, canonical joint order: 0 for a point not seen.
pub type Weights = [f64; JOINT_COUNT];

/// Weights below this share of a full point are left out of a fit, so that a nearly rejected
/// point cannot raise a fit's degree and leave it ill-conditioned.
const MIN_WEIGHT: f64 = 1e-3;

/// Tukey's biweight constant of [`smooth_robust`], in residual scales: 95 % efficiency on Gaussian
/// noise, i.e. clean tracks keep almost all their weight.
pub const ROBUST_TUNING: f64 = 4.685;

/// Reweighting rounds of [`smooth_robust`] after the plain fit (as in LOWESS).
const ROBUST_ROUNDS: usize = 3;

/// Median of the length of a 2D standard normal vector (Rayleigh): turns a median residual into
/// a per-coordinate standard deviation.
const RAYLEIGH_MEDIAN: f64 = 1.177_410_022_515_474_7;

/// Floor of the residual scale in pixels, so that exact clicks do not make every deviation an outlier.
const MIN_RESIDUAL_PX: f64 = 0.5;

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
        fit_tracks(frames, weights, numbers, sigma, Evaluate::Seen, &mut out);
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
    /// The weights of the last fit: the given ones times each point's biweight.
    pub weights: Vec<Weights>,
}

/// [`smooth_weighted`] made robust: after a plain fit, each point's weight is multiplied by
/// Tukey's biweight of its residual (in units of [`ROBUST_TUNING`] residual scales), and the
/// tracks are fitted again, [`ROBUST_ROUNDS`] times. A point far off its track ends with weight
/// 0, and its fitted value comes from its neighbours. The fit is evaluated at every frame near a
/// seen point, also where the joint itself is unseen.
pub fn smooth_robust(
    frames: &[Points2],
    weights: &[Weights],
    numbers: &[u64],
    sigma: f64,
) -> Result<RobustFit, LiftError> {
    check_sigma(sigma)?;
    let mut fit = RobustFit { points: frames.to_vec(), residual_scale: MIN_RESIDUAL_PX, weights: weights.to_vec() };
    if sigma == 0.0 {
        return Ok(fit);
    }
    fit_tracks(frames, weights, numbers, sigma, Evaluate::All, &mut fit.points);
    let mut residuals = Vec::with_capacity(frames.len() * JOINT_COUNT);
    for _ in 0..ROBUST_ROUNDS {
        residuals.clear();
        for ((given, fitted), w) in frames.iter().zip(&fit.points).zip(weights) {
            for j in (0..JOINT_COUNT).filter(|&j| w[j] > 0.0) {
                residuals.push(distance(given[j], fitted[j]));
            }
        }
        fit.residual_scale = (median(&mut residuals) / RAYLEIGH_MEDIAN).max(MIN_RESIDUAL_PX);
        let limit = ROBUST_TUNING * fit.residual_scale;
        for (((out, given), fitted), w) in fit.weights.iter_mut().zip(frames).zip(&fit.points).zip(weights) {
            for j in 0..JOINT_COUNT {
                let u = distance(given[j], fitted[j]) / limit;
                out[j] = if w[j] > 0.0 && u < 1.0 { w[j] * (1.0 - u * u).powi(2) } else { 0.0 };
            }
        }
        fit.points.copy_from_slice(frames);
        fit_tracks(frames, &fit.weights, numbers, sigma, Evaluate::All, &mut fit.points);
    }
    Ok(fit)
}

fn check_sigma(sigma: f64) -> Result<(), LiftError> {
    if sigma.is_finite() && sigma >= 0.0 {
        Ok(())
    } else {
        Err(LiftError::new(format!("track smoothing must be a non-negative number of frames, got {sigma}")))
    }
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

/// Writes each joint's local quadratic fit into `out` where `evaluate` says; other entries stay.
fn fit_tracks(
    frames: &[Points2],
    weights: &[Weights],
    numbers: &[u64],
    sigma: f64,
    evaluate: Evaluate,
    out: &mut [Points2],
) {
    // The filter of a window whose points all weigh 1 (shared by most joints), and of one joint's points.
    let (mut full, mut partial) = (Vec::new(), Vec::new());
    for (i, &centre) in numbers.iter().enumerate() {
        let offset = |j: usize| (numbers[j] as f64 - centre as f64) / sigma;
        let lo = (0..i).rev().take_while(|&j| -offset(j) <= HALF_WIDTH_SIGMAS).last().unwrap_or(i);
        let hi = (i + 1..numbers.len()).take_while(|&j| offset(j) <= HALF_WIDTH_SIGMAS).last().unwrap_or(i);
        full.clear();
        for joint in 0..JOINT_COUNT {
            if evaluate == Evaluate::Seen && weights[i][joint] < MIN_WEIGHT {
                continue;
            }
            let used = |n: &usize| weights[*n][joint] >= MIN_WEIGHT;
            if !(lo..=hi).any(|n| used(&n)) {
                continue;
            }
            let filter = if (lo..=hi).all(|n| weights[n][joint] == 1.0) {
                if full.is_empty() {
                    local_quadratic_weights((lo..=hi).map(|n| (offset(n), 1.0)), &mut full);
                }
                &full
            } else {
                local_quadratic_weights((lo..=hi).filter(used).map(|n| (offset(n), weights[n][joint])), &mut partial);
                &partial
            };
            let mut p = [0.0; 2];
            for (h, n) in filter.iter().zip((lo..=hi).filter(used)) {
                p[0] += h * frames[n][joint][0];
                p[1] += h * frames[n][joint][1];
            }
            out[i][joint] = p;
        }
    }
}

/// The linear filter h with fit(0) = Σ h_j y_j for a least-squares polynomial in the offsets x_j
/// (in σ units), each point weighted by its Gaussian times its own weight w_j, of degree
/// min(2, points − 1).
fn local_quadratic_weights(points: impl Iterator<Item = (f64, f64)>, out: &mut Vec<f64>) {
    let (x, g): (Vec<f64>, Vec<f64>) = points.map(|(x, w)| (x, w * (-0.5 * x * x).exp())).unzip();
    let degree = (x.len() - 1).min(2);
    let n = degree + 1;
    // Normal equations M a = e0 with M_kl = Σ g x^(k+l); then h_j = g_j Σ_k a_k x_j^k.
    let mut m = [[0.0; 3]; 3];
    for (x, g) in x.iter().zip(&g) {
        let powers = [1.0, *x, x * x];
        for k in 0..n {
            for l in 0..n {
                m[k][l] += g * powers[k] * powers[l];
            }
        }
    }
    let a = solve(m, n);
    out.clear();
    out.extend(x.iter().zip(&g).map(|(x, g)| g * (a[0] + a[1] * x + a[2] * x * x)));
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

    #[test]
    fn filter_matches_a_brute_force_least_squares_fit() {
        // Fit value at 0 of a weighted quadratic through 7 points, by the 3 × 3 normal equations
        // solved with Cramer's rule, against the filter.
        let x = [-2.5, -1.5, -0.5, 0.0, 0.7, 1.9, 2.6];
        let y = [1.0, -2.0, 0.5, 3.0, 2.2, -1.0, 4.0];
        let mut h = Vec::new();
        local_quadratic_weights(x.iter().map(|x| (*x, 1.0)), &mut h);
        let g: Vec<f64> = x.iter().map(|x: &f64| (-0.5 * x * x).exp()).collect();
        let s = |k: i32| x.iter().zip(&g).map(|(x, g)| g * x.powi(k)).sum::<f64>();
        let t = |k: i32| x.iter().zip(&g).zip(&y).map(|((x, g), y)| g * x.powi(k) * y).sum::<f64>();
        let det = |m: [[f64; 3]; 3]| {
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        };
        let m = [[s(0), s(1), s(2)], [s(1), s(2), s(3)], [s(2), s(3), s(4)]];
        let mut m0 = m;
        for (row, k) in m0.iter_mut().zip(0..) {
            row[0] = t(k);
        }
        let expected = det(m0) / det(m);
        let got: f64 = h.iter().zip(&y).map(|(h, y)| h * y).sum();
        assert!((got - expected).abs() < 1e-10, "{got} vs {expected}");
    }
}
