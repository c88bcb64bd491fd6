//! Initialisation: greedy k-means++ seeding, optional Lloyd iterations, then a mixture from the hard
//! assignment (weights = cluster shares, means and covariances of each cluster, plus the floor).
//!
//! All passes use the same fixed-block parallel scheme as the EM pass, so initialisation is as
//! deterministic as EM. Distances to all centres of a chunk are one faer matmul (x·cᵀ) on data
//! centred on the global mean (the ‖x‖² − 2x·c + ‖c‖² expansion then has no large cancellation).

use crate::kernel::{block_count, block_rows, for_each_block, per_thread, sum8, CHUNK};
use crate::simd::multiversion;
use crate::{em::regularised_mixture, GaussianMixture, Init};
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Greedy k-means++ seedings per initialisation, the one with the lowest potential kept.
const SEEDINGS: usize = 3;

struct Workspace {
    /// C × D, column-major, centred rows.
    xt: Vec<f64>,
    /// C × K, column-major, x·cᵀ.
    g: Vec<f64>,
}

#[derive(Clone)]
struct Slot {
    counts: Vec<f64>,
    /// K × D: Σ (x − c) over each cluster.
    sums: Vec<f64>,
    /// K × D × D: Σ (x − c)(x − c)ᵀ (final pass only).
    second: Vec<f64>,
    inertia: f64,
}

/// Builds the initial mixture for one restart.
pub(crate) fn initial_mixture(
    data: &[f64],
    dim: usize,
    k: usize,
    init: &Init,
    reg_covar: f64,
    centre: &[f64],
    rng: &mut ChaCha8Rng,
) -> GaussianMixture {
    let n = data.len() / dim;
    // The best of a few seedings by potential (Σ squared distance to the nearest seed): one
    // greedy seeding still lands two seeds in one cluster now and then, which Lloyd and EM then
    // keep; the seedings are cheap next to a restart of the whole fit.
    let mut centres = Vec::new();
    let mut best = f64::INFINITY;
    for _ in 0..SEEDINGS {
        let (seeds, potential) = plus_plus(data, dim, k, rng);
        if centres.is_empty() || potential < best {
            (centres, best) = (seeds, potential);
        }
    }
    let workspaces = per_thread(|| Workspace { xt: vec![0.0; CHUNK * dim], g: vec![0.0; CHUNK * k] });
    let mut slots = vec![
        Slot { counts: vec![0.0; k], sums: vec![0.0; k * dim], second: Vec::new(), inertia: 0.0 };
        block_count(n)
    ];
    if let Init::KMeans { max_iter, tol } = *init {
        let mut previous = f64::INFINITY;
        for _ in 0..max_iter {
            let total = assign(data, dim, &centres, centre, &mut slots, &workspaces);
            for c in 0..k {
                if total.counts[c] > 0.0 {
                    for p in 0..dim {
                        centres[c * dim + p] += total.sums[c * dim + p] / total.counts[c];
                    }
                }
            }
            if (previous - total.inertia).abs() <= tol * total.inertia {
                break;
            }
            previous = total.inertia;
        }
    }
    slots.iter_mut().for_each(|s| s.second = vec![0.0; k * dim * dim]);
    let total = assign(data, dim, &centres, centre, &mut slots, &workspaces);
    let mut means = centres.clone();
    let mut covariances = vec![0.0; k * dim * dim];
    for c in 0..k {
        let count = total.counts[c].max(1.0);
        let delta: Vec<f64> = (0..dim).map(|p| total.sums[c * dim + p] / count).collect();
        for p in 0..dim {
            means[c * dim + p] += delta[p];
            for q in 0..dim {
                covariances[c * dim * dim + p * dim + q] =
                    total.second[c * dim * dim + p * dim + q] / count - delta[p] * delta[q];
            }
        }
    }
    regularised_mixture(dim, &total.counts, means, covariances, reg_covar)
}

