//! The commands' flags. Every default comes from the core's `Default`s
//! (`CollectConfig`, `ProtocolConfig`, `ReservoirParams`, `TrainParams`), so
//! each is written once.

use anyhow::{Context, Result};
use recna::arena::generate::GeneratorConfig;
use recna::collect::CollectConfig;
use recna::protocol::ProtocolConfig;
use recna::reservoir::ReservoirParams;
use recna::teacher::TeacherParams;
use recna::training::TrainParams;
use std::path::PathBuf;

/// The seed of an evaluation run's world (sensor noise) when none is given.
pub const DEFAULT_EVAL_SEED: u64 = 1;

/// DAgger rounds of the default pipeline (`recna fit`, the `dagger` method of
/// `recna generalize`), chosen on the validation arenas (2000-2019, 600 runs
/// a row; README, "Methods"): first 3 rounds from the arena's start, 41 %
/// [37, 45] correct against 34 % [31, 38] for the one-shot fit; then, with
/// [`DEFAULT_DAGGER_STARTS`] start poses a round, 5 rounds 53 % [49, 57]
/// against 48 % for 3 rounds and 53 % for 8 (a tie goes to fewer rounds).
pub const DEFAULT_DAGGER_ROUNDS: usize = 5;

/// Start poses of each DAgger round's rollout in the default pipeline:
/// chosen on the validation arenas (2000-2019, 600 runs a row), where with 3
/// rounds 10 start poses a round gave 48 % [44, 52] correct runs and 18 %
/// stuck against 42 % [38, 46] and 32 % stuck from the arena's start alone
/// (README, "Methods").
pub const DEFAULT_DAGGER_STARTS: usize = 10;

/// The DAgger rounds of the default pipeline (`recna fit`, the `dagger`
/// method of `recna generalize`).
#[derive(clap::Args, Clone, Debug)]
pub struct DaggerArgs {
    /// Rounds of DAgger after the one-shot fit (0: the paper's one-shot fit):
    /// the model drives the protocol in the arena, the teachers label every
    /// frame, the labels join the data, the readout is fitted again. The
    /// default, 5, was chosen on the validation arenas (README, "Methods").
    #[arg(long = "dagger-rounds", id = "dagger_rounds", value_name = "ROUNDS", default_value_t = DEFAULT_DAGGER_ROUNDS)]
    pub rounds: usize,
    /// Start poses of each round's protocol rollout: 1 starts at the arena's
    /// start pose only; N > 1 moves the robot to a random free pose (any
    /// heading) after each 1/N of the protocol, so RECNA also drives, and the
    /// teachers label, the states that follow a start facing a wall. The
    /// default, 10, was chosen on the validation arenas (README, "Methods").
    #[arg(long = "dagger-starts", id = "dagger_starts", value_name = "N", default_value_t = DEFAULT_DAGGER_STARTS)]
    pub starts: usize,
    /// Beyond the paper: the rounds' rollouts run in these generated arenas
    /// (`recna arena --seed N`, training seeds 1000-1999; comma separated;
    /// round r in the ((r - 1) mod count)-th) instead of the demonstrations'
    /// arena, so RECNA meets, and the teachers label, the walls and corners
    /// of arenas it was not shown.
    #[arg(long = "dagger-arenas", id = "dagger_arenas", value_name = "SEEDS", value_delimiter = ',')]
    pub arenas: Vec<u64>,
}

impl DaggerArgs {
    /// No DAgger: the paper's one-shot fit.
    pub const NONE: DaggerArgs = DaggerArgs { rounds: 0, starts: 1, arenas: Vec::new() };

    /// Refuses counts no run needs (they would only cost time).
    pub fn validate(&self) -> Result<()> {
        anyhow::ensure!(self.rounds <= 20, "--dagger-rounds: at most 20, not {}", self.rounds);
        anyhow::ensure!(
            (1..=1_000).contains(&self.starts),
            "--dagger-starts: 1 to 1,000 start poses a round, not {}",
            self.starts
        );
        if let Some(bad) = self.arenas.iter().find(|s| !(1000..2000).contains(*s)) {
            anyhow::bail!(
                "--dagger-arenas: {bad} is not a training arena's seed (1000-1999; 2000-2099 are the validation \
                 arenas and 3000-3099 the test arenas, which no training may see)"
            );
        }
        Ok(())
    }
}

