//! The single-step commands: collect, train, eval, export-reservoir.

use anyhow::{Context, Result};
use recna::arena::Arena;
use recna::collect::{collect as run_collect, CollectConfig};
use recna::dataset::Dataset;
use recna::model::{write_atomic, Model};
use recna::protocol::{evaluate, trajectory_csv, ProtocolConfig};
use recna::recna::Recna;
use recna::reservoir::{Reservoir, ReservoirParams};
use recna::training::{train as fit, TrainParams};
use recna::World;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// Reservoir and training options shared by `train` and `reproduce`.
#[derive(clap::Args, Clone, Debug)]
pub struct ReservoirArgs {
    /// Target spectral radius of W.
    #[arg(long, default_value_t = 0.9)]
    pub spectral_radius: f64,
    /// Magnitude of the non-zero input and bias weights.
    #[arg(long, default_value_t = 0.2)]
    pub input_value: f64,
    /// Probability of each sign for an input or bias weight.
    #[arg(long, default_value_t = 0.1)]
    pub input_probability: f64,
    /// Magnitude of the behaviour input's weights (the paper: 0.2).
    #[arg(long, default_value_t = 3.0)]
    pub behavior_scale: f64,
    /// Non-zero fraction of the behaviour input's weights (the paper: 0.2).
    #[arg(long, default_value_t = 0.5)]
    pub behavior_density: f64,
    /// Leak rate in (0, 1].
    #[arg(long, default_value_t = 1.0)]
    pub leak_rate: f64,
    /// Ridge factor of the least-squares solve, relative to the mean diagonal
    /// of MᵀM (1e-8 is the paper's plain least squares, numerically guarded).
    #[arg(long, default_value_t = 0.02)]
    pub ridge: f64,
    /// Samples left out of the fit at the start of each run of the state.
    #[arg(long, default_value_t = 0)]
    pub washout: usize,
    /// Run one state through all the data, without restarting it from 0 at
    /// each recorded stage.
    #[arg(long)]
    pub continuous_state: bool,
    /// Use the paper's behaviour column (scale 0.2, density 0.2).
    #[arg(long)]
    pub paper_behavior_column: bool,
}

impl ReservoirArgs {
    pub fn params(&self, size: usize, seed: u64) -> ReservoirParams {
        let (behavior_scale, behavior_density) = if self.paper_behavior_column {
            (self.input_value, 2.0 * self.input_probability)
        } else {
            (self.behavior_scale, self.behavior_density)
        };
        ReservoirParams {
            size,
            seed,
            spectral_radius: self.spectral_radius,
            input_value: self.input_value,
            input_probability: self.input_probability,
            behavior_scale,
            behavior_density,
            leak_rate: self.leak_rate,
        }
    }

    pub fn train_params(&self) -> TrainParams {
        TrainParams {
            ridge: self.ridge,
            washout: self.washout,
            reset_each_stage: !self.continuous_state,
            single_thread: false,
        }
    }
}

pub fn load_arena(path: &Path) -> Result<Arc<Arena>> {
    Ok(Arc::new(Arena::load(path)?))
}

