//! `recna reproduce`: the paper's Table III (five runs for each of 100, 200,
//! 400 and 600 units, trained on E1 data and evaluated in E1), the 600-unit
//! models in E2 and E3 for generalization, and the paper's behaviour-column
//! setting beside RECNA's. Runs are spread over threads; every run's seeds
//! depend only on its place in the table, so results do not depend on the
//! thread count (training times do).

use crate::commands::{load_arena, train_model, ReservoirArgs};
use crate::figures::{roughness, save, Figure};
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use recna::collect::{collect, CollectConfig};
use recna::dataset::Dataset;
use recna::model::{write_atomic, Model};
use recna::protocol::{evaluate, trajectory_csv, ProtocolConfig, RunSummary, TrajectoryRow};
use recna::recna::Recna;
use recna::training::TrainParams;
use recna::{Behavior, World};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Clone, Debug)]
pub struct ReproduceArgs {
    /// Reservoir sizes (comma separated).
    #[arg(long, value_delimiter = ',', default_value = "100,200,400,600")]
    pub sizes: Vec<usize>,
    /// Runs (reservoir seeds 1..=runs) per size.
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
    /// Seed of the teacher data collection.
    #[arg(long, default_value_t = 1)]
    pub data_seed: u64,
    /// Recorded steps per stage.
    #[arg(long, default_value_t = 22_500)]
    pub stage_steps: usize,
    /// Conditioning steps per teacher.
    #[arg(long, default_value_t = 30_000)]
    pub conditioning_steps: usize,
    /// Steps of each evaluation run.
    #[arg(long, default_value_t = 20_000)]
    pub eval_steps: usize,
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
    #[arg(long, default_value_t = 1)]
    pub start_poses: usize,
    /// Skip the ablation rows (the paper's behaviour column; plain least
    /// squares; one state through both stages).
    #[arg(long)]
    pub no_paper_rows: bool,
    #[command(flatten)]
    pub reservoir: ReservoirArgs,
}

/// One evaluated run.
#[derive(Clone, Debug, Serialize)]
struct RunRecord {
    setting: String,
    size: usize,
    reservoir_seed: u64,
    arena: String,
    nmse: f64,
    train_seconds: f64,
    summary: RunSummary,
}

/// One table row.
#[derive(Clone, Debug, Serialize)]
struct Row {
    setting: String,
    arena: String,
    size: usize,
    runs: usize,
    nmse: f64,
    train_seconds: f64,
    captures: f64,
    collisions: f64,
    correct_percent: f64,
}

/// A job's evaluated runs, each with its trajectory CSV when it is kept.
type JobOutput = Vec<(RunRecord, Option<Vec<TrajectoryRow>>)>;

struct Job {
    setting: Setting,
    size: usize,
    seed: u64,
}

/// Which settings a run uses: RECNA's defaults, or one of the paper's
/// settings put back (an ablation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Setting {
    Recna,
    /// The behaviour column drawn like the other inputs (±0.2, 80 % zeros).
    PaperColumn,
    /// Plain least squares (eq. 6), ridge factor 1e-8.
    PlainLeastSquares,
    /// One state through both stages, not restarted at the second.
    ContinuousState,
}

impl Setting {
    fn key(self) -> &'static str {
        match self {
            Setting::Recna => "recna",
            Setting::PaperColumn => "paper-behaviour-column",
            Setting::PlainLeastSquares => "plain-least-squares",
            Setting::ContinuousState => "continuous-state",
        }
    }

    fn label(key: &str) -> &'static str {
        match key {
            "recna" => "RECNA",
            "paper-behaviour-column" => "paper's behaviour column (±0.2)",
            "continuous-state" => "one state through both stages",
            _ => "plain least squares (ridge 1e-8)",
        }
    }

    fn args(self, base: &ReservoirArgs) -> ReservoirArgs {
        let mut a = base.clone();
        match self {
            Setting::Recna => {}
            Setting::PaperColumn => a.paper_behavior_column = true,
            Setting::PlainLeastSquares => a.ridge = 1e-8,
            Setting::ContinuousState => a.continuous_state = true,
        }
        a
    }
}

