//! The single-step commands: collect, train, eval, arena, export-reservoir.

use crate::args::{ArenaArgs, CollectArgs, DaggerArgs, EvalArgs, ExportArgs, FitArgs, TrainArgs};
use crate::memory::{count, Need, DATA_CSV_ROW_BYTES, TRAJECTORY_CSV_ROW_BYTES};
use crate::teachers::choose_teachers;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use recna::arena::generate::{generate, generate_json, GeneratorConfig};
use recna::arena::{Arena, ObstacleSpec};
use recna::collect::{collect as run_collect, condition, CollectConfig, Collection};
use recna::controller::TeacherPair;
use recna::dataset::{Dataset, Sample};
use recna::episode::Driver;
use recna::imitation::{labelled_rollout, RolloutStarts};
use recna::io::write_atomic;
use recna::model::{DaggerInfo, Model, TrainingSource};
use recna::protocol::{evaluate_driver, trajectory_csv, ProtocolConfig, TrajectoryRow};
use recna::recna::Recna;
use recna::reservoir::{ParamError, Reservoir, ReservoirParams};
use recna::teacher::Drive;
use recna::training::{data_warnings, train_with_progress, TrainParams, TrainProgress};
use recna::World;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Loads an arena, shared between runs.
pub fn load_arena(path: &Path) -> Result<Arc<Arena>> {
    Ok(Arc::new(Arena::load(path)?))
}

/// Bytes a recorded sample takes while collecting: the row, its copy in the
/// stage's buffer, and its CSV text.
pub fn sample_bytes() -> u64 {
    2 * count(std::mem::size_of::<Sample>()) + DATA_CSV_ROW_BYTES
}

/// Bytes an evaluation step takes: the trajectory row and its CSV text.
pub fn trajectory_row_bytes() -> u64 {
    count(std::mem::size_of::<TrajectoryRow>()) + TRAJECTORY_CSV_ROW_BYTES
}

/// Bytes of the conditioning curves per conditioning step (two teachers,
/// two `u64` counters a block of 1,000 steps, rounded up to one byte).
pub const CURVE_BYTES_PER_STEP: u64 = 1;

/// Checks that collecting `stage_steps` per stage (two stages, `arenas`
/// times) and conditioning `conditioning_steps` fits in memory.
pub fn check_collect_memory(
    steps_flag: &str,
    stage_steps: usize,
    conditioning_flag: &str,
    conditioning_steps: usize,
    arenas: u64,
) -> Result<()> {
    let rows = count(stage_steps).saturating_mul(2).saturating_mul(arenas);
    Need::default()
        .add(steps_flag, rows, sample_bytes())
        .add(conditioning_flag, count(conditioning_steps).saturating_mul(arenas), CURVE_BYTES_PER_STEP)
        .check()
}

