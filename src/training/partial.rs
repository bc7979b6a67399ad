//! Shares of a fit (see [`partial_fit`]): the normal equations of some of
//! the data's runs of the state, harvested apart (the web page's two Web
//! Workers) and finished together with the bits of [`super::train`].

use super::{
    checked_runs, run_normals, solve_total, FitReport, Normal, Readout, TrainError, TrainParams, TrainProgress,
};
use crate::dataset::{Dataset, Sample};
use crate::reservoir::Reservoir;

/// The largest n1 (units + 1) a [`PartialFit`] read from numbers may have:
/// MᵀM's n1² entries must be countable in 32 bits.
const MAX_SHARE_N1: usize = 1 << 15;

/// A share of a fit: the normal equations of some of the data's runs of
/// the state (see the module docs), so that the runs can be harvested in
/// separate workers (the web page's two Web Workers) and the fit finished
/// in one with [`finish_fit`], with the bits of [`super::train`].
#[derive(Clone, Debug, PartialEq)]
pub struct PartialFit {
    /// Reservoir units + 1.
    n1: usize,
    /// Runs in the data.
    runs: usize,
    /// The runs of this share, each with its normal equations.
    normals: Vec<(usize, Normal)>,
}

/// What can be wrong with the shares given to [`finish_fit`] or read by
/// [`PartialFit::from_f64s`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PartialFitError {
    /// The numbers are not a partial fit (too short, or their counts do not
    /// add up).
    #[error("a partial fit's numbers are malformed: {0}")]
    Malformed(String),
    /// Shares of different fits (reservoir sizes or data).
    #[error("the partial fits are of different fits ({0})")]
    Mismatched(String),
    /// A run of the data is in no share, or in two.
    #[error("run {run} of {runs} is in {count} of the partial fits, not exactly one")]
    Coverage {
        /// The run.
        run: usize,
        /// Runs in the data.
        runs: usize,
        /// Shares it is in.
        count: usize,
    },
    /// The fit itself failed.
    #[error(transparent)]
    Train(#[from] TrainError),
}

/// Share `part` of `parts` of fitting `data`: the runs of the state whose
/// index is `part` modulo `parts`. [`finish_fit`] of all `parts` shares is
/// [`super::train`]'s fit, bit for bit. `progress` counts this share's samples.
pub fn partial_fit(
    reservoir: &Reservoir,
    data: &Dataset,
    params: &TrainParams,
    part: usize,
    parts: usize,
    progress: &(dyn Fn(TrainProgress) + Sync),
) -> Result<PartialFit, TrainError> {
    assert!(part < parts, "share {part} of {parts}");
    let runs = checked_runs(data, params)?;
    let mine: Vec<usize> = (part..runs.len()).step_by(parts).collect();
    let chosen: Vec<&[Sample]> = mine.iter().map(|&k| runs[k]).collect();
    let normals = run_normals(reservoir, &chosen, params, progress);
    Ok(PartialFit { n1: reservoir.size() + 1, runs: runs.len(), normals: mine.into_iter().zip(normals).collect() })
}

/// Solves the fit from all its shares (any order): their runs' normal
/// equations are added in the runs' order, as [`super::train`] adds them.
pub fn finish_fit(parts: Vec<PartialFit>, params: &TrainParams) -> Result<(Readout, FitReport), PartialFitError> {
    let first = parts.first().ok_or_else(|| PartialFitError::Malformed("no partial fits".into()))?;
    let (n1, runs) = (first.n1, first.runs);
    if let Some(p) = parts.iter().find(|p| (p.n1, p.runs) != (n1, runs)) {
        return Err(PartialFitError::Mismatched(format!(
            "{} and {} units, {} and {} runs",
            n1 - 1,
            p.n1 - 1,
            runs,
            p.runs
        )));
    }
    let mut slots: Vec<Vec<Normal>> = (0..runs).map(|_| Vec::new()).collect();
    for (run, normal) in parts.into_iter().flat_map(|p| p.normals) {
        let Some(slot) = slots.get_mut(run) else {
            return Err(PartialFitError::Malformed(format!("run {run} of {runs}")));
        };
        slot.push(normal);
    }
    let mut total = Normal::new(n1);
    for (run, mut slot) in slots.into_iter().enumerate() {
        match (slot.pop(), slot.len()) {
            (Some(normal), 0) => total.add(&normal),
            (None, _) => return Err(PartialFitError::Coverage { run, runs, count: 0 }),
            (Some(_), more) => return Err(PartialFitError::Coverage { run, runs, count: more + 1 }),
        }
    }
    Ok(solve_total(total, params)?)
}

