//! `recna generalize`: RECNA in arenas it has never seen. For each data seed
//! the teachers are conditioned and recorded in the training arena (E1) by
//! the default pipeline (`recna fit`'s); for each reservoir seed a model is
//! trained on those demonstrations; each model runs the paper's protocol in
//! E1, E2, E3 and a set of generated arenas: the validation set (generator
//! seeds 2000-2019) while choosing anything, the test set (3000-3019) once.
//! Runs go in parallel; every run's seeds depend only on its place in the
//! suite, so the tables do not depend on the thread count.

use crate::args::DaggerArgs;
use crate::args::ReservoirArgs;
use crate::commands::{load_arena, train_dagger, Demonstrations};
use crate::shard::{self, Shard};
use crate::teachers::choose_teachers;
use anyhow::{ensure, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use recna::arena::generate::{generate, GeneratorConfig};
use recna::arena::Arena;
use recna::baselines::{LinearPolicy, Mlp, MlpConfig};
use recna::collect::{collect, record, CollectConfig};
use recna::controller::{Behavior, TeacherPair};
use recna::dataset::Dataset;
use recna::episode::Driver;
use recna::model::TrainingSource;
use recna::protocol::{evaluate_many, ProtocolConfig, RunSummary, TrajectoryRow};
use recna::recna::Recna;
use recna::reservoir::ReservoirParams;
use recna::training::TrainParams;
use recna::World;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::Arc;

mod report;
use report::report;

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

/// How the controller of a suite row is made. Every method learns from
/// demonstrations in the training arena only.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The paper's one-shot fit: RECNA on the recorded stages (the pipeline's
    /// reservoir settings, targets read at `--target-input`).
    OneShot,
    /// One-shot, then `--dagger-rounds` rounds of DAgger in the training arena.
    Dagger,
    /// RECNA on noise-injected stages (DART): the recording teacher's
    /// executed turn perturbed by N(0, `--turn-noise`²), its intended turn recorded.
    Dart,
    /// RECNA on more varied stages in the training arena: twice as long, each
    /// from 5 start poses (the first the arena's, then seeded random ones).
    Varied,
    /// Beyond the paper (domain randomisation): the training arena's stages
    /// plus stages of 5,625 steps a behaviour in each of the generated
    /// arenas 1500-1503 (training seeds), with the same teachers.
    Randomized,
    /// The paper's settings all at once: its behaviour column, plain least
    /// squares (ridge 1e-8) and one state through both stages.
    PaperLiteral,
    /// A reservoir without recurrent weights (W = 0: no memory).
    NoRecurrence,
    /// A linear readout of the 35 inputs alone (no reservoir).
    LinearInputs,
    /// An MLP with one hidden layer of 64 tanh units, backpropagation.
    Mlp1,
    /// An MLP with two hidden layers of 64 tanh units, backpropagation.
    Mlp2,
    /// The teacher pair itself (the ceiling): the teachers that recorded
    /// the demonstrations drive, one run for each reservoir seed's noise seed.
    Teachers,
}

impl Method {
    /// The method's name on the command line, in tables and in records.
    pub(super) fn name(self) -> String {
        use clap::ValueEnum;
        self.to_possible_value().expect("no method is hidden").get_name().to_string()
    }

    /// The demonstrations this method learns from.
    fn demos(self) -> Demos {
        match self {
            Method::Dart => Demos::Dart,
            Method::Varied => Demos::Varied,
            Method::Randomized => Demos::Randomized,
            _ => Demos::Plain,
        }
    }

    /// Whether the row has a reservoir (a size).
    fn has_reservoir(self) -> bool {
        !matches!(self, Method::LinearInputs | Method::Mlp1 | Method::Mlp2 | Method::Teachers)
    }

    /// Whether the row is RECNA with the pipeline's reservoir settings (and
    /// so its target input), not the paper-literal row's.
    pub(super) fn fits_reservoir_pipeline(self) -> bool {
        self.has_reservoir() && self != Method::PaperLiteral
    }
}

/// The kinds of demonstrations the methods use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Demos {
    Plain,
    Dart,
    Varied,
    Randomized,
}

