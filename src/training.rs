//! Training the readout (the paper's eq. 5-7): drive the reservoir with the
//! recorded inputs, and solve M W = Y in the least-squares sense, M holding
//! the states with a column of ones for the bias.
//!
//! M is never stored: blocks of states are multiplied in `f32` (blocks of
//! 256 rows, so each product sums only 256 terms, in a fixed order on every
//! target: `gram`) and their Gram matrices MᵀM and MᵀY are accumulated in
//! `f64`. The normal equations are solved by
//! Cholesky with a ridge λ = ridge × mean(diag(MᵀM)) added to the diagonal,
//! raised tenfold (and reported) should the factorisation fail. A ridge
//! factor of 1e-8 is the paper's plain least squares (eq. 6) with a guard
//! against an ill-conditioned MᵀM; RECNA's default, 0.02, regularises the
//! readout (README, "Results": it is what makes 400 and 600 units reliable).
//!
//! The output gain (`TrainParams::output_gain`, default 1: the paper's
//! readout) multiplies the solved weights and bias. Least squares on noisy
//! readings shrinks the readout towards the mean turn, and a closed loop
//! that turns too little near a wall or a target meets it; the default
//! pipeline (`recna fit`, `recna generalize`) uses 1.5, chosen on the
//! validation arenas (README, "Methods"). The fit's NMSE is the least-squares
//! one, before the gain.
//!
//! The contact input (`TrainParams::contact_after`, default 0: none, the
//! paper's readout) is beyond the paper: a readout term `w_c c`, where c is
//! the side of the contact (±1) once the robot has stood blocked for K steps
//! in a row (`robot::Touch::contact_input`), else 0. The reservoir never
//! reads it. Blocked against a corner, the robot's readings can leave the
//! readout's turn at 0 for good (a fixed point of the closed loop), while the
//! teacher, which feels the contact, labels a full turn away; c gives the
//! readout that side. Its weight is fitted after the rest of the readout, to
//! what the readout leaves unexplained (`w_c = Σ c (y - ŷ) / Σ c²`), so the
//! weights of the states are the ones the fit without it gives, and the gain
//! does not multiply it. The default pipeline uses K = 2
//! ([`PIPELINE_CONTACT_AFTER`], chosen on the validation arenas with the
//! proximity coding, whose robot seldom stands blocked for long in E1: the
//! fits looked at with K = 30 or 10 had no such sample, and so no contact
//! input, `docs/results/validation/screens/val20/NOTE.md`; K = 30 was the
//! choice with the distance cap). `TrainParams::contact_side` picks the side
//! c reads: the last blocked step's contact (the default), or the blocked
//! streak's first, held while the robot stays blocked (in a corner the
//! last step's side can flip from wall to wall at every step); the default
//! pipeline reads the streak's ([`PIPELINE_CONTACT_SIDE`], chosen on the
//! validation arenas: README, "Methods").
//!
//! The rows of M are those of both recorded stages, concatenated as in the
//! paper. By default the state starts from x(0) = 0 at the start of each
//! stage (each run of one behaviour), as it does at the start of an
//! evaluation: each stage was recorded from the arena's start pose, and a
//! state carried over from the other stage's last pose would describe a
//! history the robot never had. The two stages are then harvested side by
//! side (see `harvest`). `reset_each_stage: false` runs one state through the
//! whole dataset instead. The washout applies at the start of each run of
//! the state. MᵀM is accumulated per stage and the stages' sums added in
//! order, so the fit has the same bits on one thread or two.

use crate::dataset::{Dataset, Sample};
use crate::inputs::InputCoding;
use crate::reservoir::{Reservoir, N_INPUTS};
use crate::robot::ContactSide;
use serde::{Deserialize, Serialize};

/// Rows of states multiplied at a time.
const BLOCK_ROWS: usize = 256;

use crate::recna::TURN_SCALE_DEG;

mod gram;
mod partial;
mod together;

