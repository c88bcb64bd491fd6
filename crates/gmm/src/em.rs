//! EM for full-covariance mixtures: parameters, the driver with restarts, and the M-step.
//!
//! Each iteration is one pass over the data (`kernel.rs`) that yields the mean log-likelihood of
//! the current parameters and the statistics for the next; EM stops when the relative change of
//! the mean log-likelihood drops to `tol`. The reported log-likelihood is that of the returned
//! model (one extra scoring pass), and restarts are compared on it.

use crate::kernel::{Engine, Prepared};
use crate::kmeans::Init;
use crate::{linalg, GaussianMixture, GmmError};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// The most EM restarts of one fit ([`FitParams::n_init`]).
pub const MAX_RESTARTS: usize = 1000;

/// EM settings. Defaults: 50 components, 200 iterations, `tol` 1e-4 on the relative change of
/// the mean log-likelihood (scikit-learn's 1e-3 is absolute, which for |ll| ≈ 10 is the same),
/// `reg_covar` 1e-6 (as scikit-learn), one restart, seed 0, k-means initialisation.
#[derive(Clone, Debug, PartialEq)]
pub struct FitParams {
    /// Mixture components.
    pub n_components: usize,
    /// Most EM iterations per restart.
    pub max_iter: usize,
    /// Convergence threshold on the relative change of the mean log-likelihood.
    pub tol: f64,
    /// Added to every covariance's diagonal: keeps components on duplicate points invertible.
    pub reg_covar: f64,
    /// Restarts with different seeds, 1 to [`MAX_RESTARTS`]; the one with the best final
    /// log-likelihood is kept.
    pub n_init: usize,
    /// Seed of the initialisation: restart r draws from stream r of its ChaCha generator.
    pub seed: u64,
    /// How components are initialised.
    pub init: Init,
}

impl Default for FitParams {
    fn default() -> Self {
        FitParams {
            n_components: 50,
            max_iter: 200,
            tol: 1e-4,
            reg_covar: 1e-6,
            n_init: 1,
            seed: 0,
            init: Init::KMeans { max_iter: 100, tol: 1e-4 },
        }
    }
}

impl FitParams {
    /// Checks the values that do not depend on the data.
    pub fn validate(&self) -> Result<(), GmmError> {
        let bad = |m: &str| Err(GmmError::InvalidParam(m.to_string()));
        if self.n_components == 0 {
            return bad("n_components must be at least 1");
        }
        if self.max_iter == 0 {
            return bad("max_iter must be at least 1");
        }
        if self.n_init == 0 || self.n_init > MAX_RESTARTS {
            return bad(&format!("n_init must be 1 to {MAX_RESTARTS}"));
        }
        if !self.tol.is_finite() || self.tol < 0.0 {
            return bad("tol must be finite and non-negative");
        }
        if !self.reg_covar.is_finite() || self.reg_covar < 0.0 {
            return bad("reg_covar must be finite and non-negative");
        }
        if let Init::KMeans { tol, .. } = self.init {
            if !tol.is_finite() || tol < 0.0 {
                return bad("k-means tol must be finite and non-negative");
            }
        }
        Ok(())
    }
}

/// Sent to the progress callback after every EM iteration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterationReport {
    /// 0-based index of the restart.
    pub restart: usize,
    /// 1-based.
    pub iteration: usize,
    /// Mean log-likelihood per sample of the parameters this iteration started from.
    pub mean_log_likelihood: f64,
}

/// Outcome of one restart.
#[derive(Clone, Debug, PartialEq)]
pub struct RestartReport {
    /// False when `max_iter` was reached first.
    pub converged: bool,
    /// EM iterations run.
    pub n_iter: usize,
    /// Of the restart's final model.
    pub mean_log_likelihood: f64,
    /// k-means++ seeding and Lloyd iterations.
    pub init_seconds: f64,
    /// The `n_iter` E+M passes (not the final scoring pass).
    pub em_seconds: f64,
}

/// The best model over the restarts and how it was reached.
#[derive(Clone, Debug, PartialEq)]
pub struct FitReport {
    /// The model of the best restart.
    pub model: GaussianMixture,
    /// False when `max_iter` was reached first: the model is still the last iterate.
    pub converged: bool,
    /// EM iterations of the best restart.
    pub n_iter: usize,
    /// Mean log-likelihood per sample of the final model.
    pub mean_log_likelihood: f64,
    /// Every restart, in order.
    pub restarts: Vec<RestartReport>,
}

