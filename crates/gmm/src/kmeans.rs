//! Initialisation: greedy k-means++ seeding, optional Lloyd iterations, then a mixture from the hard
//! assignment (weights = cluster shares, means and covariances of each cluster, plus the floor).
//!
//! All passes use the same fixed-block parallel scheme as the EM pass, so initialisation is as
//! deterministic as EM. Distances to all centres of a chunk are one faer matmul (x·cᵀ) on data
//! centred on the global mean (the ‖x‖² − 2x·c + ‖c‖² expansion then has no large cancellation).

use crate::kernel::{block_count, block_rows, for_each_block, per_thread, CHUNK};
use crate::GaussianMixture;
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use pointlight_simd::multiversion;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Greedy k-means++ seedings per initialisation, the one with the lowest potential kept.
const SEEDINGS: usize = 3;

/// Rows the seeding looks at, at most (a strided sample of larger data).
const SEED_SAMPLE: usize = 262_144;

struct Workspace {
    /// C × D, column-major, centred rows.
    xt: Vec<f64>,
    /// C × K, column-major, x·cᵀ.
    g: Vec<f64>,
    /// Per row of the chunk: ‖c‖² − 2x·c of the nearest centre, and its index.
    best: Vec<f64>,
    arg: Vec<u32>,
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

/// How the initial mixture is built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Init {
    /// k-means++ seeding (the best of three greedy seedings by potential), clusters from the
    /// nearest seed.
    KMeansPlusPlus,
    /// k-means++ seeding followed by Lloyd iterations, until the relative change of the inertia
    /// is at most `tol` (scikit-learn's default initialisation runs k-means to convergence too).
    KMeans {
        /// Most Lloyd iterations.
        max_iter: usize,
        /// Threshold on the relative change of the inertia.
        tol: f64,
    },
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
    let workspaces = per_thread(|| Workspace {
        xt: vec![0.0; CHUNK * dim],
        g: vec![0.0; CHUNK * k],
        best: vec![0.0; CHUNK],
        arg: vec![0; CHUNK],
    });
    let slots = vec![
        Slot { counts: vec![0.0; k], sums: vec![0.0; k * dim], second: Vec::new(), inertia: 0.0 };
        block_count(data.len() / dim)
    ];
    let mut passes = Passes { data, dim, centre, slots, workspaces };
    let mut centres = passes.best_seeding(k, rng);
    if let Init::KMeans { max_iter, tol } = *init {
        passes.lloyd(&mut centres, max_iter, tol);
    }
    passes.cluster_mixture(&centres, reg_covar)
}

/// The data and the buffers that every assignment pass over it reuses.
struct Passes<'a> {
    data: &'a [f64],
    dim: usize,
    centre: &'a [f64],
    slots: Vec<Slot>,
    workspaces: Vec<std::sync::Mutex<Workspace>>,
}

