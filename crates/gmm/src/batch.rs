//! Single-precision batch scorer behind `GaussianMixture::log_density_batch`.
//!
//! Rows are scored 16 at a time (one AVX-512 f32 vector per coordinate). Per component, the
//! whitened vector z = L⁻¹ (x − μ) is built in tiles of `TILE` output coordinates held in
//! registers: each step reads one centred coordinate and does `TILE` independent FMAs, and a tile
//! is squared into the Mahalanobis sum as soon as it is done, so z never goes through memory
//! (accumulating z in scratch chained every FMA on a store-to-load round trip). The log-sum-exp
//! uses the vectorisable `exp` and `ln`.
//! `mul_add` becomes one FMA instruction in the AVX2/AVX-512 builds (the baseline build, for CPUs
//! without FMA, calls the slower software fma: correct, just not the fast path).

use crate::simd::{exp_neg_f32, ln_f32};
use pointlight_simd::multiversion;
use std::cell::RefCell;

const LANES: usize = 16;
/// Output coordinates of z per register tile: independent FMA chains, enough to hide the FMA
/// latency, few enough (with the centred coordinate) to stay in registers on AVX2 too.
const TILE: usize = 4;

#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Tables {
    dim: usize,
    /// Weighted mean of the component means: subtracted (in f64) before rounding to f32.
    centre: Vec<f64>,
    /// K × D, means minus `centre`.
    means: Vec<f32>,
    /// Per component, per tile of `TILE` rows of L⁻¹ (rows j0..j0 + TILE): for each column p up to
    /// the tile's last row, the `TILE` entries L⁻¹[j0 + i][p] (zero above the diagonal and past D).
    tiles: Vec<f32>,
    log_norm: Vec<f32>,
}

thread_local! {
    /// Per-thread scratch (D × 16 transposed rows; K × 16 log terms), so that scoring does not
    /// allocate after the first call.
    static SCRATCH: RefCell<(Vec<f32>, Vec<f32>)> = const { RefCell::new((Vec::new(), Vec::new())) };
}

/// Columns that tile `t` (rows t·TILE ..) reads: up to its last row within D.
#[inline(always)]
fn tile_columns(t: usize, dim: usize) -> usize {
    ((t + 1) * TILE).min(dim)
}

/// f32 values per component in [`Tables::tiles`].
fn tile_values(dim: usize) -> usize {
    (0..dim.div_ceil(TILE)).map(|t| tile_columns(t, dim) * TILE).sum()
}

impl Tables {
    pub(crate) fn new(
        dim: usize,
        weights: &[f64],
        means: &[f64],
        inverse_cholesky: &[f64],
        log_norm: &[f64],
    ) -> Tables {
        let k = weights.len();
        let mut centre = vec![0.0; dim];
        for c in 0..k {
            for d in 0..dim {
                centre[d] += weights[c] * means[c * dim + d];
            }
        }
        let means32 = (0..k * dim).map(|i| (means[i] - centre[i % dim]) as f32).collect();
        let mut tiles = Vec::with_capacity(k * tile_values(dim));
        for c in 0..k {
            let li = &inverse_cholesky[c * dim * dim..][..dim * dim];
            for t in 0..dim.div_ceil(TILE) {
                for p in 0..tile_columns(t, dim) {
                    for j in t * TILE..(t + 1) * TILE {
                        tiles.push(if j < dim && p <= j { li[j * dim + p] as f32 } else { 0.0 });
                    }
                }
            }
        }
        Tables { dim, centre, means: means32, tiles, log_norm: log_norm.iter().map(|&v| v as f32).collect() }
    }

    pub(crate) fn score(&self, xs: &[f64], out: &mut [f64]) {
        let (d, k) = (self.dim, self.log_norm.len());
        SCRATCH.with(|cell| {
            let mut scratch = cell.borrow_mut();
            let (xt, terms) = &mut *scratch;
            xt.resize(d * LANES, 0.0);
            terms.resize(k * LANES, 0.0);
            score_all(self, xs, out, xt, terms);
        })
    }

    #[inline(always)]
    fn score_block(&self, rows: &[f64], out: &mut [f64], x: &mut [f32], terms: &mut [f32]) {
        let d = self.dim;
        let m = out.len();
        // Transpose and centre; pad the tail block by repeating its last row.
        for l in 0..LANES {
            let row = &rows[l.min(m - 1) * d..][..d];
            for p in 0..d {
                x[p * LANES + l] = (row[p] - self.centre[p]) as f32;
            }
        }
        let per_component = tile_values(d);
        for (c, term) in terms.chunks_exact_mut(LANES).enumerate() {
            let mu = &self.means[c * d..][..d];
            let mut coefs = &self.tiles[c * per_component..][..per_component];
            let mut maha = [0.0f32; LANES];
            for t in 0..d.div_ceil(TILE) {
                let columns = tile_columns(t, d);
                let (tile, rest) = coefs.split_at(columns * TILE);
                coefs = rest;
                let mut acc = [[0.0f32; LANES]; TILE];
                for (p, coef) in tile.chunks_exact(TILE).enumerate() {
                    let xp = &x[p * LANES..][..LANES];
                    let xc: [f32; LANES] = std::array::from_fn(|l| xp[l] - mu[p]);
                    for i in 0..TILE {
                        for l in 0..LANES {
                            acc[i][l] = coef[i].mul_add(xc[l], acc[i][l]);
                        }
                    }
                }
                for zi in &acc {
                    for l in 0..LANES {
                        maha[l] = zi[l].mul_add(zi[l], maha[l]);
                    }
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
        let log_sum = sum.map(ln_f32);
        for (l, o) in out.iter_mut().enumerate() {
            *o = max[l] as f64 + log_sum[l] as f64;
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

    /// Random mixtures (correlated covariances, means far from the origin to exercise the
    /// centring) scored in batch against the f64 reference, including a partial tail block; the
    /// dimensions cover a whole number of tiles (12), a partial last tile (7) and a single one (3).
    #[test]
    fn batch_matches_reference_log_density() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for (d, k, n) in [(12, 50, 133), (7, 10, 40), (3, 5, 9)] {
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
                assert!(
                    (out[i] - exact).abs() < 1e-4 * exact.abs().max(1.0),
                    "dim {d}, row {i}: {} vs {exact}",
                    out[i]
                );
            }
        }
    }
}