/// Fits a mixture to `data` (N × `dim`, row-major). Errors only for bad input; a fit that did
/// not converge is returned with `converged == false`. Same seed, same data: bit-identical result
/// on any number of threads (runs in the current rayon pool).
pub fn fit(
    data: &[f64],
    dim: usize,
    params: &FitParams,
    progress: &mut dyn FnMut(IterationReport),
) -> Result<FitReport, GmmError> {
    params.validate()?;
    if dim == 0 || !data.len().is_multiple_of(dim) {
        return Err(GmmError::Shape(format!("{} values do not form rows of {dim}", data.len())));
    }
    let n = data.len() / dim;
    if n == 0 {
        return Err(GmmError::EmptyData);
    }
    if let Some(i) = data.iter().position(|v| !v.is_finite()) {
        return Err(GmmError::NotFinite { row: i / dim, column: i % dim, value: data[i] });
    }
    let k = params.n_components;
    if k > n {
        return Err(GmmError::TooFewSamples { components: k, samples: n });
    }
    let mut centre = vec![0.0; dim];
    for row in data.chunks_exact(dim) {
        centre.iter_mut().zip(row).for_each(|(c, v)| *c += v);
    }
    centre.iter_mut().for_each(|c| *c /= n as f64);

    let mut engine = Engine::new(n, dim, k);
    let mut best: Option<(GaussianMixture, usize)> = None;
    let mut restarts = Vec::with_capacity(params.n_init);
    for restart in 0..params.n_init {
        let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
        rng.set_stream(restart as u64);
        let start = Instant::now();
        let mut model = crate::kmeans::initial_mixture(data, dim, k, &params.init, params.reg_covar, &centre, &mut rng);
        let init_seconds = start.elapsed().as_secs_f64();
        let start = Instant::now();
        let mut prep = Prepared::new(&model, &centre);
        let (mut converged, mut n_iter, mut previous) = (false, 0, f64::NAN);
        for iteration in 1..=params.max_iter {
            let stats = engine.pass(data, &prep, true);
            let ll = stats.log_likelihood / n as f64;
            progress(IterationReport { restart, iteration, mean_log_likelihood: ll });
            model = m_step(&model, stats, params.reg_covar);
            prep.update(&model);
            n_iter = iteration;
            if (ll - previous).abs() <= params.tol * ll.abs() {
                converged = true;
                break;
            }
            previous = ll;
        }
        let em_seconds = start.elapsed().as_secs_f64();
        let ll = engine.pass(data, &prep, false).log_likelihood / n as f64;
        restarts.push(RestartReport { converged, n_iter, mean_log_likelihood: ll, init_seconds, em_seconds });
        if best.as_ref().is_none_or(|(_, b)| ll > restarts[*b].mean_log_likelihood) {
            best = Some((model, restart));
        }
    }
    let (model, index) = best.expect("n_init >= 1");
    let chosen = &restarts[index];
    Ok(FitReport {
        model,
        converged: chosen.converged,
        n_iter: chosen.n_iter,
        mean_log_likelihood: chosen.mean_log_likelihood,
        restarts,
    })
}

