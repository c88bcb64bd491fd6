//! A small feed-forward classifier: dense layers with ReLU between them and one logistic output
//! per target (independent yes/no answers), trained by Adam on the binary cross-entropy.
//!
//! Every product is a faer matmul run sequentially on fixed batches in a seeded order, so training
//! gives the same bits for a seed whatever the thread count. It knows nothing of poses.
//!
//! ```
//! use pointlight_mlp::{train, Mlp, TrainParams};
//!
//! // One input, one target: is x positive?
//! let mut net = Mlp::new(&[1, 8, 1], 3).unwrap();
//! let params = TrainParams { epochs: 30, batch: 16, learning_rate: 0.05, decay: 0.95, seed: 1 };
//! let mut fill = |_epoch: usize, x: &mut Vec<f64>, t: &mut Vec<f64>| {
//!     x.clear();
//!     t.clear();
//!     for i in 0..64 {
//!         let v = i as f64 / 32.0 - 1.0;
//!         x.push(v);
//!         t.push(f64::from(v > 0.0));
//!     }
//! };
//! train(&mut net, &params, &mut fill, &mut |_| {}).unwrap();
//! let mut logits = [0.0; 2];
//! net.forward(&[-0.8, 0.8], &mut logits);
//! assert!(logits[0] < 0.0 && logits[1] > 0.0);
//! ```
#![warn(missing_docs)]

mod train;

pub use train::{train, EpochReport, FillEpoch, TrainParams, MAX_BATCH, MAX_EPOCHS};

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

/// Widths far above any model of ours: bounds what a model file can ask to allocate.
pub const MAX_WIDTH: usize = 4096;
/// Layers at most, likewise.
pub const MAX_LAYERS: usize = 8;

/// One dense layer: `outputs × inputs` weights (column-major: input `i`'s column is contiguous)
/// and a bias per output.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    inputs: usize,
    outputs: usize,
    weights: Vec<f64>,
    bias: Vec<f64>,
}

impl Layer {
    /// Inputs of the layer.
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// Outputs of the layer.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// Weights, column-major `outputs × inputs`.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Biases, one per output.
    pub fn bias(&self) -> &[f64] {
        &self.bias
    }

    fn weight_matrix(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.weights, self.outputs, self.inputs)
    }
}

/// A network: its layers in order; ReLU after every layer but the last, whose outputs are logits.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    layers: Vec<Layer>,
}

/// Why a network could not be built or trained.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MlpError {
    /// Layer sizes that do not chain, are zero or exceed the caps, or arrays of the wrong length.
    #[error("inconsistent shapes: {0}")]
    Shape(String),
    /// A weight, a bias or a training value that is not finite.
    #[error("{0} is not finite")]
    NotFinite(String),
    /// Settings out of range, or no training data.
    #[error("invalid training: {0}")]
    Params(String),
}

impl Mlp {
    /// A network of the given widths (input first, outputs last), He-initialised from `seed`,
    /// biases zero.
    pub fn new(sizes: &[usize], seed: u64) -> Result<Mlp, MlpError> {
        check_sizes(sizes)?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let layers = sizes
            .windows(2)
            .map(|w| {
                let normal = Normal::new(0.0, (2.0 / w[0] as f64).sqrt()).expect("a positive width");
                Layer {
                    inputs: w[0],
                    outputs: w[1],
                    weights: (0..w[0] * w[1]).map(|_| normal.sample(&mut rng)).collect(),
                    bias: vec![0.0; w[1]],
                }
            })
            .collect();
        Ok(Mlp { layers })
    }

    /// A network from stored arrays: `(inputs, outputs, weights, bias)` per layer, checked.
    pub fn from_parts(parts: Vec<(usize, usize, Vec<f64>, Vec<f64>)>) -> Result<Mlp, MlpError> {
        let mut sizes: Vec<usize> = parts.first().map(|p| vec![p.0]).unwrap_or_default();
        for (k, (inputs, outputs, weights, bias)) in parts.iter().enumerate() {
            if sizes.last() != Some(inputs) {
                return Err(MlpError::Shape(format!("layer {k} takes {inputs} inputs after {:?}", sizes.last())));
            }
            sizes.push(*outputs);
            check_sizes(&sizes)?;
            if weights.len() != inputs * outputs || bias.len() != *outputs {
                return Err(MlpError::Shape(format!(
                    "layer {k}: {} weights and {} biases for {inputs} × {outputs}",
                    weights.len(),
                    bias.len()
                )));
            }
            if weights.iter().chain(bias).any(|v| !v.is_finite()) {
                return Err(MlpError::NotFinite(format!("a parameter of layer {k}")));
            }
        }
        check_sizes(&sizes)?;
        let layers = parts
            .into_iter()
            .map(|(inputs, outputs, weights, bias)| Layer { inputs, outputs, weights, bias })
            .collect();
        Ok(Mlp { layers })
    }

    /// The layers, input side first.
    pub fn layers(&self) -> &[Layer] {
        &self.layers
    }

    /// Values per input row.
    pub fn input_dim(&self) -> usize {
        self.layers[0].inputs
    }

    /// Logits per row.
    pub fn output_dim(&self) -> usize {
        self.layers[self.layers.len() - 1].outputs
    }

    /// Logits of every row of `inputs` (row-major, [`Mlp::input_dim`] values a row) into `out`
    /// (row-major, [`Mlp::output_dim`] a row). Panics if the lengths disagree.
    pub fn forward(&self, inputs: &[f64], out: &mut [f64]) {
        let rows = inputs.len() / self.input_dim();
        assert_eq!(inputs.len(), rows * self.input_dim(), "inputs must be whole rows");
        assert_eq!(out.len(), rows * self.output_dim(), "one output row per input row");
        let mut work = Activations::new(self, rows);
        work.values[0].copy_from_slice(inputs);
        self.forward_into(&mut work, rows);
        out.copy_from_slice(&work.values[self.layers.len()][..out.len()]);
    }