impl PartialFit {
    /// The share as numbers, for a message between workers: n1, runs, the
    /// count of its runs, then per run its index, rows, yᵀy, Σy, Mᵀy (n1),
    /// the lower triangle of MᵀM (n1 (n1 + 1) / 2, row by row), and the
    /// contact input's Σ c y, Σ c² and Σ c m (n1).
    pub fn to_f64s(&self) -> Vec<f64> {
        let n1 = self.n1;
        let mut out = vec![n1 as f64, self.runs as f64, self.normals.len() as f64];
        for (run, n) in &self.normals {
            out.extend([*run as f64, n.rows as f64, n.yy, n.y_sum]);
            out.extend_from_slice(&n.my);
            for i in 0..n1 {
                out.extend_from_slice(&n.gram[i * n1..i * n1 + i + 1]);
            }
            out.extend([n.cy, n.cc]);
            out.extend_from_slice(&n.cm);
        }
        out
    }

    /// Reads [`PartialFit::to_f64s`]'s numbers, refusing malformed ones.
    pub fn from_f64s(v: &[f64]) -> Result<PartialFit, PartialFitError> {
        let bad = |why: &str| PartialFitError::Malformed(why.into());
        let count = |x: f64, what: &str| -> Result<usize, PartialFitError> {
            if x.is_finite() && x >= 0.0 && x.fract() == 0.0 && x < 1e9 {
                Ok(x as usize)
            } else {
                Err(bad(&format!("{what} is {x}, not a count")))
            }
        };
        let [n1, runs, shared, ..] = v else { return Err(bad("fewer than 3 numbers")) };
        let (n1, runs, shared) = (count(*n1, "n1")?, count(*runs, "runs")?, count(*shared, "its runs")?);
        // n1² must fit a 32-bit usize (wasm32) before anything is allocated.
        if !(2..=MAX_SHARE_N1).contains(&n1) || shared > runs {
            return Err(bad(&format!("n1 = {n1} (2 to {MAX_SHARE_N1}), {shared} of {runs} runs")));
        }
        let each = 6 + 2 * n1 + n1 * (n1 + 1) / 2;
        let expected = shared.checked_mul(each).and_then(|n| n.checked_add(3));
        if expected != Some(v.len()) {
            let expected = expected.map_or("more than fit in memory".to_string(), |n| n.to_string());
            return Err(bad(&format!("{} numbers, {expected} expected", v.len())));
        }
        let mut normals = Vec::with_capacity(shared);
        for chunk in v[3..].chunks(each) {
            let mut n = Normal::new(n1);
            let run = count(chunk[0], "a run")?;
            n.rows = count(chunk[1], "rows")?;
            (n.yy, n.y_sum) = (chunk[2], chunk[3]);
            n.my.copy_from_slice(&chunk[4..4 + n1]);
            let mut k = 4 + n1;
            for i in 0..n1 {
                n.gram[i * n1..i * n1 + i + 1].copy_from_slice(&chunk[k..k + i + 1]);
                k += i + 1;
            }
            (n.cy, n.cc) = (chunk[k], chunk[k + 1]);
            n.cm.copy_from_slice(&chunk[k + 2..k + 2 + n1]);
            normals.push((run, n));
        }
        Ok(PartialFit { n1, runs, normals })
    }
}
