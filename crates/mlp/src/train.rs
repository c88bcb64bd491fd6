//! Adam on the mean binary cross-entropy, over shuffled minibatches of data drawn anew each epoch.

use crate::{softplus, Activations, Mlp, MlpError};
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rayon::prelude::*;

/// Each batch is split into this many contiguous parts, whose gradients are computed in parallel
/// and summed in order: a fixed split, so the bits do not depend on the thread count.
const PARTS: usize = 2;

/// The most epochs a training takes: far past any that converges, short of a run that never ends.
pub const MAX_EPOCHS: usize = 100_000;

/// The most rows of one Adam step; each part of a batch holds its rows' activations.
pub const MAX_BATCH: usize = 1 << 16;

/// How to train.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainParams {
    /// Passes over the data (each with data drawn afresh by the caller).
    pub epochs: usize,
    /// Rows per Adam step.
    pub batch: usize,
    /// Adam's step size in the first epoch.
    pub learning_rate: f64,
    /// The step size's factor from one epoch to the next.
    pub decay: f64,
    /// Seed of the shuffles.
    pub seed: u64,
}

/// One epoch's summary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpochReport {
    /// 0-based epoch.
    pub epoch: usize,
    /// Mean cross-entropy per row and target over the epoch's steps, nats.
    pub mean_loss: f64,
}

const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const EPSILON: f64 = 1e-8;

/// Fills one epoch's data: `(epoch, inputs, targets)`, see [`train`].
pub type FillEpoch<'a> = dyn FnMut(usize, &mut Vec<f64>, &mut Vec<f64>) + 'a;

/// Trains `mlp` in place. Before each epoch, `fill(epoch, inputs, targets)` replaces the data:
/// row-major inputs ([`Mlp::input_dim`] a row) and targets in [0, 1] ([`Mlp::output_dim`] a row).
/// Returns each epoch's report (also passed to `progress`).
pub fn train(
    mlp: &mut Mlp,
    params: &TrainParams,
    fill: &mut FillEpoch<'_>,
    progress: &mut dyn FnMut(EpochReport),
) -> Result<Vec<EpochReport>, MlpError> {
    let rate_ok = params.learning_rate.is_finite() && params.learning_rate > 0.0;
    if params.batch == 0 || !rate_ok || !(params.decay.is_finite() && params.decay > 0.0) {
        return Err(MlpError::Params("batch, learning rate and decay must be positive".into()));
    }
    if params.epochs > MAX_EPOCHS || params.batch > MAX_BATCH {
        return Err(MlpError::Params(format!(
            "epochs must be at most {MAX_EPOCHS} and the batch at most {MAX_BATCH} rows, got {} and {}",
            params.epochs, params.batch
        )));
    }
    let (d, o) = (mlp.input_dim(), mlp.output_dim());
    let part_rows = params.batch.div_ceil(PARTS);
    let mut parts: Vec<Workspace> = (0..PARTS).map(|_| Workspace::new(mlp, part_rows)).collect();
    let mut gradients = zero_gradients(mlp);
    let mut adam = Adam::new(mlp);
    let (mut inputs, mut targets) = (Vec::new(), Vec::new());
    let mut order: Vec<usize> = Vec::new();
    let mut reports = Vec::new();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(params.seed);
    for epoch in 0..params.epochs {
        fill(epoch, &mut inputs, &mut targets);
        let rows = inputs.len() / d;
        if rows == 0 || inputs.len() != rows * d || targets.len() != rows * o {
            return Err(MlpError::Params(format!(
                "epoch {epoch}: {} inputs and {} targets are not {rows} rows of {d} and {o}",
                inputs.len(),
                targets.len()
            )));
        }
        if let Some(i) = inputs.iter().chain(&targets).position(|v| !v.is_finite()) {
            return Err(MlpError::NotFinite(format!("epoch {epoch}'s training value {i}")));
        }
        order.clear();
        order.extend(0..rows);
        order.shuffle(&mut rng);
        let rate = params.learning_rate * params.decay.powi(epoch as i32);
        let mut loss = 0.0;
        for chunk in order.chunks(params.batch) {
            let model: &Mlp = mlp;
            parts.par_iter_mut().zip(chunk.par_chunks(part_rows)).for_each(|(work, rows)| {
                work.gather(rows, &inputs, &targets, d, o);
                work.loss = work.gradient(model, rows.len(), chunk.len());
            });
            let used = chunk.len().div_ceil(part_rows);
            for (k, (weights, bias)) in gradients.iter_mut().enumerate() {
                weights.copy_from_slice(&parts[0].gradients[k].0);
                bias.copy_from_slice(&parts[0].gradients[k].1);
                for part in &parts[1..used] {
                    weights.iter_mut().zip(&part.gradients[k].0).for_each(|(g, p)| *g += p);
                    bias.iter_mut().zip(&part.gradients[k].1).for_each(|(g, p)| *g += p);
                }
            }
            loss += parts[..used].iter().map(|p| p.loss).sum::<f64>() / o as f64;
            adam.step(mlp, &gradients, rate);
        }
        let report = EpochReport { epoch, mean_loss: loss / rows as f64 };
        progress(report);
        reports.push(report);
    }
    Ok(reports)
}

