//! Dynamic programming over frames: the configuration path minimising
//! Σ travel(n−1 → n) + α · Σ (−log-prior_n).
//!
//! Travel is the sum over the 12 joints of the distance (or squared distance, [`TravelNorm`])
//! between consecutive root-relative poses.
//! Upper joints depend only on `u` and lower joints only on `l`, so travel = A(u', u) + B(l', l);
//! and A itself splits as L(u' & 15, u & 15) + R(r(u'), r(u)): L holds both shoulders and the left
//! arm (bits torso, shoulders, left arm), R the right arm (r(u) = torso, shoulders, right arm). Write
//! u' = (ts', a', c') for its torso-and-shoulders, left-arm and right-arm bits. One step factors
//! exactly into three stages:
//!   M(u', l)        = min_{l'}      S_{n−1}(u', l') + B(l', l)              (64·32·32 operations)
//!   Q(ts', c', k, l) = min_{a'}      M(u', l) + L(ts' a', k)   for k = u & 15 (16·16·4·32)
//!   S_n(u, l)       = min_{ts', c'} Q(ts', c', u & 15, l) + R(ts' c', r(u)) + unary_n(u, l) (64·16·32)
//! — 131,072 operations per frame pair instead of 2048² = 4,194,304. Costs are f32, and each
//! frame's S is shifted so its minimum is 0 (argmins unchanged, precision kept over long videos).
//! Backtracking recomputes each argmin from S, which the forward pass keeps for a few thousand
//! frames at a time and recomputes for the rest.
//!
//! Because rounding is monotone, fl(min x + a) = min fl(x + a): the factored step yields
//! bit-for-bit the S of the brute-force step that evaluates every ((S + B) + L) + R, which
//! [`best_path_brute_force`] does as the reference.

use crate::pattern::{lower_key, upper_key, SignPattern, LOWER_COUNT, SIGN_PATTERNS, UPPER_COUNT};
use crate::{FrameCandidates, FrameScores};
use pointlight_simd::multiversion;
use pointlight_skeleton::{Point3, JOINT_COUNT};
use rayon::prelude::*;

/// Min-plus operations per frame pair of the factored step.
pub const FACTORED_OPERATIONS_PER_PAIR: usize =
    UPPER_COUNT * LOWER_COUNT * LOWER_COUNT + 16 * 16 * 4 * LOWER_COUNT + UPPER_COUNT * 16 * LOWER_COUNT;
/// Transitions per frame pair of the unfactored DP (as computed in the thesis).
pub const BRUTE_FORCE_OPERATIONS_PER_PAIR: usize = SIGN_PATTERNS * SIGN_PATTERNS;

/// Travel between two frames in the f32 tables the step reads: B(l', l) as `lower[l'][l]` (both
/// hip-side halves summed in f64, rounded once), L(u' & 15, u & 15) as `left` and R(r(u'), r(u))
/// as `right` (`upper_key(4, ·)` and `upper_key(5, ·)` are the two keys).
struct Travel {
    lower: [Row; LOWER_COUNT],
    left: [[f32; 16]; 16],
    right: [[f32; 16]; 16],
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
    pub(crate) fn between(self, a: Point3, b: Point3) -> f64 {
        let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let squared = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        match self {
            TravelNorm::Distance => squared.sqrt(),
            TravelNorm::SquaredDistance => squared,
        }
    }
}

/// Mask of each joint's chain key within its group's key (see `pattern::upper_key`): shoulders
/// key & 3, elbows key & 7, wrists the whole 4-bit key; hips key & 1, knees key & 3, ankles the
/// whole 3-bit key. The mask + 1 is the number of rows of the joint's table.
const UPPER_KEY_MASK: [usize; 6] = [3, 3, 7, 7, 15, 15];
const LOWER_KEY_MASK: [usize; 6] = [1, 1, 3, 3, 7, 7];
/// The joints of each travel group. Tables and backtracking both sum a group's joints through
/// [`group_sum`], in this order, so that their f32 costs are bit-identical.
const LEFT_GROUP: [usize; 4] = [0, 1, 2, 4];
const RIGHT_GROUP: [usize; 2] = [3, 5];

