//! `cargo bench -p pointlight-gmm --bench gmm [-- ROWS]`: medians, as a markdown table, of
//! CPU time (this machine is shared: wall time would measure the neighbours too) for
//! - faer's matmul rate (one thread) at the shapes of a matmul formulation of the E+M pass
//!   (whitening C×(D+1)·(D+1)×K·D, moments D×C·C×(D+1)) and at a large square shape;
//! - one E+M iteration of `fit` on ROWS (default 100,000) synthetic 12-D vectors, 50 overlapping
//!   components, with its rate in matmul-equivalent flops (what that formulation would execute)
//!   against faer's rate per busy core;
//! - `log_density_batch` on one frame's worth of candidates (130 × 12 against 50 components).

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use pointlight_gmm::{fit, FitParams, GaussianMixture, Init};
use pointlight_testkit::cpu::process_cpu_seconds;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

const D: usize = 12;
const K: usize = 50;
const CHUNK: usize = 256;

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

/// CPU seconds a timed run lasts at least: 50 ticks, so that the counters' granularity is 2 %.
const RUN_SECONDS: f64 = 0.2;

/// Median CPU seconds per call of a single-threaded `f`, over `reps` runs of enough calls to last
/// [`RUN_SECONDS`] each (a 20 µs call timed 200 at a time read as one tick / 200 = 20 µs).
fn time(reps: usize, mut f: impl FnMut()) -> f64 {
    let start = Instant::now();
    let mut calls = 0usize;
    while start.elapsed().as_secs_f64() < RUN_SECONDS {
        f();
        calls += 1;
    }
    median(
        (0..reps)
            .map(|_| {
                let start = process_cpu_seconds();
                for _ in 0..calls {
                    f();
                }
                (process_cpu_seconds() - start) / calls as f64
            })
            .collect(),
    )
}

fn matmul_gflops(m: usize, k: usize, n: usize) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let a = Mat::<f64>::from_fn(m, k, |_, _| rng.gen());
    let b = Mat::<f64>::from_fn(k, n, |_, _| rng.gen());
    let mut c = Mat::<f64>::zeros(m, n);
    let s = time(9, || matmul(c.as_mut(), Accum::Add, a.as_ref(), b.as_ref(), 1.0, Par::Seq));
    2.0 * (m * k * n) as f64 / s / 1e9
}

fn main() {
    let rows: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(100_000);
    let threads = rayon::current_num_threads();
    println!("| measurement | median | rate |");
    println!("| --- | --- | --- |");
    let whiten = matmul_gflops(CHUNK, D + 1, K * D);
    println!(
        "| faer matmul {CHUNK}×{}·{}×{} (whitening shape), 1 thread | | {whiten:.1} GFLOP/s |",
        D + 1,
        D + 1,
        K * D
    );
    let moments = matmul_gflops(D, CHUNK, D + 1);
    println!("| faer matmul {D}×{CHUNK}·{CHUNK}×{} (moment shape), 1 thread | | {moments:.1} GFLOP/s |", D + 1);
    let square = matmul_gflops(512, 512, 512);
    println!("| faer matmul 512×512·512×512, 1 thread | | {square:.1} GFLOP/s |");

    // Synthetic mixture data (the bench script's CSV has the same kind; in memory here).
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    // Overlapping clusters: well-separated ones make EM converge exactly after two iterations.
    let centres: Vec<f64> = (0..K * D).map(|_| rng.gen_range(-2.0..2.0)).collect();
    let data: Vec<f64> = (0..rows * D).map(|i| centres[(i / D % K) * D + i % D] + rng.gen_range(-1.0..1.0)).collect();
    let iters = 7;
    let params = FitParams { max_iter: iters, tol: 0.0, init: Init::KMeansPlusPlus, ..FitParams::default() };
    let (mut walls, mut cpus) = (Vec::new(), Vec::new());
    let mut last = (Instant::now(), process_cpu_seconds());
    let report = fit(&data, D, &params, &mut |r| {
        let now = (Instant::now(), process_cpu_seconds());
        if r.iteration > 1 {
            walls.push((now.0 - last.0).as_secs_f64());
            cpus.push(now.1 - last.1);
        }
        last = now;
    })
    .expect("valid synthetic data");
    let (per_iter, cpu_per_iter) = (median(walls), median(cpus));
    // Matmul-equivalent flops of one E+M pass: whitening N·(D+1)·K·D and moments N·D·(D+1)·K
    // multiply-adds. The kernel executes fewer (triangular whitening, lower-triangle moments over
    // the non-negligible rows only), so this rate can exceed faer's.
    let flops = 2.0 * 2.0 * (rows * (D + 1) * K * D) as f64;
    let rate = flops / per_iter / 1e9;
    let cpu_rate = flops / cpu_per_iter / 1e9;
    println!(
        "| EM iteration, {rows} × {D}, K = {K}, {threads} threads | {:.1} ms wall, {:.1} ms CPU | {rate:.1} GFLOP/s wall; {cpu_rate:.1} GFLOP/s per busy core = {:.0}% of faer's whitening-shape rate |",
        per_iter * 1e3,
        cpu_per_iter * 1e3,
        100.0 * cpu_rate / whiten
    );

    let model: &GaussianMixture = &report.model;
    let frame: Vec<f64> = data[..130 * D].to_vec();
    let mut out = vec![0.0; 130];
    let batch = time(9, || model.log_density_batch(&frame, &mut out));
    let scalar = time(5, || {
        for (x, o) in frame.chunks(D).zip(out.iter_mut()) {
            *o = model.log_density(x);
        }
    });
    println!(
        "| log_density_batch, 130 × {D}, K = {K} (one frame) | {:.1} µs | {:.0}× the scalar reference ({:.0} µs) |",
        batch * 1e6,
        scalar / batch,
        scalar * 1e6
    );
}
