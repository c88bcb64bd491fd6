//! The E+M hot loop: one pass over the data computes the log-likelihood and every component's
//! sufficient statistics, chunk by chunk, without an N × K matrix and without allocating.
//!
//! Per chunk of `CHUNK` rows (x̃ = x − centre, D × C, column-major), for every component k with
//! L_k⁻¹ packed as a lower triangle and b_k = −L_k⁻¹(μ_k − centre):
//! 1. y = L_k⁻¹x̃ + b_k = L_k⁻¹(x − μ_k), the whitened vectors, and log π_k N(x | k) =
//!    log_norm_k − ½|y|² (`whiten`: triangular, so about half the flops of a dense whitening);
//! 2. a log-sum-exp per row (vectorised `exp`) gives the responsibilities r;
//! 3. N_k += Σ r, and the lower triangle of Σ r y yᵀ and Σ r y (`moments`): second and first
//!    moments in the whitened frame of the current parameters, i.e. centred on the current mean
//!    and scaled to unit covariance, so that the M-step has no cancellation.
//!
//! The loops are written over fixed-size lane arrays (rows in the lanes) and compiled for
//! AVX-512 / AVX2 at run time (`simd.rs`) rather than as matrix products: at these shapes (inner
//! dimension 13, or K products of D × C · C × (D + 1)) a general matmul spends its time packing,
//! and cannot use the triangular structure.
//!
//! Parallelism is over fixed blocks of rows (size set by N alone), each block accumulating into its
//! own slot; slots are then summed in block order. The result is therefore bit-identical for any
//! number of threads.

use crate::simd::exp_neg;
use crate::GaussianMixture;
use pointlight_simd::multiversion;
use rayon::prelude::*;
use std::sync::Mutex;

/// Rows per chunk: the whitened block (C × K·D f64, 1.2 MB at K = 50, D = 12) stays in a typical
/// core's L2 between the E and M phases, and one component's (24 KB) in L1.
pub(crate) const CHUNK: usize = 256;

/// Rows per tile of the whitening: 32 f64 lanes = four AVX-512 registers per accumulator, two
/// accumulators (eight FMA chains) at a time. Chunks are padded to a multiple.
const TILE: usize = 32;

/// Partial sums per moment (two AVX-512 registers); divides `TILE`.
const LANES: usize = 16;

/// Log-ratio to a row's largest term below which a component's responsibility is set to 0:
/// e^-45 ≈ 3e-20 is below f64 resolution next to the largest term (1) unless thousands of
/// components sit that far below it, so the log-likelihood does not change; the moments lose
/// contributions of relative size 3e-20. In exchange most (row, component) pairs drop out of
/// the moments, and no product r·y·y becomes subnormal (each would cost an Intel core a
/// microcode assist, which a cut near the f64 limit of e^-708 would make common).
const NEGLIGIBLE: f64 = -45.0;

/// Column stride of Y: C rows plus one cache line, so that the D columns a component's moments
/// read together do not all map to the same L1 set.
const STRIDE: usize = CHUNK + 8;

/// Rows per parallel block: at least 16 chunks, and at most ~256 blocks whatever N is, so that
/// the per-block statistics stay small. Depends on N only (determinism across thread counts).
pub(crate) fn block_rows(n: usize) -> usize {
    let min = 8192;
    let by_count = n.div_ceil(256).div_ceil(CHUNK) * CHUNK;
    min.max(by_count)
}

/// Runs `f(block, workspace, slot)` over fixed blocks of rows in parallel, each block with its own
/// slot and a per-thread workspace (preallocated; the mutex is uncontended).
pub(crate) fn for_each_block<S: Send, W: Send>(
    data: &[f64],
    dim: usize,
    slots: &mut [S],
    workspaces: &[Mutex<W>],
    f: impl Fn(&[f64], &mut W, &mut S) + Sync,
) {
    let rows = block_rows(data.len() / dim);
    data.par_chunks(rows * dim).zip(slots.par_iter_mut()).for_each(|(block, slot)| {
        let index = rayon::current_thread_index().unwrap_or(0) % workspaces.len();
        let mut ws = workspaces[index].lock().unwrap_or_else(|e| e.into_inner());
        f(block, &mut ws, slot);
    });
}

