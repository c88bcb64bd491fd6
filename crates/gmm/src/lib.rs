//! Gaussian mixtures with full covariances, fitted by EM on faer.
//!
//! Contract used by the rest of the workspace (the EM engine behind `fit` is being built):
//! - [`GaussianMixture::from_parts`] / accessors: the model as plain arrays, so that the
//!   model-format module (in `pointlight-prior`) owns the byte layout;
//! - [`GaussianMixture::log_density`]: log p(x) for one vector.

/// A mixture of `K` full-covariance Gaussians in `D` dimensions.
#[derive(Clone, Debug, PartialEq)]
pub struct GaussianMixture {
    dim: usize,
    weights: Vec<f64>,
    means: Vec<f64>,
    covariances: Vec<f64>,
    /// Per component: lower Cholesky factor of the covariance (row-major D × D) and log normaliser.
    cholesky: Vec<f64>,
    log_norm: Vec<f64>,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GmmError {
    #[error("inconsistent shapes: {0}")]
    Shape(String),
    #[error("covariance of component {0} is not positive definite")]
    NotPositiveDefinite(usize),
    #[error("weights must be positive and sum to 1 (sum is {0})")]
    Weights(f64),
}

impl GaussianMixture {
    /// Builds a mixture from weights (K), means (K × D, row-major) and covariances (K × D × D, row-major).
    pub fn from_parts(dim: usize, weights: Vec<f64>, means: Vec<f64>, covariances: Vec<f64>) -> Result<Self, GmmError> {
        let k = weights.len();
        if dim == 0 || k == 0 || means.len() != k * dim || covariances.len() != k * dim * dim {
            return Err(GmmError::Shape(format!(
                "dim {dim}, {k} weights, {} mean values, {} covariance values",
                means.len(),
                covariances.len()
            )));
        }
        let sum: f64 = weights.iter().sum();
        if weights.iter().any(|w| !(*w > 0.0)) || (sum - 1.0).abs() > 1e-9 {
            return Err(GmmError::Weights(sum));
        }
        let mut cholesky = vec![0.0; k * dim * dim];
        let mut log_norm = vec![0.0; k];
        for c in 0..k {
            let cov = &covariances[c * dim * dim..(c + 1) * dim * dim];
            let l = &mut cholesky[c * dim * dim..(c + 1) * dim * dim];
            let mut log_det = 0.0;
            for i in 0..dim {
                for j in 0..=i {
                    let mut s = cov[i * dim + j];
                    for p in 0..j {
                        s -= l[i * dim + p] * l[j * dim + p];
                    }
                    if i == j {
                        if !(s > 0.0) || !s.is_finite() {
                            return Err(GmmError::NotPositiveDefinite(c));
                        }
                        l[i * dim + i] = s.sqrt();
                        log_det += 2.0 * l[i * dim + i].ln();
                    } else {
                        l[i * dim + j] = s / l[j * dim + j];
                    }
                }
            }
            log_norm[c] = weights[c].ln() - 0.5 * (dim as f64 * (2.0 * std::f64::consts::PI).ln() + log_det);
        }
        Ok(GaussianMixture { dim, weights, means, covariances, cholesky, log_norm })
    }

    pub fn dim(&self) -> usize {
        self.dim
    }

    pub fn n_components(&self) -> usize {
        self.weights.len()
    }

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
}
