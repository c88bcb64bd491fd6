//! Dynamic programming over frames: the configuration path minimising
//! Σ travel(n−1 → n) + α · Σ (−log-prior_n).
//!
//! Travel is the sum over the 12 joints of the distance (or squared distance, [`TravelNorm`])
//! between consecutive root-relative poses.
//! Upper joints depend only on `u` and lower joints only on `l`, so travel = A(u', u) + B(l', l) and
//! one step factors exactly:
//!   M(u', l) = min_{l'} S_{n−1}(u', l') + B(l', l)          (64·32·32 operations)
//!   S_n(u, l) = min_{u'} M(u', l) + A(u', u) + unary_n(u, l) (64·64·32)
//! — 196,608 operations per frame pair instead of 2048² = 4,194,304. Costs are f32, and each
//! frame's S is shifted so its minimum is 0 (argmins unchanged, precision kept over long videos).
//! The forward pass keeps S per frame; backtracking recomputes each argmin from it.
//!
//! Because rounding is monotone, fl(min x + a) = min fl(x + a): the factored step yields
//! bit-for-bit the S of the brute-force step that evaluates every (S + B) + A, which
//! [`best_path_brute_force`] does as the reference.

use crate::config::{lower_key, upper_key, Config, CONFIG_COUNT, LOWER_COUNT, UPPER_COUNT};
use crate::{FrameCandidates, FrameScores};
use pointlight_skeleton::Point3;
use rayon::prelude::*;

/// Min-plus operations per frame pair of the factored step.
pub const FACTORED_OPERATIONS_PER_PAIR: usize = UPPER_COUNT * LOWER_COUNT * LOWER_COUNT + UPPER_COUNT * UPPER_COUNT * LOWER_COUNT;
/// Transitions per frame pair of the unfactored DP (as computed in the thesis).
pub const BRUTE_FORCE_OPERATIONS_PER_PAIR: usize = CONFIG_COUNT * CONFIG_COUNT;

/// Travel between two frames, grouped by the sign bits it depends on: A(u', u) =
/// left[u' & 15][u & 15] + right[r(u')][r(u)] with both shoulders in `left` and r(u) = the torso,
/// shoulders and right-arm bits; B(l', l) likewise with both hips in `left`. Two lookups per entry
/// instead of six.
struct Travel {
    upper_left: [[f64; 16]; 16],
    upper_right: [[f64; 16]; 16],
    lower_left: [[f64; 8]; 8],
    lower_right: [[f64; 8]; 8],
}

/// How one joint's move between frames is charged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TravelNorm {
    /// Euclidean distance, metres (the thesis).
    Distance,
    /// Squared distance, m²: small moves cost little next to the jump of a wrong depth sign, so
    /// sign changes are pushed to frames where the segment crosses the image plane.
    SquaredDistance,
}

impl TravelNorm {
    #[inline]
    fn between(self, a: Point3, b: Point3) -> f64 {
        let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let squared = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        match self {
            TravelNorm::Distance => squared.sqrt(),
            TravelNorm::SquaredDistance => squared,
        }
    }
}

impl Travel {
    fn new(prev: &FrameCandidates, cur: &FrameCandidates, norm: TravelNorm) -> Travel {
        let mut t = Travel { upper_left: [[0.0; 16]; 16], upper_right: [[0.0; 16]; 16], lower_left: [[0.0; 8]; 8], lower_right: [[0.0; 8]; 8] };
        for a in 0..16 {
            for b in 0..16 {
                t.upper_left[a][b] = upper_left(prev, cur, a, b, norm);
                t.upper_right[a][b] = upper_right(prev, cur, a, b, norm);
            }
        }
        for a in 0..8 {
            for b in 0..8 {
                t.lower_left[a][b] = lower_left(prev, cur, a, b, norm);
                t.lower_right[a][b] = lower_right(prev, cur, a, b, norm);
            }
        }
        t
    }

    /// A(u', u): travel of the six upper joints.
    #[inline]
    fn upper(&self, prev: usize, cur: usize) -> f32 {
        (self.upper_left[upper_key(4, prev)][upper_key(4, cur)] + self.upper_right[upper_key(5, prev)][upper_key(5, cur)]) as f32
    }

    /// B(l', l): travel of the six lower joints.
    #[inline]
    fn lower(&self, prev: usize, cur: usize) -> f32 {
        (self.lower_left[lower_key(4, prev)][lower_key(4, cur)] + self.lower_right[lower_key(5, prev)][lower_key(5, cur)]) as f32
    }