/// Number of slots `for_each_block` needs for `n` rows.
pub(crate) fn block_count(n: usize) -> usize {
    n.div_ceil(block_rows(n))
}

/// One workspace per thread of the current rayon pool.
pub(crate) fn per_thread<W>(make: impl Fn() -> W) -> Vec<Mutex<W>> {
    (0..rayon::current_num_threads().max(1)).map(|_| Mutex::new(make())).collect()
}

/// The current parameters laid out for the hot loop.
pub(crate) struct Prepared {
    dim: usize,
    k: usize,
    /// Per component, L⁻¹ as a packed lower triangle, row by row (row j: j+1 values from offset j(j+1)/2).
    tri: Vec<f64>,
    /// Per component, b = −L⁻¹(μ − centre) (K × D).
    bias: Vec<f64>,
    log_norm: Vec<f64>,
    centre: Vec<f64>,
}

impl Prepared {
    pub(crate) fn new(model: &GaussianMixture, centre: &[f64]) -> Prepared {
        let (d, k) = (model.dim(), model.n_components());
        let mut p = Prepared {
            dim: d,
            k,
            tri: vec![0.0; k * d * (d + 1) / 2],
            bias: vec![0.0; k * d],
            log_norm: vec![0.0; k],
            centre: centre.to_vec(),
        };
        p.update(model);
        p
    }

    pub(crate) fn update(&mut self, model: &GaussianMixture) {
        let d = self.dim;
        let tri = d * (d + 1) / 2;
        let inv = model.inverse_cholesky();
        for c in 0..self.k {
            let mu = &model.means()[c * d..(c + 1) * d];
            for j in 0..d {
                let row = &inv[c * d * d + j * d..][..=j];
                self.tri[c * tri + j * (j + 1) / 2..][..=j].copy_from_slice(row);
                self.bias[c * d + j] = -(0..=j).map(|p| row[p] * (mu[p] - self.centre[p])).sum::<f64>();
            }
        }
        self.log_norm.copy_from_slice(model.log_norm());
    }
}

/// Per-thread buffers of the hot loop, sized for one chunk.
pub(crate) struct Workspace {
    xt: Vec<f64>,
    y: Vec<f64>,
    terms: Vec<f64>,
    max: Vec<f64>,
    inv_sum: Vec<f64>,
    /// Responsibilities of one component, r ∘ y_a, and the packed y of the rows with r > 0.
    r: Vec<f64>,
    w: Vec<f64>,
    packed: Vec<f64>,
}

impl Workspace {
    pub(crate) fn new(dim: usize, k: usize) -> Workspace {
        Workspace {
            xt: vec![0.0; CHUNK * dim],
            y: vec![0.0; STRIDE * k * dim],
            terms: vec![0.0; STRIDE * k],
            max: vec![0.0; CHUNK],
            inv_sum: vec![0.0; CHUNK],
            r: vec![0.0; CHUNK],
            w: vec![0.0; CHUNK],
            packed: vec![0.0; CHUNK * dim],
        }
    }
}

/// Sufficient statistics of one block (or, summed, of the whole data set).
#[derive(Clone)]
pub(crate) struct Stats {
    dim: usize,
    /// Σ r per component.
    pub(crate) nk: Vec<f64>,
    /// Per component, D × (D+1) column-major: [Σ r y yᵀ | Σ r y] in that component's whitened
    /// frame; of Σ r y yᵀ only the lower triangle (row ≥ column) is filled.
    pub(crate) moments: Vec<f64>,
    pub(crate) log_likelihood: f64,
}

impl Stats {
    pub(crate) fn new(dim: usize, k: usize) -> Stats {
        Stats { dim, nk: vec![0.0; k], moments: vec![0.0; k * dim * (dim + 1)], log_likelihood: 0.0 }
    }

    fn clear(&mut self) {
        self.nk.fill(0.0);
        self.moments.fill(0.0);
        self.log_likelihood = 0.0;
    }

    fn add(&mut self, other: &Stats) {
        self.nk.iter_mut().zip(&other.nk).for_each(|(a, b)| *a += b);
        self.moments.iter_mut().zip(&other.moments).for_each(|(a, b)| *a += b);
        self.log_likelihood += other.log_likelihood;
    }

