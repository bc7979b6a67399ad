//! Fits harvested together on one thread: several runs of the state, of
//! one fit or of several fits on one W, four a pass over W
//! ([`crate::harvest::harvest_lanes_serial`]), each accumulated into its own
//! normal equations; a run that begins with another's samples (one state
//! through both stages begins with the first stage) goes on from that run's
//! end. Every fit is the bits of its own [`train_ridges`](super::train_ridges).

use super::{
    checked_runs, input_of, solved, Accumulator, FitReport, Normal, Readout, TrainError, TrainParams, TrainProgress,
    BLOCK_ROWS,
};
use crate::dataset::{Dataset, Sample};
use crate::reservoir::{Reservoir, ReservoirParams, N_INPUTS};

/// What a run's accumulation depends on: its reservoir (parameters and W's
/// scale), its samples, and the settings that shape its rows (washout,
/// contact input).
#[derive(Clone, Copy)]
struct RunKey<'a> {
    params: ReservoirParams,
    scale_bits: u64,
    run: &'a [Sample],
    washout: usize,
    contact_after: u32,
}

impl<'a> RunKey<'a> {
    fn of(reservoir: &Reservoir, run: &'a [Sample], params: &TrainParams) -> Self {
        RunKey {
            params: reservoir.params,
            scale_bits: reservoir.scale_factor.to_bits(),
            run,
            washout: params.washout,
            contact_after: params.contact_after,
        }
    }

    /// Whether some run of `lanes` begins with this one.
    fn continued_by_any(&self, lanes: &[RunLane]) -> bool {
        lanes.iter().any(|&(r, run, params)| self.continued_by(&RunKey::of(r, run, params)))
    }

    /// Whether the run `later` begins with this one: the same reservoir and
    /// accumulation, and this run's samples its first.
    fn continued_by(&self, later: &RunKey) -> bool {
        self.params == later.params
            && self.scale_bits == later.scale_bits
            && self.washout == later.washout
            && self.contact_after == later.contact_after
            && std::ptr::eq(self.run.as_ptr(), later.run.as_ptr())
            && self.run.len() < later.run.len()
    }
}

/// A run of the state harvested to its end, kept so that a longer run that
/// begins with it ([`RunKey::continued_by`]: one state through both stages
/// begins with the first stage) goes on from it: its last state and its
/// accumulator (rows, block and normal equations so far), which are what
/// that run's own harvest would have at that sample.
pub(super) struct Prefix<'a> {
    key: RunKey<'a>,
    state: Vec<f32>,
    acc: Accumulator<'a>,
}

