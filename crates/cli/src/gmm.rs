//! The `gmm` command: fits a Gaussian mixture to any CSV of vectors and reports timings, to
//! benchmark the EM engine on its own.

use crate::Failure;
use pointlight_gmm::{csv, fit, FitParams, Init, MAX_RESTARTS};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// CSV of vectors: one per line, comma-separated, no header.
    #[arg(long)]
    pub input: PathBuf,
    /// Number of mixture components (1 to 10,000).
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u64).range(1..=10_000))]
    pub components: u64,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Most EM iterations of a restart (1 to 1,000,000).
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub max_iter: u64,
    /// Stop when the mean log-likelihood changes by at most this fraction (finite, at least 0).
    #[arg(long, default_value_t = 1e-4, value_parser = crate::non_negative)]
    pub tol: f64,
    /// Restarts; the best final log-likelihood wins (1 to 1,000).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=MAX_RESTARTS as u64))]
    pub n_init: u64,
    /// Added to each covariance's diagonal (finite, at least 0).
    #[arg(long, default_value_t = 1e-6, value_parser = crate::non_negative)]
    pub reg_covar: f64,
    /// Lloyd iterations of the k-means initialisation (0: k-means++ seeding only).
    #[arg(long, default_value_t = 100)]
    pub kmeans_iter: usize,
    /// Worker threads (0: one per core; at most 1,024).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u64).range(0..=1024))]
    pub threads: u64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> Result<(), Failure> {
    let start = Instant::now();
    let (data, dim) = csv::read_vectors(&args.input).map_err(Failure::input)?;
    let read_seconds = start.elapsed().as_secs_f64();
    let init = match args.kmeans_iter {
        0 => Init::KMeansPlusPlus,
        max_iter => Init::KMeans { max_iter, tol: args.tol },
    };
    // Each count is bounded by its flag's range, so it fits a usize as it is.
    let params = FitParams {
        n_components: args.components as usize,
        max_iter: args.max_iter as usize,
        tol: args.tol,
        reg_covar: args.reg_covar,
        n_init: args.n_init as usize,
        seed: args.seed,
        init,
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads as usize).build().map_err(Failure::other)?;
    let threads = pool.current_num_threads();
    let json = args.json;
    let start = Instant::now();
    let report = pool
        .install(|| {
            fit(&data, dim, &params, &mut |it| {
                if !json {
                    eprintln!(
                        "restart {} iteration {:>3}: mean log-likelihood {:.6}",
                        it.restart, it.iteration, it.mean_log_likelihood
                    );
                }
            })
        })
        .map_err(|e| Failure::input(format!("{}: {e}", args.input.display())))?;
    let seconds = start.elapsed().as_secs_f64();
    let samples = data.len() / dim;
    let init_seconds: f64 = report.restarts.iter().map(|r| r.init_seconds).sum();
    let em_seconds: f64 = report.restarts.iter().map(|r| r.em_seconds).sum();
    let iterations: usize = report.restarts.iter().map(|r| r.n_iter).sum();
    let per_iteration = em_seconds / iterations as f64;
    if json {
        let restarts: Vec<_> = report
            .restarts
            .iter()
            .map(|r| {
                serde_json::json!({
                    "converged": r.converged, "iterations": r.n_iter, "mean_log_likelihood": r.mean_log_likelihood,
                    "init_seconds": r.init_seconds, "em_seconds": r.em_seconds,
                })
            })
            .collect();
        let out = serde_json::json!({
            "input": args.input.display().to_string(), "samples": samples, "dim": dim,
            "components": args.components, "threads": threads, "converged": report.converged,
            "iterations": report.n_iter, "read_seconds": read_seconds, "seconds": seconds,
            "init_seconds": init_seconds, "em_seconds": em_seconds, "seconds_per_iteration": per_iteration,
            "mean_log_likelihood": report.mean_log_likelihood, "restarts": restarts,
        });
        println!("{out}");
    } else {
        println!("samples {samples} × {dim}, {} components, {threads} threads", args.components);
        println!(
            "iterations {} ({}), mean log-likelihood per sample {:.6}",
            report.n_iter,
            if report.converged { "converged" } else { "not converged" },
            report.mean_log_likelihood
        );
        println!("seconds: total {seconds:.3}, init {init_seconds:.3}, per iteration {per_iteration:.4} (read {read_seconds:.3})");
    }
    Ok(())
}
