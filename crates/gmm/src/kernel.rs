//! The E+M hot loop: one pass over the data computes the log-likelihood and every component's
//! sufficient statistics, chunk by chunk, without an N × K matrix and without allocating.
//!
//! Per chunk of `CHUNK` rows (x̃ = [x − centre, 1], C × (D+1), column-major):
//! 1. Y = x̃ · W with W = [[L₁⁻ᵀ … L_K⁻ᵀ], [−(L_k⁻¹(μ_k − centre))ᵀ …]] ((D+1) × K·D): all whitened
//!    vectors y = L_k⁻¹ (x − μ_k) in one faer matmul;
//! 2. log π_k N(x | k) = log_norm_k − ½|y|², then a log-sum-exp per row (vectorised `exp`);
//! 3. with r = responsibilities, per component S_k += [Y_kᵀ diag(r) Y_k | Y_kᵀ r] (D × (D+1)):
//!    second and first moments in the whitened frame of the current parameters, i.e. centred on the
//!    current mean and scaled to unit covariance, so that the M-step has no cancellation (faer matmul;
//!    a hand-written lower-triangle dot-product kernel was measured slower).
//!
//! Parallelism is over fixed blocks of rows (size set by N alone), each block accumulating into its
//! own slot; slots are then summed in block order. The result is therefore bit-identical for any
//! number of threads.

use crate::simd::{exp_neg, multiversion};
use crate::GaussianMixture;
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;
use std::sync::Mutex;

/// Rows per chunk: Y is C × K·D f64 (2.4 MB at K=50, D=12, about a core's L2); 512 measured
/// fastest next to 128, 256 and 1024.
pub(crate) const CHUNK: usize = 512;

/// Column stride of Y: C rows plus one cache line, so that the D columns a component's moments
/// read together do not all map to the same L1 set (a 4 KiB stride did, and ran 10× slower).
const STRIDE: usize = CHUNK + 8;

/// Rows per parallel block: at least 16 chunks, and at most ~256 blocks whatever N is, so that
/// the per-block statistics stay small. Depends on N only (determinism across thread counts).
pub(crate) fn block_rows(n: usize) -> usize {
    let min = 16 * CHUNK;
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
    /// (D+1) × K·D, column-major.
    w: Vec<f64>,
    log_norm: Vec<f64>,
    centre: Vec<f64>,
}

impl Prepared {
    pub(crate) fn new(model: &GaussianMixture, centre: &[f64]) -> Prepared {
        let (d, k) = (model.dim(), model.n_components());
        let mut p = Prepared { dim: d, k, w: vec![0.0; (d + 1) * k * d], log_norm: vec![0.0; k], centre: centre.to_vec() };
        p.update(model);
        p
    }

