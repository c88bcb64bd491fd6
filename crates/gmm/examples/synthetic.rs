//! Writes a deterministic synthetic data set for the EM benchmark: N vectors (CSV, no header)
//! from a 12-D mixture of 50 anisotropic, correlated Gaussians.
//!
//! `cargo run --release -p pointlight-gmm --example synthetic -- ROWS SEED OUT.csv`

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

const DIM: usize = 12;
const CLUSTERS: usize = 50;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 4 {
        eprintln!("usage: synthetic ROWS SEED OUT.csv");
        std::process::exit(2);
    }
    let (rows, seed): (usize, u64) = match (args[1].parse(), args[2].parse()) {
        (Ok(r), Ok(s)) => (r, s),
        _ => {
            eprintln!("synthetic: ROWS and SEED must be non-negative integers");
            std::process::exit(2);
        }
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let normal = move |rng: &mut ChaCha8Rng| -> f64 { StandardNormal.sample(rng) };
    // Each cluster: mean in [-8, 8]^D, factor A = random matrix with log-uniform column scales,
    // so that samples mean + A z have covariance A Aᵀ (correlated and anisotropic).
    let weights: Vec<f64> = (0..CLUSTERS).map(|_| rng.gen_range(0.5..1.5)).collect();
    let total: f64 = weights.iter().sum();
    let mut cumulative = Vec::with_capacity(CLUSTERS);
    let mut acc = 0.0;
    for w in &weights {
        acc += w / total;
        cumulative.push(acc);
    }
    let means: Vec<f64> = (0..CLUSTERS * DIM).map(|_| rng.gen_range(-8.0..8.0)).collect();
    let mut factors = vec![0.0; CLUSTERS * DIM * DIM];
    for c in 0..CLUSTERS {
        for j in 0..DIM {
            let scale = (rng.gen_range(0.2f64..2.0f64).ln()).exp() / (DIM as f64).sqrt();
            for i in 0..DIM {
                factors[c * DIM * DIM + i * DIM + j] = scale * normal(&mut rng);
            }
        }
    }
    let path = std::path::Path::new(&args[3]);
    let result = pointlight_fileio::write_atomic(path, |w| {
        let mut z = [0.0; DIM];
        let mut line = String::with_capacity(DIM * 16);
        for _ in 0..rows {
            let u: f64 = rng.gen();
            let c = cumulative.iter().position(|&b| u < b).unwrap_or(CLUSTERS - 1);
            z.iter_mut().for_each(|v| *v = normal(&mut rng));
            line.clear();
            for i in 0..DIM {
                let a = &factors[c * DIM * DIM + i * DIM..][..DIM];
                let x = means[c * DIM + i] + a.iter().zip(&z).map(|(a, z)| a * z).sum::<f64>();
                if i > 0 {
                    line.push(',');
                }
                line.push_str(&format!("{x:.6}"));
            }
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
        Ok(())
    });
    if let Err(e) = result {
        eprintln!("synthetic: {}: {e}", path.display());
        std::process::exit(1);
    }
}
