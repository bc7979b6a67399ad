//! The paper's comparisons: controllers without a reservoir, fitted to the
//! same demonstrations and driving through the same runner.
//!
//! - [`LinearPolicy`]: a linear readout of the 35 inputs alone, turn =
//!   15° × (wᵀu + b), fitted by the same ridge least squares as RECNA's
//!   readout (λ = ridge × mean diag of the Gram matrix). No memory, no
//!   nonlinearity.
//! - [`Mlp`]: a multilayer perceptron with one or two hidden tanh layers,
//!   trained by backpropagation (the paper: "an MLP trained by
//!   backpropagation failed to drive the robot stably and safely"). A short
//!   implementation here rather than a framework crate (candle, burn): the
//!   networks are tiny (35 → 64 → 64 → 1), the fit runs in a few seconds, and
//!   a framework would add minutes of build time to every CI run for one
//!   comparison row. Training: mean squared error on turn / 15°, Adam
//!   (Kingma and Ba, 2015; lr 1e-3, β = 0.9, 0.999), minibatches of 64 in a
//!   seeded order, Glorot-uniform initial weights, at most
//!   [`MlpConfig::epochs`] epochs with early stopping on a seeded 10 %
//!   held-out split (the weights of the best held-out epoch are kept).
//!
//! The memoryless reservoir (W = 0) needs no code of its own: it is a
//! [`crate::reservoir::ReservoirParams`] with spectral radius 0.

use crate::controller::{Behavior, Controller};
use crate::dataset::Dataset;
use crate::inputs::{InputCoding, N_INPUTS};
use crate::recna::TURN_SCALE_DEG;
use crate::rng::Rng;
use crate::robot::SensorFrame;
use crate::training::input_of;

/// The inputs of a frame as `f64`, as the paper's RECNA sees them (targets
/// read 1: the comparisons keep the paper's coding).
fn inputs(frame: &SensorFrame, behavior: Behavior) -> [f64; N_INPUTS] {
    crate::recna::input_vector(frame, behavior, InputCoding::PAPER).map(f64::from)
}

/// Why a comparison could not be fitted.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BaselineError {
    /// Too few samples to fit anything.
    #[error("the data has {0} samples; a fit needs at least 10")]
    TooFewSamples(usize),
    /// The normal equations of the linear policy could not be solved.
    #[error("the linear policy's normal equations could not be solved")]
    Singular,
    /// A setting outside its range.
    #[error("{field} = {value} is out of range: {rule}")]
    BadSetting {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        rule: &'static str,
    },
}

/// A linear readout of the inputs: turn = 15° × (wᵀu + b).
#[derive(Clone, Debug, PartialEq)]
pub struct LinearPolicy {
    /// [`N_INPUTS`] weights, then the bias.
    pub weights: Vec<f64>,
}

impl LinearPolicy {
    /// Ridge least squares on every sample of `data`.
    pub fn fit(data: &Dataset, ridge: f64) -> Result<LinearPolicy, BaselineError> {
        if data.samples.len() < 10 {
            return Err(BaselineError::TooFewSamples(data.samples.len()));
        }
        if !(ridge.is_finite() && ridge >= 0.0) {
            return Err(BaselineError::BadSetting { field: "ridge", value: ridge, rule: "non-negative and finite" });
        }
        let n1 = N_INPUTS + 1;
        let mut gram = nalgebra::DMatrix::<f64>::zeros(n1, n1);
        let mut my = nalgebra::DVector::<f64>::zeros(n1);
        for s in &data.samples {
            let u = input_of(s, InputCoding::PAPER);
            let row: Vec<f64> = u.iter().map(|&v| f64::from(v)).chain([1.0]).collect();
            let y = s.turn_deg / TURN_SCALE_DEG;
            for i in 0..n1 {
                my[i] += row[i] * y;
                for j in 0..n1 {
                    gram[(i, j)] += row[i] * row[j];
                }
            }
        }
        let lambda = ridge * gram.diagonal().mean();
        for i in 0..n1 {
            gram[(i, i)] += lambda.max(1e-12);
        }
        let ch = nalgebra::linalg::Cholesky::new(gram).ok_or(BaselineError::Singular)?;
        Ok(LinearPolicy { weights: ch.solve(&my).iter().copied().collect() })
    }

    /// The turn for one input vector, degrees.
    pub fn turn(&self, u: &[f64; N_INPUTS]) -> f64 {
        let s: f64 = u.iter().zip(&self.weights).map(|(a, b)| a * b).sum::<f64>() + self.weights[N_INPUTS];
        TURN_SCALE_DEG * s
    }
}