    /// A transposed (`a_t[u][u']`) and B (`b[l'][l]`), the layouts the step reads contiguously.
    fn tables(&self) -> (Vec<[f32; UPPER_COUNT]>, Vec<Row>) {
        let a_t = (0..UPPER_COUNT).map(|u| std::array::from_fn(|up| self.upper(up, u))).collect();
        let b = (0..LOWER_COUNT).map(|lp| std::array::from_fn(|l| self.lower(lp, l))).collect();
        (a_t, b)
    }
}

// Joint tables are indexed by their chain keys (see `config::upper_key`): shoulders by key & 3,
// elbows by key & 7, wrists by the whole 4-bit key; hips by key & 1, knees by key & 3, ankles by
// the whole 3-bit key. Forward pass and backtracking both go through these, so that their f32
// costs are bit-identical.

/// Both shoulders, the left elbow and the left wrist, between chain keys `a` (previous) and `b`.
#[inline]
fn upper_left(prev: &FrameCandidates, cur: &FrameCandidates, a: usize, b: usize, norm: TravelNorm) -> f64 {
    let (p, c) = (&prev.upper, &cur.upper);
    norm.between(p[0][a & 3], c[0][b & 3]) + norm.between(p[1][a & 3], c[1][b & 3]) + norm.between(p[2][a & 7], c[2][b & 7]) + norm.between(p[4][a], c[4][b])
}

/// The right elbow and wrist.
#[inline]
fn upper_right(prev: &FrameCandidates, cur: &FrameCandidates, a: usize, b: usize, norm: TravelNorm) -> f64 {
    let (p, c) = (&prev.upper, &cur.upper);
    norm.between(p[3][a & 7], c[3][b & 7]) + norm.between(p[5][a], c[5][b])
}

/// Both hips, the left knee and the left ankle.
#[inline]
fn lower_left(prev: &FrameCandidates, cur: &FrameCandidates, a: usize, b: usize, norm: TravelNorm) -> f64 {
    let (p, c) = (&prev.lower, &cur.lower);
    norm.between(p[0][a & 1], c[0][b & 1]) + norm.between(p[1][a & 1], c[1][b & 1]) + norm.between(p[2][a & 3], c[2][b & 3]) + norm.between(p[4][a], c[4][b])
}

/// The right knee and ankle.
#[inline]
fn lower_right(prev: &FrameCandidates, cur: &FrameCandidates, a: usize, b: usize, norm: TravelNorm) -> f64 {
    let (p, c) = (&prev.lower, &cur.lower);
    norm.between(p[3][a & 3], c[3][b & 3]) + norm.between(p[5][a], c[5][b])
}

/// A(u', u) for every u' and B(l', l) for every l' (one column of each), for backtracking.
fn travel_columns(prev: &FrameCandidates, cur: &FrameCandidates, u: usize, l: usize, norm: TravelNorm) -> ([f32; UPPER_COUNT], Row) {
    let a = std::array::from_fn(|up| {
        (upper_left(prev, cur, upper_key(4, up), upper_key(4, u), norm) + upper_right(prev, cur, upper_key(5, up), upper_key(5, u), norm)) as f32
    });
    let b = std::array::from_fn(|lp| {
        (lower_left(prev, cur, lower_key(4, lp), lower_key(4, l), norm) + lower_right(prev, cur, lower_key(5, lp), lower_key(5, l), norm)) as f32
    });
    (a, b)
}

/// Travel between two root-relative poses: their 12 joints' moves summed under `norm`.
pub fn travel(a: &pointlight_skeleton::Pose, b: &pointlight_skeleton::Pose, norm: TravelNorm) -> f64 {
    a.points.iter().zip(&b.points).map(|(p, q)| norm.between(*p, *q)).sum()
}

/// Costs of the 32 lower configurations for one upper configuration: S is `[Row; 64]`, `[u][l]`.
type Row = [f32; LOWER_COUNT];

/// α · (−log-prior) of every configuration.
fn unary(scores: &FrameScores, alpha: f64) -> Vec<Row> {
    (0..UPPER_COUNT)
        .map(|u| std::array::from_fn(|l| (-alpha * scores.log_prior(Config { upper: u, lower: l })) as f32))
        .collect()
}

/// Shifts costs so the minimum is 0 (left alone if no configuration is finite).
fn normalise(s: &mut [Row]) {
    let min = s.as_flattened().iter().copied().fold(f32::INFINITY, f32::min);
    if min.is_finite() {
        s.as_flattened_mut().iter_mut().for_each(|v| *v -= min);
    }
}

#[inline(always)]
fn min_plus_into(acc: &mut Row, row: &Row, add: f32) {
    // A select, not a conditional store, so that it compiles to vector min instructions.
    for (a, r) in acc.iter_mut().zip(row) {
        let v = r + add;
        *a = if v < *a { v } else { *a };
    }
}