pub use partial::{finish_fit, partial_fit, PartialFit, PartialFitError};
use together::{harvest_ticks, serial_normals};
pub use together::{train_together, Fit, Solved};

/// Training settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainParams {
    /// Relative ridge (Tikhonov) factor, see the module docs.
    pub ridge: f64,
    /// Samples at the start of the run left out of the fit (transient).
    pub washout: usize,
    /// Start each recorded stage from x(0) = 0 (see the module docs).
    #[serde(default = "yes")]
    pub reset_each_stage: bool,
    /// Harvest on one thread even where two cores exist (for callers that
    /// already run one training per core).
    #[serde(default, skip)]
    pub single_thread: bool,
    /// What the solved readout (weights and bias) is multiplied by: 1 is the
    /// paper's least-squares readout; the default pipeline (`recna fit`,
    /// `recna generalize`) uses [`PIPELINE_OUTPUT_GAIN`] (see the module
    /// docs). In (0, 10].
    #[serde(default = "one")]
    pub output_gain: f64,
    /// The contact input's K: blocked steps in a row before the readout
    /// reads the contact's side (see the module docs); 0, the default: no
    /// contact input (the paper's readout). The default pipeline uses
    /// [`PIPELINE_CONTACT_AFTER`].
    #[serde(default)]
    pub contact_after: u32,
    /// Which side the contact input reads: the last blocked step's contact
    /// (the default) or the blocked streak's first
    /// ([`crate::robot::ContactSide`]).
    #[serde(default, skip_serializing_if = "ContactSide::is_step")]
    pub contact_side: ContactSide,
}

fn yes() -> bool {
    true
}

fn one() -> f64 {
    1.0
}

/// The output gain of the default pipeline (`recna fit`, `recna
/// generalize`), chosen on the validation arenas (README, "Methods").
pub const PIPELINE_OUTPUT_GAIN: f64 = 1.5;

/// The contact input's K in the default pipeline (`recna fit`, `recna
/// generalize`), chosen on the validation arenas (README, "Methods").
pub const PIPELINE_CONTACT_AFTER: u32 = 2;

/// The side the default pipeline's contact input reads: the blocked
/// streak's first, chosen on the validation arenas with the proximity
/// length 0.02 ([`crate::inputs::PIPELINE_PROXIMITY`]; README, "Methods").
pub const PIPELINE_CONTACT_SIDE: ContactSide = ContactSide::Streak;

/// Whether `gain` is the paper's readout (exactly 1: a model file then leaves
/// the gain out).
pub fn is_paper_output_gain(gain: f64) -> bool {
    gain.to_bits() == 1.0f64.to_bits()
}

/// Why `gain` cannot be an output gain, if it cannot.
pub fn check_output_gain(gain: f64) -> Result<(), String> {
    if gain.is_finite() && gain > 0.0 && gain <= 10.0 {
        Ok(())
    } else {
        Err(format!("{gain} must be a finite number in (0, 10]"))
    }
}

impl Default for TrainParams {
    fn default() -> Self {
        Self {
            ridge: 0.02,
            washout: 0,
            reset_each_stage: true,
            single_thread: false,
            output_gain: 1.0,
            contact_after: 0,
            contact_side: ContactSide::Step,
        }
    }
}

/// What can go wrong in training.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrainError {
    /// The ridge factor is negative or not finite.
    #[error("training parameter `ridge` = {0} must be non-negative and finite")]
    BadRidge(f64),
    /// The output gain is not in (0, 10].
    #[error("training parameter `output_gain` = {0} must be a finite number in (0, 10]")]
    BadOutputGain(f64),
    /// The washout leaves nothing to fit.
    #[error("washout of {washout} leaves no samples out of {samples}")]
    WashoutTooLong {
        /// Samples left out at the start of each run of the state.
        washout: usize,
        /// Samples in the data.
        samples: usize,
    },
    /// Cholesky failed however large the ridge.
    #[error("the normal equations could not be solved even with ridge {0}")]
    Singular(f64),
    /// Every fitted turn is the same: the NMSE (eq. 7) divides by the
    /// targets' variance, and a readout fitted to a constant learns nothing.
    #[error(
        "the recorded turn (column `turn`) is the same in all {samples} fitted samples: its variance is zero, so the fit's NMSE is undefined and the readout would learn nothing; record more varied data"
    )]
    ConstantTarget {
        /// Samples in the fit.
        samples: usize,
    },
    /// The fit gave a non-finite NMSE (the data or parameters overflowed).
    #[error("the fit's NMSE is {nmse}, not a finite number; no model is written")]
    NotFinite {
        /// The NMSE computed.
        nmse: f64,
    },
}