    pub(crate) fn update(&mut self, model: &GaussianMixture) {
        let d = self.dim;
        let inv = model.inverse_cholesky();
        for c in 0..self.k {
            let mu = &model.means()[c * d..(c + 1) * d];
            for j in 0..d {
                let col = &mut self.w[(c * d + j) * (d + 1)..][..d + 1];
                let row = &inv[c * d * d + j * d..][..d];
                let mut offset = 0.0;
                for p in 0..d {
                    col[p] = row[p];
                    offset += row[p] * (mu[p] - self.centre[p]);
                }
                col[d] = -offset;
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
    /// [r ∘ Y_k, r] of one component.
    z: Vec<f64>,
}

impl Workspace {
    pub(crate) fn new(dim: usize, k: usize) -> Workspace {
        Workspace {
            xt: vec![0.0; CHUNK * (dim + 1)],
            y: vec![0.0; STRIDE * k * dim],
            terms: vec![0.0; STRIDE * k],
            max: vec![0.0; CHUNK],
            inv_sum: vec![0.0; CHUNK],
            z: vec![0.0; CHUNK * (dim + 1)],
        }
    }
}

/// Sufficient statistics of one block (or, summed, of the whole data set).
#[derive(Clone)]
pub(crate) struct Stats {
    dim: usize,
    /// Σ r per component.
    pub(crate) nk: Vec<f64>,
    /// Per component, D × (D+1) column-major: [Σ r y yᵀ | Σ r y] in that component's whitened frame.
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

    /// Component `c`'s moment block, D × (D+1) column-major.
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
fn sum8(xs: &[f64]) -> f64 {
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
    /// x̃ = [x − centre, 1] as a C × (D+1) column-major block.
    fn centred_transpose(rows: &[f64], centre: &[f64], xt: &mut [f64]) -> () {
        let d = centre.len();
        let c = rows.len() / d;
        for (p, &shift) in centre.iter().enumerate() {
            for (i, x) in xt[p * c..(p + 1) * c].iter_mut().enumerate() {
                *x = rows[i * d + p] - shift;
            }
        }
        xt[d * c..(d + 1) * c].fill(1.0);
    }
}

multiversion! {
    /// From the whitened Y (C × K·D, column stride `STRIDE`): exp(log term − row max) into `terms` (C × K, same stride), the row
    /// sums' reciprocals into `inv_sum`; returns Σ log p(x) over the chunk.
    fn log_sum_exp(y: &[f64], log_norm: &[f64], d: usize, terms: &mut [f64], max: &mut [f64], inv_sum: &mut [f64]) -> f64 {
        let c = max.len();
        for ((t, yk), &ln) in terms.chunks_exact_mut(STRIDE).zip(y.chunks_exact(d * STRIDE)).zip(log_norm) {
            let t = &mut t[..c];
            t.copy_from_slice(&yk[..c]);
            t.iter_mut().for_each(|v| *v *= *v);
            for col in yk.chunks_exact(STRIDE).skip(1) {
                t.iter_mut().zip(&col[..c]).for_each(|(v, &yv)| *v += yv * yv);
            }
            t.iter_mut().for_each(|v| *v = ln - 0.5 * *v);
        }
        max.fill(f64::NEG_INFINITY);
        for t in terms.chunks_exact(STRIDE) {
            max.iter_mut().zip(t).for_each(|(m, &v)| *m = m.max(v));
        }
        inv_sum.fill(0.0);
        for t in terms.chunks_exact_mut(STRIDE) {
            for ((v, s), &m) in t[..c].iter_mut().zip(inv_sum.iter_mut()).zip(max.iter()) {
                *v = exp_neg(*v - m);
                *s += *v;
            }
        }
        let mut ll = 0.0;
        for (s, &m) in inv_sum.iter_mut().zip(max.iter()) {
            ll += m + s.ln();
            *s = 1.0 / *s;
        }
        ll
    }
}

multiversion! {
    /// Z = [r ∘ Y_k, r] (C × (D+1), column-major) for one component, r = its responsibilities;
    /// returns Σ r.
    fn weighted(e: &[f64], inv_sum: &[f64], yk: &[f64], z: &mut [f64]) -> f64 {
        let c = inv_sum.len();
        let (zy, r) = z.split_at_mut(z.len() - c);
        r.iter_mut().zip(e).zip(inv_sum).for_each(|((r, &e), &s)| *r = e * s);
        for (zcol, ycol) in zy.chunks_exact_mut(c).zip(yk.chunks_exact(STRIDE)) {
            zcol.iter_mut().zip(&ycol[..c]).zip(r.iter()).for_each(|((z, &yv), &r)| *z = yv * r);
        }
        sum8(r)
    }
}

fn chunk(rows: &[f64], prep: &Prepared, ws: &mut Workspace, stats: &mut Stats, with_moments: bool) {
    let (d, k) = (prep.dim, prep.k);
    let c = rows.len() / d;
    let kd = k * d;
    centred_transpose(rows, &prep.centre, &mut ws.xt[..c * (d + 1)]);
    matmul(
        MatMut::from_column_major_slice_with_stride_mut(&mut ws.y, c, kd, STRIDE),
        Accum::Replace,
        MatRef::from_column_major_slice(&ws.xt[..c * (d + 1)], c, d + 1),
        MatRef::from_column_major_slice(&prep.w, d + 1, kd),
        1.0,
        Par::Seq,
    );
    let y = &ws.y[..];
    let terms = &mut ws.terms[..];
    let inv_sum = &mut ws.inv_sum[..c];
    stats.log_likelihood += log_sum_exp(y, &prep.log_norm, d, terms, &mut ws.max[..c], inv_sum);
    if !with_moments {
        return;
    }
    let size = d * (d + 1);
    for comp in 0..k {
        let yk = &y[comp * d * STRIDE..(comp + 1) * d * STRIDE];
        let z = &mut ws.z[..c * (d + 1)];
        stats.nk[comp] += weighted(&terms[comp * STRIDE..comp * STRIDE + c], inv_sum, yk, z);
        matmul(
            MatMut::from_column_major_slice_mut(&mut stats.moments[comp * size..(comp + 1) * size], d, d + 1),
            Accum::Add,
            MatRef::from_column_major_slice_with_stride(yk, c, d, STRIDE).transpose(),
            MatRef::from_column_major_slice(&ws.z[..c * (d + 1)], c, d + 1),
            1.0,
            Par::Seq,
        );
    }
}