    /// Runs the layers on the first `rows` columns of `work.values[0]`, leaving each layer's
    /// output (after ReLU, except the logits) in `work.values[k + 1]`.
    fn forward_into(&self, work: &mut Activations, rows: usize) {
        let last = self.layers.len() - 1;
        for (k, layer) in self.layers.iter().enumerate() {
            let (before, after) = work.values.split_at_mut(k + 1);
            let (input, output) = (&before[k][..layer.inputs * rows], &mut after[0][..layer.outputs * rows]);
            matmul(
                MatMut::from_column_major_slice_mut(output, layer.outputs, rows),
                Accum::Replace,
                layer.weight_matrix(),
                MatRef::from_column_major_slice(input, layer.inputs, rows),
                1.0,
                Par::Seq,
            );
            for column in output.chunks_exact_mut(layer.outputs) {
                for (v, b) in column.iter_mut().zip(&layer.bias) {
                    *v += b;
                    if k < last {
                        *v = v.max(0.0);
                    }
                }
            }
        }
    }
}

/// Each layer's input and output for a batch: `values[0]` the inputs, `values[k + 1]` layer k's
/// output, column-major (one row of the batch per column), allocated once for `rows` rows.
struct Activations {
    values: Vec<Vec<f64>>,
}

impl Activations {
    fn new(mlp: &Mlp, rows: usize) -> Activations {
        let mut values = vec![vec![0.0; mlp.input_dim() * rows]];
        values.extend(mlp.layers.iter().map(|l| vec![0.0; l.outputs * rows]));
        Activations { values }
    }
}

fn check_sizes(sizes: &[usize]) -> Result<(), MlpError> {
    if sizes.len() < 2 || sizes.len() > MAX_LAYERS + 1 {
        return Err(MlpError::Shape(format!("{} widths; 2 to {} expected", sizes.len(), MAX_LAYERS + 1)));
    }
    if let Some(w) = sizes.iter().find(|&&w| w == 0 || w > MAX_WIDTH) {
        return Err(MlpError::Shape(format!("width {w} outside 1..={MAX_WIDTH}")));
    }
    Ok(())
}

/// log σ(z), computed without overflow.
pub fn log_sigmoid(z: f64) -> f64 {
    -softplus(-z)
}

/// log(1 + eᶻ), computed without overflow.
fn softplus(z: f64) -> f64 {
    z.max(0.0) + (-z.abs()).exp().ln_1p()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plain reference: each output as a sum over inputs, layer by layer.
    fn forward_by_loops(mlp: &Mlp, x: &[f64]) -> Vec<f64> {
        let mut a = x.to_vec();
        for (k, layer) in mlp.layers.iter().enumerate() {
            let mut next = vec![0.0; layer.outputs];
            for (o, v) in next.iter_mut().enumerate() {
                *v =
                    layer.bias[o] + (0..layer.inputs).map(|i| layer.weights[i * layer.outputs + o] * a[i]).sum::<f64>();
                if k + 1 < mlp.layers.len() {
                    *v = v.max(0.0);
                }
            }
            a = next;
        }
        a
    }

    #[test]
    fn batch_forward_equals_the_loops_row_by_row() {
        let mlp = Mlp::new(&[5, 7, 6, 3], 11).unwrap();
        let x: Vec<f64> = (0..5 * 9).map(|i| ((i * 37 % 17) as f64 - 8.0) / 5.0).collect();
        let mut out = vec![0.0; 3 * 9];
        mlp.forward(&x, &mut out);
        for (row, got) in x.chunks(5).zip(out.chunks(3)) {
            for (a, b) in got.iter().zip(forward_by_loops(&mlp, row)) {
                assert!((a - b).abs() < 1e-12, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn from_parts_refuses_what_does_not_chain_or_is_not_finite() {
        let net = Mlp::new(&[2, 3, 1], 1).unwrap();
        let parts = |mlp: &Mlp| -> Vec<(usize, usize, Vec<f64>, Vec<f64>)> {
            mlp.layers.iter().map(|l| (l.inputs, l.outputs, l.weights.clone(), l.bias.clone())).collect()
        };
        assert_eq!(Mlp::from_parts(parts(&net)).unwrap(), net);
        let mut bad = parts(&net);
        bad[1].0 = 4;
        assert!(matches!(Mlp::from_parts(bad), Err(MlpError::Shape(_))));
        let mut bad = parts(&net);
        bad[0].2.pop();
        assert!(matches!(Mlp::from_parts(bad), Err(MlpError::Shape(_))));
        let mut bad = parts(&net);
        bad[0].3[1] = f64::NAN;
        assert!(matches!(Mlp::from_parts(bad), Err(MlpError::NotFinite(_))));
        assert!(matches!(Mlp::from_parts(vec![]), Err(MlpError::Shape(_))));
        assert!(matches!(Mlp::new(&[2, MAX_WIDTH + 1, 1], 0), Err(MlpError::Shape(_))));
    }

    #[test]
    fn log_sigmoid_matches_the_formula_and_stays_finite() {
        for z in [-30.0f64, -2.0, 0.0, 0.5, 3.0, 30.0] {
            let direct = (1.0 / (1.0 + (-z).exp())).ln();
            assert!((log_sigmoid(z) - direct).abs() < 1e-12, "{z}");
        }
        assert!(log_sigmoid(-1000.0).is_finite() && log_sigmoid(1000.0) == 0.0);
    }
}