    /// Component `c`'s moment block, D × (D+1) column-major (second moments: lower triangle).
    pub(crate) fn moments_of(&self, c: usize) -> &[f64] {
        let size = self.dim * (self.dim + 1);
        &self.moments[c * size..(c + 1) * size]
    }
}

/// Preallocated state of the E+M passes for one data set.
pub(crate) struct Engine {
    slots: Vec<Stats>,
    workspaces: Vec<Mutex<Workspace>>,
    pub(crate) total: Stats,
}

impl Engine {
    pub(crate) fn new(n: usize, dim: usize, k: usize) -> Engine {
        Engine {
            slots: vec![Stats::new(dim, k); block_count(n)],
            workspaces: per_thread(|| Workspace::new(dim, k)),
            total: Stats::new(dim, k),
        }
    }

    /// One pass over `data`: the log-likelihood always, the moments when `with_moments`.
    pub(crate) fn pass(&mut self, data: &[f64], prep: &Prepared, with_moments: bool) -> &Stats {
        let d = prep.dim;
        for_each_block(data, d, &mut self.slots, &self.workspaces, |block, ws, slot| {
            slot.clear();
            for rows in block.chunks(CHUNK * d) {
                chunk(rows, prep, ws, slot, with_moments);
            }
        });
        self.total.clear();
        for slot in &self.slots {
            self.total.add(slot);
        }
        &self.total
    }
}

/// Sum with eight independent accumulators (vectorises; fixed order, so deterministic).
#[inline(always)]
pub(crate) fn sum8(xs: &[f64]) -> f64 {
    let mut acc = [0.0; 8];
    let mut it = xs.chunks_exact(8);
    for c in &mut it {
        for l in 0..8 {
            acc[l] += c[l];
        }
    }
    let tail: f64 = it.remainder().iter().sum();
    acc.iter().sum::<f64>() + tail
}

multiversion! {
    /// x̃ = x − centre as a D × `cp` column-major block; rows past the chunk's end (up to the
    /// tile-padded `cp`) are zero, so that the padded lanes stay finite.
    fn centred_transpose(rows: &[f64], centre: &[f64], cp: usize, xt: &mut [f64]) -> () {
        let d = centre.len();
        let c = rows.len() / d;
        for (p, &shift) in centre.iter().enumerate() {
            let col = &mut xt[p * cp..(p + 1) * cp];
            for (i, x) in col[..c].iter_mut().enumerate() {
                *x = rows[i * d + p] - shift;
            }
            col[c..].fill(0.0);
        }
    }
}

/// Rows `j0..j0 + R` of y = L⁻¹x̃ + b for one tile of `TILE` rows (`x`: x̃ from the tile's first
/// row on, columns `cp` apart; `y`: the component's y from the same row on, columns `STRIDE` apart):
/// the R triangle rows share their loads of x̃ over the common columns 0..=j0, which gives
/// R·TILE/8 independent FMA chains per load of x̃. Adds |y_j|² into `maha`.
#[inline(always)]
fn whiten_rows<const R: usize>(
    l: &[f64],
    bias: &[f64],
    j0: usize,
    x: &[f64],
    cp: usize,
    y: &mut [f64],
    maha: &mut [f64; TILE],
) {
    let rows: [&[f64]; R] = std::array::from_fn(|r| &l[(j0 + r) * (j0 + r + 1) / 2..][..=j0 + r]);
    let mut acc: [[f64; TILE]; R] = std::array::from_fn(|r| [bias[j0 + r]; TILE]);
    for p in 0..=j0 {
        let x = &x[p * cp..][..TILE];
        for r in 0..R {
            let coef = rows[r][p];
            for lane in 0..TILE {
                acc[r][lane] = coef.mul_add(x[lane], acc[r][lane]);
            }
        }
    }
    // The rest of the triangle: row j0 + r also has columns j0 + 1..=j0 + r.
    for r in 1..R {
        for p in j0 + 1..=j0 + r {
            let x = &x[p * cp..][..TILE];
            let coef = rows[r][p];
            for lane in 0..TILE {
                acc[r][lane] = coef.mul_add(x[lane], acc[r][lane]);
            }
        }
    }
    for (r, a) in acc.iter().enumerate() {
        y[(j0 + r) * STRIDE..][..TILE].copy_from_slice(a);
        for lane in 0..TILE {
            maha[lane] = a[lane].mul_add(a[lane], maha[lane]);
        }
    }
}