/// `recna collect`.
pub fn collect(a: &CollectArgs) -> Result<()> {
    anyhow::ensure!(a.steps > 0, "--steps must be at least 1");
    anyhow::ensure!(a.start_poses > 0, "--start-poses must be at least 1");
    anyhow::ensure!(
        a.turn_noise.is_finite() && (0.0..=90.0).contains(&a.turn_noise),
        "--turn-noise must be a standard deviation in [0, 90] degrees, not {}",
        a.turn_noise
    );
    check_collect_memory("--steps", a.steps, "--conditioning-steps", a.conditioning_steps, 1)?;
    let arena = load_arena(&a.arena)?;
    let cfg = CollectConfig {
        steps_per_stage: a.steps,
        conditioning_steps: a.conditioning_steps,
        seed: a.seed,
        start_poses: a.start_poses,
        turn_noise_deg: a.turn_noise,
        teacher: a.teacher.params()?,
        ..Default::default()
    };
    let c = run_collect(&arena, &cfg)?;
    write_atomic(&a.out, c.dataset.to_csv().as_bytes()).with_context(|| format!("writing {}", a.out.display()))?;
    if let Some(path) = &a.curves {
        let json = serde_json::json!({ "ee": c.ee_curve, "ts": c.ts_curve });
        write_atomic(path, serde_json::to_string_pretty(&json)?.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    println!("arena {} seed {}: conditioning {} steps per teacher", arena.name, a.seed, a.conditioning_steps);
    print_stages(&c);
    println!("wrote {} ({} samples, data hash {})", a.out.display(), c.dataset.samples.len(), c.dataset.hash_hex());
    Ok(())
}

/// Bytes the reservoir of `size` units needs while it is drawn: the f64 draw
/// of W, the Schur decomposition's working copies, the f32 W and MᵀM.
pub fn reservoir_bytes(size: usize) -> Option<u64> {
    count(size).checked_mul(count(size))?.checked_mul(48)
}

/// A spinner on stderr that ticks by itself (hidden when stderr is not a
/// terminal), for a step that gives no progress of its own.
fn spinner(msg: String) -> ProgressBar {
    let bar = ProgressBar::new_spinner();
    bar.set_style(ProgressStyle::with_template("{spinner} {msg} {elapsed}").expect("template"));
    bar.set_message(msg);
    bar.enable_steady_tick(Duration::from_millis(120));
    bar
}

/// Trains one model, showing the progress of each slow step (drawing the
/// reservoir, harvesting, solving) on stderr when `show_progress`.
pub fn train_model(
    data: &Dataset,
    source: TrainingSource,
    params: ReservoirParams,
    train: &TrainParams,
    show_progress: bool,
) -> Result<Model> {
    let drawing =
        show_progress.then(|| spinner(format!("drawing the {0}x{0} reservoir and its spectral radius", params.size)));
    // The data's hash (for the model file) on a second core meanwhile.
    let (reservoir, data_hash) = draw_while(params, || data.hash_hex());
    let reservoir = reservoir?;
    if let Some(d) = drawing {
        d.finish_and_clear();
    }
    fit_model(reservoir, data_hash, data, source, train, show_progress)
}

/// [`train_model`] once the reservoir is drawn and the data hashed.
fn fit_model(
    reservoir: Reservoir,
    data_hash: String,
    data: &Dataset,
    source: TrainingSource,
    train: &TrainParams,
    show_progress: bool,
) -> Result<Model> {
    let params = reservoir.params;
    let bar = if show_progress { ProgressBar::new(count(data.samples.len())) } else { ProgressBar::hidden() };
    bar.set_style(ProgressStyle::with_template("{msg} {bar:40} {pos}/{len} samples {elapsed}").expect("template"));
    bar.set_message("harvesting states");
    let solving = std::sync::OnceLock::new();
    let t0 = Instant::now();
    let result = train_with_progress(&reservoir, data, train, &|p| match p {
        TrainProgress::Harvest { done, .. } => bar.set_position(count(done)),
        TrainProgress::Solve => {
            bar.finish_and_clear();
            if show_progress {
                let _ = solving.set(spinner(format!("solving the readout ({} weights)", params.size + 1)));
            }
        }
        _ => {}
    });
    let seconds = t0.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if let Some(s) = solving.get() {
        s.finish_and_clear();
    }
    let (readout, report) = result?;
    Ok(Model::trained(reservoir, readout, &report, train, source, seconds, data_hash))
}

/// Draws the reservoir of `params` while `meanwhile` runs on another thread
/// (the draw needs nothing from it), and returns both.
fn draw_while<T: Send>(
    params: ReservoirParams,
    meanwhile: impl FnOnce() -> T + Send,
) -> (Result<Reservoir, ParamError>, T) {
    std::thread::scope(|s| {
        let other = s.spawn(meanwhile);
        let reservoir = Reservoir::generate(params);
        (reservoir, other.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)))
    })
}

