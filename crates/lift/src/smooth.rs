//! Temporal smoothing of the click tracks before lifting.
//!
//! Near d = L·s the depth |Δz| = sqrt(L² − (d/s)²) has an unbounded derivative, so a few pixels of
//! click noise on a short segment move its depth (and the frame's feasible scale) a lot. In a
//! video the tracks are smooth, so each coordinate is replaced by a Gaussian-weighted local
//! quadratic fit over neighbouring frames (Savitzky–Golay with Gaussian weights). A local
//! quadratic keeps peaks of the motion (it reproduces any quadratic track exactly, also at the
//! ends and across gaps in the frame numbers), where a plain moving average would flatten them.

use crate::geometry::Points2;
use crate::LiftError;
use pointlight_skeleton::JOINT_COUNT;

/// Window half-width in standard deviations: weights beyond 3σ are below 1.2 % of the peak.
const HALF_WIDTH_SIGMAS: f64 = 3.0;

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
    crate::SMOOTHING.check(sigma).map_err(|m| LiftError::new(format!("the track smoothing {m}")))?;
    if sigma == 0.0 {
        return Ok(frames.to_vec());
    }
    let mut out = frames.to_vec();
    // Weights of the fully seen window (shared by most joints), and of one joint's seen frames.
    let (mut full, mut partial) = (Vec::new(), Vec::new());
    for (i, &centre) in numbers.iter().enumerate() {
        let offset = |j: usize| (numbers[j] as f64 - centre as f64) / sigma;
        let lo = (0..i).rev().take_while(|&j| -offset(j) <= HALF_WIDTH_SIGMAS).last().unwrap_or(i);
        let hi = (i + 1..numbers.len()).take_while(|&j| offset(j) <= HALF_WIDTH_SIGMAS).last().unwrap_or(i);
        local_quadratic_weights((lo..=hi).map(offset), &mut full);
        for joint in (0..JOINT_COUNT).filter(|&j| seen[i][j]) {
            let weights = if (lo..=hi).all(|n| seen[n][joint]) {
                &full
            } else {
                local_quadratic_weights((lo..=hi).filter(|&n| seen[n][joint]).map(offset), &mut partial);
                &partial
            };
            let mut p = [0.0; 2];
            for (w, n) in weights.iter().zip((lo..=hi).filter(|&n| seen[n][joint])) {
                p[0] += w * frames[n][joint][0];
                p[1] += w * frames[n][joint][1];
            }
            out[i][joint] = p;
        }
    }
    Ok(out)
}

/// The linear filter h with fit(0) = Σ h_j y_j for a Gaussian-weighted least-squares polynomial in
/// the offsets x_j (in σ units) of degree min(2, points − 1).
fn local_quadratic_weights(offsets: impl Iterator<Item = f64>, out: &mut Vec<f64>) {
    let x: Vec<f64> = offsets.collect();
    let g: Vec<f64> = x.iter().map(|x| (-0.5 * x * x).exp()).collect();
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
        local_quadratic_weights(x.iter().copied(), &mut h);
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
