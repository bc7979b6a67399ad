//! `recna generalize`: RECNA in arenas it has never seen. For each data seed
//! the teachers are conditioned and recorded in the training arena (E1) by
//! the default pipeline (`recna fit`'s); for each reservoir seed a model is
//! trained on those demonstrations; each model runs the paper's protocol in
//! E1, E2, E3 and a set of generated arenas: the validation set (generator
//! seeds 2000-2019) while choosing anything, the test set (3000-3019) once.
//! Runs go in parallel; every run's seeds depend only on its place in the
//! suite, so the tables do not depend on the thread count.

use crate::args::ReservoirArgs;
use crate::commands::{load_arena, train_dagger, Demonstrations};
use crate::figures::{save, Figure};
use crate::stats::{mean_interval, proportion_interval, Interval};
use crate::table;
use anyhow::{ensure, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use recna::arena::generate::{generate, GeneratorConfig};
use recna::arena::Arena;
use recna::collect::{collect, CollectConfig};
use recna::controller::TeacherPair;
use recna::dataset::Dataset;
use recna::model::TrainingSource;
use recna::protocol::{evaluate, ProtocolConfig, RunSummary, TrajectoryRow};
use recna::recna::Recna;
use recna::training::TrainParams;
use recna::World;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;

/// Which generated arenas the suite runs in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ArenaSet {
    /// Generator seeds 2000-2019: for choosing defaults and methods.
    Validation,
    /// Generator seeds 3000-3019: reported once, never used for a choice.
    Test,
}

impl ArenaSet {
    /// The first generator seed of the set.
    pub fn first_seed(self) -> u64 {
        match self {
            ArenaSet::Validation => 2000,
            ArenaSet::Test => 3000,
        }
    }
}

/// `recna generalize`.
#[derive(clap::Args, Clone, Debug)]
pub struct GeneralizeArgs {
    /// The results folder (`table.md`, `table.csv`, `runs.json`, `figures/`).
    #[arg(long)]
    pub out: PathBuf,
    /// Which generated arenas: the validation set (2000-) or the test set (3000-).
    #[arg(long, value_enum, default_value_t = ArenaSet::Test)]
    pub set: ArenaSet,
    /// How many generated arenas of the set.
    #[arg(long, default_value_t = 20)]
    pub arenas: u64,
    /// Reservoir sizes (comma separated).
    #[arg(long, value_delimiter = ',', default_value = "600")]
    pub sizes: Vec<usize>,
    /// Reservoir seeds 1..=N for each data seed.
    #[arg(long, default_value_t = 10)]
    pub reservoir_seeds: u64,
    /// Data seeds 1..=N (teachers' conditioning and recording).
    #[arg(long, default_value_t = 3)]
    pub data_seeds: u64,
    /// The arena of the demonstrations.
    #[arg(long, default_value = "assets/arenas/e1.json")]
    pub train_arena: PathBuf,
    /// Arena files evaluated beside the generated ones (comma separated).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "assets/arenas/e1.json,assets/arenas/e2.json,assets/arenas/e3.json"
    )]
    pub eval_arenas: Vec<PathBuf>,
    /// Steps of each protocol run.
    #[arg(long, default_value_t = ProtocolConfig::default().steps)]
    pub steps: usize,
    /// Rounds of DAgger after the one-shot fit (0: the paper's one-shot fit;
    /// see `recna fit --dagger-rounds`), in the training arena.
    #[arg(long, default_value_t = 0)]
    pub dagger_rounds: usize,
    /// Reservoir and training settings.
    #[command(flatten)]
    pub reservoir: ReservoirArgs,
}

/// One protocol run of the suite.
#[derive(Clone, Debug, Serialize)]
struct Record {
    size: usize,
    data_seed: u64,
    reservoir_seed: u64,
    summary: RunSummary,
}

/// One evaluated run: the arena's index in the suite, its record, and the
/// trajectory when it is kept for the figure.
type Evaluated = (usize, Record, Option<Vec<TrajectoryRow>>);

/// One (size, arena) row.
#[derive(Clone, Debug, Serialize)]
struct Row {
    size: usize,
    arena: String,
    runs: usize,
    correct: Interval,
    strict: Interval,
    captures: Interval,
    collisions: Interval,
}

