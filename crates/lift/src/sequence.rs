//! Dynamic programming over frames: the configuration path minimising
//! Σ travel(n−1 → n) + α · Σ (−log-prior_n).
//!
//! Travel is the sum over the 12 joints of the distance between consecutive root-relative poses.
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

use crate::config::{lower_key, upper_key, Config, CONFIG_COUNT, LOWER_COUNT, LOWER_KEY_BITS, UPPER_COUNT, UPPER_KEY_BITS};
use crate::{FrameCandidates, FrameScores};
use pointlight_skeleton::Point3;

/// Min-plus operations per frame pair of the factored step.
pub const FACTORED_OPERATIONS_PER_PAIR: usize = UPPER_COUNT * LOWER_COUNT * LOWER_COUNT + UPPER_COUNT * UPPER_COUNT * LOWER_COUNT;
/// Transitions per frame pair of the unfactored DP (as computed in the thesis).
pub const BRUTE_FORCE_OPERATIONS_PER_PAIR: usize = CONFIG_COUNT * CONFIG_COUNT;

/// Per-joint travel between two frames: for joint j, `dist[j][prev_key * 16 + key]`.
struct JointTravel {
    upper: [[f64; 256]; 6],
    lower: [[f64; 64]; 6],
}

impl JointTravel {
    fn new(prev: &FrameCandidates, cur: &FrameCandidates) -> JointTravel {
        let mut t = JointTravel { upper: [[0.0; 256]; 6], lower: [[0.0; 64]; 6] };
        for j in 0..6 {
            for a in 0..1 << UPPER_KEY_BITS[j] {
                for b in 0..1 << UPPER_KEY_BITS[j] {
                    t.upper[j][a * 16 + b] = distance(prev.upper[j][a], cur.upper[j][b]);
                }
            }
            for a in 0..1 << LOWER_KEY_BITS[j] {
                for b in 0..1 << LOWER_KEY_BITS[j] {
                    t.lower[j][a * 8 + b] = distance(prev.lower[j][a], cur.lower[j][b]);
                }
            }
        }
        t
    }

    /// A(u', u): travel of the six upper joints.
    #[inline]
    fn upper(&self, prev: usize, cur: usize) -> f32 {
        (0..6).map(|j| self.upper[j][upper_key(j, prev) * 16 + upper_key(j, cur)]).sum::<f64>() as f32
    }

    /// B(l', l): travel of the six lower joints.
    #[inline]
    fn lower(&self, prev: usize, cur: usize) -> f32 {
        (0..6).map(|j| self.lower[j][lower_key(j, prev) * 8 + lower_key(j, cur)]).sum::<f64>() as f32
    }

    /// A transposed (`a_t[u][u']`) and B (`b[l'][l]`), the layouts the step reads contiguously.
    fn tables(&self) -> (Vec<[f32; UPPER_COUNT]>, Vec<Row>) {
        let a_t = (0..UPPER_COUNT).map(|u| std::array::from_fn(|up| self.upper(up, u))).collect();
        let b = (0..LOWER_COUNT).map(|lp| std::array::from_fn(|l| self.lower(lp, l))).collect();
        (a_t, b)
    }
}

/// Travel between two root-relative poses: the summed distance of their 12 joints.
pub fn travel(a: &pointlight_skeleton::Pose, b: &pointlight_skeleton::Pose) -> f64 {
    a.points.iter().zip(&b.points).map(|(p, q)| distance(*p, *q)).sum()
}