/// Σ over a group's joints of `moves(joint, previous key, current key)`, from group keys `a`, `b`.
#[inline(always)]
fn group_sum(
    group: &[usize],
    masks: &[usize; 6],
    a: usize,
    b: usize,
    moves: impl Fn(usize, usize, usize) -> f64,
) -> f64 {
    group.iter().map(|&j| moves(j, a & masks[j], b & masks[j])).sum()
}

impl Travel {
    /// Each joint's moves are computed once per pair of its own keys (840 per frame pair instead
    /// of 1,920 when every table entry measured its joints afresh), then summed by group.
    fn new(prev: &FrameCandidates, cur: &FrameCandidates, norm: TravelNorm) -> Travel {
        let mut upper = [[[0.0; 16]; 16]; 6];
        for (j, moves) in upper.iter_mut().enumerate() {
            for (a, row) in moves.iter_mut().enumerate().take(UPPER_KEY_MASK[j] + 1) {
                for (b, m) in row.iter_mut().enumerate().take(UPPER_KEY_MASK[j] + 1) {
                    *m = norm.between(prev.upper[j][a], cur.upper[j][b]);
                }
            }
        }
        let mut lower = [[[0.0; 8]; 8]; 6];
        for (j, moves) in lower.iter_mut().enumerate() {
            for (a, row) in moves.iter_mut().enumerate().take(LOWER_KEY_MASK[j] + 1) {
                for (b, m) in row.iter_mut().enumerate().take(LOWER_KEY_MASK[j] + 1) {
                    *m = norm.between(prev.lower[j][a], cur.lower[j][b]);
                }
            }
        }
        let up = |j: usize, a: usize, b: usize| upper[j][a][b];
        let low = |j: usize, a: usize, b: usize| lower[j][a][b];
        Travel {
            lower: std::array::from_fn(|lp| std::array::from_fn(|l| lower_pair(lp, l, low) as f32)),
            left: std::array::from_fn(|a| {
                std::array::from_fn(|b| group_sum(&LEFT_GROUP, &UPPER_KEY_MASK, a, b, up) as f32)
            }),
            right: std::array::from_fn(|a| {
                std::array::from_fn(|b| group_sum(&RIGHT_GROUP, &UPPER_KEY_MASK, a, b, up) as f32)
            }),
        }
    }

    /// The terms into `to` from every predecessor, read off the tables.
    fn columns(&self, to: SignPattern) -> TravelColumns {
        let (k4, k5) = (upper_key(4, to.upper), upper_key(5, to.upper));
        TravelColumns {
            lower: std::array::from_fn(|lp| self.lower[lp][to.lower]),
            left: std::array::from_fn(|up| self.left[upper_key(4, up)][k4]),
            right: std::array::from_fn(|up| self.right[upper_key(5, up)][k5]),
        }
    }
}

/// B(l', l) in f64: both lower groups.
#[inline(always)]
fn lower_pair(lp: usize, l: usize, moves: impl Fn(usize, usize, usize) -> f64 + Copy) -> f64 {
    group_sum(&LEFT_GROUP, &LOWER_KEY_MASK, lower_key(4, lp), lower_key(4, l), moves)
        + group_sum(&RIGHT_GROUP, &LOWER_KEY_MASK, lower_key(5, lp), lower_key(5, l), moves)
}

/// Travel terms into one configuration from every predecessor, for backtracking: B(l', l) for
/// every l', and L and R for every u'.
struct TravelColumns {
    lower: Row,
    left: [f32; UPPER_COUNT],
    right: [f32; UPPER_COUNT],
}