fn row(size: usize, arena: &str, runs: &[&RunSummary]) -> Row {
    let f = |g: &dyn Fn(&RunSummary) -> f64| mean_interval(&runs.iter().map(|s| g(s)).collect::<Vec<_>>());
    Row {
        size,
        arena: arena.into(),
        runs: runs.len(),
        correct: proportion_interval(runs.iter().filter(|s| s.correct).count(), runs.len()),
        strict: proportion_interval(runs.iter().filter(|s| s.strict).count(), runs.len()),
        captures: f(&|s| s.captures as f64),
        collisions: f(&|s| s.collisions as f64),
    }
}

/// Runs the suite and writes its tables and figure.
pub fn run(a: &GeneralizeArgs) -> Result<()> {
    ensure!(a.steps > 0, "--steps must be at least 1");
    ensure!(a.reservoir_seeds > 0 && a.reservoir_seeds <= 1000, "--reservoir-seeds: 1 to 1,000");
    ensure!(a.data_seeds > 0 && a.data_seeds <= 100, "--data-seeds: 1 to 100");
    ensure!(a.arenas <= 1000, "--arenas: at most 1,000");
    ensure!(!a.sizes.is_empty(), "--sizes: at least one size");
    for &size in &a.sizes {
        a.reservoir.params(size, 1).validate().with_context(|| format!("--sizes {size}"))?;
    }
    let train_arena = load_arena(&a.train_arena)?;
    let mut arenas: Vec<Arc<Arena>> = a.eval_arenas.iter().map(|p| load_arena(p)).collect::<Result<_>>()?;
    let first = a.set.first_seed();
    for s in first..first + a.arenas {
        arenas
            .push(Arc::new(generate(s, &GeneratorConfig::default()).with_context(|| format!("generating arena {s}"))?));
    }
    let files = a.eval_arenas.len();
    let protocol = ProtocolConfig { steps: a.steps, ..Default::default() };
    println!("recording demonstrations in {} for data seeds 1..={}", train_arena.name, a.data_seeds);
    let data: Vec<(Dataset, TeacherPair)> = (1..=a.data_seeds)
        .into_par_iter()
        .map(|seed| -> Result<(Dataset, TeacherPair)> {
            let c = collect(&train_arena, &CollectConfig { seed, ..Default::default() })?;
            // What a CSV round trip gives, as `recna fit` trains on.
            let demos = Dataset::from_csv(&c.dataset.to_csv(), "the demonstrations")?;
            Ok((demos, TeacherPair { ee: c.ee_teacher, ts: c.ts_teacher }))
        })
        .collect::<Result<_>>()?;
    let jobs: Vec<(usize, u64, u64)> = a
        .sizes
        .iter()
        .flat_map(|&n| (1..=a.data_seeds).flat_map(move |d| (1..=a.reservoir_seeds).map(move |r| (n, d, r))))
        .collect();
    let bar = ProgressBar::new((jobs.len() * arenas.len()) as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs {elapsed}/{duration}").expect("a valid template"),
    );
    let train = TrainParams { single_thread: true, ..a.reservoir.train_params() };
    let results: Vec<Vec<Evaluated>> = jobs
        .par_iter()
        .map(|&(size, d, r)| -> Result<Vec<Evaluated>> {
            let source =
                TrainingSource { data_files: Vec::new(), demo_arenas: vec![a.train_arena.display().to_string()] };
            let (recorded, teachers) = &data[(d - 1) as usize];
            let demos = Demonstrations { data: recorded, teachers, arena: &train_arena, source };
            let (model, _) = train_dagger(&demos, a.reservoir.params(size, r), &train, a.dagger_rounds, false)?;
            let mut out = Vec::new();
            for (k, arena) in arenas.iter().enumerate() {
                let world = World::new(arena.clone(), Default::default(), r)?;
                let run = evaluate(world, Recna::new(model.reservoir.clone(), &model.readout), &protocol, r);
                let keep = (d == 1 && r == 1 && size == a.sizes[0]).then_some(run.trajectory);
                out.push((k, Record { size, data_seed: d, reservoir_seed: r, summary: run.summary }, keep));
                bar.inc(1);
            }
            Ok(out)
        })
        .collect::<Result<_>>()?;
    bar.finish_and_clear();
    let records: Vec<Evaluated> = results.into_iter().flatten().collect();
    let mut rows = Vec::new();
    for &size in &a.sizes {
        let pick = |keep: &dyn Fn(usize) -> bool| {
            records
                .iter()
                .filter(|(k, rec, _)| rec.size == size && keep(*k))
                .map(|(_, rec, _)| &rec.summary)
                .collect::<Vec<_>>()
        };
        for (k, arena) in arenas.iter().enumerate().take(files) {
            rows.push(row(size, &arena.name, &pick(&|j| j == k)));
        }
        if a.arenas > 0 {
            let label = format!("{} generated ({:?}, {}-{})", a.arenas, a.set, first, first + a.arenas - 1);
            rows.push(row(size, &label, &pick(&|j| j >= files)));
        }
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let md = markdown(&rows, a, &train_arena.name);
    println!("{md}");
    let runs: Vec<&Record> = records.iter().map(|(_, r, _)| r).collect();
    let per_arena: Vec<Row> = (0..arenas.len())
        .map(|k| {
            let summaries: Vec<&RunSummary> = records
                .iter()
                .filter(|(j, rec, _)| *j == k && rec.size == a.sizes[0])
                .map(|(_, rec, _)| &rec.summary)
                .collect();
            row(a.sizes[0], &arenas[k].name, &summaries)
        })
        .collect();
    let json = serde_json::json!({ "set": a.set, "rows": rows, "per_arena": per_arena, "runs": runs });
    table::write_suite(&a.out, &md, &csv(&rows), &json)?;
    let kept: Vec<(&Arena, &[TrajectoryRow])> =
        records.iter().filter_map(|(k, _, t)| t.as_deref().map(|t| (arenas[*k].as_ref(), t))).skip(files).collect();
    if !kept.is_empty() {
        let dir = a.out.join("figures");
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let title = format!("RECNA {} units (data seed 1, reservoir seed 1) in the {:?} arenas", a.sizes[0], a.set);
        save(&dir, "arena-grid", &Figure::Grid { title: &title, panels: &kept })?;
    }
    println!("wrote {0}/table.md, table.csv, runs.json and figures/", a.out.display());
    Ok(())
}

fn markdown(rows: &[Row], a: &GeneralizeArgs, train: &str) -> String {
    let headers =
        ["n_r", "Arena", "Runs", "Correct (95 % CI)", "Strict (≤ 1 collision)", "Captures a run", "Collisions a run"];
    let cells: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                r.size.to_string(),
                r.arena.clone(),
                r.runs.to_string(),
                r.correct.show_percent(),
                r.strict.show_percent(),
                r.captures.show(1),
                r.collisions.show(2),
            ]
        })
        .collect();
    let mut s = table::markdown(&headers, "rlrrrrr", &cells);
    let _ = writeln!(
        s,
        "\nRECNA trained by the default pipeline on demonstrations in {train} only (data seeds 1..={}, reservoir seeds 1..={} for each; {} DAgger rounds), each model run through the protocol ({} steps) with noise seed = its reservoir seed. Means with Student's t 95 % intervals; correct and strict with Wilson's.",
        a.data_seeds, a.reservoir_seeds, a.dagger_rounds, a.steps
    );
    s
}

fn csv(rows: &[Row]) -> String {
    let headers = [
        "n_r",
        "arena",
        "runs",
        "correct",
        "correct_lo",
        "correct_hi",
        "strict",
        "captures",
        "collisions",
        "collisions_lo",
        "collisions_hi",
    ];
    let cells: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                r.size.to_string(),
                r.arena.clone(),
                r.runs.to_string(),
                format!("{:.4}", r.correct.mean),
                format!("{:.4}", r.correct.lo),
                format!("{:.4}", r.correct.hi),
                format!("{:.4}", r.strict.mean),
                format!("{:.3}", r.captures.mean),
                format!("{:.3}", r.collisions.mean),
                format!("{:.3}", r.collisions.lo),
                format!("{:.3}", r.collisions.hi),
            ]
        })
        .collect();
    table::csv(&headers, &cells)
}