/// Models of reservoirs with one W for several (reservoir parameters,
/// training settings) pairs, each the model [`train_model`] gives (the same
/// bits; no progress shown), harvested on the calling thread (for callers
/// that run one training per core). `jobs[k]` is the k-th model's; every
/// parameter set must have the first one's W (size, seed, spectral radius).
/// W's spectral radius is found once; `data_hash` is the data's
/// [`Dataset::hash_hex`], which a caller with many calls hashes once. The harvests
/// are shared where that changes no timing that a table reports as a
/// model's own: the first job's fit (RECNA's row) is harvested alone, with
/// the jobs that differ from it only in the ridge, and every other fit
/// (other input weights, one state through both stages) shares its passes
/// over W with the rest, a one-state fit going on from the end of the first
/// fit's first stage ([`recna::training::train_together`]). Each model's
/// training seconds are its part's harvest plus its own solve.
pub fn train_models(
    data: &Dataset,
    data_hash: &str,
    source: &TrainingSource,
    jobs: &[(ReservoirParams, TrainParams)],
) -> Result<Vec<Model>> {
    let Some(&(first, _)) = jobs.first() else { return Ok(Vec::new()) };
    let drawn = Reservoir::generate(first)?;
    // One fit for each (parameters, settings but the ridge): its jobs.
    let mut fits: Vec<(ReservoirParams, TrainParams, Vec<usize>)> = Vec::new();
    for (k, &(params, train)) in jobs.iter().enumerate() {
        let key = TrainParams { ridge: 0.0, ..train };
        match fits.iter_mut().find(|f| f.0 == params && f.1 == key) {
            Some(f) => f.2.push(k),
            None => fits.push((params, key, vec![k])),
        }
    }
    // The other reservoirs take the first's scale factor (W's spectral
    // radius is not searched again: the same stream draws the same W) and
    // read its copy of W.
    let mut reservoirs: Vec<(ReservoirParams, Reservoir)> = vec![(first, drawn)];
    for (params, _, _) in &fits {
        if !reservoirs.iter().any(|r| r.0 == *params) {
            let r = Reservoir::with_scale(*params, reservoirs[0].1.scale_factor).context("the reservoir flags")?;
            anyhow::ensure!(r.shares_w(&reservoirs[0].1), "train_models: {params:?} has another W than {first:?}");
            reservoirs.push((*params, r.reading_w_of(&reservoirs[0].1)));
        }
    }
    let reservoir_of = |p: &ReservoirParams| &reservoirs.iter().find(|r| r.0 == *p).expect("drawn above").1;
    let as_fits = |part: &[(ReservoirParams, TrainParams, Vec<usize>)]| -> Vec<recna::training::Fit> {
        part.iter()
            .map(|(p, train, ks)| (reservoir_of(p), *train, ks.iter().map(|&k| jobs[k].1.ridge).collect()))
            .collect()
    };
    let (alone, shared) = fits.split_at(1);
    // When each part's harvest began (the second's announced by a harvest of
    // 0 samples) and each solve.
    let (first_solves, then_start, then_solves) = (Mutex::new(Vec::new()), Mutex::new(None), Mutex::new(Vec::new()));
    let t0 = Instant::now();
    let (first_fits, then_fits) = recna::training::train_together(
        data,
        &as_fits(alone),
        &as_fits(shared),
        &|p| {
            if p == TrainProgress::Solve {
                first_solves.lock().expect("not poisoned").push(Instant::now());
            }
        },
        &|p| match p {
            TrainProgress::Solve => then_solves.lock().expect("not poisoned").push(Instant::now()),
            TrainProgress::Harvest { done: 0, .. } => *then_start.lock().expect("not poisoned") = Some(Instant::now()),
            _ => {}
        },
    )?;
    let end = Instant::now();
    let then_start = then_start.into_inner().expect("not poisoned").unwrap_or(end);
    let mut models: Vec<Option<Model>> = jobs.iter().map(|_| None).collect();
    // Each model's seconds: its part's harvest (start to first solve) and its
    // own solve (to the next solve, or to the part's end).
    let parts = [
        (alone, first_fits, first_solves.into_inner().expect("not poisoned"), t0, then_start),
        (shared, then_fits, then_solves.into_inner().expect("not poisoned"), then_start, end),
    ];
    for (part, solved, solves, start, stop) in parts {
        let mut solve = 0;
        for ((_, _, ks), fit) in part.iter().zip(solved) {
            for (&k, (readout, report)) in ks.iter().zip(fit) {
                let harvest = solves[0] - start;
                let took = solves.get(solve + 1).copied().unwrap_or(stop) - solves[solve];
                solve += 1;
                let (params, train) = &jobs[k];
                models[k] = Some(Model::trained(
                    reservoir_of(params).clone(),
                    readout,
                    &report,
                    train,
                    source.clone(),
                    (harvest + took).as_secs_f64(),
                    data_hash.to_string(),
                ));
            }
        }
    }
    Ok(models.into_iter().map(|m| m.expect("every job trained")).collect())
}