/// Generator seeds of the randomised demonstrations' arenas (within the
/// training range 1000-1999).
pub(super) const RANDOMIZED_ARENAS: std::ops::Range<u64> = 1500..1504;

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
    /// The methods compared (comma separated; see `--help` of each value).
    /// The default, `dagger`, is the default pipeline (`recna fit`'s).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "dagger")]
    pub methods: Vec<Method>,
    /// DAgger of the `dagger` method (see `recna fit --dagger-rounds`).
    #[command(flatten)]
    pub dagger: crate::args::DaggerArgs,
    /// Standard deviation of the executed-turn noise of the `dart` method, degrees.
    #[arg(long, default_value_t = 5.0)]
    pub turn_noise: f64,
    /// `--teacher-candidates` and `--teacher-select-arenas` (see `recna fit`).
    #[command(flatten)]
    pub teachers: crate::args::TeacherChoiceArgs,
    /// `--shard K/N` and `--merge FILES`.
    #[command(flatten)]
    pub sharding: shard::ShardArgs,
    /// Reservoir and training settings.
    #[command(flatten)]
    pub reservoir: ReservoirArgs,
}

/// One protocol run of the suite.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct Record {
    method: Method,
    size: usize,
    data_seed: u64,
    reservoir_seed: u64,
    summary: RunSummary,
}

/// One evaluated run: the arena's index in the suite, its record, and the
/// trajectory when it is kept for the figure.
pub(super) type Evaluated = (usize, Record, Option<Vec<TrajectoryRow>>);

/// The demonstrations of one kind and data seed, and the teachers that
/// recorded them.
struct Recorded {
    demos: Demos,
    data_seed: u64,
    data: Dataset,
    teachers: TeacherPair,
}

/// Records the demonstrations of `kind` for data seed `data_seed` in `arena`
/// with the teachers of collect seed `seed` (the data seed's own, or the one
/// [`choose_teachers`] chose for it).
fn record_demos(a: &GeneralizeArgs, arena: &Arc<Arena>, kind: Demos, data_seed: u64, seed: u64) -> Result<Recorded> {
    let turn_noise = a.turn_noise;
    let plain = CollectConfig { seed, ..Default::default() };
    let cfg = match kind {
        Demos::Plain | Demos::Randomized => plain,
        Demos::Dart => CollectConfig { turn_noise_deg: turn_noise, ..plain },
        Demos::Varied => CollectConfig { steps_per_stage: 2 * plain.steps_per_stage, start_poses: 5, ..plain },
    };
    let c = collect(arena, &cfg)?;
    let mut teachers = TeacherPair { ee: c.ee_teacher, ts: c.ts_teacher };
    let mut samples = c.dataset.samples;
    if kind == Demos::Randomized {
        let steps = plain.steps_per_stage / 4;
        for g in RANDOMIZED_ARENAS {
            let other = Arc::new(generate(g, &GeneratorConfig::default()).with_context(|| format!("arena {g}"))?);
            let cfg = CollectConfig { seed: seed * 10_000 + g, ..plain };
            for (teacher, behavior) in [(&mut teachers.ee, Behavior::Ee), (&mut teachers.ts, Behavior::Ts)] {
                let first = samples.last().map_or(0, |s| s.step + 1);
                record(&other, teacher, behavior, steps, first, &cfg, &mut samples)?;
            }
        }
    }
    // What a CSV round trip gives, as `recna fit` trains on.
    let data = Dataset::from_csv(&Dataset { samples }.to_csv(), "the demonstrations")?;
    Ok(Recorded { demos: kind, data_seed, data, teachers })
}

/// A job's fitted controller, from which each run gets a fresh driver.
enum Trained {
    Recna(Box<recna::model::Model>),
    Linear(LinearPolicy),
    Mlp(Mlp),
    Teachers(Box<TeacherPair>),
}

impl Trained {
    /// A driver in its starting state (zero reservoir state, teachers'
    /// short-term state reset).
    fn driver(&self) -> Driver {
        match self {
            Trained::Recna(m) => Driver::Recna(Box::new(Recna::new(m.reservoir.clone(), &m.readout))),
            Trained::Linear(p) => Driver::Custom(Box::new(p.clone())),
            Trained::Mlp(p) => Driver::Custom(Box::new(p.clone())),
            Trained::Teachers(pair) => {
                let mut pair = pair.as_ref().clone();
                pair.ee.reset_state();
                pair.ts.reset_state();
                Driver::Teachers(Box::new(pair))
            }
        }
    }
}