fn distance(a: Point3, b: Point3) -> f64 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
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
    for (a, r) in acc.iter_mut().zip(row) {
        let v = r + add;
        if v < *a {
            *a = v;
        }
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
#[target_feature(enable = "avx2")]
unsafe fn step_avx2(prev: &[Row], a_t: &[[f32; UPPER_COUNT]], b: &[Row], unary: &[Row], out: &mut [Row]) {
    step_kernel(prev, a_t, b, unary, out)
}

/// The step, compiled for AVX2 when the processor has it (same arithmetic, wider registers).
fn step(prev: &[Row], a_t: &[[f32; UPPER_COUNT]], b: &[Row], unary: &[Row], out: &mut [Row]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor supports AVX2, checked just above.
        return unsafe { step_avx2(prev, a_t, b, unary, out) };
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

/// The minimum-cost configuration path, by the factored step. Empty input gives an empty path.
pub fn best_path(frames: &[FrameCandidates], scores: &[FrameScores], alpha: f64) -> Vec<Config> {
    check(frames, scores);
    let Some(first) = scores.first() else { return Vec::new() };
    let mut costs: Vec<Vec<Row>> = Vec::with_capacity(frames.len());
    let mut s0 = unary(first, alpha);
    normalise(&mut s0);
    costs.push(s0);
    for n in 1..frames.len() {
        let (a_t, b) = JointTravel::new(&frames[n - 1], &frames[n]).tables();
        let un = unary(&scores[n], alpha);
        let mut out = vec![[0.0f32; LOWER_COUNT]; UPPER_COUNT];
        step(&costs[n - 1], &a_t, &b, &un, &mut out);
        normalise(&mut out);
        costs.push(out);
    }
    // Backtrack: recompute each predecessor's argmin with the forward pass's exact arithmetic.
    let last = costs.len() - 1;
    let mut state = argmin(costs[last].as_flattened().iter().copied());
    let mut path = vec![Config::from_index(state); frames.len()];
    for n in (1..frames.len()).rev() {
        let Config { upper: u, lower: l } = path[n];
        let travel = JointTravel::new(&frames[n - 1], &frames[n]);
        let a: Vec<f32> = (0..UPPER_COUNT).map(|up| travel.upper(up, u)).collect();
        let b: Vec<f32> = (0..LOWER_COUNT).map(|lp| travel.lower(lp, l)).collect();
        let prev = costs[n - 1].as_flattened();
        state = argmin((0..CONFIG_COUNT).map(|i| (prev[i] + b[i % LOWER_COUNT]) + a[i / LOWER_COUNT]));
        path[n - 1] = Config::from_index(state);
    }
    path
}

/// Reference: the unfactored DP over all 2048 × 2048 transitions per frame pair, with argmins kept.
pub fn best_path_brute_force(frames: &[FrameCandidates], scores: &[FrameScores], alpha: f64) -> Vec<Config> {
    check(frames, scores);
    let Some(first) = scores.first() else { return Vec::new() };
    let mut s = unary(first, alpha);
    normalise(&mut s);
    let mut back: Vec<Vec<u16>> = Vec::with_capacity(frames.len());
    for n in 1..frames.len() {
        let (a_t, b) = JointTravel::new(&frames[n - 1], &frames[n]).tables();
        let un = unary(&scores[n], alpha);
        let mut next = vec![[0.0f32; LOWER_COUNT]; UPPER_COUNT];
        let mut arg = vec![0u16; CONFIG_COUNT];
        for c in 0..CONFIG_COUNT {
            let (u, l) = (c / LOWER_COUNT, c % LOWER_COUNT);
            let flat = s.as_flattened();
            let p = argmin((0..CONFIG_COUNT).map(|i| (flat[i] + b[i % LOWER_COUNT][l]) + a_t[u][i / LOWER_COUNT]));
            let (up, lp) = (p / LOWER_COUNT, p % LOWER_COUNT);
            next[u][l] = ((s[up][lp] + b[lp][l]) + a_t[u][up]) + un[u][l];
            arg[c] = p as u16;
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
pub fn path_cost(frames: &[FrameCandidates], scores: &[FrameScores], alpha: f64, path: &[Config]) -> f64 {
    let prior: f64 = scores.iter().zip(path).map(|(s, c)| -alpha * s.log_prior(*c)).sum();
    let moves: f64 = (1..path.len()).map(|n| travel(&frames[n - 1].pose(path[n - 1]), &frames[n].pose(path[n]))).sum();
    prior + moves
}