/// Teacher pairs the default pipeline chooses among for a data seed (`recna
/// fit`, `recna generalize`), chosen on the validation arenas (2000-2019, 600
/// runs a row, paired; README, "Methods"): with 5 DAgger rounds of 10 start
/// poses, the best of 5 pairs gave 63 % [59, 67] correct runs and 57 % strict
/// against 53 % and 46 % for the data seed's own pair.
pub const DEFAULT_TEACHER_CANDIDATES: u64 = 5;

/// Which teacher pair records the demonstrations and labels DAgger's rounds
/// (`recna fit`, `recna generalize`).
#[derive(clap::Args, Clone, Debug)]
pub struct TeacherChoiceArgs {
    /// Teacher pairs (1 to 20) conditioned for data seed d (collect seeds d,
    /// d + 1000, d + 2000, ...); each runs the paper's protocol in the selection arenas,
    /// and the one with the most strict-correct runs (ties: the most correct,
    /// then the first) records the demonstrations and labels DAgger. 1: the
    /// data seed's own pair, no choice (the paper's). The default, 5, was
    /// chosen on the validation arenas (README, "Methods").
    #[arg(long, default_value_t = DEFAULT_TEACHER_CANDIDATES)]
    pub teacher_candidates: u64,
    /// Generator seeds of the arenas the pairs are chosen in, FIRST-LAST:
    /// from the training range (1000-1999), never the validation or test sets.
    #[arg(long, default_value = "1000-1009", value_parser = crate::teachers::parse_range)]
    pub teacher_select_arenas: (u64, u64),
}

impl TeacherChoiceArgs {
    /// Refuses a count of 0 or above 20, and selection arenas outside the
    /// training range.
    pub fn validate(&self) -> Result<()> {
        anyhow::ensure!(
            (1..=20).contains(&self.teacher_candidates),
            "--teacher-candidates: 1 to 20, not {}",
            self.teacher_candidates
        );
        let (first, last) = self.teacher_select_arenas;
        anyhow::ensure!(
            first >= 1000 && last <= 1999,
            "--teacher-select-arenas {first}-{last}: choose among the training arenas 1000-1999, never the \
             validation (2000-) or test (3000-) sets"
        );
        Ok(())
    }
}

/// The teachers' two settings chosen on validation (`docs/teacher.md`) and
/// the range of the approach reflex, as flags, so that a suite can measure
/// the teachers with any of them off.
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct TeacherParamArgs {
    /// How much the aversion blocking a direction takes from its attraction
    /// in the teachers' motor map (0: none, the teachers before 2026-12-21).
    #[arg(long, default_value_t = TeacherParams::default().attraction_gate)]
    pub attraction_gate: f64,
    /// Width, in sensor steps, of the stimulus generalization of the EE
    /// teacher's aversive conditioning (0: each sensor learns alone, the
    /// teachers before 2026-12-21).
    #[arg(long, default_value_t = TeacherParams::default().explore_generalization)]
    pub explore_generalization: f64,
    /// Range of the TS teacher's innate approach reflex, in reading units
    /// (0.06 = 18 d.u.; 0: no approach reflex, only contact reflexes).
    #[arg(long, default_value_t = TeacherParams::default().approach_range)]
    pub approach_range: f64,
}

impl TeacherParamArgs {
    /// The teachers' parameters with these three; a bad value is an error
    /// naming its flag.
    pub fn params(&self) -> Result<TeacherParams> {
        anyhow::ensure!(
            self.attraction_gate.is_finite() && (0.0..=100.0).contains(&self.attraction_gate),
            "--attraction-gate must be in [0, 100], not {}",
            self.attraction_gate
        );
        anyhow::ensure!(
            self.explore_generalization.is_finite() && (0.0..=1000.0).contains(&self.explore_generalization),
            "--explore-generalization must be a width in [0, 1000] sensor steps, not {}",
            self.explore_generalization
        );
        anyhow::ensure!(
            self.approach_range.is_finite() && (0.0..=1.0).contains(&self.approach_range),
            "--approach-range must be a reading in [0, 1], not {}",
            self.approach_range
        );
        Ok(TeacherParams {
            attraction_gate: self.attraction_gate,
            explore_generalization: self.explore_generalization,
            approach_range: self.approach_range,
            ..Default::default()
        })
    }
}

