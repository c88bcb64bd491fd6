//! Gaussian mixtures with full covariances, fitted by a deterministic, parallel EM (its own SIMD
//! kernels, k-means++ initialisation with the distances as a faer matmul).
//!
//! ```
//! use pointlight_gmm::{fit, FitParams};
//!
//! // Two clusters in the plane, at (0, 0) and (10, 10); rows of `dim` values, one after another.
//! let data: Vec<f64> = (0..400)
//!     .flat_map(|i| {
//!         let centre = if i % 2 == 0 { 0.0 } else { 10.0 };
//!         let (a, b) = ((i as f64 * 0.37).sin(), (i as f64 * 0.91).cos());
//!         [centre + a, centre + b]
//!     })
//!     .collect();
//! let params = FitParams { n_components: 2, seed: 7, ..FitParams::default() };
//! let fitted = fit(&data, 2, &params, &mut |_| {}).unwrap();
//! let model = fitted.model;
//! // Near a cluster the density is high; between them it is far lower.
//! assert!(model.log_density(&[10.0, 10.0]) > model.log_density(&[5.0, 5.0]) + 10.0);
//! ```
//!
//! - [`GaussianMixture::from_parts`] / accessors: the model as plain arrays, so that the
//!   model-format module (in `pointlight-prior`) owns the byte layout;
//! - [`GaussianMixture::log_density`]: log p(x) for one vector (the plain reference);
//! - [`GaussianMixture::log_density_batch`]: the fast scorer for many vectors;
//! - [`fit`] with [`FitParams`]: deterministic, parallel EM (see `em.rs` for the algorithm);
//! - [`csv::read_vectors`]: a CSV of vectors, for the `train-prior gmm` command;
//! - the same EM through linfa's `Fit` / `PredictInplace` traits (`linfa_impl.rs`, feature `linfa`).
#![warn(missing_docs)]

mod batch;
pub mod csv;
mod em;
mod kernel;
mod kmeans;
mod linalg;
#[cfg(feature = "linfa")]
mod linfa_impl;
mod simd;

pub use em::{fit, FitParams, FitReport, IterationReport, RestartReport, MAX_RESTARTS};
pub use kmeans::Init;
#[cfg(feature = "linfa")]
pub use linfa_impl::{GmmParams, ValidFitParams};

/// A mixture of `K` full-covariance Gaussians in `D` dimensions.
#[derive(Clone, Debug, PartialEq)]
pub struct GaussianMixture {
    dim: usize,
    weights: Vec<f64>,
    means: Vec<f64>,
    covariances: Vec<f64>,
    /// Per component: lower Cholesky factor L of the covariance (row-major D × D) and log normaliser
    /// (log weight included).
    cholesky: Vec<f64>,
    log_norm: Vec<f64>,
    /// Per component: L⁻¹ (row-major, lower), so that the whitened vector is L⁻¹ (x − μ).
    inverse_cholesky: Vec<f64>,
    /// Single-precision tables of the batch scorer (derived, compared along with the rest).
    batch: batch::Tables,
}

/// Why a mixture could not be built, fitted or evaluated.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GmmError {
    /// Arrays whose sizes disagree.
    #[error("inconsistent shapes: {0}")]
    Shape(String),
    /// A covariance whose Cholesky factorisation failed.
    #[error("covariance of component {0} is not positive definite")]
    NotPositiveDefinite(usize),
    /// Mixture weights not positive or not summing to 1.
    #[error("weights must be positive and sum to 1 (sum is {0})")]
    Weights(f64),
    /// No samples.
    #[error("no data to fit")]
    EmptyData,
    /// A NaN or infinite value in the data.
    #[error("row {row}, column {column}: value {value} is not finite")]
    NotFinite {
        /// Sample index, 0-based.
        row: usize,
        /// Feature index, 0-based.
        column: usize,
        /// The value found.
        value: f64,
    },
    /// Fewer samples than components.
    #[error("{components} components need at least as many samples, got {samples}")]
    TooFewSamples {
        /// Components asked for.
        components: usize,
        /// Samples given.
        samples: usize,
    },
    /// A fit setting out of its range.
    #[error("invalid parameter: {0}")]
    InvalidParam(String),
}

#[cfg(feature = "linfa")]
impl From<linfa::Error> for GmmError {
    fn from(e: linfa::Error) -> Self {
        GmmError::InvalidParam(e.to_string())
    }
}