/// The controller of one suite job.
fn build(
    a: &GeneralizeArgs,
    method: Method,
    size: usize,
    seed: u64,
    rec: &Recorded,
    train_arena: &Arc<Arena>,
) -> Result<Trained> {
    let train = TrainParams { single_thread: true, ..a.reservoir.pipeline_train_params() };
    let source = TrainingSource { data_files: Vec::new(), demo_arenas: vec![a.train_arena.display().to_string()] };
    let demos = Demonstrations { data: &rec.data, teachers: &rec.teachers, arena: train_arena, source };
    let params = a.reservoir.pipeline_params(size, seed);
    let recna = |params: ReservoirParams, train: &TrainParams, dagger: &DaggerArgs| -> Result<Trained> {
        Ok(Trained::Recna(Box::new(train_dagger(&demos, params, train, dagger, false)?.0)))
    };
    let none = &DaggerArgs::NONE;
    match method {
        Method::OneShot | Method::Dart | Method::Varied | Method::Randomized => recna(params, &train, none),
        Method::Dagger => recna(params, &train, &a.dagger),
        Method::PaperLiteral => {
            let paper = ReservoirParams::paper(size, seed);
            recna(
                paper,
                &TrainParams { ridge: 1e-8, reset_each_stage: false, output_gain: 1.0, contact_after: 0, ..train },
                none,
            )
        }
        Method::NoRecurrence => recna(ReservoirParams { spectral_radius: 0.0, ..params }, &train, none),
        Method::LinearInputs => Ok(Trained::Linear(LinearPolicy::fit(&rec.data, train.ridge)?)),
        Method::Mlp1 | Method::Mlp2 => {
            let layers = if method == Method::Mlp1 { 1 } else { 2 };
            Ok(Trained::Mlp(Mlp::fit(&rec.data, &MlpConfig::new(layers, seed))?))
        }
        Method::Teachers => Ok(Trained::Teachers(Box::new(rec.teachers.clone()))),
    }
}

/// A job of the suite: (method, size, data seed, reservoir seed).
pub(super) type Job = (Method, usize, u64, u64);

/// Runs the suite (or a shard of it, or merges the shards) and writes its
/// tables and figure.
pub fn run(a: &GeneralizeArgs) -> Result<()> {
    ensure!(a.steps > 0, "--steps must be at least 1");
    ensure!(a.reservoir_seeds > 0 && a.reservoir_seeds <= 1000, "--reservoir-seeds: 1 to 1,000");
    ensure!(a.data_seeds > 0 && a.data_seeds <= 100, "--data-seeds: 1 to 100");
    ensure!(a.arenas <= 1000, "--arenas: at most 1,000");
    ensure!(!a.sizes.is_empty(), "--sizes: at least one size");
    ensure!(!a.methods.is_empty(), "--methods: at least one method");
    a.dagger.validate()?;
    a.teachers.validate()?;
    ensure!(
        a.turn_noise.is_finite() && (0.0..=90.0).contains(&a.turn_noise),
        "--turn-noise must be a standard deviation in [0, 90] degrees, not {}",
        a.turn_noise
    );
    for &size in &a.sizes {
        a.reservoir.pipeline_params(size, 1).validate().with_context(|| format!("--sizes {size}"))?;
    }
    // A method or size named twice runs once.
    let mut a = a.clone();
    let mut seen = Vec::new();
    a.methods.retain(|m| {
        !seen.contains(m) && {
            seen.push(*m);
            true
        }
    });
    let mut seen = Vec::new();
    a.sizes.retain(|n| {
        !seen.contains(n) && {
            seen.push(*n);
            true
        }
    });
    let a = &a;
    let train_arena = load_arena(&a.train_arena)?;
    let mut arenas: Vec<Arc<Arena>> = a.eval_arenas.iter().map(|p| load_arena(p)).collect::<Result<_>>()?;
    let first = a.set.first_seed();
    for s in first..first + a.arenas {
        arenas
            .push(Arc::new(generate(s, &GeneratorConfig::default()).with_context(|| format!("generating arena {s}"))?));
    }
    let mut jobs: Vec<Job> = Vec::new();
    for &m in &a.methods {
        let sizes: &[usize] = if m.has_reservoir() { &a.sizes } else { &[0] };
        for &n in sizes {
            for d in 1..=a.data_seeds {
                jobs.extend((1..=a.reservoir_seeds).map(|r| (m, n, d, r)));
            }
        }
    }
    let fingerprint = {
        let settings = GeneralizeArgs { out: PathBuf::new(), sharding: Default::default(), ..a.clone() };
        let all: Vec<&Arena> = std::iter::once(train_arena.as_ref()).chain(arenas.iter().map(|x| x.as_ref())).collect();
        shard::fingerprint(&format!("{settings:?}"), &format!("{all:?}"))
    };
    let per_job: Vec<Vec<Evaluated>> = if a.sharding.merge.is_empty() {
        let mine = a.sharding.shard.unwrap_or(Shard::ALL);
        let results = run_jobs(a, &jobs, mine, &train_arena, &arenas)?;
        if let Some(k) = a.sharding.shard {
            let path = shard::write(&a.out, k, &fingerprint, jobs.len(), results)?;
            println!(
                "wrote {} ({} of the suite's {} jobs)",
                path.display(),
                jobs.iter().enumerate().filter(|(i, _)| k.owns(*i)).count(),
                jobs.len()
            );
            return Ok(());
        }
        results.into_iter().map(|(_, r)| r).collect()
    } else {
        shard::merge(&a.sharding.merge, &fingerprint, jobs.len())?
    };
    let records: Vec<Evaluated> = per_job.into_iter().flatten().collect();
    report(a, &jobs, &records, &arenas, &train_arena.name)
}