/// Buffers of one part of a batch, allocated once: activations, the targets, two error buffers,
/// the gradient of every layer's weights and biases, and the part's summed loss.
struct Workspace {
    activations: Activations,
    targets: Vec<f64>,
    delta: Vec<f64>,
    next: Vec<f64>,
    gradients: Vec<(Vec<f64>, Vec<f64>)>,
    loss: f64,
}

/// Zeroed gradients of every layer's weights and biases.
fn zero_gradients(mlp: &Mlp) -> Vec<(Vec<f64>, Vec<f64>)> {
    mlp.layers.iter().map(|l| (vec![0.0; l.weights.len()], vec![0.0; l.outputs])).collect()
}

impl Workspace {
    fn new(mlp: &Mlp, batch: usize) -> Workspace {
        let widest = mlp.layers.iter().map(|l| l.inputs.max(l.outputs)).max().unwrap_or(0);
        Workspace {
            activations: Activations::new(mlp, batch),
            targets: vec![0.0; mlp.output_dim() * batch],
            delta: vec![0.0; widest * batch],
            next: vec![0.0; widest * batch],
            gradients: zero_gradients(mlp),
            loss: 0.0,
        }
    }

    /// Copies the rows `chunk` of the data into the batch's columns.
    fn gather(&mut self, chunk: &[usize], inputs: &[f64], targets: &[f64], d: usize, o: usize) {
        for (c, &row) in chunk.iter().enumerate() {
            self.activations.values[0][c * d..(c + 1) * d].copy_from_slice(&inputs[row * d..(row + 1) * d]);
            self.targets[c * o..(c + 1) * o].copy_from_slice(&targets[row * o..(row + 1) * o]);
        }
    }