/// Something in the data that makes a fit doubtful but not impossible.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DataWarning {
    /// A contact input is asked for, and no sample stood blocked for that
    /// long (or the file is from before the touch columns): its weight is 0.
    #[error(
        "no sample stands blocked for {after_steps} steps in a row (columns `blocked`, `contact`; a file written before them reads 0): the contact input's weight will be 0"
    )]
    NoContact {
        /// The contact input's K.
        after_steps: u32,
    },
    /// Recorded turns beyond the readout's ±`TURN_SCALE_DEG` range, which the
    /// controller can never output (it clamps).
    #[error(
        "{count} recorded turns (column `turn`) lie outside ±{limit_deg}°, the largest {largest_deg}°: the controller's output is clamped to ±{limit_deg}°"
    )]
    TurnOutOfRange {
        /// How many samples.
        count: usize,
        /// The largest |turn|, degrees.
        largest_deg: f64,
        /// The readout's range, degrees.
        limit_deg: f64,
    },
    /// All samples have the same behaviour input.
    #[error(
        "the data holds one behaviour only (column `behavior` is always {behavior}): the model cannot learn to switch"
    )]
    OneBehavior {
        /// The one behaviour input, 0 (EE) or 1 (TS).
        behavior: u8,
    },
    /// Fewer fitted samples than reservoir units: the readout is
    /// underdetermined, only the ridge decides it.
    #[error(
        "the washout of {washout} leaves {samples} samples, fewer than the reservoir's {units} units: the fit is underdetermined"
    )]
    FewSamples {
        /// Samples left to fit.
        samples: usize,
        /// Reservoir units.
        units: usize,
        /// The washout.
        washout: usize,
    },
}

/// How far a training run is, for a progress display.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum TrainProgress {
    /// States harvested so far, of `total`.
    Harvest {
        /// Samples driven through the reservoir.
        done: usize,
        /// Samples in all.
        total: usize,
    },
    /// Harvesting done; solving the normal equations.
    Solve,
}

/// Doubts about fitting `data` with a reservoir of `units` units (a fit
/// still runs; a caller shows these).
pub fn data_warnings(data: &Dataset, params: &TrainParams, units: usize) -> Vec<DataWarning> {
    let mut warnings = Vec::new();
    let outside: Vec<f64> = data.samples.iter().map(|s| s.turn_deg.abs()).filter(|t| *t > TURN_SCALE_DEG).collect();
    if !outside.is_empty() {
        warnings.push(DataWarning::TurnOutOfRange {
            count: outside.len(),
            largest_deg: outside.iter().copied().fold(0.0, f64::max),
            limit_deg: TURN_SCALE_DEG,
        });
    }
    if let Some(first) = data.samples.first() {
        if data.samples.iter().all(|s| s.behavior == first.behavior) {
            warnings.push(DataWarning::OneBehavior { behavior: first.behavior });
        }
    }
    let k = params.contact_after;
    if k > 0 && data.samples.iter().all(|s| s.touch.contact_input(k, params.contact_side) == 0.0) {
        warnings.push(DataWarning::NoContact { after_steps: k });
    }
    let samples: usize =
        state_runs(&data.samples, params.reset_each_stage).iter().map(|r| r.len().saturating_sub(params.washout)).sum();
    if samples < units {
        warnings.push(DataWarning::FewSamples { samples, units, washout: params.washout });
    }
    warnings
}

