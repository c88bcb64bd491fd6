//! Single-precision batch scorer behind `GaussianMixture::log_density_batch`.
//!
//! Rows are scored 16 at a time (one AVX-512 f32 vector per coordinate); per component the
//! whitening walks only the lower triangle of L⁻¹ (D(D+1)/2 multiply-adds per row instead of D²)
//! on L1-resident scratch, and the log-sum-exp uses the vectorisable `exp`.
//! `mul_add` becomes one FMA instruction in the AVX2/AVX-512 builds (the baseline build, for CPUs
//! without FMA, calls the slower software fma: correct, just not the fast path).

use crate::simd::{exp_neg_f32, multiversion};
use std::cell::RefCell;

const LANES: usize = 16;

#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Tables {
    dim: usize,
    /// Weighted mean of the component means: subtracted (in f64) before rounding to f32.
    centre: Vec<f64>,
    /// K × D, means minus `centre`.
    means: Vec<f32>,
    /// K × D(D+1)/2: columns of L⁻¹'s lower triangle, packed (column p holds rows p..D).
    inverse_cholesky: Vec<f32>,
    log_norm: Vec<f32>,
}

thread_local! {
    /// Per-thread scratch (D × 16 transposed rows, the same minus one mean, their whitened
    /// values; K × 16 log terms),
    /// so scoring does not allocate after the first call.
    static SCRATCH: RefCell<(Vec<f32>, Vec<f32>)> = const { RefCell::new((Vec::new(), Vec::new())) };
}

impl Tables {
    pub(crate) fn new(dim: usize, weights: &[f64], means: &[f64], inverse_cholesky: &[f64], log_norm: &[f64]) -> Tables {
        let k = weights.len();
        let mut centre = vec![0.0; dim];
        for c in 0..k {
            for d in 0..dim {
                centre[d] += weights[c] * means[c * dim + d];
            }
        }
        let means32 = (0..k * dim).map(|i| (means[i] - centre[i % dim]) as f32).collect();
        let mut packed = Vec::with_capacity(k * dim * (dim + 1) / 2);
        for c in 0..k {
            for p in 0..dim {
                for j in p..dim {
                    packed.push(inverse_cholesky[c * dim * dim + j * dim + p] as f32);
                }
            }
        }
        Tables {
            dim,
            centre,
            means: means32,
            inverse_cholesky: packed,
            log_norm: log_norm.iter().map(|&v| v as f32).collect(),
        }
    }

    pub(crate) fn score(&self, xs: &[f64], out: &mut [f64]) {
        let (d, k) = (self.dim, self.log_norm.len());
        SCRATCH.with(|cell| {
            let mut scratch = cell.borrow_mut();
            let (xt, terms) = &mut *scratch;
            xt.resize(3 * d * LANES, 0.0);
            terms.resize(k * LANES, 0.0);
            score_all(self, xs, out, xt, terms);
        })
    }

    #[inline(always)]
    fn score_block(&self, rows: &[f64], out: &mut [f64], xt: &mut [f32], terms: &mut [f32]) {
        let d = self.dim;
        let m = out.len();
        // Transpose and centre; pad the tail block by repeating its last row.
        for l in 0..LANES {
            let row = &rows[l.min(m - 1) * d..][..d];
            for p in 0..d {
                xt[p * LANES + l] = (row[p] - self.centre[p]) as f32;
            }
        }
        let tri = d * (d + 1) / 2;
        let (x, rest) = xt.split_at_mut(d * LANES);
        let (xc, z) = rest.split_at_mut(d * LANES);
        for (c, term) in terms.chunks_exact_mut(LANES).enumerate() {
            let mu = &self.means[c * d..][..d];
            let li = &self.inverse_cholesky[c * tri..][..tri];
            for p in 0..d {
                for l in 0..LANES {
                    xc[p * LANES + l] = x[p * LANES + l] - mu[p];
                }
            }
            // z = L⁻¹ xc column by column: the D accumulators are independent, so the FMAs
            // pipeline instead of waiting on one another (row by row was latency-bound).
            z.fill(0.0);
            let mut offset = 0;
            for p in 0..d {
                let xp = &xc[p * LANES..][..LANES];
                for j in p..d {
                    let coef = li[offset + j - p];
                    let zj = &mut z[j * LANES..][..LANES];
                    for l in 0..LANES {
                        zj[l] = coef.mul_add(xp[l], zj[l]);
                    }
                }
                offset += d - p;
            }
            let mut maha = [0.0f32; LANES];
            for zj in z.chunks_exact(LANES) {
                for l in 0..LANES {
                    maha[l] = zj[l].mul_add(zj[l], maha[l]);
                }
            }
            for l in 0..LANES {
                term[l] = self.log_norm[c] - 0.5 * maha[l];
            }
        }
        let mut max = [f32::NEG_INFINITY; LANES];
        for term in terms.chunks_exact(LANES) {
            for l in 0..LANES {
                max[l] = if term[l] > max[l] { term[l] } else { max[l] };
            }
        }
        let mut sum = [0.0f32; LANES];
        for term in terms.chunks_exact(LANES) {
            for l in 0..LANES {
                sum[l] += exp_neg_f32(term[l] - max[l]);
            }
        }
        for (l, o) in out.iter_mut().enumerate() {
            *o = max[l] as f64 + (sum[l] as f64).ln();
        }
    }
}

multiversion! {
    fn score_all(tables: &Tables, xs: &[f64], out: &mut [f64], xt: &mut [f32], terms: &mut [f32]) -> () {
        for (rows, out) in xs.chunks(LANES * tables.dim).zip(out.chunks_mut(LANES)) {
            tables.score_block(rows, out, xt, terms);
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::GaussianMixture;
    use rand::{Rng, SeedableRng};

    /// Random 12-D mixture (correlated covariances, means far from the origin to exercise the
    /// centring) scored in batch against the f64 reference, including a partial tail block.
    #[test]
    fn batch_matches_reference_log_density() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (d, k, n) = (12, 50, 133);
        let mut weights: Vec<f64> = (0..k).map(|_| rng.gen_range(0.1..1.0)).collect();
        let total: f64 = weights.iter().sum();
        weights.iter_mut().for_each(|w| *w /= total);
        let means: Vec<f64> = (0..k * d).map(|_| 5.0 + rng.gen_range(-1.0..1.0)).collect();
        let mut covs = vec![0.0; k * d * d];
        for c in 0..k {
            let a: Vec<f64> = (0..d * d).map(|_| rng.gen_range(-0.3..0.3)).collect();
            for i in 0..d {
                for j in 0..d {
                    let dot: f64 = (0..d).map(|p| a[i * d + p] * a[j * d + p]).sum();
                    covs[c * d * d + i * d + j] = dot + if i == j { 0.01 } else { 0.0 };
                }
            }
        }
        let g = GaussianMixture::from_parts(d, weights, means, covs).unwrap();
        let xs: Vec<f64> = (0..n * d).map(|_| 5.0 + rng.gen_range(-1.0..1.0)).collect();
        let mut out = vec![0.0; n];
        g.log_density_batch(&xs, &mut out);
        for i in 0..n {
            let exact = g.log_density(&xs[i * d..(i + 1) * d]);
            assert!((out[i] - exact).abs() < 1e-4 * exact.abs().max(1.0), "row {i}: {} vs {exact}", out[i]);
        }
    }
}