    /// Cross-entropy of the first `rows` columns summed over rows and targets, leaving in
    /// `gradients` its gradient with respect to every parameter divided by `batch_rows` (the whole
    /// batch's rows, of which these are a part).
    fn gradient(&mut self, mlp: &Mlp, rows: usize, batch_rows: usize) -> f64 {
        mlp.forward_into(&mut self.activations, rows);
        let layers = mlp.layers.len();
        let o = mlp.output_dim();
        let logits = &self.activations.values[layers][..o * rows];
        let mut loss = 0.0;
        for ((z, t), g) in logits.iter().zip(&self.targets[..o * rows]).zip(&mut self.delta[..o * rows]) {
            loss += softplus(*z) - t * z;
            *g = (1.0 / (1.0 + (-z).exp()) - t) / batch_rows as f64;
        }
        for (k, layer) in mlp.layers.iter().enumerate().rev() {
            let delta = &self.delta[..layer.outputs * rows];
            let input = &self.activations.values[k][..layer.inputs * rows];
            let (weights, bias) = &mut self.gradients[k];
            matmul(
                MatMut::from_column_major_slice_mut(weights, layer.outputs, layer.inputs),
                Accum::Replace,
                MatRef::from_column_major_slice(delta, layer.outputs, rows),
                MatRef::from_column_major_slice(input, layer.inputs, rows).transpose(),
                1.0,
                Par::Seq,
            );
            bias.fill(0.0);
            for column in delta.chunks_exact(layer.outputs) {
                for (b, v) in bias.iter_mut().zip(column) {
                    *b += v;
                }
            }
            if k == 0 {
                break;
            }
            let next = &mut self.next[..layer.inputs * rows];
            matmul(
                MatMut::from_column_major_slice_mut(next, layer.inputs, rows),
                Accum::Replace,
                layer.weight_matrix().transpose(),
                MatRef::from_column_major_slice(delta, layer.outputs, rows),
                1.0,
                Par::Seq,
            );
            // ReLU passes the error only where its output was positive.
            for (g, a) in next.iter_mut().zip(input) {
                if *a <= 0.0 {
                    *g = 0.0;
                }
            }
            std::mem::swap(&mut self.delta, &mut self.next);
        }
        loss
    }
}

/// Adam's first and second moment estimates of one layer's weights and biases.
struct Moments {
    weights: (Vec<f64>, Vec<f64>),
    bias: (Vec<f64>, Vec<f64>),
}

/// Adam's moment estimates, one pair per parameter, and the step count.
struct Adam {
    moments: Vec<Moments>,
    steps: i32,
}

impl Adam {
    fn new(mlp: &Mlp) -> Adam {
        let zeros = |n: usize| vec![0.0; n];
        let moments = mlp
            .layers
            .iter()
            .map(|l| Moments {
                weights: (zeros(l.weights.len()), zeros(l.weights.len())),
                bias: (zeros(l.outputs), zeros(l.outputs)),
            })
            .collect();
        Adam { moments, steps: 0 }
    }