/// The fitted readout: n_r weights and the bias, in that order, and the
/// contact input's weight where it has one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Readout {
    /// n_r weights, then the bias.
    pub weights: Vec<f64>,
    /// The contact input (see the module docs), if the readout reads one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact: Option<ContactWeight>,
}

/// The contact input of a readout: `weight` × the contact's side once the
/// robot has been blocked for `after_steps` steps in a row.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactWeight {
    /// K, at least 1.
    pub after_steps: u32,
    /// The weight, in readout units (× 15° for degrees).
    pub weight: f64,
    /// The side it reads: the last blocked step's contact (the default,
    /// left out of model files) or the streak's first.
    #[serde(default, skip_serializing_if = "ContactSide::is_step")]
    pub side: ContactSide,
}

impl Readout {
    /// A readout of the reservoir alone (no contact input).
    pub fn of_states(weights: Vec<f64>) -> Readout {
        Readout { weights, contact: None }
    }
}

/// Figures of a fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Samples in the fit.
    pub samples: usize,
    /// Training NMSE (eq. 7) on the fitted samples.
    pub nmse: f64,
    /// The absolute ridge λ that was used.
    pub ridge_used: f64,
}

/// The reservoir input of a recorded sample, read in `coding`
/// ([`crate::reservoir::ReservoirParams::input_coding`]).
pub fn input_of(sample: &Sample, coding: InputCoding) -> [f32; N_INPUTS] {
    let behavior = crate::controller::Behavior::from_index(usize::from(sample.behavior))
        .expect("a loaded sample's behaviour is 0, 1 or 2");
    crate::inputs::input_vector(&sample.distance, &sample.colour, behavior.input(), coding)
}

/// Accumulated normal equations.
#[derive(Clone, Debug, PartialEq)]
struct Normal {
    n1: usize,
    gram: Vec<f64>,
    my: Vec<f64>,
    yy: f64,
    y_sum: f64,
    rows: usize,
    /// The contact input's sums over the rows where it is not 0: Σ c m
    /// (n1), Σ c y, Σ c².
    cm: Vec<f64>,
    cy: f64,
    cc: f64,
}

/// Writes one zero to each 4 KiB page of each row's lower part of `gram`
/// (`n1` × `n1`), the part the Gram kernels add to. A large `vec![0.0;
/// len]` is fresh pages, which the kernel maps to its shared zero page on
/// the first read, so the kernels' first `+=` on each page would fault
/// again, copy it and, in a process with more threads, interrupt the other
/// cores to flush their TLBs (3 % of `recna train`'s samples under `perf`);
/// a page written first takes one fault. Only the lower part: writing the
/// whole matrix added 13 MB to the peak at 2,000 units.
fn write_lower_pages(gram: &mut [f64], n1: usize) {
    /// `f64`s a 4 KiB page holds.
    const PAGE: usize = 512;
    for i in 0..n1 {
        let row = &mut gram[i * n1..=i * n1 + i];
        let last = row.len() - 1;
        for j in (0..row.len()).step_by(PAGE).chain([last]) {
            // SAFETY: j < row.len(). Volatile, so that the store of a zero
            // into memory the allocator returned zeroed is not removed.
            unsafe { std::ptr::write_volatile(&mut row[j], 0.0) };
        }
    }
}

impl Normal {
    fn new(n1: usize) -> Self {
        Self {
            n1,
            gram: vec![0.0; n1 * n1],
            my: vec![0.0; n1],
            yy: 0.0,
            y_sum: 0.0,
            rows: 0,
            cm: vec![0.0; n1],
            cy: 0.0,
            cc: 0.0,
        }
    }

    /// Adds the row m = (`x`, 1) whose contact input is `c` (not 0) and
    /// target `y` to the contact input's sums.
    fn add_contact(&mut self, c: f32, x: &[f32], y: f64) {
        let c = f64::from(c);
        for (a, v) in self.cm.iter_mut().zip(x.iter().copied().chain([1.0])) {
            *a += c * f64::from(v);
        }
        self.cy += c * y;
        self.cc += c * c;
    }

