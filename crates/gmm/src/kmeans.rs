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

/// Rows the seeding looks at, at most (a strided sample of larger data).
const SEED_SAMPLE: usize = 262_144;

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
    // Seeds only need to cover the clusters: on large data, pick them from every s-th row
    // (Lloyd and EM then run on all rows). Each seeding costs 1 + trials sweeps per seed.
    // Measured on the 100k benchmark, seeding from a 32k sample found worse optima (final
    // log-likelihood 0.2–0.4 % lower on two seeds of three), hence a sample this large.
    let sample: Vec<f64>;
    let seed_data = if n > SEED_SAMPLE && 8 * k <= SEED_SAMPLE {
        sample = data.chunks_exact(dim).step_by(n.div_ceil(SEED_SAMPLE)).flatten().copied().collect();
        &sample[..]
    } else {
        data
    };
    let workspaces = per_thread(|| Workspace { xt: vec![0.0; CHUNK * dim], g: vec![0.0; CHUNK * k] });
    let mut slots = vec![
        Slot { counts: vec![0.0; k], sums: vec![0.0; k * dim], second: Vec::new(), inertia: 0.0 };
        block_count(n)
    ];
    // The best of a few seedings by inertia on all rows: one greedy seeding still lands two
    // seeds in one cluster now and then, which Lloyd and EM then keep; the seedings are cheap
    // next to a restart of the whole fit.
    let mut centres = Vec::new();
    let mut best = f64::INFINITY;
    for _ in 0..SEEDINGS {
        let (seeds, potential) = plus_plus(seed_data, dim, k, rng);
        let inertia = if seed_data.len() == data.len() {
            potential
        } else {
            assign(data, dim, &seeds, centre, &mut slots, &workspaces).inertia
        };
        if centres.is_empty() || inertia < best {
            (centres, best) = (seeds, inertia);
        }
    }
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
    let workspaces = per_thread(|| SeedWorkspace { tile: vec![0.0; SEED_LANES * dim], lanes: vec![0.0; SEED_LANES * trials] });
    let mut candidate_rows = vec![0.0; trials * dim];
    let mut newest = first;
    // Of the seeds chosen so far, once the last one is in.
    let mut potential = f64::INFINITY;
    for _ in 1..k {
        // Fold the newest centre into the distances.
        let centre = &data[newest * dim..(newest + 1) * dim];
        {
            let mut pairs: Vec<(&mut [f64], &mut f64)> = dist2.chunks_mut(rows).zip(block_sums.iter_mut()).collect();
            for_each_block(data, dim, &mut pairs, &workspaces, |block, ws, (dist, sum)| {
                **sum = fold_nearest(block, centre, dist, ws);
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
            for_each_block(data, dim, &mut pairs, &workspaces, |block, ws, (dist, pot)| {
                candidate_potentials(block, &candidate_rows, dist, pot, ws);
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

/// Rows per tile of the seeding sweeps: one AVX-512 register of f64, a row per lane.
const SEED_LANES: usize = 8;

/// Per-thread buffers of the seeding sweeps: one tile transposed (D × `SEED_LANES`) and the
/// per-lane potential sums of every candidate.
struct SeedWorkspace {
    tile: Vec<f64>,
    lanes: Vec<f64>,
}

/// |x − c|² with four partial sums over the coordinates (independent add chains), in the same
/// order as `tile_distances` per lane: a row's distance does not depend on where it sits.
#[inline(always)]
fn squared_distance(x: &[f64], c: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let mut xs = x.chunks_exact(4);
    let mut cs = c.chunks_exact(4);
    for (xv, cv) in (&mut xs).zip(&mut cs) {
        for q in 0..4 {
            let d = xv[q] - cv[q];
            acc[q] += d * d;
        }
    }
    let mut tail = 0.0;
    for (a, b) in xs.remainder().iter().zip(cs.remainder()) {
        let d = a - b;
        tail += d * d;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// Transposes `SEED_LANES` rows (row-major, D each) into `tile` (D × `SEED_LANES`).
#[inline(always)]
fn transpose_tile(rows: &[f64], dim: usize, tile: &mut [f64]) {
    for p in 0..dim {
        for l in 0..SEED_LANES {
            tile[p * SEED_LANES + l] = rows[l * dim + p];
        }
    }
}

/// |x_l − c|² for the `SEED_LANES` rows of a transposed tile, one row per lane.
#[inline(always)]
fn tile_distances(tile: &[f64], c: &[f64]) -> [f64; SEED_LANES] {
    let mut acc = [[0.0; SEED_LANES]; 4];
    let mut cols = tile.chunks_exact(4 * SEED_LANES);
    let mut cs = c.chunks_exact(4);
    for (block, cv) in (&mut cols).zip(&mut cs) {
        for q in 0..4 {
            for l in 0..SEED_LANES {
                let d = block[q * SEED_LANES + l] - cv[q];
                acc[q][l] += d * d;
            }
        }
    }
    let mut tail = [0.0; SEED_LANES];
    for (col, &cp) in cols.remainder().chunks_exact(SEED_LANES).zip(cs.remainder()) {
        for l in 0..SEED_LANES {
            let d = col[l] - cp;
            tail[l] += d * d;
        }
    }
    std::array::from_fn(|l| (acc[0][l] + acc[1][l]) + (acc[2][l] + acc[3][l]) + tail[l])
}

multiversion! {
    /// dist_i = min(dist_i, |x_i − c|²) over a block's rows; returns Σ dist.
    fn fold_nearest(block: &[f64], c: &[f64], dist: &mut [f64], ws: &mut SeedWorkspace) -> f64 {
        let dim = c.len();
        let tiles = block.chunks_exact(SEED_LANES * dim);
        let tail = tiles.remainder();
        let (dist_tiles, dist_tail) = dist.split_at_mut(dist.len() - tail.len() / dim);
        for (rows, dv) in tiles.zip(dist_tiles.chunks_exact_mut(SEED_LANES)) {
            transpose_tile(rows, dim, &mut ws.tile);
            let d = tile_distances(&ws.tile, c);
            for l in 0..SEED_LANES {
                dv[l] = if d[l] < dv[l] { d[l] } else { dv[l] };
            }
        }
        for (x, dv) in tail.chunks_exact(dim).zip(dist_tail.iter_mut()) {
            let d = squared_distance(x, c);
            *dv = if d < *dv { d } else { *dv };
        }
        sum8(dist)
    }
}

multiversion! {
    /// pot_t = Σ_i min(dist_i, |x_i − c_t|²) for each candidate row c_t of `candidates`: all
    /// candidates in one sweep over the block, rows in lanes, per-lane sums reduced in order.
    fn candidate_potentials(block: &[f64], candidates: &[f64], dist: &[f64], pot: &mut [f64], ws: &mut SeedWorkspace) -> () {
        let trials = pot.len();
        let dim = candidates.len() / trials;
        let lanes = &mut ws.lanes[..trials * SEED_LANES];
        lanes.fill(0.0);
        let tiles = block.chunks_exact(SEED_LANES * dim);
        let tail = tiles.remainder();
        for (rows, dv) in tiles.zip(dist.chunks_exact(SEED_LANES)) {
            transpose_tile(rows, dim, &mut ws.tile);
            for (lane_sums, c) in lanes.chunks_exact_mut(SEED_LANES).zip(candidates.chunks_exact(dim)) {
                let d = tile_distances(&ws.tile, c);
                for l in 0..SEED_LANES {
                    lane_sums[l] += if d[l] < dv[l] { d[l] } else { dv[l] };
                }
            }
        }
        for (p, lane_sums) in pot.iter_mut().zip(lanes.chunks_exact(SEED_LANES)) {
            *p = lane_sums.iter().sum();
        }
        let dist_tail = &dist[dist.len() - tail.len() / dim..];
        for (x, &dv) in tail.chunks_exact(dim).zip(dist_tail) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Above `SEED_SAMPLE` rows the seeds come from a strided sample: three separated clusters
    /// (rows interleaved, so every stride sees all three) are still found, with their shares.
    #[test]
    fn sampled_seeding_finds_separated_clusters() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let n = SEED_SAMPLE + 40_000;
        let truth = [[0.0, 0.0], [30.0, 0.0], [0.0, 30.0]];
        let data: Vec<f64> = (0..n).flat_map(|i| truth[i % 3].map(|m| m + rng.gen_range(-1.0..1.0))).collect();
        let init = Init::KMeans { max_iter: 20, tol: 1e-6 };
        let g = initial_mixture(&data, 2, 3, &init, 1e-6, &[10.0, 10.0], &mut rng);
        for m in &truth {
            let c = (0..3)
                .min_by(|&a, &b| {
                    let d = |c: usize| (g.means()[2 * c] - m[0]).powi(2) + (g.means()[2 * c + 1] - m[1]).powi(2);
                    d(a).total_cmp(&d(b))
                })
                .unwrap();
            assert!((g.means()[2 * c] - m[0]).abs() < 0.05 && (g.means()[2 * c + 1] - m[1]).abs() < 0.05, "{:?}", g.means());
            assert!((g.weights()[c] - 1.0 / 3.0).abs() < 1e-3);
        }
    }

    /// The tiled seeding sweeps against plain loops: 29 rows (three tiles and a tail), 7
    /// coordinates (one group of four and a remainder), three candidates.
    #[test]
    fn seeding_sweeps_match_plain_loops() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (n, dim, trials) = (29, 7, 3);
        let block: Vec<f64> = (0..n * dim).map(|_| rng.gen_range(-3.0..3.0)).collect();
        let candidates: Vec<f64> = (0..trials * dim).map(|_| rng.gen_range(-3.0..3.0)).collect();
        let start: Vec<f64> = (0..n).map(|i| if i % 3 == 0 { f64::INFINITY } else { rng.gen_range(0.0..20.0) }).collect();
        let plain = |x: &[f64], c: &[f64]| -> f64 { x.iter().zip(c).map(|(a, b)| (a - b) * (a - b)).sum() };
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
        let mut ws = SeedWorkspace { tile: vec![0.0; SEED_LANES * dim], lanes: vec![0.0; SEED_LANES * trials] };

        let mut dist = start.clone();
        let total = fold_nearest(&block, &candidates[..dim], &mut dist, &mut ws);
        let expected: Vec<f64> = (0..n).map(|i| start[i].min(plain(&block[i * dim..][..dim], &candidates[..dim]))).collect();
        assert!(dist.iter().zip(&expected).all(|(&a, &b)| close(a, b)), "{dist:?} vs {expected:?}");
        assert!(close(total, expected.iter().sum()));

        let mut pot = vec![0.0; trials];
        candidate_potentials(&block, &candidates, &dist, &mut pot, &mut ws);
        for (t, &p) in pot.iter().enumerate() {
            let c = &candidates[t * dim..][..dim];
            let want: f64 = (0..n).map(|i| dist[i].min(plain(&block[i * dim..][..dim], c))).sum();
            assert!(close(p, want), "candidate {t}: {p} vs {want}");
        }
    }
}
