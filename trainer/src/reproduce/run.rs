//! Running the plan's jobs in parallel: train each reservoir, evaluate it,
//! keep the seed-1 trajectories and models.

use super::plan::{Job, Plan, Setting};
use crate::commands::train_models;
use crate::schedule::largest_first;
use crate::shard::Shard;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use recna::arena::Arena;
use recna::dataset::Dataset;
use recna::episode::Driver;
use recna::io::write_atomic;
use recna::model::{Model, TrainingSource};
use recna::protocol::{evaluate_many, RunSummary, TrajectoryRow};
use recna::recna::Recna;
use recna::recna::N_PROBES;
use recna::reservoir::ReservoirParams;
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
    /// Their [`Dataset::hash_hex`], hashed once for every model.
    pub data_hash: String,
    /// Where they were recorded.
    pub source: TrainingSource,
    /// The training arena.
    pub train_arena: Arc<Arena>,
    /// The generalization arenas.
    pub general: Vec<Arc<Arena>>,
    /// The reservoir flags.
    pub reservoir: &'a crate::args::ReservoirArgs,
}

/// Runs the job groups of shard `mine` (in parallel, the largest first; the
/// results do not depend on the thread count) and returns (group index, its jobs' (job
/// index, output)).
pub fn run_jobs(plan: &Plan, inputs: &Inputs, mine: Shard) -> Result<Vec<(usize, GroupOutput)>> {
    let groups: Vec<(usize, &[usize])> =
        plan.groups.iter().enumerate().filter(|(g, _)| mine.owns(*g)).map(|(g, jobs)| (g, jobs.as_slice())).collect();
    let total: usize =
        groups.iter().flat_map(|(_, g)| g.iter()).map(|&i| plan.evals(&plan.jobs[i], inputs.general.len())).sum();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} runs  {elapsed} {msg}").expect("template"));
    // The groups differ in size (RECNA's alone at 100 units, four settings
    // with twelve runs at the largest): the largest start first.
    let cost = |&(_, group): &(usize, &[usize])| -> u64 {
        group
            .iter()
            .map(|&i| &plan.jobs[i])
            .map(|j| (j.size * j.size * (2 + plan.evals(j, inputs.general.len()))) as u64)
            .sum()
    };
    let results: Vec<Result<(usize, GroupOutput)>> =
        largest_first(&groups, cost, |&(g, group)| Ok((g, run_group(plan, inputs, group, &bar)?)));
    bar.finish_with_message("done");
    results.into_iter().collect()
}

/// A group's jobs: (job index, its output).
pub type GroupOutput = Vec<(usize, JobOutput)>;

/// The groups' outputs as every job's, in the plan's order.
pub fn job_outputs(groups: Vec<GroupOutput>) -> Vec<JobOutput> {
    let mut jobs: Vec<(usize, JobOutput)> = groups.into_iter().flatten().collect();
    jobs.sort_by_key(|(i, _)| *i);
    jobs.into_iter().map(|(_, j)| j).collect()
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

/// Trains the models of one group (one W; see [`Plan::groups`]) and
/// evaluates every one in its arenas, all in lockstep.
fn run_group(plan: &Plan, inputs: &Inputs, group: &[usize], bar: &ProgressBar) -> Result<GroupOutput> {
    let jobs: Vec<&Job> = group.iter().map(|&i| &plan.jobs[i]).collect();
    // One training per core already: each harvests on one thread.
    let settings: Vec<(ReservoirParams, TrainParams)> = jobs
        .iter()
        .map(|j| {
            let args = j.setting.args(inputs.reservoir);
            (args.params(j.size, j.seed), TrainParams { single_thread: true, ..args.train_params() })
        })
        .collect();
    let models = train_models(inputs.data, &inputs.data_hash, &inputs.source, &settings)?;
    let mut runs = Vec::new();
    let mut which = Vec::new();
    for (k, (job, model)) in jobs.iter().zip(&models).enumerate() {
        let mut arenas = vec![&inputs.train_arena];
        if job.size == plan.largest {
            arenas.extend(&inputs.general);
        }
        for arena in arenas {
            let world = World::new(arena.clone(), Default::default(), job.seed)?;
            let recna = Recna::new(model.reservoir.clone(), &model.readout);
            runs.push((world, Driver::Recna(Box::new(recna)), job.seed));
            which.push((k, arena.name.clone()));
        }
    }
    let mut records: Vec<Vec<(RunRecord, Option<KeptTrajectory>)>> = jobs.iter().map(|_| Vec::new()).collect();
    for ((k, arena), run) in which.into_iter().zip(evaluate_many(runs, &plan.protocol)) {
        let (job, model) = (jobs[k], &models[k]);
        let kept = (job.seed == 1).then(|| KeptTrajectory {
            setting: job.setting,
            size: job.size,
            arena: arena.clone(),
            probes: run.summary.probe_units.unwrap_or_default(),
            rows: run.trajectory,
        });
        let record = RunRecord {
            setting: job.setting,
            size: job.size,
            reservoir_seed: job.seed,
            arena,
            nmse: model.file.training.nmse,
            train_seconds: model.file.training.seconds,
            summary: run.summary,
        };
        records[k].push((record, kept));
        bar.inc(1);
    }
    Ok(group
        .iter()
        .zip(jobs)
        .zip(models)
        .zip(records)
        .map(|(((&i, job), model), runs)| {
            let model = (job.seed == 1 && job.setting == Setting::Recna).then(|| (job.size, model.to_json()));
            (i, JobOutput { runs, model })
        })
        .collect())
}