/// The normal equations of each `(reservoir, run of the state, settings)`,
/// in order, harvested on the calling thread four runs a pass over W (the
/// reservoirs have one W: [`crate::harvest::harvest_lanes_serial`]); a run's
/// accumulator lives while the run is in a lane. A run that begins with one
/// of `from` goes on from it (each prefix serves one run; another run that
/// begins with it is harvested from its start); the runs `k` with `keep(k)`
/// are returned as prefixes too. `tick(k)`: k more samples driven.
pub(super) fn serial_normals<'a>(
    lanes: &[(&Reservoir, &'a [Sample], &TrainParams)],
    from: Vec<Prefix<'a>>,
    keep: &dyn Fn(usize) -> bool,
    tick: &dyn Fn(usize),
) -> (Vec<Normal>, Vec<Prefix<'a>>) {
    let mut from: Vec<Option<Prefix<'a>>> = from.into_iter().map(Some).collect();
    let keys: Vec<RunKey<'a>> = lanes.iter().map(|&(r, run, params)| RunKey::of(r, run, params)).collect();
    let (mut states, mut begun, mut skips) = (Vec::new(), Vec::new(), Vec::new());
    for key in &keys {
        let i = from.iter().position(|p| p.as_ref().is_some_and(|p| p.key.continued_by(key)));
        let prefix = i.and_then(|i| from[i].take());
        skips.push(prefix.as_ref().map_or(0, |p| p.key.run.len()));
        let (state, acc) = prefix.map_or((None, None), |p| (Some(p.state), Some(p.acc)));
        states.push(state);
        begun.push(acc);
    }
    let inputs: Vec<Vec<[f32; N_INPUTS]>> = lanes
        .iter()
        .zip(&skips)
        .map(|((r, run, _), &skip)| {
            let coding = r.params.input_coding();
            run[skip..].iter().map(|s| input_of(s, coding)).collect()
        })
        .collect();
    let seqs: Vec<crate::harvest::Lane> =
        lanes.iter().zip(&inputs).zip(&states).map(|((&(r, _, _), u), x)| (r, u.as_slice(), x.as_deref())).collect();
    let mut accs: Vec<Option<Accumulator<'a>>> = lanes.iter().map(|_| None).collect();
    let mut normals: Vec<Option<Normal>> = lanes.iter().map(|_| None).collect();
    let mut kept = Vec::new();
    crate::harvest::harvest_lanes_serial(&seqs, |k, local, x| {
        let (r, run, params) = lanes[k];
        let t = skips[k] + local;
        let acc = accs[k].get_or_insert_with(|| match begun[k].take() {
            Some(acc) => Accumulator { samples: run, ..acc },
            None => Accumulator::new(r.size() + 1, run, params),
        });
        acc.visit(t, x);
        if local % BLOCK_ROWS == BLOCK_ROWS - 1 {
            tick(BLOCK_ROWS);
        }
        if t + 1 == run.len() {
            let acc = accs[k].take().expect("visited above");
            if keep(k) {
                kept.push(Prefix { key: keys[k], state: x.to_vec(), acc: acc.clone() });
            }
            normals[k] = Some(acc.finish());
            tick((run.len() - skips[k]) % BLOCK_ROWS);
        }
    });
    let normals = normals
        .into_iter()
        .zip(lanes)
        .map(|(normal, &(r, run, params))| {
            normal.unwrap_or_else(|| Accumulator::new(r.size() + 1, run, params).finish())
        })
        .collect();
    (normals, kept)
}

/// One fit of [`train_together`]: a reservoir, the training settings, and
/// the ridge factors to solve for (`settings.ridge` is not used).
pub type Fit<'a> = (&'a Reservoir, TrainParams, Vec<f64>);

/// A fit's solutions, one for each of its ridge factors, in order.
pub type Solved = Vec<(Readout, FitReport)>;

/// One run of the state to harvest: its reservoir, samples and settings.
type RunLane<'a> = (&'a Reservoir, &'a [Sample], &'a TrainParams);

