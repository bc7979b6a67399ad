//! The state map: the reservoir's full state over the last steps projected
//! onto its first two principal components, recomputed every
//! [`RECOMPUTE_EVERY`] steps, so that the two behaviours show as two regions
//! of state space and a switch as a jump between them. GPU-free; the scene
//! draws it.

use recna::controller::Behavior;
use std::collections::VecDeque;

/// States kept (the last steps).
pub const WINDOW: usize = 600;
/// Steps between two recomputations of the components.
pub const RECOMPUTE_EVERY: usize = 200;
/// Power-iteration sweeps per component.
const SWEEPS: usize = 20;

/// The window of states and its two principal directions.
#[derive(Clone, Debug, Default)]
pub struct StateMap {
    states: VecDeque<(Vec<f32>, Behavior)>,
    mean: Vec<f64>,
    axes: [Vec<f64>; 2],
    since: usize,
}

impl StateMap {
    /// Keeps the state after a step (and every [`RECOMPUTE_EVERY`] steps
    /// recomputes the components).
    pub fn push(&mut self, state: &[f32], behavior: Behavior) {
        if self.states.len() == WINDOW {
            self.states.pop_front();
        }
        self.states.push_back((state.to_vec(), behavior));
        self.since += 1;
        if (self.axes[0].is_empty() && self.states.len() >= 20) || self.since >= RECOMPUTE_EVERY {
            self.recompute();
        }
    }

    /// Forgets everything (a reset).
    pub fn clear(&mut self) {
        *self = StateMap::default();
    }

    /// Steps in the window.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Whether the window is empty.
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// Mean and the first two principal directions of the window, by power
    /// iteration on the covariance (X − μ)ᵀ(X − μ) from a fixed start, the
    /// second deflated against the first; each keeps its previous sign.
    fn recompute(&mut self) {
        self.since = 0;
        let n = self.states[0].0.len();
        let t = self.states.len() as f64;
        let mut mean = vec![0.0; n];
        for (x, _) in &self.states {
            for (m, v) in mean.iter_mut().zip(x) {
                *m += f64::from(*v) / t;
            }
        }
        let mut axes: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        for c in 0..2 {
            let mut v: Vec<f64> = (0..n).map(|i| 1.0 + ((i * 7 + c * 3) % 11) as f64 / 11.0).collect();
            for _ in 0..SWEEPS {
                // w = Σ_t (x_t − μ) ((x_t − μ) · v)
                let mut w = vec![0.0; n];
                for (x, _) in &self.states {
                    let d: f64 = x.iter().zip(&mean).zip(&v).map(|((x, m), v)| (f64::from(*x) - m) * v).sum();
                    for ((wi, xi), m) in w.iter_mut().zip(x).zip(&mean) {
                        *wi += (f64::from(*xi) - m) * d;
                    }
                }
                if c == 1 {
                    let p: f64 = w.iter().zip(&axes[0]).map(|(a, b)| a * b).sum();
                    w.iter_mut().zip(&axes[0]).for_each(|(a, b)| *a -= p * b);
                }
                let norm = w.iter().map(|a| a * a).sum::<f64>().sqrt();
                if !norm.is_finite() || norm <= 1e-12 {
                    break;
                }
                v = w.into_iter().map(|a| a / norm).collect();
            }
            if let Some(prev) = self.axes[c].get(..n) {
                if prev.iter().zip(&v).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
                    v.iter_mut().for_each(|a| *a = -*a);
                }
            }
            axes[c] = v;
        }
        self.mean = mean;
        self.axes = axes;
    }

    /// Every kept state's (PC1, PC2) coordinates and behaviour, oldest
    /// first (empty until the first components exist).
    pub fn points(&self) -> Vec<([f64; 2], Behavior)> {
        if self.axes[0].is_empty() {
            return Vec::new();
        }
        self.states
            .iter()
            .map(|(x, b)| {
                let p = |axis: &[f64]| -> f64 {
                    x.iter().zip(&self.mean).zip(axis).map(|((x, m), a)| (f64::from(*x) - m) * a).sum()
                };
                ([p(&self.axes[0]), p(&self.axes[1])], *b)
            })
            .collect()
    }
}