pub fn run(out: &Path, a: &ReproduceArgs) -> Result<()> {
    anyhow::ensure!(a.runs > 0 && !a.sizes.is_empty(), "--runs and --sizes must not be empty");
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let train_arena = load_arena(&a.train_arena)?;
    let general: Vec<_> = a.general_arenas.iter().map(|p| load_arena(p)).collect::<Result<_>>()?;
    let cfg = CollectConfig {
        steps_per_stage: a.stage_steps,
        conditioning_steps: a.conditioning_steps,
        seed: a.data_seed,
        start_poses: a.start_poses,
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
    // Train on exactly what a CSV round trip gives, as `recna train` would.
    let data = Dataset::from_csv(&csv, "teacher data")?;
    write_atomic(&out.join("data.csv"), csv.as_bytes())?;
    let curves =
        serde_json::json!({ "ee": c.ee_curve, "ts": c.ts_curve, "ee_stage": c.ee_stats, "ts_stage": c.ts_stats });
    write_atomic(&out.join("teacher_curves.json"), serde_json::to_string_pretty(&curves)?.as_bytes())?;
    println!(
        "  EE stage: {} captures, {} collisions; TS stage: {} captures, {} collisions",
        c.ee_stats.captures, c.ee_stats.collisions, c.ts_stats.captures, c.ts_stats.collisions
    );

    let largest = *a.sizes.iter().max().expect("non-empty");
    let mut jobs: Vec<Job> = Vec::new();
    for &size in &a.sizes {
        for k in 1..=a.runs as u64 {
            jobs.push(Job { setting: Setting::Recna, size, seed: k });
        }
    }
    if !a.no_paper_rows {
        for k in 1..=a.runs as u64 {
            jobs.push(Job { setting: Setting::PaperColumn, size: largest, seed: k });
            jobs.push(Job { setting: Setting::PlainLeastSquares, size: largest, seed: k });
            jobs.push(Job { setting: Setting::ContinuousState, size: largest, seed: k });
        }
    }
    let evals_per_job = |j: &Job| {
        if j.size == largest {
            1 + general.len()
        } else {
            1
        }
    };
    let total: usize = jobs.iter().map(evals_per_job).sum();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} runs  {elapsed} {msg}").expect("template"));
    let protocol = ProtocolConfig { steps: a.eval_steps, ..Default::default() };
    let results: Vec<Result<JobOutput>> = jobs
        .par_iter()
        .map(|job| {
            let args = job.setting.args(&a.reservoir);
            // One training per core already: each harvests on one thread.
            let train = TrainParams { single_thread: true, ..args.train_params() };
            let model = train_model(&data, &demo_name, args.params(job.size, job.seed), &train)?;
            let mut arenas = vec![train_arena.clone()];
            if job.size == largest {
                arenas.extend(general.iter().cloned());
            }
            let mut records = Vec::new();
            for arena in arenas {
                let world = World::new(arena.clone(), Default::default(), job.seed)?;
                let recna = Recna::new(model.reservoir.clone(), &model.readout);
                let run = evaluate(world, recna, &protocol, job.seed);
                let keep = (job.seed == 1).then_some(run.trajectory);
                records.push((
                    RunRecord {
                        setting: job.setting.key().into(),
                        size: job.size,
                        reservoir_seed: job.seed,
                        arena: arena.name.clone(),
                        nmse: model.file.training.nmse,
                        train_seconds: model.file.training.seconds,
                        summary: run.summary,
                    },
                    keep,
                ));
                bar.inc(1);
            }
            if job.seed == 1 && job.setting == Setting::Recna {
                save_model(out, &model, job.size)?;
            }
            Ok(records)
        })
        .collect();
    bar.finish_with_message("done");
    let mut records = Vec::new();
    let mut kept = Vec::new();
    for r in results {
        for (rec, traj) in r? {
            if let Some(t) = traj {
                let name = format!("trajectory-{}-{}-{}.csv", rec.setting, rec.size, rec.arena.to_lowercase());
                write_atomic(&out.join(name), trajectory_csv(&t).as_bytes())?;
                kept.push((rec.setting.clone(), rec.size, rec.arena.clone(), rec.summary.probe_units, t));
            }
            records.push(rec);
        }
    }
    let rows = table(&records);
    let mut md = markdown(&rows, &c.ee_stats, &c.ts_stats, &demo_name, &a.reservoir);
    let figures_dir = out.join("figures");
    std::fs::create_dir_all(&figures_dir).with_context(|| format!("creating {}", figures_dir.display()))?;
    let find = |arena: &str| kept.iter().find(|k| k.0 == "recna" && k.1 == largest && k.2 == arena);
    save(&figures_dir, "teacher-curves", &Figure::Curves { ee: &c.ee_curve, ts: &c.ts_curve })?;
    if let Some((_, _, _, probes, t)) = find(&train_arena.name) {
        let title = format!("Fig. 5: RECNA {largest} units in {}", train_arena.name);
        save(&figures_dir, "fig5-e1", &Figure::Trajectory { title: &title, arena: &train_arena, rows: t })?;
        save(&figures_dir, "fig6-states", &Figure::States { rows: t, probes: *probes })?;
        let teacher: Vec<f64> =
            data.samples.iter().filter(|s| s.behavior == 0).take(3000).map(|s| s.turn_deg).collect();
        let recna: Vec<f64> =
            t.iter().filter(|r| r.behavior == Behavior::Ee && !r.held).take(3000).map(|r| r.turn_deg).collect();
        save(&figures_dir, "fig8-outputs", &Figure::Outputs { teacher: &teacher, recna: &recna })?;
        let _ = writeln!(
            md,
            "\nTurning output over 3,000 EE steps (Fig. 8), mean |change per step|: teacher {:.2} deg, RECNA ({largest} units, seed 1) {:.2} deg.",
            roughness(&teacher),
            roughness(&recna)
        );
    }
    for g in &general {
        if let Some((_, _, _, _, t)) = find(&g.name) {
            let title = format!("Fig. 7: RECNA {largest} units (trained in {}) in {}", demo_name, g.name);
            save(
                &figures_dir,
                &format!("fig7-{}", g.name.to_lowercase()),
                &Figure::Trajectory { title: &title, arena: g, rows: t },
            )?;
        }
    }
    println!("\n{md}");
    write_atomic(&out.join("table.md"), md.as_bytes())?;
    write_atomic(&out.join("table.csv"), csv_table(&rows).as_bytes())?;
    write_atomic(
        &out.join("table.json"),
        serde_json::to_string_pretty(&serde_json::json!({ "rows": rows, "runs": records }))?.as_bytes(),
    )?;
    println!("wrote {0}/table.md, table.csv, table.json and {0}/figures/", out.display());
    Ok(())
}