/// Greedy k-means++ seeding (as scikit-learn): for each new centre, 2 + ⌊ln K⌋ candidates are
/// drawn with probability ∝ squared distance to the nearest centre so far, and the one that
/// lowers the total squared distance most is kept; plain k-means++ often seeds two centres in one
/// cluster and none in another, a local optimum EM does not leave. Distances, per-block sums and
/// candidate potentials are computed in parallel blocks and reduced in block order.
fn plus_plus(data: &[f64], dim: usize, k: usize, rng: &mut ChaCha8Rng) -> (Vec<f64>, f64) {
    let n = data.len() / dim;
    let rows = block_rows(n);
    let blocks = block_count(n);
    let trials = 2 + (k as f64).ln() as usize;
    let mut centres = Vec::with_capacity(k * dim);
    let first = rng.gen_range(0..n);
    centres.extend_from_slice(&data[first * dim..(first + 1) * dim]);
    let mut dist2 = vec![f64::INFINITY; n];
    let mut block_sums = vec![0.0; blocks];
    let mut potentials = vec![vec![0.0; trials]; blocks];
    let workspaces = per_thread(|| ());
    let mut candidate_rows = vec![0.0; trials * dim];
    let mut newest = first;
    // Of the seeds chosen so far, once the last one is in.
    let mut potential = f64::INFINITY;
    for _ in 1..k {
        // Fold the newest centre into the distances.
        let centre = &data[newest * dim..(newest + 1) * dim];
        {
            let mut pairs: Vec<(&mut [f64], &mut f64)> = dist2.chunks_mut(rows).zip(block_sums.iter_mut()).collect();
            for_each_block(data, dim, &mut pairs, &workspaces, |block, _, (dist, sum)| {
                **sum = fold_nearest(block, centre, dist);
            });
        }
        let total: f64 = block_sums.iter().sum();
        if !(total > 0.0) {
            // Every row coincides with a centre already: any row will do.
            newest = rng.gen_range(0..n);
            centres.extend_from_slice(&data[newest * dim..(newest + 1) * dim]);
            potential = 0.0;
            continue;
        }
        let candidates: Vec<usize> = (0..trials).map(|_| draw(&dist2, &block_sums, rows, rng.gen::<f64>() * total)).collect();
        for (row, &cand) in candidate_rows.chunks_exact_mut(dim).zip(&candidates) {
            row.copy_from_slice(&data[cand * dim..(cand + 1) * dim]);
        }
        {
            let mut pairs: Vec<(&[f64], &mut Vec<f64>)> = dist2.chunks(rows).zip(potentials.iter_mut()).collect();
            for_each_block(data, dim, &mut pairs, &workspaces, |block, _, (dist, pot)| {
                candidate_potentials(block, &candidate_rows, dist, pot);
            });
        }
        let best;
        (potential, best) = (0..trials)
            .map(|t| (potentials.iter().map(|p| p[t]).sum::<f64>(), t))
            .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
        newest = candidates[best];
        centres.extend_from_slice(&data[newest * dim..(newest + 1) * dim]);
    }
    (centres, potential)
}

