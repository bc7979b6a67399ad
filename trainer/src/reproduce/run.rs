//! Running the plan's jobs in parallel: train each reservoir, evaluate it,
//! keep the seed-1 trajectories and models.

use super::plan::{Job, Plan, Setting};
use crate::commands::train_model;
use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use recna::arena::Arena;
use recna::dataset::Dataset;
use recna::model::{Model, TrainingSource};
use recna::protocol::{evaluate, RunSummary, TrajectoryRow};
use recna::recna::Recna;
use recna::recna::N_PROBES;
use recna::training::TrainParams;
use recna::World;
use serde::Serialize;
use std::path::Path;
use std::sync::Arc;

/// One evaluated run.
#[derive(Clone, Debug, Serialize)]
pub struct RunRecord {
    /// The settings.
    pub setting: Setting,
    /// Units.
    pub size: usize,
    /// Reservoir (and evaluation) seed.
    pub reservoir_seed: u64,
    /// The arena evaluated in.
    pub arena: String,
    /// Training NMSE.
    pub nmse: f64,
    /// Training seconds.
    pub train_seconds: f64,
    /// The protocol run's summary.
    pub summary: RunSummary,
}

/// A seed-1 run's trajectory, kept for the figures and the CSV files.
#[derive(Clone, Debug)]
pub struct KeptTrajectory {
    /// The settings.
    pub setting: Setting,
    /// Units.
    pub size: usize,
    /// The arena's name.
    pub arena: String,
    /// The reservoir units whose states the rows hold.
    pub probes: [usize; N_PROBES],
    /// The rows.
    pub rows: Vec<TrajectoryRow>,
}

/// What the runs gave, in the plan's order.
#[derive(Debug, Default)]
pub struct Outcome {
    /// Every evaluated run.
    pub records: Vec<RunRecord>,
    /// The seed-1 trajectories.
    pub kept: Vec<KeptTrajectory>,
}

/// A job's evaluated runs, each with its trajectory when it is kept.
type JobOutput = Vec<(RunRecord, Option<KeptTrajectory>)>;

/// The data and arenas every job shares.
pub struct Inputs<'a> {
    /// The demonstrations.
    pub data: &'a Dataset,
    /// Where they were recorded.
    pub source: TrainingSource,
    /// The training arena.
    pub train_arena: Arc<Arena>,
    /// The generalization arenas.
    pub general: Vec<Arc<Arena>>,
    /// The reservoir flags.
    pub reservoir: &'a crate::args::ReservoirArgs,
}

/// Runs every job (in parallel; the results do not depend on the thread
/// count) and saves the seed-1 RECNA models into `out`.
pub fn run_all(plan: &Plan, inputs: &Inputs, out: &Path) -> Result<Outcome> {
    let total: usize = plan.jobs.iter().map(|j| plan.evals(j, inputs.general.len())).sum();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} runs  {elapsed} {msg}").expect("template"));
    let results: Vec<Result<JobOutput>> =
        plan.jobs.par_iter().map(|job| run_job(plan, inputs, job, out, &bar)).collect();
    bar.finish_with_message("done");
    let mut outcome = Outcome::default();
    for r in results {
        for (rec, kept) in r? {
            outcome.kept.extend(kept);
            outcome.records.push(rec);
        }
    }
    Ok(outcome)
}

fn run_job(plan: &Plan, inputs: &Inputs, job: &Job, out: &Path, bar: &ProgressBar) -> Result<JobOutput> {
    let args = job.setting.args(inputs.reservoir);
    // One training per core already: each harvests on one thread.
    let train = TrainParams { single_thread: true, ..args.train_params() };
    let model = train_model(inputs.data, inputs.source.clone(), args.params(job.size, job.seed), &train, false)?;
    let mut arenas = vec![inputs.train_arena.clone()];
    if job.size == plan.largest {
        arenas.extend(inputs.general.iter().cloned());
    }
    let mut records = Vec::new();
    for arena in arenas {
        let world = World::new(arena.clone(), Default::default(), job.seed)?;
        let recna = Recna::new(model.reservoir.clone(), &model.readout);
        let run = evaluate(world, recna, &plan.protocol, job.seed);
        let kept = (job.seed == 1).then(|| KeptTrajectory {
            setting: job.setting,
            size: job.size,
            arena: arena.name.clone(),
            probes: run.summary.probe_units.unwrap_or_default(),
            rows: run.trajectory,
        });
        records.push((
            RunRecord {
                setting: job.setting,
                size: job.size,
                reservoir_seed: job.seed,
                arena: arena.name.clone(),
                nmse: model.file.training.nmse,
                train_seconds: model.file.training.seconds,
                summary: run.summary,
            },
            kept,
        ));
        bar.inc(1);
    }
    if job.seed == 1 && job.setting == Setting::Recna {
        save_model(out, &model, job.size)?;
    }
    Ok(records)
}

fn save_model(out: &Path, model: &Model, size: usize) -> Result<()> {
    model.save(&out.join(format!("model-{size}.json")))?;
    Ok(())
}
