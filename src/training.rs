//! Training the readout (the paper's eq. 5-7): drive the reservoir with the
//! recorded inputs, and solve M W = Y in the least-squares sense, M holding
//! the states with a column of ones for the bias.
//!
//! M is never stored: blocks of states are multiplied in `f32` (blocks of
//! 256 rows, so each product sums only 256 terms) and their Gram matrices
//! MᵀM and MᵀY are accumulated in `f64`. The normal equations are solved by
//! Cholesky with a ridge λ = ridge × mean(diag(MᵀM)) added to the diagonal,
//! raised tenfold (and reported) should the factorisation fail. A ridge
//! factor of 1e-8 is the paper's plain least squares (eq. 6) with a guard
//! against an ill-conditioned MᵀM; RECNA's default, 0.05, regularises the
//! readout (README, "Results": it is what makes 400 and 600 units reliable). The state runs through the
//! whole dataset without a reset, as the paper concatenates its two stages.

use crate::dataset::{Dataset, Sample};
use crate::reservoir::{Reservoir, N_INPUTS};
use crate::robot::N_SENSORS;
use serde::{Deserialize, Serialize};

/// Rows of states multiplied at a time.
const BLOCK_ROWS: usize = 256;

/// The output's scale: the readout is trained on turn / 15°, and its output
/// clamped to [-1, 1] and multiplied back.
pub const TURN_SCALE_DEG: f64 = 15.0;

/// Training settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainParams {
    /// Relative ridge (Tikhonov) factor, see the module docs.
    pub ridge: f64,
    /// Samples at the start of the run left out of the fit (transient).
    pub washout: usize,
    /// Harvest on one thread even where two cores exist (for callers that
    /// already run one training per core).
    #[serde(default, skip)]
    pub single_thread: bool,
}

impl Default for TrainParams {
    fn default() -> Self {
        Self { ridge: 0.05, washout: 0, single_thread: false }
    }
}

/// What can go wrong in training.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error("training parameter `ridge` = {0} must be non-negative and finite")]
    BadRidge(f64),
    #[error("washout of {washout} leaves no samples out of {samples}")]
    WashoutTooLong { washout: usize, samples: usize },
    #[error("the normal equations could not be solved even with ridge {0}")]
    Singular(f64),
}

/// The fitted readout: n_r weights and the bias, in that order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Readout {
    pub weights: Vec<f64>,
}

/// Figures of a fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    pub samples: usize,
    /// Training NMSE (eq. 7) on the fitted samples.
    pub nmse: f64,
    /// The absolute ridge λ that was used.
    pub ridge_used: f64,
}

/// The reservoir input of a recorded sample.
pub fn input_of(sample: &Sample) -> [f32; N_INPUTS] {
    let mut u = [0.0f32; N_INPUTS];
    for i in 0..N_SENSORS {
        u[i] = sample.distance[i] as f32;
        u[N_SENSORS + i] = sample.colour[i] as f32;
    }
    u[N_INPUTS - 1] = f32::from(sample.behavior);
    u
}

/// Accumulated normal equations.
struct Normal {
    n1: usize,
    gram: Vec<f64>,
    my: Vec<f64>,
    yy: f64,
    y_sum: f64,
    rows: usize,
}

impl Normal {
    fn new(n1: usize) -> Self {
        Self { n1, gram: vec![0.0; n1 * n1], my: vec![0.0; n1], yy: 0.0, y_sum: 0.0, rows: 0 }
    }

    /// Adds `rows` rows of `block` (row-major, `n1` columns) with targets `y`.
    fn add_block(&mut self, block: &[f32], y: &[f64], tmp: &mut Vec<f32>) {
        let n1 = self.n1;
        let rows = y.len();
        tmp.clear();
        tmp.resize(n1 * n1, 0.0);
        // SAFETY: `block` holds `rows * n1` values and `tmp` `n1 * n1`; the
        // strides describe exactly those row-major layouts.
        unsafe {
            matrixmultiply::sgemm(
                n1,
                rows,
                n1,
                1.0,
                block.as_ptr(),
                1,
                n1 as isize,
                block.as_ptr(),
                n1 as isize,
                1,
                0.0,
                tmp.as_mut_ptr(),
                n1 as isize,
                1,
            );
        }
        for (g, t) in self.gram.iter_mut().zip(tmp.iter()) {
            *g += f64::from(*t);
        }
        for (r, &yr) in y.iter().enumerate() {
            let row = &block[r * n1..(r + 1) * n1];
            for (m, &v) in self.my.iter_mut().zip(row) {
                *m += f64::from(v) * yr;
            }
            self.yy += yr * yr;
            self.y_sum += yr;
        }
        self.rows += rows;
    }

