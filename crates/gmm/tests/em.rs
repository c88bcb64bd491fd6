//! EM behaviour through the public API: recovery, monotonicity, determinism across thread
//! counts, non-convergence, the covariance floor, input errors and the linfa interface.

use linfa::prelude::*;
use ndarray::Array2;
use pointlight_gmm::{fit, FitParams, GaussianMixture, GmmError, GmmParams, Init};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Samples from a mixture with anisotropic (sheared) clusters; returns data and true labels.
fn sample(centres: &[[f64; 3]], weights: &[f64], n: usize, seed: u64) -> (Vec<f64>, Vec<usize>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut data = Vec::with_capacity(n * 3);
    let mut labels = Vec::with_capacity(n);
    let mut acc = 0.0;
    let bounds: Vec<f64> = weights
        .iter()
        .map(|w| {
            acc += w;
            acc
        })
        .collect();
    for i in 0..n {
        let u = (i as f64 + 0.5) / n as f64;
        let c = bounds.iter().position(|&b| u < b).unwrap_or(weights.len() - 1);
        let z: [f64; 3] = std::array::from_fn(|_| StandardNormal.sample(&mut rng));
        let s = 0.3 + 0.1 * c as f64;
        data.extend_from_slice(&[
            centres[c][0] + s * (2.0 * z[0]),
            centres[c][1] + s * (z[0] + 0.5 * z[1]),
            centres[c][2] + s * (0.3 * z[2]),
        ]);
        labels.push(c);
    }
    (data, labels)
}

const CENTRES: [[f64; 3]; 3] = [[0.0, 0.0, 0.0], [10.0, 0.0, 5.0], [0.0, 10.0, -5.0]];
const WEIGHTS: [f64; 3] = [0.2, 0.3, 0.5];

fn params(k: usize) -> FitParams {
    FitParams { n_components: k, seed: 1, ..FitParams::default() }
}

#[test]
fn recovers_well_separated_mixture() {
    let (data, _) = sample(&CENTRES, &WEIGHTS, 6000, 11);
    let report = fit(&data, 3, &FitParams { n_init: 2, ..params(3) }, &mut |_| {}).unwrap();
    assert!(report.converged);
    assert_eq!(report.restarts.len(), 2);
    let g = &report.model;
    for (c, centre) in CENTRES.iter().enumerate() {
        let found = (0..3)
            .min_by(|&a, &b| {
                let da: f64 = (0..3).map(|p| (g.means()[a * 3 + p] - centre[p]).powi(2)).sum();
                let db: f64 = (0..3).map(|p| (g.means()[b * 3 + p] - centre[p]).powi(2)).sum();
                da.total_cmp(&db)
            })
            .unwrap();
        for (mean, want) in g.means()[found * 3..found * 3 + 3].iter().zip(centre) {
            assert!((mean - want).abs() < 0.05, "component {c} mean");
        }
        assert!((g.weights()[found] - WEIGHTS[c]).abs() < 0.01, "component {c} weight");
        // Variance along the first axis is (2 s)².
        let s = 0.3 + 0.1 * c as f64;
        let v = g.covariances()[found * 9];
        assert!((v / (4.0 * s * s) - 1.0).abs() < 0.1, "component {c} variance {v}");
    }
    // The reported log-likelihood is that of the returned model.
    let direct: f64 = data.chunks(3).map(|x| g.log_density(x)).sum::<f64>() / 6000.0;
    assert!((direct - report.mean_log_likelihood).abs() < 1e-9 * direct.abs());
}

#[test]
fn log_likelihood_never_decreases() {
    let (data, _) = sample(&CENTRES, &WEIGHTS, 5000, 5);
    let mut lls = Vec::new();
    let p = FitParams { reg_covar: 0.0, tol: 0.0, max_iter: 40, init: Init::KMeansPlusPlus, ..params(6) };
    fit(&data, 3, &p, &mut |r| lls.push(r.mean_log_likelihood)).unwrap();
    assert_eq!(lls.len(), 40);
    for w in lls.windows(2) {
        assert!(w[1] >= w[0] - 1e-12 * w[0].abs(), "{} then {}", w[0], w[1]);
    }
}