/// `recna collect`.
#[derive(clap::Args, Clone, Debug)]
pub struct CollectArgs {
    /// The arena (JSON).
    #[arg(long)]
    pub arena: PathBuf,
    /// Seed of the teachers and the sensor noise.
    #[arg(long, default_value_t = CollectConfig::default().seed)]
    pub seed: u64,
    /// Recorded steps per stage.
    #[arg(long, default_value_t = CollectConfig::default().steps_per_stage)]
    pub steps: usize,
    /// Conditioning steps per teacher.
    #[arg(long, default_value_t = CollectConfig::default().conditioning_steps)]
    pub conditioning_steps: usize,
    /// The data file (CSV) to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Start poses per recorded stage (1 = the paper's single run).
    #[arg(long, default_value_t = CollectConfig::default().start_poses)]
    pub start_poses: usize,
    /// Noise injected into the recording teacher's executed turn (standard
    /// deviation, degrees; its intended turn is recorded: DART). 0 = the paper's recording.
    #[arg(long, default_value_t = CollectConfig::default().turn_noise_deg)]
    pub turn_noise: f64,
    /// Also write the conditioning curves (collisions and captures per 1,000 steps) as JSON.
    #[arg(long)]
    pub curves: Option<PathBuf>,
    #[command(flatten)]
    pub teacher: TeacherParamArgs,
}

/// `recna train`.
#[derive(clap::Args, Clone, Debug)]
pub struct TrainArgs {
    /// Collected data (CSV); several files (repeated or comma separated)
    /// are concatenated in order, each stage a run of the state.
    #[arg(long, required = true, value_delimiter = ',')]
    pub data: Vec<PathBuf>,
    /// Reservoir size n_r.
    #[arg(long, default_value_t = ReservoirParams::default().size)]
    pub reservoir: usize,
    /// Seed of the reservoir's random draw.
    #[arg(long, default_value_t = ReservoirParams::default().seed)]
    pub seed: u64,
    /// The model file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// The name of a third behaviour, taught by demonstration alone: the
    /// data's rows with `behavior` 2 (its behaviour input is -1). The model
    /// file is then version 3.
    #[arg(long, value_name = "NAME")]
    pub taught_behavior: Option<String>,
    /// Reservoir and training settings.
    #[command(flatten)]
    pub params: ReservoirArgs,
}

/// `recna eval`.
#[derive(clap::Args, Clone, Debug)]
pub struct EvalArgs {
    /// The model file (RECNA drives).
    #[arg(long, required_unless_present = "teacher", conflicts_with = "teacher")]
    pub model: Option<PathBuf>,
    /// Let the conditioned teacher pair drive instead of a model (the EE
    /// teacher while EE is selected, the TS teacher while TS is), conditioned
    /// from naive with the collect defaults and this run's seed.
    #[arg(long)]
    pub teacher: bool,
    /// The arena the teachers are conditioned in (with --teacher).
    #[arg(long, requires = "teacher", default_value = "assets/arenas/e1.json")]
    pub condition_arena: PathBuf,
    /// The arena (JSON).
    #[arg(long)]
    pub arena: PathBuf,
    /// Seed of the world's sensor noise.
    #[arg(long, default_value_t = DEFAULT_EVAL_SEED)]
    pub seed: u64,
    /// Steps of the protocol run.
    #[arg(long, default_value_t = ProtocolConfig::default().steps)]
    pub steps: usize,
    /// Run one behaviour for all the steps (ee, ts, or taught: a version 3
    /// model's third) instead of the paper's protocol.
    #[arg(long)]
    pub behavior: Option<recna::Behavior>,
    /// The folder for `summary.json` and `trajectory.csv`.
    #[arg(long)]
    pub out: PathBuf,
}