/// One factored step: `out = min over predecessors of (prev + B) + A, plus unary`.
#[inline(always)]
fn step_kernel(prev: &[Row], a_t: &[[f32; UPPER_COUNT]], b: &[Row], unary: &[Row], out: &mut [Row]) {
    let mut m = [[f32::INFINITY; LOWER_COUNT]; UPPER_COUNT];
    for (m_row, prev_row) in m.iter_mut().zip(prev) {
        for (s, b_row) in prev_row.iter().zip(b) {
            min_plus_into(m_row, b_row, *s);
        }
    }
    for ((out_row, unary_row), a_row) in out.iter_mut().zip(unary).zip(a_t) {
        let mut acc = [f32::INFINITY; LOWER_COUNT];
        for (a, m_row) in a_row.iter().zip(&m) {
            min_plus_into(&mut acc, m_row, *a);
        }
        for ((o, a), x) in out_row.iter_mut().zip(&acc).zip(unary_row) {
            *o = a + x;
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn step_avx512(prev: &[Row], a_t: &[[f32; UPPER_COUNT]], b: &[Row], unary: &[Row], out: &mut [Row]) {
    step_kernel(prev, a_t, b, unary, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn step_avx2(prev: &[Row], a_t: &[[f32; UPPER_COUNT]], b: &[Row], unary: &[Row], out: &mut [Row]) {
    step_kernel(prev, a_t, b, unary, out)
}

/// The step, compiled for the widest vectors the processor has (same arithmetic, same results:
/// adds and mins are exact per lane, whatever the width).
fn step(prev: &[Row], a_t: &[[f32; UPPER_COUNT]], b: &[Row], unary: &[Row], out: &mut [Row]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the processor supports AVX-512F, checked just above.
            return unsafe { step_avx512(prev, a_t, b, unary, out) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor supports AVX2, checked just above.
            return unsafe { step_avx2(prev, a_t, b, unary, out) };
        }
    }
    step_kernel(prev, a_t, b, unary, out)
}

fn check(frames: &[FrameCandidates], scores: &[FrameScores]) {
    assert_eq!(frames.len(), scores.len(), "one score table per frame");
}

fn argmin(values: impl Iterator<Item = f32>) -> usize {
    let mut best = (0, f32::INFINITY);
    for (i, v) in values.enumerate() {
        if v < best.1 {
            best = (i, v);
        }
    }
    best.0
}

/// Frame pairs whose step inputs are prepared together in parallel (about 30 KB each), so that
/// memory stays bounded on long videos while both cores work.
const CHUNK: usize = 128;

/// What one forward step reads besides the previous costs.
struct StepInput {
    a_t: Vec<[f32; UPPER_COUNT]>,
    b: Vec<Row>,
    unary: Vec<Row>,
}

/// The chunks of frame numbers 1..n, in order.
fn chunks(n: usize) -> impl Iterator<Item = std::ops::Range<usize>> {
    (1..n).step_by(CHUNK).map(move |start| start..(start + CHUNK).min(n))
}

/// The minimum-cost configuration path, by the factored step. Empty input gives an empty path.
pub fn best_path(frames: &[FrameCandidates], scores: &[FrameScores], alpha: f64, norm: TravelNorm) -> Vec<Config> {
    check(frames, scores);
    let Some(first) = scores.first() else { return Vec::new() };
    // S of every frame, contiguous: frame n is rows n * 64 .. (n + 1) * 64.
    let mut costs: Vec<Row> = vec![[0.0; LOWER_COUNT]; UPPER_COUNT * frames.len()];
    costs[..UPPER_COUNT].copy_from_slice(&unary(first, alpha));
    normalise(&mut costs[..UPPER_COUNT]);
    for chunk in chunks(frames.len()) {
        let inputs: Vec<StepInput> = chunk
            .clone()
            .into_par_iter()
            .map(|n| {
                let (a_t, b) = Travel::new(&frames[n - 1], &frames[n], norm).tables();
                StepInput { a_t, b, unary: unary(&scores[n], alpha) }
            })
            .collect();
        for (n, input) in chunk.zip(inputs) {
            let (done, rest) = costs.split_at_mut(n * UPPER_COUNT);
            let out = &mut rest[..UPPER_COUNT];
            step(&done[(n - 1) * UPPER_COUNT..], &input.a_t, &input.b, &input.unary, out);
            normalise(out);
        }
    }
    let frame_costs = |n: usize| costs[n * UPPER_COUNT..(n + 1) * UPPER_COUNT].as_flattened();
    // Backtrack: recompute each predecessor's argmin with the forward pass's exact arithmetic.
    let mut state = argmin(frame_costs(frames.len() - 1).iter().copied());
    let mut path = vec![Config::from_index(state); frames.len()];
    for n in (1..frames.len()).rev() {
        let Config { upper: u, lower: l } = path[n];
        let (a, b) = travel_columns(&frames[n - 1], &frames[n], u, l, norm);
        let prev = frame_costs(n - 1);
        state = argmin((0..CONFIG_COUNT).map(|i| (prev[i] + b[i % LOWER_COUNT]) + a[i / LOWER_COUNT]));
        path[n - 1] = Config::from_index(state);
    }
    path
}

/// Reference: the unfactored DP over all 2048 × 2048 transitions per frame pair, with argmins kept.
pub fn best_path_brute_force(frames: &[FrameCandidates], scores: &[FrameScores], alpha: f64, norm: TravelNorm) -> Vec<Config> {
    check(frames, scores);
    let Some(first) = scores.first() else { return Vec::new() };
    let mut s = unary(first, alpha);
    normalise(&mut s);
    let mut back: Vec<Vec<u16>> = Vec::with_capacity(frames.len());
    for n in 1..frames.len() {
        let (a_t, b) = Travel::new(&frames[n - 1], &frames[n], norm).tables();
        let un = unary(&scores[n], alpha);
        let mut next = vec![[0.0f32; LOWER_COUNT]; UPPER_COUNT];
        let mut arg = vec![0u16; CONFIG_COUNT];
        let flat = s.as_flattened();
        for (c, arg) in arg.iter_mut().enumerate() {
            let (u, l) = (c / LOWER_COUNT, c % LOWER_COUNT);
            let p = argmin((0..CONFIG_COUNT).map(|i| (flat[i] + b[i % LOWER_COUNT][l]) + a_t[u][i / LOWER_COUNT]));
            let (up, lp) = (p / LOWER_COUNT, p % LOWER_COUNT);
            next[u][l] = ((s[up][lp] + b[lp][l]) + a_t[u][up]) + un[u][l];
            *arg = p as u16;
        }
        normalise(&mut next);
        s = next;
        back.push(arg);
    }
    let mut state = argmin(s.as_flattened().iter().copied());
    let mut path = vec![Config::from_index(state); frames.len()];
    for n in (0..back.len()).rev() {
        state = usize::from(back[n][state]);
        path[n] = Config::from_index(state);
    }
    path
}

/// The objective of a path, evaluated directly on its poses in f64.
pub fn path_cost(frames: &[FrameCandidates], scores: &[FrameScores], alpha: f64, norm: TravelNorm, path: &[Config]) -> f64 {
    let prior: f64 = scores.iter().zip(path).map(|(s, c)| -alpha * s.log_prior(*c)).sum();
    let moves: f64 = (1..path.len()).map(|n| travel(&frames[n - 1].pose(path[n - 1]), &frames[n].pose(path[n]), norm)).sum();
    prior + moves
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BoneLengths, Camera, Projection};

    /// Reference: A(u', u) + B(l', l) must be the travel of the full poses, joint by joint.
    #[test]
    fn grouped_tables_equal_direct_travel() {
        let lengths = BoneLengths::new([0.36, 0.30, 0.26, 0.30, 0.26, 0.22, 0.44, 0.42, 0.44, 0.42, 0.52]).unwrap();
        let projection = Projection { camera: Camera::Pinhole { focal: 900.0 }, principal: [0.0, 0.0] };
        let clicks = |t: f64| -> crate::Points2 { std::array::from_fn(|j| [40.0 * (j as f64 + t).sin() * j as f64, 30.0 * j as f64 - 150.0]) };
        let prev = FrameCandidates::new(&clicks(0.0), &projection, 300.0, &lengths);
        let cur = FrameCandidates::new(&clicks(0.3), &projection, 310.0, &lengths);
        for norm in [TravelNorm::Distance, TravelNorm::SquaredDistance] {
            let t = Travel::new(&prev, &cur, norm);
            for (a, b) in [(0, 0), (5, 2047), (1000, 77), (2047, 1024), (333, 1999)] {
                let (ca, cb) = (Config::from_index(a), Config::from_index(b));
                // Closed form, joint by joint.
                let pa = prev.pose(ca);
                let pb = cur.pose(cb);
                let direct: f64 = pa.points.iter().zip(&pb.points).map(|(p, q)| {
                    let d2: f64 = (0..3).map(|k| (p[k] - q[k]).powi(2)).sum();
                    if norm == TravelNorm::Distance { d2.sqrt() } else { d2 }
                }).sum();
                assert!((travel(&pa, &pb, norm) - direct).abs() < 1e-12 * direct.max(1.0));
                let grouped = f64::from(t.upper(ca.upper, cb.upper)) + f64::from(t.lower(ca.lower, cb.lower));
                assert!((direct - grouped).abs() < 1e-5 * direct, "{norm:?}: {direct} vs {grouped}");
            }
        }
    }
}