#[test]
fn same_seed_gives_identical_bits_on_one_and_two_threads() {
    let (data, _) = sample(&CENTRES, &WEIGHTS, 30_000, 9);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| fit(&data, 3, &FitParams { max_iter: 15, ..params(8) }, &mut |_| {}).unwrap())
    };
    let (one, two) = (run(1), run(2));
    let bits = |g: &GaussianMixture| {
        g.weights().iter().chain(g.means()).chain(g.covariances()).map(|v| v.to_bits()).collect::<Vec<_>>()
    };
    assert_eq!(bits(&one.model), bits(&two.model));
    assert_eq!(one.mean_log_likelihood.to_bits(), two.mean_log_likelihood.to_bits());
}

#[test]
fn stopping_at_max_iter_returns_the_model_unconverged() {
    let (data, _) = sample(&CENTRES, &WEIGHTS, 3000, 2);
    let report = fit(&data, 3, &FitParams { max_iter: 2, tol: 0.0, ..params(4) }, &mut |_| {}).unwrap();
    assert!(!report.converged);
    assert_eq!(report.n_iter, 2);
    assert!(report.mean_log_likelihood.is_finite());
    assert_eq!(report.model.n_components(), 4);
}

#[test]
fn covariance_floor_keeps_duplicate_points_finite() {
    let mut data = Vec::new();
    for i in 0..200 {
        data.extend_from_slice(if i % 2 == 0 { &[1.0, 2.0, 3.0] } else { &[5.0, 5.0, 5.0] });
    }
    let report = fit(&data, 3, &FitParams { reg_covar: 1e-6, ..params(2) }, &mut |_| {}).unwrap();
    for c in 0..2 {
        for a in 0..3 {
            for b in 0..3 {
                let v = report.model.covariances()[c * 9 + a * 3 + b];
                let expected = if a == b { 1e-6 } else { 0.0 };
                assert!((v - expected).abs() < 1e-12, "component {c} ({a},{b}) = {v}");
            }
        }
    }
    // Without a floor, the fallback floor still yields a usable model.
    let report = fit(&data, 3, &FitParams { reg_covar: 0.0, ..params(2) }, &mut |_| {}).unwrap();
    assert!(report.mean_log_likelihood.is_finite());
    assert!(report.model.log_density(&[1.0, 2.0, 3.0]).is_finite());
}

#[test]
fn bad_input_is_an_error() {
    let p = params(2);
    assert_eq!(fit(&[], 3, &p, &mut |_| {}).unwrap_err(), GmmError::EmptyData);
    assert!(matches!(fit(&[1.0, 2.0], 3, &p, &mut |_| {}), Err(GmmError::Shape(_))));
    let nan = [1.0, 2.0, 3.0, 4.0, f64::NAN, 6.0];
    assert!(matches!(fit(&nan, 3, &p, &mut |_| {}), Err(GmmError::NotFinite { row: 1, column: 1, .. })));
    assert_eq!(
        fit(&[1.0, 2.0, 3.0], 3, &p, &mut |_| {}).unwrap_err(),
        GmmError::TooFewSamples { components: 2, samples: 1 }
    );
    assert!(matches!(fit(&nan, 3, &FitParams { n_init: 0, ..p }, &mut |_| {}), Err(GmmError::InvalidParam(_))));
}

#[test]
fn fits_and_predicts_through_linfa() {
    let (data, labels) = sample(&CENTRES, &WEIGHTS, 3000, 4);
    let records = Array2::from_shape_vec((3000, 3), data).unwrap();
    let dataset = DatasetBase::from(records.clone());
    let report = GmmParams::from(params(3)).fit(&dataset).unwrap();
    let predicted = report.predict(&records);
    // Same partition as the truth, up to a permutation of the labels.
    let mut map = [usize::MAX; 3];
    for (&p, &t) in predicted.iter().zip(&labels) {
        if map[t] == usize::MAX {
            map[t] = p;
        }
        assert_eq!(map[t], p);
    }
    let bad = GmmParams::from(FitParams { tol: -1.0, ..params(3) });
    assert!(matches!(bad.fit(&dataset), Err(GmmError::InvalidParam(_))));
}