impl Controller for LinearPolicy {
    fn act(&mut self, frame: &SensorFrame, behavior: Behavior) -> f64 {
        self.turn(&inputs(frame, behavior))
    }
}

/// How an [`Mlp`] is built and trained.
#[derive(Clone, Debug, PartialEq)]
pub struct MlpConfig {
    /// Units of each hidden layer (one or two layers).
    pub hidden: Vec<usize>,
    /// Most passes over the training split.
    pub epochs: usize,
    /// Adam's learning rate.
    pub learning_rate: f64,
    /// Samples per gradient step.
    pub batch: usize,
    /// Seed of the initial weights, the held-out split and the batch order.
    pub seed: u64,
}

impl MlpConfig {
    /// `layers` hidden layers of 64 units, 30 epochs, lr 1e-3, batches of 64.
    pub fn new(layers: usize, seed: u64) -> MlpConfig {
        MlpConfig { hidden: vec![64; layers], epochs: 30, learning_rate: 1e-3, batch: 64, seed }
    }
}

/// One fully connected layer: `outs` × `ins` weights (row-major), then the
/// biases.
#[derive(Clone, Debug, PartialEq)]
struct Layer {
    ins: usize,
    outs: usize,
    w: Vec<f64>,
    b: Vec<f64>,
}

/// A multilayer perceptron: tanh hidden layers, a linear output unit; the
/// turn is 15° × its output.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    layers: Vec<Layer>,
    /// The held-out mean squared error (in (turn / 15°)²) of the kept epoch.
    pub held_out_mse: f64,
    /// The epoch whose weights were kept (1-based).
    pub best_epoch: usize,
}

/// Adam's running moments for every parameter, in the layers' order.
struct Adam {
    m: Vec<f64>,
    v: Vec<f64>,
    t: i32,
}

impl Mlp {
    fn new(cfg: &MlpConfig, rng: &mut Rng) -> Mlp {
        let mut sizes = vec![N_INPUTS];
        sizes.extend(&cfg.hidden);
        sizes.push(1);
        let layers = sizes
            .windows(2)
            .map(|p| {
                let (ins, outs) = (p[0], p[1]);
                let limit = (6.0 / (ins + outs) as f64).sqrt();
                Layer {
                    ins,
                    outs,
                    w: (0..ins * outs).map(|_| (2.0 * rng.uniform() - 1.0) * limit).collect(),
                    b: vec![0.0; outs],
                }
            })
            .collect();
        Mlp { layers, held_out_mse: f64::NAN, best_epoch: 0 }
    }

    /// Activations of every layer for input `u` (the last is the output).
    fn forward(&self, u: &[f64]) -> Vec<Vec<f64>> {
        let mut acts = vec![u.to_vec()];
        let last = self.layers.len() - 1;
        for (k, layer) in self.layers.iter().enumerate() {
            let x = &acts[k];
            let y: Vec<f64> = (0..layer.outs)
                .map(|o| {
                    let row = &layer.w[o * layer.ins..(o + 1) * layer.ins];
                    let s = row.iter().zip(x).map(|(w, x)| w * x).sum::<f64>() + layer.b[o];
                    if k == last {
                        s
                    } else {
                        libm::tanh(s)
                    }
                })
                .collect();
            acts.push(y);
        }
        acts
    }

    /// The network's output for one input vector (turn / 15°).
    pub fn output(&self, u: &[f64; N_INPUTS]) -> f64 {
        self.forward(u).last().expect("an output layer")[0]
    }

    /// Adds the gradient of ½(output − y)² at `u` to `grad` (the layers'
    /// weights and biases in order).
    fn backward(&self, u: &[f64], y: f64, grad: &mut [f64]) -> f64 {
        let acts = self.forward(u);
        let out = acts.last().expect("an output layer")[0];
        let mut delta = vec![out - y];
        let mut offsets = Vec::with_capacity(self.layers.len());
        let mut at = 0;
        for l in &self.layers {
            offsets.push(at);
            at += l.w.len() + l.b.len();
        }
        for k in (0..self.layers.len()).rev() {
            let layer = &self.layers[k];
            let x = &acts[k];
            let off = offsets[k];
            for o in 0..layer.outs {
                let d = delta[o];
                for i in 0..layer.ins {
                    grad[off + o * layer.ins + i] += d * x[i];
                }
                grad[off + layer.w.len() + o] += d;
            }
            if k > 0 {
                delta = (0..layer.ins)
                    .map(|i| {
                        let s: f64 = (0..layer.outs).map(|o| layer.w[o * layer.ins + i] * delta[o]).sum();
                        s * (1.0 - x[i] * x[i])
                    })
                    .collect();
            }
        }
        0.5 * (out - y) * (out - y)
    }