multiversion! {
    /// Every component's whitened vectors y = L⁻¹x̃ + b into `y` (component-major, D columns of
    /// stride `STRIDE` each) and log π_k N(x | k) = log_norm_k − ½|y|² into `terms` (stride
    /// `STRIDE`). Rows are processed in tiles of `TILE`, triangle rows two at a time
    /// (`whiten_rows`): no packing, half the flops of a dense (D+1) × D whitening.
    fn whiten(xt: &[f64], prep: &Prepared, cp: usize, y: &mut [f64], terms: &mut [f64]) -> () {
        let d = prep.dim;
        let tri = d * (d + 1) / 2;
        for comp in 0..prep.k {
            let l = &prep.tri[comp * tri..(comp + 1) * tri];
            let bias = &prep.bias[comp * d..(comp + 1) * d];
            let yk = &mut y[comp * d * STRIDE..(comp + 1) * d * STRIDE];
            let term = &mut terms[comp * STRIDE..comp * STRIDE + cp];
            for t in (0..cp).step_by(TILE) {
                let mut maha = [0.0; TILE];
                for j0 in (0..d - d % 2).step_by(2) {
                    whiten_rows::<2>(l, bias, j0, &xt[t..], cp, &mut yk[t..], &mut maha);
                }
                if d % 2 == 1 {
                    whiten_rows::<1>(l, bias, d - 1, &xt[t..], cp, &mut yk[t..], &mut maha);
                }
                let ln = prep.log_norm[comp];
                for (v, m) in term[t..t + TILE].iter_mut().zip(maha) {
                    *v = ln - 0.5 * m;
                }
            }
        }
    }
}

multiversion! {
    /// Turns the log terms (C × K, stride `STRIDE`, `cp` rows) into exp(term − row max) (0 below
    /// `NEGLIGIBLE`), the row
    /// sums' reciprocals into `inv_sum` (zero on the padded rows, so that their responsibilities
    /// vanish); returns Σ log p(x) over the first `c` rows.
    fn log_sum_exp(terms: &mut [f64], c: usize, max: &mut [f64], inv_sum: &mut [f64]) -> f64 {
        max.fill(f64::NEG_INFINITY);
        for t in terms.chunks_exact(STRIDE) {
            // Not `f64::max`, whose NaN rule stops vectorisation (terms are finite).
            max.iter_mut().zip(t).for_each(|(m, &v)| *m = if v > *m { v } else { *m });
        }
        inv_sum.fill(0.0);
        for t in terms.chunks_exact_mut(STRIDE) {
            for ((v, s), &m) in t.iter_mut().zip(inv_sum.iter_mut()).zip(max.iter()) {
                let x = *v - m;
                *v = if x < NEGLIGIBLE { 0.0 } else { exp_neg(x) };
                *s += *v;
            }
        }
        let mut ll = 0.0;
        for (i, (s, &m)) in inv_sum.iter_mut().zip(max.iter()).enumerate() {
            if i < c {
                ll += m + s.ln();
                *s = 1.0 / *s;
            } else {
                *s = 0.0;
            }
        }
        ll
    }
}

/// Σ_i w_i · ys[g]_i for `G` columns at once (one load of `w` serves G FMAs), with `LANES`
/// partial sums per column reduced in a fixed order.
#[inline(always)]
fn dots<const G: usize>(w: &[f64], ys: [&[f64]; G]) -> [f64; G] {
    let mut acc = [[0.0; LANES]; G];
    for t in (0..w.len()).step_by(LANES) {
        let wv = &w[t..t + LANES];
        for g in 0..G {
            let yv = &ys[g][t..t + LANES];
            for lane in 0..LANES {
                acc[g][lane] = wv[lane].mul_add(yv[lane], acc[g][lane]);
            }
        }
    }
    acc.map(|a| sum_lanes(&a))
}