/// [`Travel::columns`] straight from the points: each joint's moves from its predecessors'
/// keys into the one current key (84 distances instead of the tables' 840).
fn travel_columns(prev: &FrameCandidates, cur: &FrameCandidates, to: SignPattern, norm: TravelNorm) -> TravelColumns {
    let (u, l) = (to.upper, to.lower);
    let mut upper = [[0.0; 16]; 6];
    for (j, moves) in upper.iter_mut().enumerate() {
        let key = upper_key(j, u);
        for (a, m) in moves.iter_mut().enumerate().take(UPPER_KEY_MASK[j] + 1) {
            *m = norm.between(prev.upper[j][a], cur.upper[j][key]);
        }
    }
    let mut lower = [[0.0; 8]; 6];
    for (j, moves) in lower.iter_mut().enumerate() {
        let key = lower_key(j, l);
        for (a, m) in moves.iter_mut().enumerate().take(LOWER_KEY_MASK[j] + 1) {
            *m = norm.between(prev.lower[j][a], cur.lower[j][key]);
        }
    }
    let up = |j: usize, a: usize, _: usize| upper[j][a];
    let low = |j: usize, a: usize, _: usize| lower[j][a];
    TravelColumns {
        lower: std::array::from_fn(|lp| lower_pair(lp, l, low) as f32),
        left: std::array::from_fn(|p| {
            group_sum(&LEFT_GROUP, &UPPER_KEY_MASK, upper_key(4, p), upper_key(4, u), up) as f32
        }),
        right: std::array::from_fn(|p| {
            group_sum(&RIGHT_GROUP, &UPPER_KEY_MASK, upper_key(5, p), upper_key(5, u), up) as f32
        }),
    }
}

/// Travel between two root-relative poses: their 12 joints' moves summed under `norm`.
pub fn travel(a: &pointlight_skeleton::Pose, b: &pointlight_skeleton::Pose, norm: TravelNorm) -> f64 {
    travel_of(a, b, norm, &ALL_JOINTS)
}

/// Every joint index, in order: [`travel`]'s and the refinement's sums over the whole pose.
pub(crate) const ALL_JOINTS: [usize; JOINT_COUNT] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11];

/// [`travel`] summed over `joints` only, in their order.
pub(crate) fn travel_of(
    a: &pointlight_skeleton::Pose,
    b: &pointlight_skeleton::Pose,
    norm: TravelNorm,
    joints: &[usize],
) -> f64 {
    joints.iter().map(|&j| norm.between(a.points[j], b.points[j])).sum()
}

/// Costs of the 32 lower configurations for one upper configuration: S is `[Row; 64]`, `[u][l]`.
type Row = [f32; LOWER_COUNT];

/// Costs of one frame.
type Costs = [Row; UPPER_COUNT];

/// α · (−log-prior) of the configurations (u, ·), summed in [`FrameScores::log_prior`]'s order.
#[inline(always)]
fn unary_row(scores: &FrameScores, alpha: f64, u: usize) -> Row {
    let (upper, lower) = (scores.upper[u], &scores.lower[u & crate::pattern::TORSO_MASK]);
    let coupling = [0, 1].map(|hips| scores.coupling[crate::single::coupling_index(u, hips)]);
    std::array::from_fn(|l| (-alpha * (upper + lower[l] + coupling[l & crate::pattern::HIPS_MASK])) as f32)
}

/// α · (−log-prior) of every configuration.
fn unary(scores: &FrameScores, alpha: f64) -> Costs {
    std::array::from_fn(|u| unary_row(scores, alpha, u))
}

/// The smallest value (+∞ for none): 16 lane-wise minimums, then their minimum. Min is exact,
/// so this equals a left-to-right scan; written so, the scan compiles to scalar code.
fn min_value(values: &[f32]) -> f32 {
    let min = |a: f32, b: f32| if b < a { b } else { a };
    let mut lanes = [f32::INFINITY; 16];
    let mut chunks = values.chunks_exact(16);
    for chunk in &mut chunks {
        for (m, &v) in lanes.iter_mut().zip(chunk) {
            *m = min(*m, v);
        }
    }
    chunks.remainder().iter().chain(&lanes).fold(f32::INFINITY, |a, &b| min(a, b))
}