    fn step(&mut self, mlp: &mut Mlp, gradients: &[(Vec<f64>, Vec<f64>)], rate: f64) {
        self.steps += 1;
        let (c1, c2) = (1.0 - BETA1.powi(self.steps), 1.0 - BETA2.powi(self.steps));
        let update = |params: &mut [f64], grads: &[f64], m: &mut [f64], v: &mut [f64]| {
            for (((p, g), m), v) in params.iter_mut().zip(grads).zip(m.iter_mut()).zip(v.iter_mut()) {
                *m = BETA1 * *m + (1.0 - BETA1) * g;
                *v = BETA2 * *v + (1.0 - BETA2) * g * g;
                *p -= rate * (*m / c1) / ((*v / c2).sqrt() + EPSILON);
            }
        };
        for ((layer, (gw, gb)), moments) in mlp.layers.iter_mut().zip(gradients).zip(&mut self.moments) {
            update(&mut layer.weights, gw, &mut moments.weights.0, &mut moments.weights.1);
            update(&mut layer.bias, gb, &mut moments.bias.0, &mut moments.bias.1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn batch(mlp: &Mlp, rows: usize) -> Workspace {
        let mut work = Workspace::new(mlp, rows);
        let (d, o) = (mlp.input_dim(), mlp.output_dim());
        let inputs: Vec<f64> = (0..rows * d).map(|i| ((i * 29 % 23) as f64 - 11.0) / 7.0).collect();
        let targets: Vec<f64> = (0..rows * o).map(|i| f64::from(i * 7 % 3 == 0)).collect();
        work.gather(&(0..rows).collect::<Vec<_>>(), &inputs, &targets, d, o);
        work
    }

    #[test]
    fn gradient_equals_central_differences_of_the_loss() {
        let mut mlp = Mlp::new(&[4, 6, 5, 3], 5).unwrap();
        let rows = 7;
        let mut work = batch(&mlp, rows);
        work.gradient(&mlp, rows, rows);
        let analytic = work.gradients.clone();
        // The gradient is of the loss summed over targets, averaged over the batch's rows.
        let loss_sum = |mlp: &Mlp, work: &mut Workspace| work.gradient(mlp, rows, rows) / rows as f64;
        let h = 1e-6;
        for (k, (weights, bias)) in analytic.iter().enumerate() {
            for which in 0..2 {
                let n = if which == 0 { weights.len() } else { bias.len() };
                for i in 0..n {
                    fn param(mlp: &mut Mlp, k: usize, which: usize, i: usize) -> &mut f64 {
                        let layer = &mut mlp.layers[k];
                        if which == 0 {
                            &mut layer.weights[i]
                        } else {
                            &mut layer.bias[i]
                        }
                    }
                    let saved = *param(&mut mlp, k, which, i);
                    *param(&mut mlp, k, which, i) = saved + h;
                    let up = loss_sum(&mlp, &mut work);
                    *param(&mut mlp, k, which, i) = saved - h;
                    let down = loss_sum(&mlp, &mut work);
                    *param(&mut mlp, k, which, i) = saved;
                    let numeric = (up - down) / (2.0 * h);
                    let got = if which == 0 { weights[i] } else { bias[i] };
                    assert!((got - numeric).abs() < 1e-6, "layer {k} param {which}/{i}: {got} vs {numeric}");
                }
            }
        }
    }

    /// Points of the square with an XOR target (no linear model gets it, so learning it shows the
    /// hidden layers train) and a linear one.
    fn xor_data(x: &mut Vec<f64>, t: &mut Vec<f64>) {
        x.clear();
        t.clear();
        for i in 0..400 {
            let (a, b) = (((i * 37) % 100) as f64 / 50.0 - 1.0, ((i * 53) % 97) as f64 / 48.5 - 1.0);
            x.extend([a, b]);
            t.extend([f64::from(a * b > 0.0), f64::from(a > 0.0)]);
        }
    }

    #[test]
    fn training_learns_xor_and_is_deterministic_for_a_seed() {
        let params = TrainParams { epochs: 60, batch: 32, learning_rate: 0.01, decay: 0.98, seed: 9 };
        let run = || {
            let mut mlp = Mlp::new(&[2, 32, 32, 2], 4).unwrap();
            let reports = train(&mut mlp, &params, &mut |_, x, t| xor_data(x, t), &mut |_| {}).unwrap();
            (mlp, reports)
        };
        let (mlp, reports) = run();
        assert!(reports.last().unwrap().mean_loss < 0.5 * reports[0].mean_loss, "{reports:?}");
        let (mut x, mut t) = (Vec::new(), Vec::new());
        xor_data(&mut x, &mut t);
        let mut logits = vec![0.0; t.len()];
        mlp.forward(&x, &mut logits);
        let right = logits.iter().zip(&t).filter(|(z, t)| (**z > 0.0) == (**t > 0.5)).count();
        assert!(right as f64 > 0.95 * t.len() as f64, "{right} of {}", t.len());
        assert_eq!(run().0, mlp, "the same seed gives the same bits");
        let one_thread = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        assert_eq!(one_thread.install(run).0, mlp, "and so does one thread");
    }

    #[test]
    fn bad_settings_and_data_are_refused() {
        let mut mlp = Mlp::new(&[2, 3, 1], 0).unwrap();
        let params = TrainParams { epochs: 1, batch: 4, learning_rate: 0.01, decay: 1.0, seed: 0 };
        let zero_batch = TrainParams { batch: 0, ..params.clone() };
        assert!(matches!(train(&mut mlp, &zero_batch, &mut |_, _, _| {}, &mut |_| {}), Err(MlpError::Params(_))));
        let empty = train(&mut mlp, &params, &mut |_, x, t| (x.clear(), t.clear()).0, &mut |_| {});
        assert!(matches!(empty, Err(MlpError::Params(_))));
        let nan = train(&mut mlp, &params, &mut |_, x, t| (*x = vec![0.0, f64::NAN], *t = vec![1.0]).0, &mut |_| {});
        assert!(matches!(nan, Err(MlpError::NotFinite(_))));
    }
}
