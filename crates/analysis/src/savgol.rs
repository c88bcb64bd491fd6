//! Savitzky–Golay smoothing differentiator.
//!
//! Finite differences amplify click noise (by fps per derivative), so every derivative is the
//! derivative of a least-squares polynomial of degree `order` fitted to a `window` of samples
//! around the frame. Near the ends the window is shifted to stay inside the signal and the
//! polynomial is evaluated off-centre, so no frame is dropped and no padding is invented.

use serde::Serialize;

/// Window length (odd, samples) and polynomial degree of the filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct SavGol {
    /// Samples in the window (odd).
    pub window: usize,
    /// Degree of the fitted polynomial.
    pub order: usize,
}

/// Filter settings that cannot be used.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum SavGolError {
    /// The window is even or out of range.
    #[error("Savitzky-Golay window must be odd, 3 to {MAX_WINDOW}, got {0}")]
    Window(usize),
    /// The order is below 2, above [`MAX_ORDER`] or not below the window.
    #[error(
        "Savitzky-Golay order must be 2 (for accelerations) to {MAX_ORDER} and below the window {window}, got {order}"
    )]
    Order {
        /// The window asked for.
        window: usize,
        /// The order asked for.
        order: usize,
    },
    /// The sequence is shorter than the window.
    #[error("the sequence has {frames} frames, fewer than the Savitzky-Golay window of {window}")]
    TooShort {
        /// Frames in the sequence.
        frames: usize,
        /// The window asked for.
        window: usize,
    },
}

/// Convolution weights for one derivative, for each place a frame can take in its window
/// (the centre, or off-centre near the ends of the signal).
pub struct Kernel {
    window: usize,
    /// `[position_in_window * window + k]`, one row per possible frame offset in the window.
    weights: Vec<f64>,
}

/// The highest polynomial degree: a fit of degree 84 to 85 samples follows the noise, not the
/// motion (it gave speeds of 21 km/s).
pub const MAX_ORDER: usize = 6;

/// The widest window: 33 s at 30 fps. Its kernel holds window² weights, so the bound keeps a
/// flag from asking for terabytes.
pub const MAX_WINDOW: usize = 1001;

impl SavGol {
    /// The filter of this window and order, checked.
    pub fn new(window: usize, order: usize) -> Result<SavGol, SavGolError> {
        if !(3..=MAX_WINDOW).contains(&window) || window % 2 != 1 {
            return Err(SavGolError::Window(window));
        }
        if !(2..=MAX_ORDER).contains(&order) || order >= window {
            return Err(SavGolError::Order { window, order });
        }
        Ok(SavGol { window, order })
    }

    /// Weights of the `derivative`-th derivative (per sample, i.e. for a sample spacing of 1) at
    /// every position of the window: row `p` evaluates the fitted polynomial at sample `p`.
    pub fn kernel(&self, derivative: usize) -> Kernel {
        let (m, p) = (self.window, self.order + 1);
        let c = (m / 2) as f64;
        // The samples on [-1, 1] (t = (i - c) / c): powers of i - c itself reach 500^12 in the
        // widest window, and the normal matrix's solve loses every digit.
        let unit = |i: usize| (i as f64 - c) / c;
        // Normal matrix AᵀA of the Vandermonde A[i][k] = t_i^k.
        let mut normal = vec![0.0; p * p];
        for i in 0..m {
            let t = unit(i);
            for r in 0..p {
                for col in 0..p {
                    normal[r * p + col] += t.powi((r + col) as i32);
                }
            }
        }
        // d/di = (1 / c) d/dt.
        let per_sample = c.powi(-(derivative as i32));
        let mut weights = vec![0.0; m * m];
        for position in 0..m {
            // g_k = d^derivative/dt^derivative of t^k at the evaluation point.
            let t0 = unit(position);
            let g: Vec<f64> = (0..p)
                .map(|k| {
                    if k < derivative {
                        0.0
                    } else {
                        let falling: f64 = (k - derivative + 1..=k).map(|v| v as f64).product();
                        falling * t0.powi((k - derivative) as i32)
                    }
                })
                .collect();
            let z = solve_symmetric(&normal, &g, p);
            for i in 0..m {
                let t = unit(i);
                weights[position * m + i] = per_sample * (0..p).map(|k| z[k] * t.powi(k as i32)).sum::<f64>();
            }
        }
        Kernel { window: m, weights }
    }
}

impl Kernel {
    /// Applies the kernel to `signal` (samples `stride` apart in a contiguous buffer, starting at
    /// `offset`), writing `n` outputs scaled by `scale` (e.g. fps^derivative) at the same layout.
    pub fn apply_strided(&self, input: &[f64], output: &mut [f64], n: usize, stride: usize, offset: usize, scale: f64) {
        let m = self.window;
        let half = m / 2;
        for frame in 0..n {
            let start = frame.saturating_sub(half).min(n - m);
            let row = &self.weights[(frame - start) * m..(frame - start + 1) * m];
            let sum: f64 = row.iter().enumerate().map(|(k, w)| w * input[(start + k) * stride + offset]).sum();
            output[frame * stride + offset] = sum * scale;
        }
    }