/// `recna export-reservoir`.
#[derive(clap::Args, Clone, Debug)]
pub struct ExportArgs {
    /// The model file.
    #[arg(long)]
    pub model: PathBuf,
    /// The JSON file to write.
    #[arg(long)]
    pub out: PathBuf,
}

/// `recna arena`.
#[derive(clap::Args, Clone, Debug)]
pub struct ArenaArgs {
    /// Seed of the arena's random draw (same seed and flags, same file).
    #[arg(long)]
    pub seed: u64,
    /// The arena file (JSON) to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Inner room size in d.u., `WxH`; each side a number or a range `MIN-MAX` drawn per arena
    /// (e.g. `200-300x150-200`).
    #[arg(long, default_value_t = size_flag(&GeneratorConfig::default()))]
    pub size: String,
    /// Number of axis-aligned boxes, `N` or `MIN-MAX`.
    #[arg(long, default_value_t = count_flag(GeneratorConfig::default().boxes))]
    pub boxes: String,
    /// Number of convex polygons, `N` or `MIN-MAX`.
    #[arg(long, default_value_t = count_flag(GeneratorConfig::default().polygons))]
    pub polygons: String,
    /// Least gap between obstacles, and between an obstacle and a wall, d.u. (at least twice the
    /// robot's diameter).
    #[arg(long, default_value_t = GeneratorConfig::default().corridor_du)]
    pub corridor: f64,
    /// The two targets' least distance apart, as a fraction of the room's diagonal, in [0, 1)
    /// (E2's are 0.82 apart; 0.8 puts them in opposite quarters).
    #[arg(long, default_value_t = GeneratorConfig::default().target_separation)]
    pub target_separation: f64,
}

fn range_text<T: std::fmt::Display + PartialEq>(r: [T; 2]) -> String {
    if r[0] == r[1] {
        r[0].to_string()
    } else {
        format!("{}-{}", r[0], r[1])
    }
}

/// The `--size` flag of a config (`240x180`, `200-300x180`).
pub fn size_flag(cfg: &GeneratorConfig) -> String {
    format!("{}x{}", range_text(cfg.width_du), range_text(cfg.height_du))
}

/// The `--boxes` / `--polygons` flag of a count range (`2`, `1-3`).
pub fn count_flag(r: [usize; 2]) -> String {
    range_text(r)
}

/// Parses `N` or `MIN-MAX` (a range's ends may be equal).
fn parse_range<T: std::str::FromStr + Copy>(flag: &str, text: &str) -> Result<[T; 2]>
where
    T::Err: std::error::Error + Send + Sync + 'static,
{
    let one = |t: &str| {
        t.trim().parse::<T>().with_context(|| format!("{flag}: `{t}` is not a number (expected N or MIN-MAX)"))
    };
    match text.split_once('-') {
        Some((a, b)) => Ok([one(a)?, one(b)?]),
        None => one(text).map(|v| [v, v]),
    }
}

impl ArenaArgs {
    /// The generator config these flags ask for (its other fields the
    /// core's defaults), checked.
    pub fn config(&self) -> Result<GeneratorConfig> {
        let (w, h) = self
            .size
            .split_once(['x', 'X'])
            .with_context(|| format!("--size: `{}` is not WxH (e.g. 240x180 or 200-300x150-200)", self.size))?;
        let cfg = GeneratorConfig {
            width_du: parse_range("--size (width)", w)?,
            height_du: parse_range("--size (height)", h)?,
            boxes: parse_range("--boxes", &self.boxes)?,
            polygons: parse_range("--polygons", &self.polygons)?,
            corridor_du: self.corridor,
            target_separation: self.target_separation,
            ..GeneratorConfig::default()
        };
        cfg.validate().map_err(|e| {
            let flag = match &e {
                recna::arena::generate::GenerateError::Config { field, .. } => match *field {
                    "width_du" | "height_du" => "--size",
                    "boxes" => "--boxes",
                    "polygons" => "--polygons",
                    "corridor_du" => "--corridor",
                    "target_separation" => "--target-separation",
                    _ => "the generator config",
                },
                _ => "the generator config",
            };
            anyhow::Error::new(e).context(flag)
        })?;
        Ok(cfg)
    }
}