/// Fits of several reservoirs with one W ([`Reservoir::shares_w`]), each
/// with its settings and ridges: each fit's solutions are [`train_ridges`](super::train_ridges)'s
/// of it, the same bits, but every run of the state of every fit is
/// harvested together on the calling thread, four runs a pass over W
/// whatever fit they belong to (the paper's behaviour column and the
/// one-state fit of a reservoir, say). `first` is harvested and solved
/// first, then `then`; a run of `then` that begins with a run of `first` on
/// the same reservoir and settings (one state through both stages, after
/// the first stage restarted) goes on from that run's end instead of
/// driving its samples again. `progress_first` hears `first`'s harvest and
/// a [`TrainProgress::Solve`] before each of its solves; `progress_then`
/// hears a harvest of 0 samples when `then`'s harvest begins, the rest of it
/// (of the samples it drives, those it goes on from left out), and its
/// solves. Returns `first`'s solutions and `then`'s, fit by fit.
///
/// Panics if the reservoirs' W differ.
pub fn train_together(
    data: &Dataset,
    first: &[Fit],
    then: &[Fit],
    progress_first: &(dyn Fn(TrainProgress) + Sync),
    progress_then: &(dyn Fn(TrainProgress) + Sync),
) -> Result<(Vec<Solved>, Vec<Solved>), TrainError> {
    let (first_lanes, first_of) = fit_lanes(data, first)?;
    let (then_lanes, then_of) = fit_lanes(data, then)?;
    if let Some(&(w, _, _)) = first_lanes.first() {
        assert!(then_lanes.iter().all(|(r, _, _)| r.shares_w(w)), "train_together: the reservoirs have different W");
    }
    // A run of `first` is kept where a run of `then` goes on from it.
    let continued = |k: usize| {
        let (r, run, params) = first_lanes[k];
        RunKey::of(r, run, params).continued_by_any(&then_lanes)
    };
    let first_ticks = harvest_ticks(first_lanes.iter().map(|(_, run, _)| run.len()).sum(), progress_first);
    let (normals, kept) = serial_normals(&first_lanes, Vec::new(), &continued, &first_ticks);
    let first_fits = solve_fits(first, &first_of, &normals, progress_first)?;
    drop(normals);
    // The samples `then` drives: not those of the runs it goes on from
    // (each kept run serves one run of `then`).
    let skipped: usize = kept.iter().map(|p| p.key.run.len()).sum();
    let then_ticks =
        harvest_ticks(then_lanes.iter().map(|(_, run, _)| run.len()).sum::<usize>() - skipped, progress_then);
    then_ticks(0);
    let (normals, _) = serial_normals(&then_lanes, kept, &|_| false, &then_ticks);
    Ok((first_fits, solve_fits(then, &then_of, &normals, progress_then)?))
}

/// The runs of the state of each fit, checked against each of its ridges,
/// as lanes, and which lanes are whose.
fn fit_lanes<'a>(
    data: &'a Dataset,
    fits: &'a [Fit],
) -> Result<(Vec<RunLane<'a>>, Vec<std::ops::Range<usize>>), TrainError> {
    let mut lanes = Vec::new();
    let mut of_fit = Vec::with_capacity(fits.len());
    for (reservoir, params, ridges) in fits {
        let mut runs = Vec::new();
        for &ridge in ridges {
            runs = checked_runs(data, &TrainParams { ridge, ..*params })?;
        }
        of_fit.push(lanes.len()..lanes.len() + runs.len());
        lanes.extend(runs.into_iter().map(|run| (*reservoir, run, params)));
    }
    Ok((lanes, of_fit))
}

/// A tick that reports the samples harvested so far, of `total`, to
/// `progress`: `tick(n)` for n more.
pub(super) fn harvest_ticks<'p>(
    total: usize,
    progress: &'p (dyn Fn(TrainProgress) + Sync),
) -> impl Fn(usize) + Sync + 'p {
    let done = std::sync::atomic::AtomicUsize::new(0);
    move |n: usize| {
        let d = done.fetch_add(n, std::sync::atomic::Ordering::Relaxed) + n;
        progress(TrainProgress::Harvest { done: d, total });
    }
}

/// Each fit's normal equations (the sum of its lanes', in order), mirrored,
/// checked and solved for each of its ridges.
fn solve_fits(
    fits: &[Fit],
    of_fit: &[std::ops::Range<usize>],
    normals: &[Normal],
    progress: &(dyn Fn(TrainProgress) + Sync),
) -> Result<Vec<Solved>, TrainError> {
    let mut out = Vec::with_capacity(fits.len());
    for ((reservoir, params, ridges), range) in fits.iter().zip(of_fit) {
        if ridges.is_empty() {
            out.push(Vec::new());
            continue;
        }
        let mut sum = Normal::new(reservoir.size() + 1);
        for normal in &normals[range.clone()] {
            sum.add(normal);
        }
        sum.mirror();
        sum.check_variance()?;
        let solved: Result<Vec<_>, _> = ridges
            .iter()
            .map(|&ridge| {
                progress(TrainProgress::Solve);
                solved(&sum, &TrainParams { ridge, ..*params })
            })
            .collect();
        out.push(solved?);
    }
    Ok(out)
}