impl GaussianMixture {
    /// Builds a mixture from weights (K), means (K × D, row-major) and covariances (K × D × D, row-major).
    pub fn from_parts(dim: usize, weights: Vec<f64>, means: Vec<f64>, covariances: Vec<f64>) -> Result<Self, GmmError> {
        let k = weights.len();
        // Checked: a forged file may declare a `dim` whose K·D·D overflows usize.
        let sizes = k.checked_mul(dim).and_then(|kd| Some((kd, kd.checked_mul(dim)?)));
        if dim == 0 || k == 0 || sizes != Some((means.len(), covariances.len())) {
            return Err(GmmError::Shape(format!(
                "dim {dim}, {k} weights, {} mean values, {} covariance values",
                means.len(),
                covariances.len()
            )));
        }
        let sum: f64 = weights.iter().sum();
        if weights.iter().any(|w| w.is_nan() || *w <= 0.0) || (sum - 1.0).abs() > 1e-9 {
            return Err(GmmError::Weights(sum));
        }
        if means.iter().any(|m| !m.is_finite()) {
            return Err(GmmError::Shape("means must be finite".into()));
        }
        // The factorisation reads one triangle; a NaN in the other would go unseen but be kept.
        if covariances.iter().any(|v| !v.is_finite()) {
            return Err(GmmError::Shape("covariances must be finite".into()));
        }
        let dd = dim * dim;
        let mut cholesky = vec![0.0; k * dd];
        let mut inverse_cholesky = vec![0.0; k * dd];
        let mut log_norm = vec![0.0; k];
        for c in 0..k {
            let l = &mut cholesky[c * dd..(c + 1) * dd];
            let log_det = linalg::cholesky_lower(&covariances[c * dd..(c + 1) * dd], dim, l)
                .ok_or(GmmError::NotPositiveDefinite(c))?;
            linalg::invert_lower(l, dim, &mut inverse_cholesky[c * dd..(c + 1) * dd]);
            log_norm[c] = weights[c].ln() - 0.5 * (dim as f64 * (2.0 * std::f64::consts::PI).ln() + log_det);
        }
        let batch = batch::Tables::new(dim, &weights, &means, &inverse_cholesky, &log_norm);
        Ok(GaussianMixture { dim, weights, means, covariances, cholesky, log_norm, inverse_cholesky, batch })
    }

    /// The mixture with weights ∝ `counts` (+10ε, so emptied components keep a positive weight, as
    /// in scikit-learn), covariances symmetrised and floored by `reg_covar` on the diagonal. A
    /// covariance that is still not positive definite (reg_covar 0 on degenerate data, or rounding)
    /// gets a tenfold larger floor until it is.
    pub(crate) fn regularised(
        d: usize,
        counts: &[f64],
        means: Vec<f64>,
        mut covariances: Vec<f64>,
        reg_covar: f64,
    ) -> GaussianMixture {
        let total: f64 = counts.iter().map(|c| c + 10.0 * f64::EPSILON).sum();
        let weights: Vec<f64> = counts.iter().map(|c| (c + 10.0 * f64::EPSILON) / total).collect();
        let mut l = vec![0.0; d * d];
        for cov in covariances.chunks_exact_mut(d * d) {
            if cov.iter().any(|v| !v.is_finite()) {
                // Only reachable through overflow on extreme data: restart the component as a unit ball.
                cov.fill(0.0);
                (0..d).for_each(|a| cov[a * d + a] = 1.0);
            }
            for a in 0..d {
                for b in 0..a {
                    let v = 0.5 * (cov[a * d + b] + cov[b * d + a]);
                    cov[a * d + b] = v;
                    cov[b * d + a] = v;
                }
                cov[a * d + a] += reg_covar;
            }
            let scale = (0..d).map(|a| cov[a * d + a].abs()).sum::<f64>() / d as f64;
            let mut floor = reg_covar.max(1e-12 * scale).max(f64::MIN_POSITIVE);
            while linalg::cholesky_lower(cov, d, &mut l).is_none() {
                for a in 0..d {
                    cov[a * d + a] += floor;
                }
                floor *= 10.0;
            }
        }
        GaussianMixture::from_parts(d, weights, means, covariances)
            .expect("weights are positive and normalised, covariances positive definite")
    }

    /// Dimension of the samples.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of components.
    pub fn n_components(&self) -> usize {
        self.weights.len()
    }

    /// Component weights (positive, summing to 1).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// K × D, row-major.
    pub fn means(&self) -> &[f64] {
        &self.means
    }

    /// K × D × D, row-major.
    pub fn covariances(&self) -> &[f64] {
        &self.covariances
    }

    /// log p(x), through each component's Cholesky factor and a log-sum-exp over components.
    /// Plain f64 reference: the batch scorer and the EM engine are tested against it.
    pub fn log_density(&self, x: &[f64]) -> f64 {
        let d = self.dim;
        assert_eq!(x.len(), d, "vector has the wrong dimension");
        let mut terms = Vec::with_capacity(self.n_components());
        let mut z = vec![0.0; d];
        for c in 0..self.n_components() {
            let l = &self.cholesky[c * d * d..(c + 1) * d * d];
            let mu = &self.means[c * d..(c + 1) * d];
            let mut maha = 0.0;
            for i in 0..d {
                let mut s = x[i] - mu[i];
                for p in 0..i {
                    s -= l[i * d + p] * z[p];
                }
                z[i] = s / l[i * d + i];
                maha += z[i] * z[i];
            }
            terms.push(self.log_norm[c] - 0.5 * maha);
        }
        let max = terms.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        max + terms.iter().map(|t| (t - max).exp()).sum::<f64>().ln()
    }