    /// Adds the row m = (`x`, 1) with target `y` to Mᵀy and the targets'
    /// sums; its MᵀM comes with its block's ([`Normal::add_gram`]).
    fn add_row(&mut self, x: &[f32], y: f64) {
        for (m, v) in self.my.iter_mut().zip(x.iter().copied().chain([1.0])) {
            *m += f64::from(v) * y;
        }
        self.yy += y * y;
        self.y_sum += y;
        self.rows += 1;
    }

    /// Adds the lower triangle of a block's MᵀM (see [`Normal::mirror`]),
    /// in a fixed order on every target ([`gram`]), and empties the block.
    fn add_gram(&mut self, block: &mut gram::PackedBlock) {
        if self.rows == block.rows() {
            // The first block ([`Normal::add_row`] has counted its rows):
            // the pages it adds to are written first.
            write_lower_pages(&mut self.gram, self.n1);
        }
        block.add_lower_gram_and_clear(&mut self.gram);
    }

    /// Adds another accumulation (all of it: both triangles).
    fn add(&mut self, other: &Normal) {
        for (a, b) in self.gram.iter_mut().zip(&other.gram) {
            *a += b;
        }
        for (a, b) in self.my.iter_mut().zip(&other.my) {
            *a += b;
        }
        self.yy += other.yy;
        self.y_sum += other.y_sum;
        self.rows += other.rows;
        for (a, b) in self.cm.iter_mut().zip(&other.cm) {
            *a += b;
        }
        self.cy += other.cy;
        self.cc += other.cc;
    }

    /// The contact input's weight for the readout `w`: the least-squares
    /// fit of c to what `w` leaves (0 where c is 0 on every row).
    fn contact_weight(&self, w: &[f64]) -> f64 {
        if self.cc > 0.0 {
            (self.cy - self.cm.iter().zip(w).map(|(a, b)| a * b).sum::<f64>()) / self.cc
        } else {
            0.0
        }
    }

    /// Copies the lower triangle of MᵀM onto the upper one.
    fn mirror(&mut self) {
        let n1 = self.n1;
        for i in 0..n1 {
            for j in 0..i {
                self.gram[j * n1 + i] = self.gram[i * n1 + j];
            }
        }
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
                let report = self.report(&weights, lambda);
                return Ok((Readout::of_states(weights), report));
            }
            lambda = if lambda == 0.0 { 1e-12 * mean_diag.max(1e-300) } else { lambda * 10.0 };
        }
        Err(TrainError::Singular(lambda))
    }

    /// Refuses targets without variance (constant turns, or one row): the
    /// NMSE would be 0/0. "Zero" allows for the rounding of yᵀy/n - mean².
    fn check_variance(&self) -> Result<(), TrainError> {
        let n = self.rows as f64;
        let mean = self.y_sum / n;
        let var = self.yy / n - mean * mean;
        if self.rows < 2 || var.is_nan() || var <= 1e-12 * (self.yy / n) {
            return Err(TrainError::ConstantTarget { samples: self.rows });
        }
        Ok(())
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

/// One run of the state: a block of rows being filled and the normal
/// equations of the rows so far.
#[derive(Clone)]
struct Accumulator<'a> {
    normal: Normal,
    block: gram::PackedBlock,
    samples: &'a [Sample],
    washout: usize,
    contact_after: u32,
    contact_side: ContactSide,
}

impl<'a> Accumulator<'a> {
    fn new(n1: usize, samples: &'a [Sample], params: &TrainParams) -> Self {
        Self {
            normal: Normal::new(n1),
            block: gram::PackedBlock::new(n1, BLOCK_ROWS),
            samples,
            washout: params.washout,
            contact_after: params.contact_after,
            contact_side: params.contact_side,
        }
    }