    fn solve(&self, ridge: f64) -> Result<(Readout, FitReport), TrainError> {
        let n1 = self.n1;
        let mean_diag = (0..n1).map(|i| self.gram[i * n1 + i]).sum::<f64>() / n1 as f64;
        let mut lambda = ridge * mean_diag;
        for _ in 0..12 {
            let mut a = nalgebra::DMatrix::from_row_slice(n1, n1, &self.gram);
            for i in 0..n1 {
                a[(i, i)] += lambda;
            }
            if let Some(ch) = nalgebra::linalg::Cholesky::new(a) {
                let w = ch.solve(&nalgebra::DVector::from_column_slice(&self.my));
                let weights: Vec<f64> = w.iter().copied().collect();
                return Ok((Readout { weights: weights.clone() }, self.report(&weights, lambda)));
            }
            lambda = if lambda == 0.0 { 1e-12 * mean_diag.max(1e-300) } else { lambda * 10.0 };
        }
        Err(TrainError::Singular(lambda))
    }

    /// NMSE from the normal equations: SSE = yᵀy - 2 wᵀ(Mᵀy) + wᵀ(MᵀM)w.
    fn report(&self, w: &[f64], lambda: f64) -> FitReport {
        let n1 = self.n1;
        let mut wgw = 0.0;
        for i in 0..n1 {
            let row = &self.gram[i * n1..(i + 1) * n1];
            wgw += w[i] * row.iter().zip(w).map(|(g, wj)| g * wj).sum::<f64>();
        }
        let wmy: f64 = w.iter().zip(&self.my).map(|(a, b)| a * b).sum();
        let n = self.rows as f64;
        let sse = (self.yy - 2.0 * wmy + wgw).max(0.0);
        let mean = self.y_sum / n;
        let var = self.yy / n - mean * mean;
        FitReport { samples: self.rows, nmse: (sse / n) / var, ridge_used: lambda }
    }
}

/// Drives `reservoir` with the dataset and fits the readout.
pub fn train(reservoir: &Reservoir, data: &Dataset, params: &TrainParams) -> Result<(Readout, FitReport), TrainError> {
    if !(params.ridge.is_finite() && params.ridge >= 0.0) {
        return Err(TrainError::BadRidge(params.ridge));
    }
    let samples = data.samples.len();
    if params.washout >= samples {
        return Err(TrainError::WashoutTooLong { washout: params.washout, samples });
    }
    let n = reservoir.size();
    let n1 = n + 1;
    let mut normal = Normal::new(n1);
    let mut block = Vec::with_capacity(BLOCK_ROWS * n1);
    let mut ys = Vec::with_capacity(BLOCK_ROWS);
    let mut tmp = Vec::new();
    let inputs: Vec<[f32; N_INPUTS]> = data.samples.iter().map(input_of).collect();
    let visit = |t: usize, x: &[f32]| {
        if t < params.washout {
            return;
        }
        block.extend_from_slice(&x[..n]);
        block.push(1.0);
        ys.push(data.samples[t].turn_deg / TURN_SCALE_DEG);
        if ys.len() == BLOCK_ROWS {
            normal.add_block(&block, &ys, &mut tmp);
            block.clear();
            ys.clear();
        }
    };
    if params.single_thread {
        crate::harvest::harvest_serial(reservoir, &inputs, visit);
    } else {
        crate::harvest::harvest(reservoir, &inputs, visit);
    }
    if !ys.is_empty() {
        normal.add_block(&block, &ys, &mut tmp);
    }
    normal.solve(params.ridge)
}

/// An all-`f64` reference fit (f64 states with `libm` tanh, exact f64 Gram,
/// same ridge rule), to check the fast path's accuracy.
pub fn train_reference_f64(
    reservoir: &Reservoir,
    data: &Dataset,
    params: &TrainParams,
) -> Result<(Readout, FitReport), TrainError> {
    let n = reservoir.size();
    let n1 = n + 1;
    let w: Vec<f64> = reservoir.w_rows().concat().into_iter().map(f64::from).collect();
    let w_in: Vec<f64> = reservoir.w_in_rows().concat().into_iter().map(f64::from).collect();
    let bias: Vec<f64> = reservoir.bias().iter().map(|&b| f64::from(b)).collect();
    let mut normal = Normal::new(n1);
    let mut x = vec![0.0f64; n];
    let mut m = vec![0.0f64; n1];
    for (t, s) in data.samples.iter().enumerate() {
        let u = input_of(s);
        let next: Vec<f64> = (0..n)
            .map(|i| {
                let mut a = bias[i];
                for j in 0..n {
                    a += w[i * n + j] * x[j];
                }
                for k in 0..N_INPUTS {
                    a += w_in[i * N_INPUTS + k] * f64::from(u[k]);
                }
                libm::tanh(a)
            })
            .collect();
        x = next;
        if t < params.washout {
            continue;
        }
        m[..n].copy_from_slice(&x);
        m[n] = 1.0;
        let y = s.turn_deg / TURN_SCALE_DEG;
        for i in 0..n1 {
            for j in 0..n1 {
                normal.gram[i * n1 + j] += m[i] * m[j];
            }
            normal.my[i] += m[i] * y;
        }
        normal.yy += y * y;
        normal.y_sum += y;
        normal.rows += 1;
    }
    normal.solve(params.ridge)
}

#[cfg(test)]
mod tests;