/// New parameters from the whitened statistics: with δ = S1/N_k and M = S2/N_k − δδᵀ in the
/// frame y = L⁻¹(x − μ), the new mean is μ + Lδ and the new covariance L M Lᵀ + reg·I.
fn m_step(model: &GaussianMixture, stats: &crate::kernel::Stats, reg_covar: f64) -> GaussianMixture {
    let (d, k) = (model.dim(), model.n_components());
    let mut means = model.means().to_vec();
    let mut covariances = vec![0.0; k * d * d];
    let mut m = vec![0.0; d * d];
    let mut lm = vec![0.0; d * d];
    let mut lt = vec![0.0; d * d];
    for c in 0..k {
        let nk = stats.nk[c] + 10.0 * f64::EPSILON;
        let s = stats.moments_of(c);
        let delta: Vec<f64> = (0..d).map(|a| s[d * d + a] / nk).collect();
        for a in 0..d {
            for b in 0..d {
                m[a * d + b] = s[a.max(b) + a.min(b) * d] / nk - delta[a] * delta[b];
            }
        }
        let l = &model.cholesky()[c * d * d..(c + 1) * d * d];
        for a in 0..d {
            means[c * d + a] += (0..=a).map(|p| l[a * d + p] * delta[p]).sum::<f64>();
            for b in 0..d {
                lt[a * d + b] = l[b * d + a];
            }
        }
        linalg::matmul_small(l, &m, d, &mut lm);
        linalg::matmul_small(&lm, &lt, d, &mut covariances[c * d * d..(c + 1) * d * d]);
    }
    GaussianMixture::regularised(d, &stats.nk, means, covariances, reg_covar)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    /// Plain O(N K D²) EM step: explicit inverse and determinant (Gauss-Jordan), densities,
    /// normalised responsibilities, then weighted means and covariances.
    fn naive_step(data: &[f64], d: usize, g: &GaussianMixture, reg: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>, f64) {
        let k = g.n_components();
        let n = data.len() / d;
        let mut inv = vec![0.0; k * d * d];
        let mut det = vec![1.0; k];
        for c in 0..k {
            let mut a = g.covariances()[c * d * d..(c + 1) * d * d].to_vec();
            let mut b: Vec<f64> = (0..d * d).map(|i| if i / d == i % d { 1.0 } else { 0.0 }).collect();
            for col in 0..d {
                let pivot = a[col * d + col];
                det[c] *= pivot;
                for j in 0..d {
                    a[col * d + j] /= pivot;
                    b[col * d + j] /= pivot;
                }
                for row in 0..d {
                    if row != col {
                        let f = a[row * d + col];
                        for j in 0..d {
                            a[row * d + j] -= f * a[col * d + j];
                            b[row * d + j] -= f * b[col * d + j];
                        }
                    }
                }
            }
            inv[c * d * d..(c + 1) * d * d].copy_from_slice(&b);
        }
        let mut resp = vec![0.0; n * k];
        let mut ll = 0.0;
        for i in 0..n {
            let x = &data[i * d..(i + 1) * d];
            let mut total = 0.0;
            for c in 0..k {
                let mu = &g.means()[c * d..(c + 1) * d];
                let mut q = 0.0;
                for a in 0..d {
                    for b in 0..d {
                        q += (x[a] - mu[a]) * inv[c * d * d + a * d + b] * (x[b] - mu[b]);
                    }
                }
                let p =
                    g.weights()[c] * (-0.5 * q).exp() / ((2.0 * std::f64::consts::PI).powi(d as i32) * det[c]).sqrt();
                resp[i * k + c] = p;
                total += p;
            }
            ll += total.ln();
            for c in 0..k {
                resp[i * k + c] /= total;
            }
        }
        let mut weights = vec![0.0; k];
        let mut means = vec![0.0; k * d];
        let mut covs = vec![0.0; k * d * d];
        for c in 0..k {
            let nk: f64 = (0..n).map(|i| resp[i * k + c]).sum();
            weights[c] = nk / n as f64;
            for i in 0..n {
                for a in 0..d {
                    means[c * d + a] += resp[i * k + c] * data[i * d + a] / nk;
                }
            }
            for i in 0..n {
                for a in 0..d {
                    for b in 0..d {
                        covs[c * d * d + a * d + b] += resp[i * k + c]
                            * (data[i * d + a] - means[c * d + a])
                            * (data[i * d + b] - means[c * d + b])
                            / nk;
                    }
                }
            }
            for a in 0..d {
                covs[c * d * d + a * d + a] += reg;
            }
        }
        (weights, means, covs, ll / n as f64)
    }

    /// One E+M pass against `naive_step`, clusters `spread` apart: far apart, most responsibilities
    /// fall below the cut and the moments run over packed rows; close together, over all rows.
    fn check_one_em_step(d: usize, n: usize, spread: f64) {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let k = 4;
        let data: Vec<f64> = (0..n * d).map(|i| rng.gen_range(-1.0..1.0) + spread * ((i / d) % 5) as f64).collect();
        let weights = vec![0.1, 0.2, 0.3, 0.4];
        let means: Vec<f64> = (0..k * d).map(|i| spread * (i / d) as f64 * 0.7 + 0.1 * (i % d) as f64).collect();
        let mut covs = vec![0.0; k * d * d];
        for c in 0..k {
            for a in 0..d {
                for b in 0..d {
                    covs[c * d * d + a * d + b] = if a == b { 1.0 + c as f64 } else { 0.3 };
                }
            }
        }
        let g = GaussianMixture::from_parts(d, weights, means, covs).unwrap();
        let centre = vec![spread; d];
        let mut engine = Engine::new(n, d, k);
        let prep = Prepared::new(&g, &centre);
        let stats = engine.pass(&data, &prep, true);
        let ll = stats.log_likelihood / n as f64;
        let next = m_step(&g, stats, 1e-6);
        let (w, m, cov, naive_ll) = naive_step(&data, d, &g, 1e-6);
        assert!((ll - naive_ll).abs() < 1e-10 * naive_ll.abs(), "{ll} vs {naive_ll}");
        let close =
            |a: &[f64], b: &[f64], tol: f64| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol * (1.0 + y.abs()));
        assert!(close(next.weights(), &w, 1e-10));
        assert!(close(next.means(), &m, 1e-10));
        assert!(close(next.covariances(), &cov, 1e-9));
        // The scoring pass gives the same likelihood without the moments.
        assert_eq!(engine.pass(&data, &prep, false).log_likelihood / n as f64, ll);
    }

    #[test]
    fn one_em_step_matches_naive_implementation_separated() {
        check_one_em_step(3, 9_000, 20.0); // more than two blocks, and a partial chunk
    }

    #[test]
    fn one_em_step_matches_naive_implementation_overlapping() {
        check_one_em_step(5, 3_000, 0.5); // odd dimension: the whitening's lone last row
    }
}