    /// The state x(t+1) that input t of the run led to.
    fn visit(&mut self, t: usize, x: &[f32]) {
        if t < self.washout {
            return;
        }
        self.block.push(x, 1.0);
        let y = self.samples[t].turn_deg / TURN_SCALE_DEG;
        let c = self.samples[t].touch.contact_input(self.contact_after, self.contact_side);
        if c != 0.0 {
            self.normal.add_contact(c, x, y);
        }
        self.normal.add_row(x, y);
        if self.block.rows() == BLOCK_ROWS {
            self.flush();
        }
    }

    fn flush(&mut self) {
        if self.block.rows() > 0 {
            self.normal.add_gram(&mut self.block);
        }
    }

    fn finish(mut self) -> Normal {
        self.flush();
        self.normal
    }
}

/// The runs of the state: each run of one behaviour (a recorded stage), or
/// the whole dataset.
fn state_runs(samples: &[Sample], reset_each_stage: bool) -> Vec<&[Sample]> {
    if reset_each_stage {
        samples.chunk_by(|a, b| a.behavior == b.behavior).collect()
    } else {
        vec![samples]
    }
}

/// Drives `reservoir` with the dataset and fits the readout.
pub fn train(reservoir: &Reservoir, data: &Dataset, params: &TrainParams) -> Result<(Readout, FitReport), TrainError> {
    train_with_progress(reservoir, data, params, &|_| {})
}

/// [`train`], calling `progress` as the harvest goes on (every 256
/// samples, from whichever thread harvests them) and before the solve.
pub fn train_with_progress(
    reservoir: &Reservoir,
    data: &Dataset,
    params: &TrainParams,
    progress: &(dyn Fn(TrainProgress) + Sync),
) -> Result<(Readout, FitReport), TrainError> {
    let mut fits = train_ridges(reservoir, data, params, &[params.ridge], progress)?;
    Ok(fits.pop().expect("one ridge, one fit"))
}

/// [`train_with_progress`] for several ridge factors at once: one harvest
/// and one sum of the normal equations, then a solve for each factor, each
/// the bits of [`train`] with `params` and that ridge (`params.ridge` is not
/// used). `progress` hears the harvest, then [`TrainProgress::Solve`] before
/// each solve. For rows of a table that differ only in the ridge.
pub fn train_ridges(
    reservoir: &Reservoir,
    data: &Dataset,
    params: &TrainParams,
    ridges: &[f64],
    progress: &(dyn Fn(TrainProgress) + Sync),
) -> Result<Vec<(Readout, FitReport)>, TrainError> {
    let with = |ridge: f64| TrainParams { ridge, ..*params };
    let mut runs = None;
    for &ridge in ridges {
        runs = Some(checked_runs(data, &with(ridge))?);
    }
    let Some(runs) = runs else { return Ok(Vec::new()) };
    let mut total = Normal::new(reservoir.size() + 1);
    for normal in run_normals(reservoir, &runs, params, progress) {
        total.add(&normal);
    }
    total.mirror();
    total.check_variance()?;
    ridges
        .iter()
        .map(|&ridge| {
            progress(TrainProgress::Solve);
            solved(&total, &TrainParams { ridge, ..*params })
        })
        .collect()
}

/// Checks the settings against the data and returns its runs of the state.
fn checked_runs<'a>(data: &'a Dataset, params: &TrainParams) -> Result<Vec<&'a [Sample]>, TrainError> {
    if !(params.ridge.is_finite() && params.ridge >= 0.0) {
        return Err(TrainError::BadRidge(params.ridge));
    }
    let runs = state_runs(&data.samples, params.reset_each_stage);
    if runs.iter().all(|r| r.len() <= params.washout) {
        return Err(TrainError::WashoutTooLong { washout: params.washout, samples: data.samples.len() });
    }
    Ok(runs)
}