    fn parameters(&self) -> usize {
        self.layers.iter().map(|l| l.w.len() + l.b.len()).sum()
    }

    fn adam_step(&mut self, grad: &[f64], adam: &mut Adam, lr: f64) {
        const B1: f64 = 0.9;
        const B2: f64 = 0.999;
        adam.t += 1;
        let (c1, c2) = (1.0 - B1.powi(adam.t), 1.0 - B2.powi(adam.t));
        let mut k = 0;
        for layer in &mut self.layers {
            for p in layer.w.iter_mut().chain(layer.b.iter_mut()) {
                let g = grad[k];
                adam.m[k] = B1 * adam.m[k] + (1.0 - B1) * g;
                adam.v[k] = B2 * adam.v[k] + (1.0 - B2) * g * g;
                *p -= lr * (adam.m[k] / c1) / ((adam.v[k] / c2).sqrt() + 1e-8);
                k += 1;
            }
        }
    }

    fn mse(&self, rows: &[([f64; N_INPUTS], f64)]) -> f64 {
        rows.iter().map(|(u, y)| (self.output(u) - y).powi(2)).sum::<f64>() / rows.len() as f64
    }

    /// Trains on `data` (see the module docs); deterministic for a seed.
    pub fn fit(data: &Dataset, cfg: &MlpConfig) -> Result<Mlp, BaselineError> {
        let n = data.samples.len();
        if n < 10 {
            return Err(BaselineError::TooFewSamples(n));
        }
        if cfg.hidden.is_empty() || cfg.hidden.iter().any(|&h| h == 0 || h > 4096) {
            let value = cfg.hidden.iter().copied().max().unwrap_or(0) as f64;
            return Err(BaselineError::BadSetting {
                field: "hidden",
                value,
                rule: "1 or more layers of 1..=4096 units",
            });
        }
        if cfg.epochs == 0 || cfg.batch == 0 {
            let value = cfg.epochs.min(cfg.batch) as f64;
            return Err(BaselineError::BadSetting { field: "epochs/batch", value, rule: "at least 1" });
        }
        if !(cfg.learning_rate.is_finite() && cfg.learning_rate > 0.0) {
            let value = cfg.learning_rate;
            return Err(BaselineError::BadSetting { field: "learning_rate", value, rule: "positive and finite" });
        }
        let mut rng = Rng::stream(cfg.seed, crate::rng::streams::BASELINES);
        let rows: Vec<([f64; N_INPUTS], f64)> = data
            .samples
            .iter()
            .map(|s| (input_of(s, InputCoding::PAPER).map(f64::from), s.turn_deg / TURN_SCALE_DEG))
            .collect();
        let mut order: Vec<usize> = (0..n).collect();
        shuffle(&mut order, &mut rng);
        let held = (n / 10).max(1);
        let held_out: Vec<_> = order[..held].iter().map(|&i| rows[i]).collect();
        let mut train: Vec<usize> = order[held..].to_vec();
        let mut net = Mlp::new(cfg, &mut rng);
        let mut adam = Adam { m: vec![0.0; net.parameters()], v: vec![0.0; net.parameters()], t: 0 };
        let mut grad = vec![0.0; net.parameters()];
        let mut best = (net.mse(&held_out), 0, net.layers.clone());
        for epoch in 1..=cfg.epochs {
            shuffle(&mut train, &mut rng);
            for batch in train.chunks(cfg.batch) {
                grad.iter_mut().for_each(|g| *g = 0.0);
                for &i in batch {
                    net.backward(&rows[i].0, rows[i].1, &mut grad);
                }
                let scale = 1.0 / batch.len() as f64;
                grad.iter_mut().for_each(|g| *g *= scale);
                net.adam_step(&grad, &mut adam, cfg.learning_rate);
            }
            let mse = net.mse(&held_out);
            if mse < best.0 {
                best = (mse, epoch, net.layers.clone());
            }
        }
        net.layers = best.2;
        net.held_out_mse = best.0;
        net.best_epoch = best.1;
        Ok(net)
    }
}

/// Fisher-Yates with the project's generator.
fn shuffle(v: &mut [usize], rng: &mut Rng) {
    for i in (1..v.len()).rev() {
        let j = ((rng.uniform() * (i + 1) as f64) as usize).min(i);
        v.swap(i, j);
    }
}

impl Controller for Mlp {
    fn act(&mut self, frame: &SensorFrame, behavior: Behavior) -> f64 {
        TURN_SCALE_DEG * self.output(&inputs(frame, behavior))
    }
}

#[cfg(test)]
mod tests;