/// |x − c|² with four partial sums (vectorises, and a fixed order whatever the CPU).
#[inline(always)]
fn squared_distance(x: &[f64], c: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let mut xs = x.chunks_exact(4);
    let mut cs = c.chunks_exact(4);
    for (xv, cv) in (&mut xs).zip(&mut cs) {
        for l in 0..4 {
            let d = xv[l] - cv[l];
            acc[l] += d * d;
        }
    }
    let tail: f64 = xs.remainder().iter().zip(cs.remainder()).map(|(a, b)| (a - b) * (a - b)).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

multiversion! {
    /// dist_i = min(dist_i, |x_i − c|²) over a block's rows; returns Σ dist.
    fn fold_nearest(block: &[f64], c: &[f64], dist: &mut [f64]) -> f64 {
        for (x, dv) in block.chunks_exact(c.len()).zip(dist.iter_mut()) {
            let d = squared_distance(x, c);
            *dv = if d < *dv { d } else { *dv };
        }
        sum8(dist)
    }
}

multiversion! {
    /// pot_t = Σ_i min(dist_i, |x_i − c_t|²) for each candidate row c_t of `candidates`: all
    /// candidates in one sweep over the block (independent sums).
    fn candidate_potentials(block: &[f64], candidates: &[f64], dist: &[f64], pot: &mut [f64]) -> () {
        let dim = candidates.len() / pot.len();
        pot.fill(0.0);
        for (x, &dv) in block.chunks_exact(dim).zip(dist) {
            for (p, c) in pot.iter_mut().zip(candidates.chunks_exact(dim)) {
                let d = squared_distance(x, c);
                *p += if d < dv { d } else { dv };
            }
        }
    }
}

/// The row whose cumulative squared distance first exceeds `u` (blocks first, then rows).
fn draw(dist2: &[f64], block_sums: &[f64], rows: usize, mut u: f64) -> usize {
    let mut block = block_sums.len() - 1;
    for (b, &s) in block_sums.iter().enumerate() {
        if u < s {
            block = b;
            break;
        }
        u -= s;
    }
    let start = block * rows;
    let slice = &dist2[start..(start + rows).min(dist2.len())];
    for (i, &dv) in slice.iter().enumerate() {
        if u < dv {
            return start + i;
        }
        u -= dv;
    }
    start + slice.len() - 1
}

/// Assigns each row to its nearest centre and accumulates per-cluster statistics (second moments
/// only when the slots have room for them); returns the statistics summed in block order.
fn assign(
    data: &[f64],
    dim: usize,
    centres: &[f64],
    centre: &[f64],
    slots: &mut [Slot],
    workspaces: &[std::sync::Mutex<Workspace>],
) -> Slot {
    let k = centres.len() / dim;
    // Centred centres, D × K column-major, and their squared norms.
    let ct: Vec<f64> = (0..k * dim).map(|i| centres[i] - centre[i % dim]).collect();
    let norms: Vec<f64> = ct.chunks_exact(dim).map(|c| c.iter().map(|v| v * v).sum()).collect();
    for_each_block(data, dim, slots, workspaces, |block, ws, slot| {
        slot.counts.fill(0.0);
        slot.sums.fill(0.0);
        slot.second.fill(0.0);
        slot.inertia = 0.0;
        let with_second = !slot.second.is_empty();
        for rows in block.chunks(CHUNK * dim) {
            let c = rows.len() / dim;
            for p in 0..dim {
                for i in 0..c {
                    ws.xt[p * c + i] = rows[i * dim + p] - centre[p];
                }
            }
            matmul(
                MatMut::from_column_major_slice_mut(&mut ws.g[..c * k], c, k),
                Accum::Replace,
                MatRef::from_column_major_slice(&ws.xt[..c * dim], c, dim),
                MatRef::from_column_major_slice(&ct, dim, k),
                1.0,
                Par::Seq,
            );
            for (i, x) in rows.chunks_exact(dim).enumerate() {
                let mut best = (f64::INFINITY, 0);
                for j in 0..k {
                    let d = norms[j] - 2.0 * ws.g[j * c + i];
                    if d < best.0 {
                        best = (d, j);
                    }
                }
                let j = best.1;
                let xn: f64 = (0..dim).map(|p| ws.xt[p * c + i] * ws.xt[p * c + i]).sum();
                slot.inertia += (xn + best.0).max(0.0);
                slot.counts[j] += 1.0;
                let cj = &centres[j * dim..(j + 1) * dim];
                for p in 0..dim {
                    let dp = x[p] - cj[p];
                    slot.sums[j * dim + p] += dp;
                    if with_second {
                        for q in 0..dim {
                            slot.second[(j * dim + p) * dim + q] += dp * (x[q] - cj[q]);
                        }
                    }
                }
            }
        }
    });
    let mut total = slots[0].clone();
    for slot in &slots[1..] {
        total.counts.iter_mut().zip(&slot.counts).for_each(|(a, b)| *a += b);
        total.sums.iter_mut().zip(&slot.sums).for_each(|(a, b)| *a += b);
        total.second.iter_mut().zip(&slot.second).for_each(|(a, b)| *a += b);
        total.inertia += slot.inertia;
    }
    total
}