    /// The smoothed `signal`, each value times `scale` (e.g. fps^derivative).
    pub fn apply(&self, signal: &[f64], scale: f64) -> Vec<f64> {
        let mut out = vec![0.0; signal.len()];
        self.apply_strided(signal, &mut out, signal.len(), 1, 0, scale);
        out
    }
}

/// Solves the small symmetric positive definite system `a x = b` by Gaussian elimination with
/// partial pivoting (p ≤ window, a handful of unknowns).
fn solve_symmetric(a: &[f64], b: &[f64], p: usize) -> Vec<f64> {
    let mut m = a.to_vec();
    let mut x = b.to_vec();
    for col in 0..p {
        let pivot = (col..p).max_by(|&i, &j| m[i * p + col].abs().total_cmp(&m[j * p + col].abs())).unwrap_or(col);
        if pivot != col {
            for k in 0..p {
                m.swap(col * p + k, pivot * p + k);
            }
            x.swap(col, pivot);
        }
        let d = m[col * p + col];
        for row in col + 1..p {
            let f = m[row * p + col] / d;
            for k in col..p {
                m[row * p + k] -= f * m[col * p + k];
            }
            x[row] -= f * x[col];
        }
    }
    for row in (0..p).rev() {
        let s: f64 = (row + 1..p).map(|k| m[row * p + k] * x[k]).sum();
        x[row] = (x[row] - s) / m[row * p + row];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classic_five_point_quadratic_coefficients() {
        // Savitzky & Golay (1964): window 5, order 2, smoothing (-3, 12, 17, 12, -3)/35 and first
        // derivative (-2, -1, 0, 1, 2)/10 at the centre.
        let f = SavGol::new(5, 2).unwrap();
        let smooth = f.kernel(0);
        let first = f.kernel(1);
        let expected_smooth = [-3.0, 12.0, 17.0, 12.0, -3.0].map(|v| v / 35.0);
        let expected_first = [-2.0, -1.0, 0.0, 1.0, 2.0].map(|v| v / 10.0);
        for k in 0..5 {
            assert!((smooth.weights[2 * 5 + k] - expected_smooth[k]).abs() < 1e-12);
            assert!((first.weights[2 * 5 + k] - expected_first[k]).abs() < 1e-12);
        }
    }

    #[test]
    fn polynomials_up_to_the_order_are_differentiated_exactly_even_at_the_ends() {
        let f = SavGol::new(7, 3).unwrap();
        let dt = 0.01;
        let poly = |t: f64| 0.3 - 2.0 * t + 5.0 * t * t - 7.0 * t * t * t;
        let d1 = |t: f64| -2.0 + 10.0 * t - 21.0 * t * t;
        let d2 = |t: f64| 10.0 - 42.0 * t;
        let signal: Vec<f64> = (0..30).map(|i| poly(i as f64 * dt)).collect();
        let v = f.kernel(1).apply(&signal, 1.0 / dt);
        let a = f.kernel(2).apply(&signal, 1.0 / (dt * dt));
        let s = f.kernel(0).apply(&signal, 1.0);
        for i in 0..30 {
            let t = i as f64 * dt;
            assert!((s[i] - poly(t)).abs() < 1e-10, "value at {i}");
            assert!((v[i] - d1(t)).abs() < 1e-8, "velocity at {i}: {} vs {}", v[i], d1(t));
            assert!((a[i] - d2(t)).abs() < 1e-6, "acceleration at {i}: {} vs {}", a[i], d2(t));
        }
    }

    #[test]
    fn bad_parameters_are_rejected() {
        assert_eq!(SavGol::new(4, 2), Err(SavGolError::Window(4)));
        assert_eq!(SavGol::new(1, 0), Err(SavGolError::Window(1)));
        // A window² kernel: once `vec![0.0; m * m]` for any --window, an abort for a huge one.
        assert_eq!(SavGol::new(1003, 3), Err(SavGolError::Window(1003)));
        assert!(SavGol::new(MAX_WINDOW, 3).is_ok());
        assert_eq!(SavGol::new(5, 5), Err(SavGolError::Order { window: 5, order: 5 }));
        assert_eq!(SavGol::new(5, 1), Err(SavGolError::Order { window: 5, order: 1 }));
        assert_eq!(SavGol::new(85, 84), Err(SavGolError::Order { window: 85, order: 84 }));
    }

    #[test]
    fn the_widest_window_at_the_highest_order_still_differentiates_exactly() {
        // Against the closed form, as the small window above: the normal matrix of powers of
        // i - c (up to 500^12) lost every digit here.
        let f = SavGol::new(MAX_WINDOW, MAX_ORDER).unwrap();
        let dt = 1.0 / 30.0;
        let poly = |t: f64| 0.5 + 0.2 * t - 0.03 * t * t + 1e-4 * t.powi(5);
        let d1 = |t: f64| 0.2 - 0.06 * t + 5e-4 * t.powi(4);
        let n = MAX_WINDOW + 20;
        let signal: Vec<f64> = (0..n).map(|i| poly(i as f64 * dt)).collect();
        let v = f.kernel(1).apply(&signal, 1.0 / dt);
        for i in [0, 10, n / 2, n - 1] {
            let t = i as f64 * dt;
            assert!((v[i] - d1(t)).abs() < 1e-6 * d1(t).abs().max(1.0), "velocity at {i}: {} vs {}", v[i], d1(t));
        }
    }
}