pub fn collect(
    arena: &Path,
    seed: u64,
    steps: usize,
    conditioning: usize,
    start_poses: usize,
    out: &Path,
    curves: Option<&Path>,
) -> Result<()> {
    anyhow::ensure!(steps > 0, "--steps must be at least 1");
    anyhow::ensure!(start_poses > 0, "--start-poses must be at least 1");
    let arena = load_arena(arena)?;
    let cfg = CollectConfig {
        steps_per_stage: steps,
        conditioning_steps: conditioning,
        seed,
        start_poses,
        ..Default::default()
    };
    let c = run_collect(&arena, &cfg)?;
    write_atomic(out, c.dataset.to_csv().as_bytes()).with_context(|| format!("writing {}", out.display()))?;
    if let Some(path) = curves {
        let json = serde_json::json!({ "ee": c.ee_curve, "ts": c.ts_curve });
        write_atomic(path, serde_json::to_string_pretty(&json)?.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    println!("arena {} seed {seed}: conditioning {conditioning} steps per teacher", arena.name);
    println!(
        "stage 1 (EE, behavior 0): {} steps, {} captures, {} collisions",
        c.ee_stats.steps, c.ee_stats.captures, c.ee_stats.collisions
    );
    println!(
        "stage 2 (TS, behavior 1): {} steps, {} captures, {} collisions",
        c.ts_stats.steps, c.ts_stats.captures, c.ts_stats.collisions
    );
    println!("wrote {} ({} samples, data hash {})", out.display(), c.dataset.samples.len(), c.dataset.hash_hex());
    Ok(())
}

/// Trains one model; returns it with the training seconds (harvest + solve).
pub fn train_model(data: &Dataset, arena_name: &str, params: ReservoirParams, train: &TrainParams) -> Result<Model> {
    let reservoir = Reservoir::generate(params)?;
    let t0 = Instant::now();
    let (readout, report) = fit(&reservoir, data, train)?;
    let seconds = t0.elapsed().as_secs_f64();
    Ok(Model::new(reservoir, readout, &report, train, arena_name, seconds, data.hash_hex()))
}

pub fn train(data: &[PathBuf], size: usize, seed: u64, args: &ReservoirArgs, out: &Path) -> Result<()> {
    let mut dataset = Dataset::default();
    for path in data {
        dataset.samples.extend(Dataset::load(path)?.samples);
    }
    let names: Vec<String> = data.iter().map(|p| p.display().to_string()).collect();
    let model = train_model(&dataset, &names.join("+"), args.params(size, seed), &args.train_params())?;
    model.save(out)?;
    let t = &model.file.training;
    println!(
        "trained n_r = {size} (seed {seed}) on {} samples: NMSE {:.4}, training {:.3} s (harvest + solve); checksum {}",
        t.samples, t.nmse, t.seconds, model.file.reservoir.checksum
    );
    println!("wrote {}", out.display());
    Ok(())
}

pub fn eval(model: &Path, arena: &Path, seed: u64, steps: usize, out: &Path) -> Result<()> {
    anyhow::ensure!(steps > 0, "--steps must be at least 1");
    let model = Model::load(model)?;
    let arena = load_arena(arena)?;
    let world = World::new(arena, Default::default(), seed)?;
    let mut recna = Recna::new(model.reservoir.clone(), &model.readout);
    // One run alone: the update may have both cores (the same bits).
    recna.use_two_threads();
    let cfg = ProtocolConfig { steps, ..Default::default() };
    let run = evaluate(world, recna, &cfg, seed);
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let summary = out.join("summary.json");
    write_atomic(&summary, serde_json::to_string_pretty(&run.summary)?.as_bytes())
        .with_context(|| format!("writing {}", summary.display()))?;
    let traj = out.join("trajectory.csv");
    write_atomic(&traj, trajectory_csv(&run.trajectory).as_bytes())
        .with_context(|| format!("writing {}", traj.display()))?;
    for p in &run.summary.phases {
        println!(
            "phase {} from step {}: {} captures, {} collisions{}",
            p.behavior.label(),
            p.first_step,
            p.captures,
            p.collisions,
            if p.stuck { ", STUCK" } else { "" }
        );
    }
    println!(
        "total: {} captures, {} collisions, correct: {}, trajectory hash {}",
        run.summary.captures, run.summary.collisions, run.summary.correct, run.summary.trajectory_hash
    );
    println!("wrote {} and {}", summary.display(), traj.display());
    Ok(())
}

pub fn export(model: &Path, out: &Path) -> Result<()> {
    let model = Model::load(model)?;
    let r = &model.reservoir;
    let json = serde_json::json!({
        "w": r.w_rows(),
        "w_in": r.w_in_rows(),
        "bias": r.bias(),
        "readout": [model.readout.weights],
    });
    write_atomic(out, serde_json::to_string(&json)?.as_bytes())
        .with_context(|| format!("writing {}", out.display()))?;
    println!("wrote {} (n_r = {})", out.display(), r.size());
    Ok(())
}