impl Passes<'_> {
    fn assign(&mut self, centres: &[f64]) -> Slot {
        assign(self.data, self.dim, centres, self.centre, &mut self.slots, &self.workspaces)
    }

    /// The k-means++ seeds (K × D) of the seeding with the lowest inertia on all rows.
    fn best_seeding(&mut self, k: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
        let (data, dim) = (self.data, self.dim);
        let n = data.len() / dim;
        // Seeds only need to cover the clusters: on large data, pick them from every s-th row
        // (Lloyd and EM then run on all rows). Each seeding costs 1 + trials sweeps per seed. A
        // smaller sample finds worse optima, hence one this large.
        let sample: Vec<f64>;
        let seed_data = if n > SEED_SAMPLE && 8 * k <= SEED_SAMPLE {
            sample = data.chunks_exact(dim).step_by(n.div_ceil(SEED_SAMPLE)).flatten().copied().collect();
            &sample[..]
        } else {
            data
        };
        let tiles = SeedTiles::new(seed_data, dim, self.centre);
        let seed_rows = |seeds: &[usize]| -> Vec<f64> {
            seeds.iter().flat_map(|&i| seed_data[i * dim..][..dim].iter().copied()).collect()
        };
        // The best of a few seedings by inertia on all rows: one greedy seeding still lands two
        // seeds in one cluster now and then, which Lloyd and EM then keep; the seedings are cheap
        // next to a restart of the whole fit.
        let streams = (0..SEEDINGS).map(|_| ChaCha8Rng::seed_from_u64(rng.gen())).collect();
        let mut centres = Vec::new();
        let mut best = f64::INFINITY;
        for (seeds, potential) in plus_plus(&tiles, k, streams) {
            let seeds = seed_rows(&seeds);
            let inertia = if seed_data.len() == data.len() { potential } else { self.assign(&seeds).inertia };
            if centres.is_empty() || inertia < best {
                (centres, best) = (seeds, inertia);
            }
        }
        centres
    }

    /// Lloyd iterations until the relative change of the inertia is at most `tol`.
    fn lloyd(&mut self, centres: &mut [f64], max_iter: usize, tol: f64) {
        let (dim, k) = (self.dim, centres.len() / self.dim);
        let mut previous = f64::INFINITY;
        for _ in 0..max_iter {
            let total = self.assign(centres);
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

    /// The mixture of the clusters of the nearest centre: their shares, means and covariances.
    fn cluster_mixture(&mut self, centres: &[f64], reg_covar: f64) -> GaussianMixture {
        let (dim, k) = (self.dim, centres.len() / self.dim);
        self.slots.iter_mut().for_each(|s| s.second = vec![0.0; k * dim * dim]);
        let total = self.assign(centres);
        let mut means = centres.to_vec();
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
        GaussianMixture::regularised(dim, &total.counts, means, covariances, reg_covar)
    }
}

/// The rows the seeding reads, centred on the data's mean and rounded to f32, transposed in
/// tiles of `SEED_LANES` rows, with each row's squared norm as an extra coordinate ((D + 1) ×
/// `SEED_LANES` per tile; lanes past the last row repeat it). Built once per initialisation and
/// shared by its seedings: the sweeps read half the bytes of the f64 rows, need no transposing on
/// the fly, and get a squared distance from one FMA per coordinate (see [`query`]). f32 is plenty
/// to draw seeds by squared distance.
struct SeedTiles {
    dim: usize,
    rows: usize,
    values: Vec<f32>,
}

/// ‖v‖² of f32 coordinates, summed in f64 and rounded once (the same for a row and its query).
fn squared_norm(v: &[f32]) -> f32 {
    v.iter().map(|&x| f64::from(x) * f64::from(x)).sum::<f64>() as f32
}

/// The query vector of a centre c (D coordinates): (−2c, 1, ‖c‖²), so that a tile column's
/// (x, ‖x‖²) dotted with its first D + 1 entries, plus the last, is ‖x‖² − 2x·c + ‖c‖² = |x − c|².
/// On centred data the expansion loses little (distances that matter are not tiny next to ‖x‖²).
fn query(c: &[f32]) -> Vec<f32> {
    c.iter().map(|&v| -2.0 * v).chain([1.0, squared_norm(c)]).collect()
}

impl SeedTiles {
    fn new(data: &[f64], dim: usize, centre: &[f64]) -> SeedTiles {
        let rows = data.len() / dim;
        let stride = (dim + 1) * SEED_LANES;
        let mut values = vec![0.0; rows.div_ceil(SEED_LANES) * stride];
        let mut row32 = vec![0.0f32; dim];
        for (t, tile) in values.chunks_exact_mut(stride).enumerate() {
            for l in 0..SEED_LANES {
                let row = &data[(t * SEED_LANES + l).min(rows - 1) * dim..][..dim];
                for p in 0..dim {
                    row32[p] = (row[p] - centre[p]) as f32;
                    tile[p * SEED_LANES + l] = row32[p];
                }
                tile[dim * SEED_LANES + l] = squared_norm(&row32);
            }
        }
        SeedTiles { dim, rows, values }
    }

    /// f32 values per row: D coordinates and the squared norm.
    fn width(&self) -> usize {
        self.dim + 1
    }

    /// Row `i` as stored (centred, f32, without its norm).
    fn row(&self, i: usize) -> Vec<f32> {
        let tile = &self.values[i / SEED_LANES * SEED_LANES * self.width()..][..SEED_LANES * self.dim];
        tile.iter().skip(i % SEED_LANES).step_by(SEED_LANES).copied().collect()
    }
}

/// Per-block state of the seeding sweeps, per seeding: Σ dist, each candidate's potential, and
/// per-lane partial sums (candidates × `SEED_LANES`, f64).
struct SeedSlot {
    sums: Vec<f64>,
    potentials: Vec<Vec<f64>>,
    lanes: Vec<f64>,
}

/// One greedy seeding in progress: its random stream, seeds so far (row indices), this step's
/// candidates, and the potential of its seeds once the last one is in.
struct Seeding {
    rng: ChaCha8Rng,
    seeds: Vec<usize>,
    candidates: Vec<usize>,
    potential: f64,
}

/// Greedy k-means++ seeding (as scikit-learn): for each new centre, 2 + ⌊ln K⌋ candidates are
/// drawn with probability ∝ squared distance to the nearest centre so far, and the one that
/// lowers the total squared distance most is kept; plain k-means++ often seeds two centres in one
/// cluster and none in another, a local optimum EM does not leave.
///
/// `streams.len()` independent seedings run in lockstep, each on its own random stream, so that
/// every sweep reads the data once for all of them (a block of tiles, 8,192 rows = 416 KB at
/// D = 12, stays in L2 between seedings). Distances, per-block sums
/// and candidate potentials are computed in parallel blocks and reduced in block order. Returns
/// each seeding's seed rows (indices into the tiled rows) and final potential.
fn plus_plus(tiles: &SeedTiles, k: usize, streams: Vec<ChaCha8Rng>) -> Vec<(Vec<usize>, f64)> {
    let (n, dim, count) = (tiles.rows, tiles.dim, streams.len());
    let rows = block_rows(n);
    let trials = 2 + (k as f64).ln() as usize;
    let mut seedings: Vec<Seeding> = streams
        .into_iter()
        .map(|mut rng| {
            let first = rng.gen_range(0..n);
            Seeding { rng, seeds: vec![first], candidates: Vec::with_capacity(trials), potential: f64::INFINITY }
        })
        .collect();
    // Per block, each seeding's distances in turn. Padding lanes start (and stay) at distance 0,
    // so they add nothing and are never drawn.
    let padded = tiles.values.len() / tiles.width();
    let mut dist2 = vec![0.0f32; count * padded];
    let block_len = |b: usize| rows.min(padded - b * rows);
    for (b, block) in dist2.chunks_mut(count * rows).enumerate() {
        for seeding_dist in block.chunks_mut(block_len(b)) {
            let real = n.saturating_sub(b * rows).min(block_len(b));
            seeding_dist[..real].fill(f32::INFINITY);
        }
    }
    let mut slots: Vec<SeedSlot> = (0..block_count(n))
        .map(|_| SeedSlot {
            sums: vec![0.0; count],
            potentials: vec![vec![0.0; trials]; count],
            lanes: vec![0.0; trials * SEED_LANES],
        })
        .collect();
    let mut candidate_queries = vec![Vec::with_capacity(trials * (dim + 2)); count];
    for _ in 1..k {
        // Fold each seeding's newest centre into its distances.
        let centres: Vec<Vec<f32>> =
            seedings.iter().map(|s| query(&tiles.row(*s.seeds.last().expect("one seed")))).collect();
        sweep(tiles, rows, count, &mut dist2, &mut slots, |block, dist, slot| {
            for ((sum, centre), dist) in slot.sums.iter_mut().zip(&centres).zip(dist.chunks_mut(dist.len() / count)) {
                *sum = fold_nearest(block, centre, dist);
            }
        });
        for (i, seeding) in seedings.iter_mut().enumerate() {
            let block_sums: Vec<f64> = slots.iter().map(|s| s.sums[i]).collect();
            let total: f64 = block_sums.iter().sum();
            seeding.candidates.clear();
            if total.is_nan() || total <= 0.0 {
                // Every row coincides with a centre already: any row will do.
                let any = seeding.rng.gen_range(0..n);
                seeding.seeds.push(any);
                seeding.potential = 0.0;
                continue;
            }
            let distances = |b: usize| &dist2[b * count * rows + i * block_len(b)..][..block_len(b)];
            for _ in 0..trials {
                let u = seeding.rng.gen::<f64>() * total;
                seeding.candidates.push(draw(&distances, n, &block_sums, rows, u));
            }
            candidate_queries[i].clear();
            for &cand in &seeding.candidates {
                candidate_queries[i].extend(query(&tiles.row(cand)));
            }
        }
        sweep(tiles, rows, count, &mut dist2, &mut slots, |block, dist, slot| {
            let per_seeding = dist.len() / count;
            for ((i, dist), potentials) in dist.chunks(per_seeding).enumerate().zip(&mut slot.potentials) {
                if !seedings[i].candidates.is_empty() {
                    candidate_potentials(block, &candidate_queries[i], dist, potentials, &mut slot.lanes);
                }
            }
        });
        for (i, seeding) in seedings.iter_mut().enumerate() {
            if seeding.candidates.is_empty() {
                continue;
            }
            let best;
            (seeding.potential, best) = (0..trials)
                .map(|t| (slots.iter().map(|s| s.potentials[i][t]).sum::<f64>(), t))
                .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
            seeding.seeds.push(seeding.candidates[best]);
        }
    }
    seedings.into_iter().map(|s| (s.seeds, s.potential)).collect()
}

/// Runs `f(tiles, distances of every seeding, slot)` over the fixed blocks of `rows` rows in
/// parallel.
fn sweep(
    tiles: &SeedTiles,
    rows: usize,
    seedings: usize,
    dist2: &mut [f32],
    slots: &mut [SeedSlot],
    f: impl Fn(&[f32], &mut [f32], &mut SeedSlot) + Sync,
) {
    let blocks = tiles.values.par_chunks(rows * tiles.width()).zip(dist2.par_chunks_mut(seedings * rows));
    blocks.zip(slots.par_iter_mut()).for_each(|((block, dist), slot)| f(block, dist, slot));
}

/// Rows per tile of the seeding sweeps: one AVX-512 register of f32, a row per lane.
const SEED_LANES: usize = 16;

/// |x_l − c|² for the `SEED_LANES` rows of a tile, one row per lane, from the centre's
/// [`query`]: one FMA chain over the D + 1 tile rows (one register; tiles and candidates are
/// independent, so chains overlap), clamped at 0 (the expansion can round below). `mul_add` is
/// correctly rounded everywhere, so every instruction set gives these bits.
#[inline(always)]
fn tile_distances(tile: &[f32], query: &[f32]) -> [f32; SEED_LANES] {
    let (q, norm) = query.split_at(query.len() - 1);
    let mut acc = [norm[0]; SEED_LANES];
    for (col, &qp) in tile.chunks_exact(SEED_LANES).zip(q) {
        for l in 0..SEED_LANES {
            acc[l] = col[l].mul_add(qp, acc[l]);
        }
    }
    acc.map(|d| if d > 0.0 { d } else { 0.0 })
}

multiversion! {
    /// dist_i = min(dist_i, |x_i − c|²) over a block's tiles, c given by its [`query`]; returns
    /// Σ dist (per-lane f64 sums, reduced in lane order).
    fn fold_nearest(tiles: &[f32], query: &[f32], dist: &mut [f32]) -> f64 {
        let mut sums = [0.0f64; SEED_LANES];
        for (tile, dv) in tiles.chunks_exact(SEED_LANES * (query.len() - 1)).zip(dist.chunks_exact_mut(SEED_LANES)) {
            let d = tile_distances(tile, query);
            for l in 0..SEED_LANES {
                dv[l] = if d[l] < dv[l] { d[l] } else { dv[l] };
                sums[l] += f64::from(dv[l]);
            }
        }
        sums.iter().sum()
    }
}

multiversion! {
    /// pot_t = Σ_i min(dist_i, |x_i − c_t|²) for each candidate's [`query`] in `queries` (one
    /// after another): all candidates in one sweep over the block (each tile read once),
    /// per-lane f64 sums in `lanes`.
    fn candidate_potentials(tiles: &[f32], queries: &[f32], dist: &[f32], pot: &mut [f64], lanes: &mut [f64]) -> () {
        let width = queries.len() / pot.len();
        lanes.fill(0.0);
        for (tile, dv) in tiles.chunks_exact(SEED_LANES * (width - 1)).zip(dist.chunks_exact(SEED_LANES)) {
            for (lane_sums, query) in lanes.chunks_exact_mut(SEED_LANES).zip(queries.chunks_exact(width)) {
                let d = tile_distances(tile, query);
                for l in 0..SEED_LANES {
                    lane_sums[l] += f64::from(if d[l] < dv[l] { d[l] } else { dv[l] });
                }
            }
        }
        for (p, lane_sums) in pot.iter_mut().zip(lanes.chunks_exact(SEED_LANES)) {
            *p = lane_sums.iter().sum();
        }
    }
}

/// The row whose cumulative squared distance first exceeds `u` (blocks first, then rows);
/// `distances(b)` is block b's slice, `n` the number of real rows.
fn draw<'a>(distances: &impl Fn(usize) -> &'a [f32], n: usize, block_sums: &[f64], rows: usize, mut u: f64) -> usize {
    let mut block = block_sums.len() - 1;
    for (b, &s) in block_sums.iter().enumerate() {
        if u < s {
            block = b;
            break;
        }
        u -= s;
    }
    let start = block * rows;
    let slice = &distances(block)[..(n - start).min(rows)];
    for (i, &dv) in slice.iter().enumerate() {
        let dv = f64::from(dv);
        if u < dv {
            return start + i;
        }
        u -= dv;
    }
    start + slice.len() - 1
}