/// Pairwise sum of one partial-sum vector (fixed order).
#[inline(always)]
fn sum_lanes(a: &[f64; LANES]) -> f64 {
    let mut v = *a;
    let mut width = LANES / 2;
    while width > 0 {
        for lane in 0..width {
            v[lane] += v[lane + width];
        }
        width /= 2;
    }
    v[0]
}

multiversion! {
    /// Adds one chunk's statistics of every component: N_k += Σ r, and the lower triangle of
    /// Σ r y yᵀ and Σ r y in the component's whitened frame (`cp` rows, r = 0 on padded rows).
    /// Most rows are negligible for most components (`NEGLIGIBLE`): when fewer than a third of
    /// the rows have r > 0, those are packed first (into `r` itself and `packed`, D columns of
    /// stride `CHUNK`) and the dot products run over them only.
    fn moments(ws: &mut Workspace, d: usize, cp: usize, stats: &mut Stats) -> () {
        let size = d * (d + 1);
        let Workspace { terms, inv_sum, y, r, w, packed, .. } = ws;
        let (inv_sum, r) = (&inv_sum[..cp], &mut r[..cp]);
        for (comp, e) in terms.chunks_exact(STRIDE).enumerate() {
            r.iter_mut().zip(e).zip(inv_sum).for_each(|((r, &e), &s)| *r = e * s);
            stats.nk[comp] += sum8(r);
            let yk = &y[comp * d * STRIDE..(comp + 1) * d * STRIDE];
            let m = r.iter().filter(|&&v| v != 0.0).count();
            if m == 0 {
                continue;
            }
            // Packing costs about a third of what it saves per dropped row: worth it below C/3.
            let (len, src, stride) = if 3 * m > cp {
                (cp, yk, STRIDE)
            } else {
                let mut next = 0;
                for i in 0..cp {
                    if r[i] != 0.0 {
                        r[next] = r[i];
                        for j in 0..d {
                            packed[j * CHUNK + next] = yk[j * STRIDE + i];
                        }
                        next += 1;
                    }
                }
                let mp = m.div_ceil(LANES) * LANES;
                r[m..mp].fill(0.0);
                for j in 0..d {
                    packed[j * CHUNK + m..j * CHUNK + mp].fill(0.0);
                }
                (mp, &packed[..], CHUNK)
            };
            let (r, w) = (&r[..len], &mut w[..len]);
            let s = &mut stats.moments[comp * size..(comp + 1) * size];
            let col = |j: usize| &src[j * stride..j * stride + len];
            for a in 0..d {
                w.iter_mut().zip(r.iter()).zip(col(a)).for_each(|((w, &r), &y)| *w = r * y);
                s[d * d + a] += sum8(w);
                let mut b = 0;
                while b <= a {
                    // Lower triangle, row a: columns b.. in groups of up to four.
                    match a + 1 - b {
                        1 => {
                            let [v] = dots(w, [col(b)]);
                            s[a + b * d] += v;
                            b += 1;
                        }
                        2 => {
                            let v = dots(w, [col(b), col(b + 1)]);
                            (0..2).for_each(|g| s[a + (b + g) * d] += v[g]);
                            b += 2;
                        }
                        3 => {
                            let v = dots(w, [col(b), col(b + 1), col(b + 2)]);
                            (0..3).for_each(|g| s[a + (b + g) * d] += v[g]);
                            b += 3;
                        }
                        _ => {
                            let v = dots(w, [col(b), col(b + 1), col(b + 2), col(b + 3)]);
                            (0..4).for_each(|g| s[a + (b + g) * d] += v[g]);
                            b += 4;
                        }
                    }
                }
            }
        }
    }
}

fn chunk(rows: &[f64], prep: &Prepared, ws: &mut Workspace, stats: &mut Stats, with_moments: bool) {
    let d = prep.dim;
    let c = rows.len() / d;
    let cp = c.div_ceil(TILE) * TILE;
    centred_transpose(rows, &prep.centre, cp, &mut ws.xt[..cp * d]);
    let terms = &mut ws.terms[..];
    whiten(&ws.xt[..cp * d], prep, cp, &mut ws.y, terms);
    let inv_sum = &mut ws.inv_sum[..cp];
    stats.log_likelihood += log_sum_exp(terms, c, &mut ws.max[..cp], inv_sum);
    if with_moments {
        moments(ws, d, cp, stats);
    }
}