/// The normal equations of `runs`, one each, in order: on two cores,
/// harvested two at a time (see [`crate::harvest`]), each pair's states on
/// one thread or two; on one (`single_thread`), up to four runs a pass over
/// W ([`serial_normals`]).
fn run_normals(
    reservoir: &Reservoir,
    runs: &[&[Sample]],
    params: &TrainParams,
    progress: &(dyn Fn(TrainProgress) + Sync),
) -> Vec<Normal> {
    let n1 = reservoir.size() + 1;
    let coding = reservoir.params.input_coding();
    let two_threads = !params.single_thread && crate::harvest::two_cores_available();
    let tick = harvest_ticks(runs.iter().map(|r| r.len()).sum(), progress);
    if !two_threads {
        // One core: four runs a pass over W (a DAgger fit has many).
        let lanes: Vec<_> = runs.iter().map(|&run| (reservoir, run, params)).collect();
        return serial_normals(&lanes, Vec::new(), &|_| false, &tick).0;
    }
    let mut normals = Vec::with_capacity(runs.len());
    for pair in runs.chunks(2) {
        let (a, b) = (pair[0], pair.get(1).copied().unwrap_or(&[]));
        let (ua, ub): (Vec<_>, Vec<_>) =
            (a.iter().map(|s| input_of(s, coding)).collect(), b.iter().map(|s| input_of(s, coding)).collect());
        let mut acc_a = Accumulator::new(n1, a, params);
        let mut acc_b = Accumulator::new(n1, b, params);
        crate::harvest::harvest_pair(
            reservoir,
            &ua,
            &ub,
            |t, x| {
                acc_a.visit(t, x);
                if t % BLOCK_ROWS == BLOCK_ROWS - 1 {
                    tick(BLOCK_ROWS);
                }
            },
            |t, x| {
                acc_b.visit(t, x);
                if t % BLOCK_ROWS == BLOCK_ROWS - 1 {
                    tick(BLOCK_ROWS);
                }
            },
            two_threads,
        );
        tick(a.len() % BLOCK_ROWS + b.len() % BLOCK_ROWS);
        normals.push(acc_a.finish());
        if pair.len() == 2 {
            normals.push(acc_b.finish());
        }
    }
    normals
}

/// Mirrors, checks and solves the summed normal equations.
fn solve_total(mut total: Normal, params: &TrainParams) -> Result<(Readout, FitReport), TrainError> {
    total.mirror();
    total.check_variance()?;
    solved(&total, params)
}

/// Solves mirrored, checked normal equations with `params.ridge`, fits the
/// contact input's weight (where `params` has one) to what that readout
/// leaves, then multiplies the readout of the states by the gain (the report
/// is the least-squares fit's, without the contact input).
fn solved(total: &Normal, params: &TrainParams) -> Result<(Readout, FitReport), TrainError> {
    let gain = params.output_gain;
    if check_output_gain(gain).is_err() {
        return Err(TrainError::BadOutputGain(gain));
    }
    let (mut readout, report) = total.solve(params.ridge)?;
    if !report.nmse.is_finite() {
        return Err(TrainError::NotFinite { nmse: report.nmse });
    }
    if params.contact_after > 0 {
        let weight = total.contact_weight(&readout.weights);
        readout.contact = Some(ContactWeight { after_steps: params.contact_after, weight, side: params.contact_side });
    }
    if !is_paper_output_gain(gain) {
        for w in &mut readout.weights {
            *w *= gain;
        }
    }
    Ok((readout, report))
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
    let leak = reservoir.params.leak_rate;
    let mut normal = Normal::new(n1);
    let mut m = vec![0.0f64; n1];
    for run in state_runs(&data.samples, params.reset_each_stage) {
        let mut x = vec![0.0f64; n];
        for (t, s) in run.iter().enumerate() {
            let u = input_of(s, reservoir.params.input_coding());
            let next: Vec<f64> = (0..n)
                .map(|i| {
                    let mut a = bias[i];
                    for j in 0..n {
                        a += w[i * n + j] * x[j];
                    }
                    for k in 0..N_INPUTS {
                        a += w_in[i * N_INPUTS + k] * f64::from(u[k]);
                    }
                    (1.0 - leak) * x[i] + leak * libm::tanh(a)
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
    }
    normal.solve(params.ridge)
}

#[cfg(test)]
mod tests;