multiversion! {
    /// For each row of a chunk, the nearest centre (ties: the lowest index) by ‖c‖² − 2x·c, from
    /// g = x·cᵀ (C × K, column-major) and the centres' squared norms; rows in lanes, so that the
    /// scan over centres vectorises (the per-row scan was a chain of compare-and-branch).
    fn nearest(g: &[f64], norms: &[f64], best: &mut [f64], arg: &mut [u32]) -> () {
        let c = best.len();
        best.fill(f64::INFINITY);
        arg.fill(0);
        for (j, (col, &norm)) in g.chunks_exact(c).zip(norms).enumerate() {
            for ((b, a), &x) in best.iter_mut().zip(arg.iter_mut()).zip(col) {
                let d = norm - 2.0 * x;
                let closer = d < *b;
                *b = if closer { d } else { *b };
                *a = if closer { j as u32 } else { *a };
            }
        }
    }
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
            nearest(&ws.g[..c * k], &norms, &mut ws.best[..c], &mut ws.arg[..c]);
            for (i, x) in rows.chunks_exact(dim).enumerate() {
                let j = ws.arg[i] as usize;
                let xn: f64 = (0..dim).map(|p| ws.xt[p * c + i] * ws.xt[p * c + i]).sum();
                slot.inertia += (xn + ws.best[i]).max(0.0);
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
            assert!(
                (g.means()[2 * c] - m[0]).abs() < 0.05 && (g.means()[2 * c + 1] - m[1]).abs() < 0.05,
                "{:?}",
                g.means()
            );
            assert!((g.weights()[c] - 1.0 / 3.0).abs() < 1e-3);
        }
    }

    /// The tiled f32 seeding sweeps (expanded distances) against plain f64 loops: 29 rows (a
    /// whole tile and a padded one), 7 coordinates (pairs and a remainder), three candidates,
    /// data off-centre. The expansion's rounding is relative to ‖x‖² + ‖c‖², hence the tolerance.
    #[test]
    fn seeding_sweeps_match_plain_loops() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (n, dim, trials) = (29, 7, 3);
        let data: Vec<f64> = (0..n * dim).map(|_| rng.gen_range(7.0..13.0)).collect();
        let centre = vec![10.0; dim];
        let tiles = SeedTiles::new(&data, dim, &centre);
        assert!(tiles.row(17).iter().zip(&data[17 * dim..][..dim]).all(|(&a, b)| a == (b - 10.0) as f32));
        let candidates: Vec<f64> = (0..trials * dim).map(|_| rng.gen_range(-3.0..3.0)).collect();
        let queries: Vec<f32> = candidates
            .chunks_exact(dim)
            .flat_map(|c| query(&c.iter().map(|&v| v as f32).collect::<Vec<_>>()))
            .collect();
        let start: Vec<f64> =
            (0..n).map(|i| if i % 3 == 0 { f64::INFINITY } else { rng.gen_range(0.0..20.0) }).collect();
        let norm2 = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>();
        let x = |i: usize| -> Vec<f64> { (0..dim).map(|p| data[i * dim + p] - 10.0).collect() };
        let plain = |i: usize, c: &[f64]| -> f64 { x(i).iter().zip(c).map(|(a, b)| (a - b).powi(2)).sum() };
        let scale = |i: usize, c: &[f64]| norm2(&x(i)) + norm2(c) + 1.0;

        let mut dist: Vec<f32> = (0..2 * SEED_LANES).map(|i| if i < n { start[i] as f32 } else { 0.0 }).collect();
        let total = fold_nearest(&tiles.values, &queries[..dim + 2], &mut dist);
        let c0 = &candidates[..dim];
        let expected: Vec<f64> = (0..n).map(|i| start[i].min(plain(i, c0))).collect();
        for i in 0..n {
            assert!(
                (f64::from(dist[i]) - expected[i]).abs() <= 1e-6 * scale(i, c0),
                "row {i}: {} vs {}",
                dist[i],
                expected[i]
            );
        }
        assert!(dist[n..].iter().all(|&d| d == 0.0), "padding lanes stay at 0");
        let sum: f64 = expected.iter().sum();
        assert!((total - sum).abs() <= 1e-5 * sum, "{total} vs {sum}");

        let (mut pot, mut lanes) = (vec![0.0; trials], vec![0.0; trials * SEED_LANES]);
        candidate_potentials(&tiles.values, &queries, &dist, &mut pot, &mut lanes);
        for (t, &p) in pot.iter().enumerate() {
            let c = &candidates[t * dim..][..dim];
            let want: f64 = (0..n).map(|i| f64::from(dist[i]).min(plain(i, c))).sum();
            assert!((p - want).abs() <= 1e-5 * want, "candidate {t}: {p} vs {want}");
        }
    }

    /// Seedings in lockstep share sweeps but nothing else: each gives the seeds and potential it
    /// gives alone on the same stream. Two blocks of rows (the last one partial), a few
    /// separated clusters so that the greedy choice matters.
    #[test]
    fn lockstep_seedings_equal_seedings_alone() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (n, dim, k) = (block_rows(10_000) + 1_001, 3, 6);
        let data: Vec<f64> = (0..n * dim).map(|i| (i % 5) as f64 * 4.0 + rng.gen_range(-1.0..1.0)).collect();
        let tiles = SeedTiles::new(&data, dim, &[4.0, 4.0, 4.0]);
        let streams: Vec<ChaCha8Rng> = (0..3).map(|s| ChaCha8Rng::seed_from_u64(100 + s)).collect();
        let together = plus_plus(&tiles, k, streams.clone());
        for (stream, result) in streams.into_iter().zip(&together) {
            let alone = plus_plus(&tiles, k, vec![stream]);
            assert_eq!(&alone[0], result);
            assert_eq!(result.0.len(), k);
        }
        assert_ne!(together[0].0, together[1].0, "different streams draw different seeds");
    }
}