    /// log p(x) for each row of `xs` (n × D, row-major) into `out` (n).
    ///
    /// Fast path for scoring many candidates per frame: single precision internally (16 rows per
    /// AVX-512 vector), data and means centred on the mixture's mean first so that f32 keeps its
    /// digits; the result agrees with [`Self::log_density`] to about 1e-5 relative to the
    /// Mahalanobis distance. Panics if `xs.len() != out.len() * D` (a programming error).
    pub fn log_density_batch(&self, xs: &[f64], out: &mut [f64]) {
        assert_eq!(xs.len(), out.len() * self.dim, "xs must hold out.len() rows of dim values");
        self.batch.score(xs, out);
    }

    /// Index of the component with the largest posterior for `x` (ties: the lowest index).
    pub fn most_likely_component(&self, x: &[f64]) -> usize {
        let d = self.dim;
        let mut best = (f64::NEG_INFINITY, 0);
        for c in 0..self.n_components() {
            let li = &self.inverse_cholesky[c * d * d..(c + 1) * d * d];
            let mu = &self.means[c * d..(c + 1) * d];
            let maha = linalg::whitened_norm2(li, d, x, mu);
            let score = self.log_norm[c] - 0.5 * maha;
            if score > best.0 {
                best = (score, c);
            }
        }
        best.1
    }

    pub(crate) fn cholesky(&self) -> &[f64] {
        &self.cholesky
    }

    pub(crate) fn inverse_cholesky(&self) -> &[f64] {
        &self.inverse_cholesky
    }

    pub(crate) fn log_norm(&self) -> &[f64] {
        &self.log_norm
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed-form 1-D normal density mixture.
    #[test]
    fn log_density_matches_closed_form_1d() {
        let g = GaussianMixture::from_parts(1, vec![0.3, 0.7], vec![-1.0, 2.0], vec![0.25, 4.0]).unwrap();
        for &x in &[-3.0, -1.0, 0.0, 0.5, 2.0, 7.0] {
            let n = |m: f64, v: f64| (-(x - m) * (x - m) / (2.0 * v)).exp() / (2.0 * std::f64::consts::PI * v).sqrt();
            let expected = (0.3 * n(-1.0, 0.25) + 0.7 * n(2.0, 4.0)).ln();
            assert!((g.log_density(&[x]) - expected).abs() < 1e-12, "x = {x}");
        }
    }

    /// Closed-form 2-D correlated Gaussian: det and inverse written out by hand.
    #[test]
    fn log_density_matches_closed_form_2d() {
        let (a, b, c) = (2.0, 0.6, 1.0); // covariance [[a, b], [b, c]]
        let g = GaussianMixture::from_parts(2, vec![1.0], vec![1.0, -1.0], vec![a, b, b, c]).unwrap();
        let det = a * c - b * b;
        for &(x, y) in &[(0.0, 0.0), (1.0, -1.0), (3.0, 2.0), (-2.0, 0.5)] {
            let (dx, dy) = (x - 1.0, y + 1.0);
            let q = (c * dx * dx - 2.0 * b * dx * dy + a * dy * dy) / det;
            let expected = -0.5 * q - (2.0 * std::f64::consts::PI).ln() - 0.5 * det.ln();
            assert!((g.log_density(&[x, y]) - expected).abs() < 1e-12);
        }
    }

    #[test]
    fn from_parts_rejects_bad_input() {
        assert!(matches!(GaussianMixture::from_parts(2, vec![1.0], vec![0.0], vec![1.0; 4]), Err(GmmError::Shape(_))));
        assert!(matches!(GaussianMixture::from_parts(1, vec![0.5], vec![0.0], vec![1.0]), Err(GmmError::Weights(_))));
        // K·D·D overflows usize: a shape error, not a panic or a wrapped product that matches.
        let huge = 1usize << 33;
        assert!(matches!(
            GaussianMixture::from_parts(huge, vec![0.5, 0.5], vec![0.0; 2], vec![1.0; 4]),
            Err(GmmError::Shape(_))
        ));
        assert!(matches!(GaussianMixture::from_parts(1 << 32, vec![1.0], vec![], vec![]), Err(GmmError::Shape(_))));
        assert_eq!(
            GaussianMixture::from_parts(2, vec![1.0], vec![0.0, 0.0], vec![1.0, 2.0, 2.0, 1.0]),
            Err(GmmError::NotPositiveDefinite(0))
        );
        // A NaN in the triangle the factorisation does not read.
        for at in [1, 2] {
            let mut covariance = vec![1.0, 0.0, 0.0, 1.0];
            covariance[at] = f64::NAN;
            let got = GaussianMixture::from_parts(2, vec![1.0], vec![0.0, 0.0], covariance);
            assert!(matches!(got, Err(GmmError::Shape(ref m)) if m.contains("covariances must be finite")), "{at}");
        }
    }
}