/// `--output-gain`: a number in (0, 10].
fn parse_output_gain(s: &str) -> Result<f64, String> {
    let g: f64 = s.parse().map_err(|e| format!("{e}"))?;
    recna::training::check_output_gain(g).map(|()| g).map_err(|why| format!("output_gain = {why}"))
}

fn parse_contact_side(s: &str) -> Result<recna::robot::ContactSide, String> {
    use recna::robot::ContactSide;
    match s {
        "step" => Ok(ContactSide::Step),
        "streak" => Ok(ContactSide::Streak),
        other => Err(format!("`{other}` is not `step` or `streak`")),
    }
}

/// Reservoir and training options shared by `train` and `reproduce`.
#[derive(clap::Args, Clone, Debug)]
pub struct ReservoirArgs {
    /// Target spectral radius of W.
    #[arg(long, default_value_t = ReservoirParams::default().spectral_radius)]
    pub spectral_radius: f64,
    /// Magnitude of the non-zero input and bias weights.
    #[arg(long, default_value_t = ReservoirParams::default().input_value)]
    pub input_value: f64,
    /// Probability of each sign for an input or bias weight.
    #[arg(long, default_value_t = ReservoirParams::default().input_probability)]
    pub input_probability: f64,
    /// Magnitude of the behaviour input's weights (the paper: 0.2).
    #[arg(long, default_value_t = ReservoirParams::default().behavior_scale)]
    pub behavior_scale: f64,
    /// Non-zero fraction of the behaviour input's weights (the paper: 0.2).
    #[arg(long, default_value_t = ReservoirParams::default().behavior_density)]
    pub behavior_density: f64,
    /// Leak rate in (0, 1].
    #[arg(long, default_value_t = ReservoirParams::default().leak_rate)]
    pub leak_rate: f64,
    /// The input of a colour sensor that sees a target (obstacles read -1,
    /// nothing 0). Default: the paper's 1 for `train` and `reproduce`, 4 for
    /// `fit` and `generalize` (the default pipeline, chosen on validation).
    #[arg(long, value_name = "V")]
    pub target_input: Option<f64>,
    /// The largest distance input, in (0, 1] (beyond the paper): a reading
    /// above it (0 touching, 1 nothing within 300 d.u.) reads as it; 1: no
    /// cap (the paper's coding, the default). Without `--proximity` it asks
    /// for the reading itself: `fit --distance-cap 0.35 --contact-after 30`
    /// is the default pipeline before the proximity coding.
    #[arg(long, value_name = "C")]
    pub distance_cap: Option<f64>,
    /// The proximity coding's length λ in [0, 1] (beyond the paper): a
    /// distance input reads exp(-d / λ), 1 touching and near 0 far off, as
    /// the teachers' near-obstacle features do at λ = 0.05; 0: the reading
    /// itself (capped at `--distance-cap`). A proximity coding reads no cap,
    /// so `--distance-cap` without `--proximity` asks for the reading
    /// itself. Default: 0 (the paper's coding) for `train` and `reproduce`,
    /// 0.02 for `fit` and `generalize` (the default pipeline, chosen on
    /// validation).
    #[arg(long, value_name = "L")]
    pub proximity: Option<f64>,
    /// Ridge factor of the least-squares solve, relative to the mean diagonal
    /// of MᵀM (1e-8 is the paper's plain least squares, numerically guarded).
    #[arg(long, default_value_t = TrainParams::default().ridge)]
    pub ridge: f64,
    /// What the solved readout is multiplied by, in (0, 10]. Default: the
    /// paper's 1 for `train` and `reproduce`, 1.5 for `fit` and `generalize`
    /// (the default pipeline, chosen on validation).
    #[arg(long, value_name = "G", value_parser = parse_output_gain)]
    pub output_gain: Option<f64>,
    /// The readout's contact input (beyond the paper): the side of the
    /// contact once the robot has stood blocked for K steps in a row, its
    /// weight fitted after the rest; 0: none (the paper's readout). Default:
    /// 0 for `train` and `reproduce`, 2 for `fit` and `generalize` (the
    /// default pipeline, chosen on validation).
    #[arg(long, value_name = "K")]
    pub contact_after: Option<u32>,
    /// Which side the contact input reads (beyond the paper): `step`, the
    /// last blocked step's contact, or `streak`, the side of the blocked
    /// streak's first contact, held while the robot stays blocked (in a
    /// corner the last step's side can flip from wall to wall). Default:
    /// `step` for `train` and `reproduce`, `streak` for `fit` and
    /// `generalize` (the default pipeline, chosen on validation).
    #[arg(long, value_name = "SIDE", value_parser = parse_contact_side)]
    pub contact_side: Option<recna::robot::ContactSide>,
    /// Samples left out of the fit at the start of each run of the state.
    #[arg(long, default_value_t = TrainParams::default().washout)]
    pub washout: usize,
    /// Run one state through all the data, without restarting it from 0 at
    /// each recorded stage.
    #[arg(long)]
    pub continuous_state: bool,
    /// Use the paper's behaviour column (drawn like the other inputs).
    #[arg(long)]
    pub paper_behavior_column: bool,
}