/// Shifts costs so the minimum is 0 (left alone if no configuration is finite).
fn normalise(s: &mut Costs) {
    let min = min_value(s.as_flattened());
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

/// Rows a min-plus accumulates at once: independent chains of vector mins (one row's 16 or 32
/// sources in a row would wait on each other's latency).
const ROWS: usize = 4;

/// One factored step (the three stages of the module docs): `out = min over predecessors of
/// ((prev + B) + L) + R, plus the unary costs of `scores`. Every output row is built in a local
/// accumulator from its sources, [`ROWS`] rows at a time, vectorised along l.
#[inline(always)]
fn step_kernel(prev: &Costs, travel: &Travel, scores: &FrameScores, alpha: f64, out: &mut Costs) {
    let mut m = [[0.0; LOWER_COUNT]; UPPER_COUNT];
    for (m_rows, prev_rows) in m.chunks_exact_mut(ROWS).zip(prev.chunks_exact(ROWS)) {
        let mut acc = [[f32::INFINITY; LOWER_COUNT]; ROWS];
        for (lp, b_row) in travel.lower.iter().enumerate() {
            for (acc_row, prev_row) in acc.iter_mut().zip(prev_rows) {
                min_plus_into(acc_row, b_row, prev_row[lp]);
            }
        }
        m_rows.copy_from_slice(&acc);
    }
    // Q, indexed by tc = ts | c << 2 (R's key without the current frame's bits), then k.
    let mut q = [[[0.0; LOWER_COUNT]; 16]; 16];
    for (tc, q_rows) in q.iter_mut().enumerate() {
        let (ts, c) = (tc & 3, tc >> 2);
        for (k0, q_rows) in q_rows.chunks_exact_mut(ROWS).enumerate() {
            let mut acc = [[f32::INFINITY; LOWER_COUNT]; ROWS];
            for a in 0..4 {
                let (m_row, left) = (&m[ts | a << 2 | c << 4], &travel.left[ts | a << 2]);
                for (i, acc_row) in acc.iter_mut().enumerate() {
                    min_plus_into(acc_row, m_row, left[k0 * ROWS + i]);
                }
            }
            q_rows.copy_from_slice(&acc);
        }
    }
    for (u0, out_rows) in out.chunks_exact_mut(ROWS).enumerate() {
        let mut acc = [[f32::INFINITY; LOWER_COUNT]; ROWS];
        for (q_rows, right) in q.iter().zip(&travel.right) {
            for (i, acc_row) in acc.iter_mut().enumerate() {
                let u = u0 * ROWS + i;
                min_plus_into(acc_row, &q_rows[upper_key(4, u)], right[upper_key(5, u)]);
            }
        }
        for (i, (out_row, acc_row)) in out_rows.iter_mut().zip(&acc).enumerate() {
            let unary = unary_row(scores, alpha, u0 * ROWS + i);
            for ((o, a), x) in out_row.iter_mut().zip(acc_row).zip(&unary) {
                *o = a + x;
            }
        }
    }
}

multiversion! {
    /// The step, compiled for the widest vectors the processor has (same arithmetic, same results:
    /// adds and mins are exact per lane, whatever the width).
    fn step(prev: &Costs, travel: &Travel, scores: &FrameScores, alpha: f64, out: &mut Costs) {
        step_kernel(prev, travel, scores, alpha, out)
    }
}

fn check(frames: &[FrameCandidates], scores: &[FrameScores]) {
    assert_eq!(frames.len(), scores.len(), "one score table per frame");
}

/// The first index of the smallest value (0 if none is below +∞), as a scalar scan would find
/// it; written as a vector min, then a search for it.
fn argmin(values: &[f32]) -> usize {
    let min = min_value(values);
    if min < f32::INFINITY {
        values.iter().position(|&v| v == min).expect("the minimum is one of the values")
    } else {
        0
    }
}

/// The cost of reaching one configuration from each of the 2048 predecessors, with the step's
/// arithmetic ((S + B) + L) + R, indexed by [`SignPattern::index`].
fn predecessor_costs(prev: &Costs, columns: &TravelColumns) -> [f32; SIGN_PATTERNS] {
    let mut out = [0.0; SIGN_PATTERNS];
    for (up, (out_row, prev_row)) in out.chunks_exact_mut(LOWER_COUNT).zip(prev).enumerate() {
        let (left, right) = (columns.left[up], columns.right[up]);
        for ((o, s), b) in out_row.iter_mut().zip(prev_row).zip(&columns.lower) {
            *o = ((s + b) + left) + right;
        }
    }
    out
}

/// Frame pairs whose travel tables are prepared together in parallel (6 KB each), so that
/// memory stays bounded on long videos; the next chunk is prepared while the current one steps.
const CHUNK: usize = 128;

/// Frames whose costs backtracking holds at once (8 KB each: 32 MB). The forward pass keeps the
/// costs of every segment's first frame and of the last segment; backtracking recomputes each
/// earlier segment from its first frame, with the same steps, so with the same bits.
const SEGMENT: usize = 4096;

/// The chunks of frame numbers after `span.start`, in order.
fn chunks(span: std::ops::Range<usize>) -> impl Iterator<Item = std::ops::Range<usize>> {
    let end = span.end;
    (span.start + 1..end).step_by(CHUNK).map(move |start| start..(start + CHUNK).min(end))
}

/// The travel tables into each frame of `range`.
fn prepare(frames: &[FrameCandidates], range: std::ops::Range<usize>, norm: TravelNorm) -> Vec<Travel> {
    range.into_par_iter().map(|n| Travel::new(&frames[n - 1], &frames[n], norm)).collect()
}

/// The forward steps from `start`, the costs of frame `span.start`, to the end of `span`: `visit`
/// gets each later frame's number and costs, in order. The steps are sequential; the tables of the
/// next chunk are prepared meanwhile, by the other core and by this one once its steps are done.
fn forward(
    frames: &[FrameCandidates],
    scores: &[FrameScores],
    (alpha, norm): (f64, TravelNorm),
    start: &Costs,
    span: std::ops::Range<usize>,
    mut visit: impl FnMut(usize, &Costs) + Send,
) {
    let (mut prev, mut cur) = (*start, [[0.0; LOWER_COUNT]; UPPER_COUNT]);
    let mut ranges = chunks(span);
    let mut next = ranges.next().map(|r| (r.clone(), prepare(frames, r, norm)));
    while let Some((range, tables)) = next.take() {
        let following = ranges.next();
        ((), next) = rayon::join(
            || {
                for (n, travel) in range.zip(&tables) {
                    step(&prev, travel, &scores[n], alpha, &mut cur);
                    normalise(&mut cur);
                    visit(n, &cur);
                    std::mem::swap(&mut prev, &mut cur);
                }
            },
            || following.map(|r| (r.clone(), prepare(frames, r, norm))),
        );
    }
}

/// The minimum-cost configuration path, by the factored step. Empty input gives an empty path.
pub fn best_path(frames: &[FrameCandidates], scores: &[FrameScores], alpha: f64, norm: TravelNorm) -> Vec<SignPattern> {
    best_path_in_segments(frames, scores, alpha, norm, SEGMENT)
}

/// [`best_path`], holding the costs of at most `segment` frames at a time.
fn best_path_in_segments(
    frames: &[FrameCandidates],
    scores: &[FrameScores],
    alpha: f64,
    norm: TravelNorm,
    segment: usize,
) -> Vec<SignPattern> {
    check(frames, scores);
    let Some(first) = scores.first() else { return Vec::new() };
    let n = frames.len();
    let mut start = unary(first, alpha);
    normalise(&mut start);
    // The costs of frames 0, segment, 2 segment, ..., and of the frames from `held_from` on.
    let mut checkpoints = vec![start];
    let mut held: Vec<Costs> = Vec::with_capacity(segment.min(n));
    held.push(start);
    forward(frames, scores, (alpha, norm), &start, 0..n, |i, costs| {
        if i % segment == 0 {
            checkpoints.push(*costs);
            held.clear();
        }
        held.push(*costs);
    });
    let mut held_from = (n - 1) / segment * segment;
    // Backtrack: recompute each predecessor's argmin with the forward pass's exact arithmetic.
    let mut state = argmin(held[n - 1 - held_from].as_flattened());
    let mut path = vec![SignPattern::from_index(state); n];
    for i in (1..n).rev() {
        if i - 1 < held_from {
            held_from -= segment;
            let start = checkpoints[held_from / segment];
            held.clear();
            held.push(start);
            forward(frames, scores, (alpha, norm), &start, held_from..held_from + segment, |_, costs| {
                held.push(*costs)
            });
        }
        let columns = travel_columns(&frames[i - 1], &frames[i], path[i], norm);
        state = argmin(&predecessor_costs(&held[i - 1 - held_from], &columns));
        path[i - 1] = SignPattern::from_index(state);
    }
    path
}

/// Reference: the unfactored DP over all 2048 × 2048 transitions per frame pair, with argmins kept.
pub fn best_path_brute_force(
    frames: &[FrameCandidates],
    scores: &[FrameScores],
    alpha: f64,
    norm: TravelNorm,
) -> Vec<SignPattern> {
    check(frames, scores);
    let Some(first) = scores.first() else { return Vec::new() };
    let mut s = unary(first, alpha);
    normalise(&mut s);
    let mut back: Vec<Vec<u16>> = Vec::with_capacity(frames.len());
    for n in 1..frames.len() {
        let travel = Travel::new(&frames[n - 1], &frames[n], norm);
        let un = unary(&scores[n], alpha);
        let mut next = [[0.0f32; LOWER_COUNT]; UPPER_COUNT];
        let mut arg = vec![0u16; SIGN_PATTERNS];
        for (c, arg) in arg.iter_mut().enumerate() {
            let to = SignPattern::from_index(c);
            let costs = predecessor_costs(&s, &travel.columns(to));
            let p = argmin(&costs);
            next[to.upper][to.lower] = costs[p] + un[to.upper][to.lower];
            *arg = p as u16;
        }
        normalise(&mut next);
        s = next;
        back.push(arg);
    }
    let mut state = argmin(s.as_flattened());
    let mut path = vec![SignPattern::from_index(state); frames.len()];
    for n in (0..back.len()).rev() {
        state = usize::from(back[n][state]);
        path[n] = SignPattern::from_index(state);
    }
    path
}

/// The objective of a path, evaluated directly on its poses in f64.
pub fn path_cost(
    frames: &[FrameCandidates],
    scores: &[FrameScores],
    alpha: f64,
    norm: TravelNorm,
    path: &[SignPattern],
) -> f64 {
    let prior: f64 = scores.iter().zip(path).map(|(s, c)| -alpha * s.log_prior(*c)).sum();
    let moves: f64 =
        (1..path.len()).map(|n| travel(&frames[n - 1].pose(path[n - 1]), &frames[n].pose(path[n]), norm)).sum();
    prior + moves
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::{BoneLengths, Camera, Projection};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// `n` frames of a swinging figure (`step` radians of phase per frame) seen by `camera`, with
    /// random prior scores drawn from `seed`: paths that change configuration, for the searches'
    /// reference tests.
    pub(crate) fn swinging_clip(
        n: usize,
        step: f64,
        camera: Camera,
        seed: u64,
    ) -> (Vec<FrameCandidates>, Vec<FrameScores>) {
        let lengths = BoneLengths::new([0.36, 0.30, 0.26, 0.30, 0.26, 0.22, 0.44, 0.42, 0.44, 0.42, 0.52]).unwrap();
        let projection = Projection { camera, principal: [0.0, 0.0] };
        let frames = (0..n)
            .map(|f| {
                let t = f as f64 * step;
                let clicks: crate::Points2 =
                    std::array::from_fn(|j| [60.0 * (j as f64 + t).sin(), 25.0 * j as f64 - 150.0 + 20.0 * t.cos()]);
                FrameCandidates::new(&clicks, &projection, 300.0, &lengths)
            })
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let scores = (0..n)
            .map(|_| FrameScores {
                upper: std::array::from_fn(|_| -20.0 * rng.gen::<f64>()),
                lower: std::array::from_fn(|_| std::array::from_fn(|_| -20.0 * rng.gen::<f64>())),
                coupling: std::array::from_fn(|_| -5.0 * rng.gen::<f64>()),
            })
            .collect();
        (frames, scores)
    }

    /// Reference: A(u', u) + B(l', l) must be the travel of the full poses, joint by joint.
    #[test]
    fn grouped_tables_equal_direct_travel() {
        let lengths = BoneLengths::new([0.36, 0.30, 0.26, 0.30, 0.26, 0.22, 0.44, 0.42, 0.44, 0.42, 0.52]).unwrap();
        let projection = Projection { camera: Camera::Pinhole { focal: 900.0 }, principal: [0.0, 0.0] };
        let clicks = |t: f64| -> crate::Points2 {
            std::array::from_fn(|j| [40.0 * (j as f64 + t).sin() * j as f64, 30.0 * j as f64 - 150.0])
        };
        let prev = FrameCandidates::new(&clicks(0.0), &projection, 300.0, &lengths);
        let cur = FrameCandidates::new(&clicks(0.3), &projection, 310.0, &lengths);
        for norm in [TravelNorm::Distance, TravelNorm::SquaredDistance] {
            let t = Travel::new(&prev, &cur, norm);
            for (a, b) in [(0, 0), (5, 2047), (1000, 77), (2047, 1024), (333, 1999)] {
                let (ca, cb) = (SignPattern::from_index(a), SignPattern::from_index(b));
                // Closed form, joint by joint.
                let pa = prev.pose(ca);
                let pb = cur.pose(cb);
                let direct: f64 = pa
                    .points
                    .iter()
                    .zip(&pb.points)
                    .map(|(p, q)| {
                        let d2: f64 = (0..3).map(|k| (p[k] - q[k]).powi(2)).sum();
                        if norm == TravelNorm::Distance {
                            d2.sqrt()
                        } else {
                            d2
                        }
                    })
                    .sum();
                assert!((travel(&pa, &pb, norm) - direct).abs() < 1e-12 * direct.max(1.0));
                let terms = [
                    t.lower[ca.lower][cb.lower],
                    t.left[upper_key(4, ca.upper)][upper_key(4, cb.upper)],
                    t.right[upper_key(5, ca.upper)][upper_key(5, cb.upper)],
                ];
                let grouped: f64 = terms.iter().map(|&v| f64::from(v)).sum();
                assert!((direct - grouped).abs() < 1e-5 * direct, "{norm:?}: {direct} vs {grouped}");
            }
            // Backtracking recomputes the tables' columns from the points: they must agree bit for bit.
            for to in [0, 31, 777, 1500, 2047].map(SignPattern::from_index) {
                let (from_tables, from_points) = (t.columns(to), travel_columns(&prev, &cur, to, norm));
                assert_eq!(from_tables.lower, from_points.lower);
                assert_eq!(from_tables.left, from_points.left);
                assert_eq!(from_tables.right, from_points.right);
            }
        }
    }

    /// Backtracking through recomputed segments gives the brute-force DP's path, whatever the
    /// segment length: one frame, uneven, the clip's length and longer.
    #[test]
    fn segments_recomputed_for_backtracking_give_the_brute_force_path() {
        let (frames, scores) = swinging_clip(23, 0.4, Camera::Orthographic, 99);
        for norm in [TravelNorm::Distance, TravelNorm::SquaredDistance] {
            let brute = best_path_brute_force(&frames, &scores, 0.05, norm);
            assert!(brute.windows(2).any(|w| w[0] != w[1]), "a path that changes configuration");
            for segment in [1, 2, 5, 22, 23, 24, SEGMENT] {
                assert_eq!(best_path_in_segments(&frames, &scores, 0.05, norm, segment), brute, "segment {segment}");
            }
        }
    }

    /// The lane-wise min and argmin against a plain first-strict-minimum scan, ties and +∞
    /// included, on short inputs and on ones with 16-lane chunks and a remainder.
    #[test]
    fn argmin_is_the_first_strict_minimum() {
        let scan =
            |v: &[f32]| v.iter().enumerate().fold((0, f32::INFINITY), |b, (i, &x)| if x < b.1 { (i, x) } else { b });
        let long: Vec<f32> =
            (0..2048 + 7).map(|i| if i == 1500 || i == 1900 { -5.0 } else { ((i * 7919) % 1013) as f32 }).collect();
        let cases: [&[f32]; 6] = [
            &[3.0, 1.0, 2.0, 1.0],
            &[f32::INFINITY; 5],
            &[5.0, f32::INFINITY, -2.0, -2.0],
            &[0.5],
            &long,
            &long[..2048],
        ];
        for v in cases {
            assert_eq!(argmin(v), scan(v).0, "{v:?}");
            assert_eq!(min_value(v), scan(v).1);
        }
        assert_eq!(argmin(&long), 1500);
    }
}