/// Records the demonstrations the shard's jobs need, trains their
/// controllers and runs them in every arena; returns (job index, its runs).
fn run_jobs(
    a: &GeneralizeArgs,
    jobs: &[Job],
    mine: Shard,
    train_arena: &Arc<Arena>,
    arenas: &[Arc<Arena>],
) -> Result<Vec<(usize, Vec<Evaluated>)>> {
    let protocol = ProtocolConfig { steps: a.steps, ..Default::default() };
    let jobs: Vec<(usize, Job)> = jobs.iter().copied().enumerate().filter(|(i, _)| mine.owns(*i)).collect();
    let mut needed: Vec<(Demos, u64)> = jobs.iter().map(|(_, (m, _, d, _))| (m.demos(), *d)).collect();
    needed.sort_by_key(|&(k, d)| (k as u8, d));
    needed.dedup();
    println!("recording demonstrations in {} for data seeds 1..={}", train_arena.name, a.data_seeds);
    // One choice of teacher pair a data seed, whatever demonstrations it records.
    let mut seeds: Vec<u64> = needed.iter().map(|&(_, d)| d).collect();
    seeds.sort_unstable();
    seeds.dedup();
    let chosen: Vec<(u64, u64)> = seeds
        .par_iter()
        .map(|&d| {
            let choice = choose_teachers(train_arena, d, &a.teachers, a.steps)?;
            Ok((d, choice.seed, choice.lines(d)))
        })
        .collect::<Result<Vec<_>>>()?
        .into_iter()
        .map(|(d, seed, lines)| {
            for line in lines {
                println!("  {line}");
            }
            (d, seed)
        })
        .collect();
    let collect_seed = |d: u64| chosen.iter().find(|c| c.0 == d).map_or(d, |c| c.1);
    let recorded: Vec<Recorded> = needed
        .into_par_iter()
        .map(|(k, d)| record_demos(a, train_arena, k, d, collect_seed(d)))
        .collect::<Result<_>>()?;
    let bar = ProgressBar::new((jobs.len() * arenas.len()) as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs {elapsed}/{duration}").expect("a valid template"),
    );
    let results: Vec<(usize, Vec<Evaluated>)> = jobs
        .par_iter()
        .map(|&(i, (method, size, d, r))| -> Result<(usize, Vec<Evaluated>)> {
            let rec = recorded
                .iter()
                .find(|x| x.demos == method.demos() && x.data_seed == d)
                .expect("every kind and data seed was recorded");
            let trained = build(a, method, size, r, rec, train_arena)
                .with_context(|| format!("{} (size {size}, data seed {d}, seed {r})", method.name()))?;
            // Every arena in lockstep (RECNA's state updates two by two).
            let runs = arenas
                .iter()
                .map(|arena| Ok((World::new(arena.clone(), Default::default(), r)?, trained.driver(), r)))
                .collect::<Result<Vec<_>>>()?;
            let mut out = Vec::new();
            for (k, run) in evaluate_many(runs, &protocol).into_iter().enumerate() {
                let keep = (d == 1 && r == 1 && method == a.methods[0] && (size == a.sizes[0] || size == 0))
                    .then_some(run.trajectory);
                out.push((k, Record { method, size, data_seed: d, reservoir_seed: r, summary: run.summary }, keep));
            }
            bar.inc(arenas.len() as u64);
            Ok((i, out))
        })
        .collect::<Result<_>>()?;
    bar.finish_and_clear();
    Ok(results)
}
