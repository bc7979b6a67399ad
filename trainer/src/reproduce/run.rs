//! Running the plan's jobs in parallel: train each reservoir, evaluate it,
//! keep the seed-1 trajectories and models.

use super::plan::{Job, Plan, Setting};
use crate::commands::train_model;
use crate::shard::Shard;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use recna::arena::Arena;
use recna::dataset::Dataset;
use recna::episode::Driver;
use recna::io::write_atomic;
use recna::model::{Model, TrainingSource};
use recna::protocol::{evaluate_many, RunSummary, TrajectoryRow};
use recna::recna::Recna;
use recna::recna::N_PROBES;
use recna::training::TrainParams;
use recna::World;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

/// One evaluated run.
#[derive(Clone, Debug, Serialize, Deserialize)]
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
#[derive(Clone, Debug, Serialize, Deserialize)]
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

/// A job's evaluated runs, each with its trajectory when it is kept, and
/// the model file (JSON) when the job's model is saved (seed 1, RECNA).
#[derive(Serialize, Deserialize)]
pub struct JobOutput {
    runs: Vec<(RunRecord, Option<KeptTrajectory>)>,
    model: Option<(usize, String)>,
}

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

/// Runs the jobs of shard `mine` (in parallel; the results do not depend on
/// the thread count) and returns (job index, its output).
pub fn run_jobs(plan: &Plan, inputs: &Inputs, mine: Shard) -> Result<Vec<(usize, JobOutput)>> {
    let jobs: Vec<(usize, &Job)> = plan.jobs.iter().enumerate().filter(|(i, _)| mine.owns(*i)).collect();
    let total: usize = jobs.iter().map(|(_, j)| plan.evals(j, inputs.general.len())).sum();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} runs  {elapsed} {msg}").expect("template"));
    let results: Vec<Result<(usize, JobOutput)>> =
        jobs.par_iter().map(|&(i, job)| Ok((i, run_job(plan, inputs, job, &bar)?))).collect();
    bar.finish_with_message("done");
    results.into_iter().collect()
}

/// Every job's output, in the plan's order, into what the report reads;
/// saves the seed-1 RECNA models into `out`.
pub fn outcome(outputs: Vec<JobOutput>, out: &Path) -> Result<Outcome> {
    let mut outcome = Outcome::default();
    for job in outputs {
        if let Some((size, json)) = job.model {
            let path = out.join(format!("model-{size}.json"));
            // Checked like any model file before it is written.
            Model::from_json(&json, &path.display().to_string())?;
            write_atomic(&path, json.as_bytes()).with_context(|| format!("writing {}", path.display()))?;
        }
        for (rec, kept) in job.runs {
            outcome.kept.extend(kept);
            outcome.records.push(rec);
        }
    }
    Ok(outcome)
}

fn run_job(plan: &Plan, inputs: &Inputs, job: &Job, bar: &ProgressBar) -> Result<JobOutput> {
    let args = job.setting.args(inputs.reservoir);
    // One training per core already: each harvests on one thread.
    let train = TrainParams { single_thread: true, ..args.train_params() };
    let model = train_model(inputs.data, inputs.source.clone(), args.params(job.size, job.seed), &train, false)?;
    let mut arenas = vec![inputs.train_arena.clone()];
    if job.size == plan.largest {
        arenas.extend(inputs.general.iter().cloned());
    }
    // The arenas in lockstep: one pass over W for two runs' state updates.
    let runs = arenas
        .iter()
        .map(|arena| {
            let world = World::new(arena.clone(), Default::default(), job.seed)?;
            let recna = Recna::new(model.reservoir.clone(), &model.readout);
            Ok((world, Driver::Recna(Box::new(recna)), job.seed))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut records = Vec::new();
    for (arena, run) in arenas.iter().zip(evaluate_many(runs, &plan.protocol)) {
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
    let model = (job.seed == 1 && job.setting == Setting::Recna).then(|| (job.size, model.to_json()));
    Ok(JobOutput { runs: records, model })
}