impl ReservoirArgs {
    /// The reservoir parameters for `size` units drawn from `seed`, targets
    /// read at `--target-input` or the paper's 1, distances capped at
    /// `--distance-cap` or not at all, or read in the proximity coding of
    /// `--proximity` (`train`, `reproduce`).
    pub fn params(&self, size: usize, seed: u64) -> ReservoirParams {
        self.params_with(size, seed, recna::inputs::InputCoding::PAPER)
    }

    /// [`ReservoirArgs::params`] for the default pipeline (`fit`,
    /// `generalize`): targets read at `--target-input` or
    /// [`recna::inputs::PIPELINE_TARGET_INPUT`], distances in the proximity
    /// coding of `--proximity` or [`recna::inputs::PIPELINE_PROXIMITY`]
    /// (`--distance-cap` alone: the reading itself, capped).
    pub fn pipeline_params(&self, size: usize, seed: u64) -> ReservoirParams {
        let pipeline = recna::inputs::InputCoding {
            target_input: recna::inputs::PIPELINE_TARGET_INPUT,
            distance_cap: recna::inputs::PAPER_DISTANCE_CAP,
            proximity: recna::inputs::PIPELINE_PROXIMITY,
        };
        self.params_with(size, seed, pipeline)
    }

    fn params_with(&self, size: usize, seed: u64, default: recna::inputs::InputCoding) -> ReservoirParams {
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
            target_input: self.target_input.unwrap_or(default.target_input),
            // Both defaults (the paper's, the pipeline's) read no cap.
            distance_cap: self.distance_cap.unwrap_or(default.distance_cap),
            proximity: self.proximity.unwrap_or(if self.distance_cap.is_some() {
                recna::inputs::PAPER_PROXIMITY
            } else {
                default.proximity
            }),
        }
    }

    /// The training settings, the readout's gain `--output-gain` and contact
    /// input `--contact-after` or the paper's (`train`, `reproduce`: a gain
    /// of 1, no contact input).
    pub fn train_params(&self) -> TrainParams {
        self.train_params_with(TrainParams::default())
    }

    /// [`ReservoirArgs::train_params`] for the default pipeline (`fit`,
    /// `generalize`): the flags or [`recna::training::PIPELINE_OUTPUT_GAIN`],
    /// [`recna::training::PIPELINE_CONTACT_AFTER`] and
    /// [`recna::training::PIPELINE_CONTACT_SIDE`].
    pub fn pipeline_train_params(&self) -> TrainParams {
        use recna::training::{PIPELINE_CONTACT_AFTER, PIPELINE_CONTACT_SIDE, PIPELINE_OUTPUT_GAIN};
        self.train_params_with(TrainParams {
            output_gain: PIPELINE_OUTPUT_GAIN,
            contact_after: PIPELINE_CONTACT_AFTER,
            contact_side: PIPELINE_CONTACT_SIDE,
            ..TrainParams::default()
        })
    }

    fn train_params_with(&self, defaults: TrainParams) -> TrainParams {
        TrainParams {
            ridge: self.ridge,
            washout: self.washout,
            reset_each_stage: !self.continuous_state,
            output_gain: self.output_gain.unwrap_or(defaults.output_gain),
            contact_after: self.contact_after.unwrap_or(defaults.contact_after),
            contact_side: self.contact_side.unwrap_or(defaults.contact_side),
            ..defaults
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        params: ReservoirArgs,
    }

    /// The flags' defaults are the core's: parsing no flags gives RECNA's
    /// default reservoir and training settings.
    #[test]
    fn defaults_are_the_cores() {
        let a = Cli::parse_from(["x"]).params;
        let d = ReservoirParams::default();
        assert_eq!(a.params(d.size, d.seed), d);
        assert_eq!(a.train_params(), TrainParams::default());
        // The pipeline (fit, generalize) differs only in the input coding.
        let p = a.pipeline_params(d.size, d.seed);
        assert_eq!(
            p,
            ReservoirParams {
                target_input: recna::inputs::PIPELINE_TARGET_INPUT,
                proximity: recna::inputs::PIPELINE_PROXIMITY,
                ..d
            }
        );
        assert_ne!(p.target_input, d.target_input);
        assert_ne!(p.proximity, d.proximity);
        // ... and the readout's gain and contact input.
        let t = a.pipeline_train_params();
        assert_eq!(
            t,
            TrainParams {
                output_gain: recna::training::PIPELINE_OUTPUT_GAIN,
                contact_after: recna::training::PIPELINE_CONTACT_AFTER,
                contact_side: recna::training::PIPELINE_CONTACT_SIDE,
                ..TrainParams::default()
            }
        );
        assert_ne!(t.output_gain, 1.0);
        assert_ne!(t.contact_after, 0);
        assert_eq!(a.train_params(), TrainParams::default(), "train and reproduce keep the paper's readout");
        // The flags set them for either.
        let a = Cli::parse_from([
            "x",
            "--target-input",
            "2.5",
            "--output-gain",
            "2",
            "--contact-after",
            "0",
            "--distance-cap",
            "0.35",
        ])
        .params;
        assert_eq!(a.params(10, 1).target_input, 2.5);
        assert_eq!(a.pipeline_params(10, 1).target_input, 2.5);
        assert_eq!(a.params(10, 1).distance_cap, 0.35);
        assert_eq!(a.pipeline_params(10, 1).distance_cap, 0.35);
        assert_eq!(a.train_params().output_gain, 2.0);
        assert_eq!(a.pipeline_train_params().output_gain, 2.0);
        assert_eq!(a.pipeline_train_params().contact_after, 0);
        assert_eq!(a.pipeline_params(10, 1).proximity, 0.0, "a cap asks for the reading itself");
        // A proximity coding reads no cap, unless a cap is asked for too,
        // which the reservoir's check refuses.
        let a = Cli::parse_from(["x", "--proximity", "0.05"]).params;
        for p in [a.params(10, 1), a.pipeline_params(10, 1)] {
            assert_eq!((p.proximity, p.distance_cap), (0.05, 1.0));
        }
        let a = Cli::parse_from(["x", "--proximity", "0.05", "--distance-cap", "0.35"]).params;
        assert_eq!(a.pipeline_params(10, 1).validate().unwrap_err().field, "distance_cap");
        // `--proximity 0`: the reading itself, uncapped; `--distance-cap`
        // alone: the reading capped (the pipeline before the proximity coding).
        let p = Cli::parse_from(["x", "--proximity", "0"]).params.pipeline_params(10, 1);
        assert_eq!((p.proximity, p.distance_cap), (0.0, 1.0));
        let p = Cli::parse_from(["x", "--distance-cap", "0.35"]).params.pipeline_params(10, 1);
        assert_eq!((p.proximity, p.distance_cap, p.target_input), (0.0, 0.35, 4.0));
        // The pipeline's contact input reads the streak's first side, train's
        // the last step's; the flag sets either; other words are refused.
        use recna::robot::ContactSide;
        let a = Cli::parse_from(["x"]).params;
        assert_eq!(
            (a.train_params().contact_side, a.pipeline_train_params().contact_side),
            (ContactSide::Step, ContactSide::Streak)
        );
        let a = Cli::parse_from(["x", "--contact-side", "step"]).params;
        assert_eq!(a.pipeline_train_params().contact_side, ContactSide::Step);
        let a = Cli::parse_from(["x", "--contact-side", "streak"]).params;
        assert_eq!(
            (a.train_params().contact_side, a.pipeline_train_params().contact_side),
            (ContactSide::Streak, ContactSide::Streak)
        );
        assert!(Cli::try_parse_from(["x", "--contact-side", "first"]).is_err());
    }

    #[derive(Parser)]
    struct ArenaCli {
        #[command(flatten)]
        arena: ArenaArgs,
    }

    fn arena_config(flags: &[&str]) -> Result<GeneratorConfig> {
        let base = ["x", "--seed", "1", "--out", "a.json"];
        ArenaCli::parse_from(base.iter().chain(flags)).arena.config()
    }

    /// No flags give the core's default generator; ranges and single values parse.
    #[test]
    fn arena_defaults_are_the_cores_and_ranges_parse() {
        assert_eq!(arena_config(&[]).unwrap(), GeneratorConfig::default());
        let c =
            arena_config(&["--size", "200-300x180", "--boxes", "2", "--polygons", "0-4", "--corridor", "30"]).unwrap();
        assert_eq!((c.width_du, c.height_du), ([200.0, 300.0], [180.0, 180.0]));
        assert_eq!((c.boxes, c.polygons, c.corridor_du), ([2, 2], [0, 4], 30.0));
        assert_eq!(arena_config(&["--target-separation", "0.75"]).unwrap().target_separation, 0.75);
    }

    /// Bad flags name the flag and say what is wrong.
    #[test]
    fn bad_arena_flags_are_clear_errors() {
        let err = |flags: &[&str]| format!("{:#}", arena_config(flags).unwrap_err());
        assert!(err(&["--size", "240"]).contains("--size: `240` is not WxH"), "{}", err(&["--size", "240"]));
        assert!(err(&["--size", "60x180"]).contains("too small for a corridor"));
        assert!(err(&["--boxes", "a-3"]).contains("--boxes: `a` is not a number"));
        assert!(err(&["--boxes", "3-1"]).contains("--boxes"));
        assert!(err(&["--corridor", "8"]).contains("--corridor: generator config: `corridor_du` 8 d.u. is under"));
        for bad in ["--target-separation=1", "--target-separation=-0.1", "--target-separation=NaN"] {
            let e = err(&[bad]);
            assert!(e.contains("--target-separation: generator config: `target_separation`"), "{e}");
        }
    }
}

/// `recna fit`.
#[derive(clap::Args, Clone, Debug)]
pub struct FitArgs {
    /// The arena the teachers are conditioned in and the demonstrations are
    /// recorded in (JSON).
    #[arg(long)]
    pub arena: PathBuf,
    /// Reservoir size n_r.
    #[arg(long, default_value_t = ReservoirParams::default().size)]
    pub reservoir: usize,
    /// Seed of the reservoir's random draw.
    #[arg(long, default_value_t = ReservoirParams::default().seed)]
    pub seed: u64,
    /// The data seed d: the collect seed (the teachers' conditioning and the
    /// recording's sensor noise) is d itself with `--teacher-candidates 1`,
    /// else the chosen one of d, d + 1000, ... (the model file says which).
    #[arg(long, default_value_t = CollectConfig::default().seed)]
    pub data_seed: u64,
    /// `--dagger-rounds`, `--dagger-starts` and `--dagger-arenas`.
    #[command(flatten)]
    pub dagger: DaggerArgs,
    /// `--teacher-candidates` and `--teacher-select-arenas`.
    #[command(flatten)]
    pub teachers: TeacherChoiceArgs,
    /// The model file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Reservoir and training settings.
    #[command(flatten)]
    pub params: ReservoirArgs,
}
