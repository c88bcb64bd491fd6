//! linfa-clustering's `GaussianMixtureModel` on a CSV of vectors, for the benchmark's side-by-side
//! comparison (k-means initialisation, linfa's default seed). Runs the fit once, as it is slow,
//! and prints one JSON line: total seconds and the mean log-likelihood of the fitted model.
//!
//! `cargo run --release -p pointlight-gmm --example linfa_reference -- IN.csv K TOL MAX_ITER`

use linfa::prelude::*;
use linfa_clustering::GaussianMixtureModel;
use ndarray::Array2;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let parsed = (args.len() == 5)
        .then(|| Some((args[2].parse::<usize>().ok()?, args[3].parse::<f64>().ok()?, args[4].parse::<u64>().ok()?)));
    let Some(Some((k, tol, max_iter))) = parsed else {
        eprintln!("usage: linfa_reference IN.csv K TOL MAX_ITER");
        std::process::exit(2);
    };
    let (data, dim) = match pointlight_gmm::csv::read_vectors(std::path::Path::new(&args[1])) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("linfa_reference: {e}");
            std::process::exit(2);
        }
    };
    let n = data.len() / dim;
    let records = Array2::from_shape_vec((n, dim), data).expect("rows of dim values");
    let dataset = DatasetBase::from(records.clone());
    let start = Instant::now();
    let fitted = GaussianMixtureModel::params(k).tolerance(tol).max_n_iterations(max_iter).fit(&dataset);
    let seconds = start.elapsed().as_secs_f64();
    match fitted {
        Ok(model) => {
            // Mean log-likelihood per sample of the fitted model, with our reference formula.
            let g = pointlight_gmm::GaussianMixture::from_parts(
                dim,
                model.weights().to_vec(),
                model.means().iter().cloned().collect(),
                model.covariances().iter().cloned().collect(),
            );
            let ll = match g {
                Ok(g) => records.rows().into_iter().map(|r| g.log_density(&r.to_vec())).sum::<f64>() / n as f64,
                Err(_) => f64::NAN,
            };
            println!("{{\"seconds\": {seconds}, \"mean_log_likelihood\": {ll}}}");
        }
        Err(e) => {
            eprintln!("linfa_reference: fit failed: {e}");
            std::process::exit(1);
        }
    }
}