fn save_model(out: &Path, model: &Model, size: usize) -> Result<()> {
    model.save(&out.join(format!("model-{size}.json")))?;
    Ok(())
}

fn table(records: &[RunRecord]) -> Vec<Row> {
    let mut keys: Vec<(String, String, usize)> = Vec::new();
    for r in records {
        let k = (r.setting.clone(), r.arena.clone(), r.size);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys.sort_by(|a, b| (&a.0 != "recna", &a.1, a.2).cmp(&(&b.0 != "recna", &b.1, b.2)));
    keys.into_iter()
        .map(|(setting, arena, size)| {
            let rs: Vec<&RunRecord> =
                records.iter().filter(|r| r.setting == setting && r.arena == arena && r.size == size).collect();
            let n = rs.len() as f64;
            let mean = |f: &dyn Fn(&RunRecord) -> f64| rs.iter().map(|r| f(r)).sum::<f64>() / n;
            Row {
                setting,
                arena,
                size,
                runs: rs.len(),
                nmse: mean(&|r| r.nmse),
                train_seconds: mean(&|r| r.train_seconds),
                captures: mean(&|r| r.summary.captures as f64),
                collisions: mean(&|r| r.summary.collisions as f64),
                correct_percent: 100.0 * mean(&|r| f64::from(u8::from(r.summary.correct))),
            }
        })
        .collect()
}

fn markdown(
    rows: &[Row],
    ee: &recna::collect::StageStats,
    ts: &recna::collect::StageStats,
    demos: &str,
    r: &ReservoirArgs,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| Setting | Arena | No. neurons (n_r) | Training NMSE | Training time (s) | No. target captures | No. collisions | Correct behavior |");
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|---:|");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.3} | {:.3} | {:.1} | {:.1} | {:.0} % |",
            Setting::label(&r.setting),
            r.arena,
            r.size,
            r.nmse,
            r.train_seconds,
            r.captures,
            r.collisions,
            r.correct_percent
        );
    }
    let _ = writeln!(
        s,
        "\nMeans over {} runs a row (20,000-step protocol runs unless changed), trained on demonstrations in {demos}. Teacher data in the training arena: EE stage {} captures, {} collisions; TS stage {} captures, {} collisions.",
        rows.first().map_or(0, |r| r.runs),
        ee.captures,
        ee.collisions,
        ts.captures,
        ts.collisions
    );
    let _ = writeln!(
        s,
        "RECNA rows: spectral radius {}, inputs and bias ±{} (p = {} each), behaviour column ±{} (density {}), leak {}, ridge factor {}, state {}.",
        r.spectral_radius,
        r.input_value,
        r.input_probability,
        r.behavior_scale,
        r.behavior_density,
        r.leak_rate,
        r.ridge,
        if r.continuous_state { "through both stages" } else { "from 0 at each stage" }
    );
    s
}

fn csv_table(rows: &[Row]) -> String {
    let mut s = String::from("setting,arena,n_r,runs,nmse,train_seconds,captures,collisions,correct_percent\n");
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{:.6},{:.6},{:.3},{:.3},{:.1}",
            r.setting, r.arena, r.size, r.runs, r.nmse, r.train_seconds, r.captures, r.collisions, r.correct_percent
        );
    }
    s
}
