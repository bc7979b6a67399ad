//! `recna reproduce`: the paper's Table III (five runs for each of 100, 200,
//! 400 and 600 units, trained on E1 data and evaluated in E1), the 600-unit
//! models in E2 and E3 for generalization, and the paper's behaviour-column
//! setting beside RECNA's. Runs are spread over threads; every run's seeds
//! depend only on its place in the table, so results do not depend on the
//! thread count (training times do).
//!
//! [`plan`] checks the flags and lists the jobs, [`run`] trains and
//! evaluates them, [`report`] writes the tables and figures.

mod plan;
mod report;
mod run;

use crate::args::{ReservoirArgs, TeacherParamArgs};
use crate::commands::load_arena;
use crate::shard::{self, Shard};
use anyhow::{Context, Result};
use recna::collect::{collect, CollectConfig};
use recna::dataset::Dataset;
use recna::io::write_atomic;
use recna::model::TrainingSource;
use recna::protocol::ProtocolConfig;
use std::path::PathBuf;

/// `recna reproduce`.
#[derive(clap::Args, Clone, Debug)]
pub struct ReproduceArgs {
    /// The results folder.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Reservoir sizes (comma separated).
    #[arg(long, value_delimiter = ',', default_value = "100,200,400,600")]
    pub sizes: Vec<usize>,
    /// Runs (reservoir seeds 1..=runs) per size.
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
    /// Seed of the teacher data collection.
    #[arg(long, default_value_t = CollectConfig::default().seed)]
    pub data_seed: u64,
    /// Recorded steps per stage.
    #[arg(long, default_value_t = CollectConfig::default().steps_per_stage)]
    pub stage_steps: usize,
    /// Conditioning steps per teacher.
    #[arg(long, default_value_t = CollectConfig::default().conditioning_steps)]
    pub conditioning_steps: usize,
    /// Steps of each evaluation run.
    #[arg(long, default_value_t = ProtocolConfig::default().steps)]
    pub eval_steps: usize,
    /// The arena the demonstrations are recorded in and the models evaluated in.
    #[arg(long, default_value = "assets/arenas/e1.json")]
    pub train_arena: PathBuf,
    /// Arenas whose demonstrations are added to the training arena's (each
    /// with teachers conditioned there, same seed and lengths): RECNA's
    /// extension for more varied demonstrations. Evaluation stays in the
    /// training arena and the generalization arenas.
    #[arg(long, value_delimiter = ',')]
    pub extra_demo_arenas: Vec<PathBuf>,
    /// Arenas for the generalization runs of the largest size.
    #[arg(long, value_delimiter = ',', default_value = "assets/arenas/e2.json,assets/arenas/e3.json")]
    pub general_arenas: Vec<PathBuf>,
    /// Start poses per recorded stage (1 = the paper's single run; more is
    /// RECNA's extension for more varied demonstrations).
    #[arg(long, default_value_t = CollectConfig::default().start_poses)]
    pub start_poses: usize,
    /// Skip the ablation rows (the paper's behaviour column; plain least
    /// squares; one state through both stages).
    #[arg(long)]
    pub no_paper_rows: bool,
    /// `--shard K/N` and `--merge FILES`.
    #[command(flatten)]
    pub sharding: shard::ShardArgs,
    /// RECNA's reservoir and training settings.
    #[command(flatten)]
    pub reservoir: ReservoirArgs,
    /// The teachers' gate, generalization and approach range.
    #[command(flatten)]
    pub teacher: TeacherParamArgs,
}

/// Runs `recna reproduce`.
pub fn run(a: &ReproduceArgs) -> Result<()> {
    let plan = plan::Plan::new(a)?;
    let out = &a.out;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let train_arena = load_arena(&a.train_arena)?;
    let general: Vec<_> = a.general_arenas.iter().map(|p| load_arena(p)).collect::<Result<_>>()?;
    let cfg = CollectConfig {
        steps_per_stage: a.stage_steps,
        conditioning_steps: a.conditioning_steps,
        seed: a.data_seed,
        start_poses: a.start_poses,
        teacher: a.teacher.params()?,
        ..Default::default()
    };
    println!("collecting teacher data in {} (seed {})", train_arena.name, a.data_seed);
    let c = collect(&train_arena, &cfg)?;
    let mut demos = c.dataset.clone();
    let mut demo_names = vec![train_arena.name.clone()];
    for path in &a.extra_demo_arenas {
        let arena = load_arena(path)?;
        let extra = collect(&arena, &cfg)?;
        println!(
            "  extra demonstrations in {}: EE stage {} captures, {} collisions; TS stage {} captures, {} collisions",
            arena.name,
            extra.ee_stats.captures,
            extra.ee_stats.collisions,
            extra.ts_stats.captures,
            extra.ts_stats.collisions
        );
        demos.samples.extend(extra.dataset.samples);
        demo_names.push(arena.name.clone());
    }
    let demo_name = demo_names.join("+");
    let csv = demos.to_csv();
    drop(demos);
    // Train on exactly what a CSV round trip gives, as `recna train` would.
    let data = Dataset::from_csv(&csv, "teacher data")?;
    let data_file = out.join("data.csv");
    write_atomic(&data_file, csv.as_bytes())?;
    drop(csv);
    let curves =
        serde_json::json!({ "ee": c.ee_curve, "ts": c.ts_curve, "ee_stage": c.ee_stats, "ts_stage": c.ts_stats });
    write_atomic(&out.join("teacher_curves.json"), serde_json::to_string_pretty(&curves)?.as_bytes())?;
    println!(
        "  EE stage: {} captures, {} collisions; TS stage: {} captures, {} collisions",
        c.ee_stats.captures, c.ee_stats.collisions, c.ts_stats.captures, c.ts_stats.collisions
    );
    let inputs = run::Inputs {
        data_hash: data.hash_hex(),
        data: &data,
        source: TrainingSource { data_files: vec![data_file.display().to_string()], demo_arenas: demo_names },
        train_arena: train_arena.clone(),
        general: general.clone(),
        reservoir: &a.reservoir,
    };
    let fingerprint = {
        let settings = ReproduceArgs { out: PathBuf::new(), sharding: Default::default(), ..a.clone() };
        let arenas: Vec<_> = std::iter::once(&train_arena).chain(&general).collect();
        shard::fingerprint(&format!("{settings:?}"), &format!("{arenas:?}"))
    };
    // Shards share out the job groups (see `Plan::groups`).
    let groups = if a.sharding.merge.is_empty() {
        let results = run::run_jobs(&plan, &inputs, a.sharding.shard.unwrap_or(Shard::ALL))?;
        if let Some(k) = a.sharding.shard {
            let path = shard::write(out, k, &fingerprint, plan.groups.len(), results)?;
            println!("wrote {}", path.display());
            return Ok(());
        }
        results.into_iter().map(|(_, r)| r).collect()
    } else {
        shard::merge(&a.sharding.merge, &fingerprint, plan.groups.len())?
    };
    let outcome = run::outcome(run::job_outputs(groups), out)?;
    let cx = report::Subject {
        collection: &c,
        data: &data,
        demo_name: &demo_name,
        train_arena: &train_arena,
        general: &general,
        largest: plan.largest,
        reservoir: &a.reservoir,
    };
    report::write(out, &cx, &outcome)
}