/// `recna train`.
pub fn train(a: &TrainArgs) -> Result<()> {
    let params = checked_params(a.params.params(a.reservoir, a.seed))?;
    // A file that cannot be opened is reported at once, before any drawing.
    if a.data.iter().any(|p| std::fs::File::open(p).is_err()) {
        load_and_hash(&a.data)?;
    }
    // The reservoir needs nothing from the data: it is drawn on one core
    // while the other reads and hashes the files.
    let drawing =
        spinner(format!("reading the data; drawing the {0}x{0} reservoir and its spectral radius", params.size));
    let (reservoir, loaded) = draw_while(params, || load_and_hash(&a.data));
    drawing.finish_and_clear();
    let (dataset, data_hash) = loaded?;
    let reservoir = reservoir.context("--reservoir and the reservoir flags")?;
    let train = a.params.train_params();
    let names: Vec<String> = a.data.iter().map(|p| p.display().to_string()).collect();
    for w in data_warnings(&dataset, &train, a.reservoir) {
        eprintln!("warning: {}: {w}", names.join(", "));
    }
    let taught = dataset.samples.iter().filter(|s| s.behavior == 2).count();
    anyhow::ensure!(
        taught == 0 || a.taught_behavior.is_some(),
        "{}: {taught} rows have behavior 2 (a taught behaviour): name it with --taught-behavior NAME",
        names.join(", ")
    );
    if taught == 0 {
        if let Some(name) = &a.taught_behavior {
            eprintln!("warning: {}: no rows have behavior 2, so `{name}` is never demonstrated", names.join(", "));
        }
    }
    let source = TrainingSource { data_files: names, demo_arenas: Vec::new() };
    let model = fit_model(reservoir, data_hash, &dataset, source, &train, true).with_context(|| {
        format!("training on {}", a.data.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))
    })?;
    let model = model
        .with_taught_behavior(a.taught_behavior.as_deref())
        .map_err(|e| anyhow::anyhow!("--taught-behavior: {e}"))?;
    save_trained(&model, &a.out)
}

/// The data files, concatenated in order, and their hash (the model file's).
fn load_and_hash(paths: &[PathBuf]) -> Result<(Dataset, String)> {
    let mut dataset = Dataset::default();
    for path in paths {
        dataset.samples.extend(Dataset::load(path)?.samples);
    }
    let hash = dataset.hash_hex();
    Ok((dataset, hash))
}

/// What the teachers recorded, and where: the input of [`train_dagger`].
pub struct Demonstrations<'a> {
    /// The recorded stages (at CSV precision).
    pub data: &'a Dataset,
    /// The teachers that recorded them (they label the DAgger rounds).
    pub teachers: &'a TeacherPair,
    /// The arena they were recorded in (the DAgger rounds run there).
    pub arena: &'a Arc<Arena>,
    /// What the model file says it was trained on.
    pub source: TrainingSource,
}

/// Trains on the demonstrations, then runs `dagger.rounds` rounds of DAgger in `arena`: the
/// model drives the paper's protocol with `teachers` labelling (the noise
/// seed, and with `dagger.starts` > 1 the start poses' seed, is 1000 times
/// the reservoir seed plus the round), the labelled moving steps join the
/// data (at CSV precision, as the demonstrations) and the readout is fitted
/// again. Returns the last model and the data it was fitted on.
pub fn train_dagger(
    demos: &Demonstrations,
    params: ReservoirParams,
    train: &TrainParams,
    dagger: &DaggerArgs,
    show_progress: bool,
) -> Result<(Model, Dataset)> {
    dagger.validate()?;
    let (teachers, source) = (demos.teachers, &demos.source);
    let generated = dagger
        .arenas
        .iter()
        .map(|&g| {
            let arena = generate(g, &GeneratorConfig::default()).with_context(|| format!("--dagger-arenas {g}"))?;
            Ok(Arc::new(arena))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut data = demos.data.clone();
    let mut model = train_model(&data, source.clone(), params, train, show_progress)?;
    for round in 1..=dagger.rounds {
        let seed = params.seed.wrapping_mul(1000).wrapping_add(round as u64);
        let arena = if generated.is_empty() { demos.arena } else { &generated[(round - 1) % generated.len()] };
        let world = World::new(arena.clone(), Default::default(), seed)?;
        let recna = Recna::new(model.reservoir.clone(), &model.readout);
        let first = data.samples.last().map_or(0, |s| s.step + 1);
        let starts = RolloutStarts { poses: dagger.starts, seed };
        let samples = labelled_rollout(world, recna, teachers.clone(), &ProtocolConfig::default(), first, starts)
            .with_context(|| format!("DAgger round {round}: the start poses in {}", arena.name))?;
        let new = Dataset { samples };
        data.samples.extend(Dataset::from_csv(&new.to_csv(), "a labelled rollout")?.samples);
        model = train_model(&data, source.clone(), params, train, show_progress)
            .with_context(|| format!("refitting after DAgger round {round}"))?;
        if show_progress {
            println!(
                "DAgger round {round} (in {}): {} samples, NMSE {:.4}",
                arena.name,
                data.samples.len(),
                model.file.training.nmse
            );
        }
    }
    if dagger.rounds > 0 {
        model.file.training.dagger =
            Some(DaggerInfo { rounds: dagger.rounds, starts: dagger.starts, arenas: dagger.arenas.clone() });
    }
    Ok((model, data))
}

/// The two recorded stages' totals.
fn print_stages(c: &Collection) {
    println!(
        "stage 1 (EE, behavior 0): {} steps, {} captures, {} collisions",
        c.ee_stats.steps, c.ee_stats.captures, c.ee_stats.collisions
    );
    println!(
        "stage 2 (TS, behavior 1): {} steps, {} captures, {} collisions",
        c.ts_stats.steps, c.ts_stats.captures, c.ts_stats.collisions
    );
}

/// The reservoir settings of `train` and `fit` (`params`, from
/// [`crate::args::ReservoirArgs::params`] or `pipeline_params`), checked,
/// and refused before anything is drawn when the reservoir cannot fit in
/// memory.
fn checked_params(params: ReservoirParams) -> Result<ReservoirParams> {
    params.validate().context("--reservoir and the reservoir flags")?;
    if let Some(bytes) = reservoir_bytes(params.size) {
        Need::default().add("--reservoir", 1, bytes).check()?;
    }
    Ok(params)
}

/// Writes a trained model and says what it is.
fn save_trained(model: &Model, out: &Path) -> Result<()> {
    model.save(out)?;
    let (p, t) = (&model.file.reservoir.params, &model.file.training);
    println!(
        "trained n_r = {} (seed {}) on {} samples: NMSE {:.4}, training {:.3} s (harvest + solve); checksum {}",
        p.size, p.seed, t.samples, t.nmse, t.seconds, model.file.reservoir.checksum
    );
    println!("wrote {}", out.display());
    Ok(())
}

/// `recna fit`: the whole default pipeline in one command: choose the
/// teacher pair (conditioned from naive in the arena; with
/// `--teacher-candidates 1` the data seed's own), record the two stages
/// there, train, and run the DAgger rounds.
pub fn fit(a: &FitArgs) -> Result<()> {
    let params = checked_params(a.params.pipeline_params(a.reservoir, a.seed))?;
    a.dagger.validate()?;
    a.teachers.validate()?;
    let arena = load_arena(&a.arena)?;
    let steps = ProtocolConfig::default().steps;
    if a.teachers.teacher_candidates > 1 {
        let (first, last) = a.teachers.teacher_select_arenas;
        println!(
            "choosing the teacher pair of data seed {} among {} (conditioned in {}, each run through the protocol in \
             generated arenas {first}-{last})",
            a.data_seed, a.teachers.teacher_candidates, arena.name
        );
    }
    let choice = choose_teachers(&arena, a.data_seed, &a.teachers, steps)?;
    for line in choice.lines(a.data_seed) {
        println!("  {line}");
    }
    let cfg = CollectConfig { seed: choice.seed, ..Default::default() };
    println!(
        "conditioning the teachers in {} ({} steps each) and recording 2 x {} steps (collect seed {})",
        arena.name, cfg.conditioning_steps, cfg.steps_per_stage, choice.seed
    );
    let c = run_collect(&arena, &cfg)?;
    print_stages(&c);
    // Train on exactly what a CSV round trip gives (readings at 6 decimals),
    // as `recna collect` + `recna train` and `recna reproduce` do.
    let data = Dataset::from_csv(&c.dataset.to_csv(), "the demonstrations")?;
    let train = a.params.pipeline_train_params();
    for w in data_warnings(&data, &train, a.reservoir) {
        eprintln!("warning: {}: {w}", a.arena.display());
    }
    let source = TrainingSource { data_files: Vec::new(), demo_arenas: vec![a.arena.display().to_string()] };
    let teachers = TeacherPair { ee: c.ee_teacher.clone(), ts: c.ts_teacher.clone() };
    let demos = Demonstrations { data: &data, teachers: &teachers, arena: &arena, source };
    let (mut model, _) = train_dagger(&demos, params, &train, &a.dagger, true)
        .with_context(|| format!("training on the demonstrations in {}", a.arena.display()))?;
    model.file.training.teacher_choice = choice.info(a.data_seed, &a.teachers);
    save_trained(&model, &a.out)
}

/// `recna eval`.
pub fn eval(a: &EvalArgs) -> Result<()> {
    anyhow::ensure!(a.steps > 0, "--steps must be at least 1");
    Need::default().add("--steps", count(a.steps), trajectory_row_bytes()).check()?;
    let arena = load_arena(&a.arena)?;
    let driver = match &a.model {
        Some(path) => {
            let model = Model::load(path)?;
            anyhow::ensure!(
                a.behavior != Some(recna::Behavior::Taught) || model.behavior_name(2).is_some(),
                "{}: --behavior taught: the model has no taught behaviour (its behaviors are {:?})",
                path.display(),
                model.file.behaviors
            );
            let mut recna = Recna::new(model.reservoir.clone(), &model.readout);
            // One run alone: the update may have both cores (the same bits).
            recna.use_two_threads();
            Driver::Recna(Box::new(recna))
        }
        None => {
            let at = load_arena(&a.condition_arena)?;
            let cfg = CollectConfig { seed: a.seed, ..Default::default() };
            println!(
                "conditioning the teachers in {} ({} steps each, seed {})",
                at.name, cfg.conditioning_steps, a.seed
            );
            let pair = TeacherPair {
                ee: condition(&at, Drive::Explore, &cfg)?.0,
                ts: condition(&at, Drive::SeekTargets, &cfg)?.0,
            };
            Driver::Teachers(Box::new(pair))
        }
    };
    let world = World::new(arena, Default::default(), a.seed)?;
    let cfg = match a.behavior {
        // One phase of one behaviour.
        Some(b) => ProtocolConfig { steps: a.steps, switch_every: a.steps, first: b, ..Default::default() },
        None => ProtocolConfig { steps: a.steps, ..Default::default() },
    };
    let run = evaluate_driver(world, driver, &cfg, a.seed);
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let summary = a.out.join("summary.json");
    write_atomic(&summary, serde_json::to_string_pretty(&run.summary)?.as_bytes())
        .with_context(|| format!("writing {}", summary.display()))?;
    let traj = a.out.join("trajectory.csv");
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
        "total: {} captures, {} collisions, correct: {}, strict: {}, trajectory hash {}",
        run.summary.captures,
        run.summary.collisions,
        run.summary.correct,
        run.summary.strict,
        run.summary.trajectory_hash
    );
    println!("wrote {} and {}", summary.display(), traj.display());
    Ok(())
}

/// `recna arena`.
pub fn arena(a: &ArenaArgs) -> Result<()> {
    let cfg = a.config()?;
    let g = generate_json(a.seed, &cfg)?;
    let mut text = g.json;
    text.push('\n');
    write_atomic(&a.out, text.as_bytes()).with_context(|| format!("writing {}", a.out.display()))?;
    // The first four obstacles are the walls.
    let inner = &g.spec.obstacles[4..];
    let boxes = inner.iter().filter(|o| matches!(o, ObstacleSpec::Box(_))).count();
    println!(
        "wrote {} ({}: {} x {} d.u. room, boxes {}, polygons {}, corridor >= {} d.u., start ({}, {}), 2 targets)",
        a.out.display(),
        g.arena.name,
        g.width_du,
        g.height_du,
        boxes,
        inner.len() - boxes,
        cfg.corridor_du,
        g.arena.start.position.x,
        g.arena.start.position.y,
    );
    Ok(())
}

/// `recna export-reservoir`.
pub fn export(a: &ExportArgs) -> Result<()> {
    let model = Model::load(&a.model)?;
    let r = &model.reservoir;
    let mut json = serde_json::json!({
        "w": r.w_rows(),
        "w_in": r.w_in_rows(),
        "bias": r.bias(),
        "readout": [model.readout.weights],
        // What a colour input reads for a target (obstacles -1, nothing 0).
        "target_input": r.params.target_input,
        // The largest distance input (1: no cap).
        "distance_cap": r.params.distance_cap,
        // The proximity coding's length (0: a distance input reads d;
        // otherwise exp(-d / proximity)).
        "proximity": r.params.proximity,
    });
    if let Some(c) = model.readout.contact {
        // The readout's term for the touch sensor (not a reservoir input).
        json["contact_input"] = serde_json::to_value(c)?;
    }
    write_atomic(&a.out, serde_json::to_string(&json)?.as_bytes())
        .with_context(|| format!("writing {}", a.out.display()))?;
    println!("wrote {} (n_r = {})", a.out.display(), r.size());
    Ok(())
}
