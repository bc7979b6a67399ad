//! What `recna reproduce` will run: the settings, the jobs (one trained
//! reservoir each) and their evaluations, checked before anything runs.

use super::ReproduceArgs;
use crate::args::ReservoirArgs;
use crate::commands::{reservoir_bytes, sample_bytes, trajectory_row_bytes, CURVE_BYTES_PER_STEP};
use crate::memory::{count, Need};
use anyhow::{ensure, Context, Result};
use recna::dataset::Sample;
use recna::protocol::{PhaseSummary, ProtocolConfig};
use serde::{Deserialize, Serialize};

/// Which settings a run uses: RECNA's defaults, or one of the paper's
/// settings put back (an ablation). Serialised as its [`Setting::key`]
/// (`recna`, `paper-behaviour-column`, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Setting {
    /// RECNA's settings (the flags as given).
    Recna,
    /// The behaviour column drawn like the other inputs (±0.2, 80 % zeros).
    PaperColumn,
    /// Plain least squares (eq. 6), ridge factor 1e-8.
    PlainLeastSquares,
    /// One state through both stages, not restarted at the second.
    ContinuousState,
}

impl Serialize for Setting {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.key())
    }
}

impl<'de> Deserialize<'de> for Setting {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let key = String::deserialize(d)?;
        [Setting::Recna]
            .into_iter()
            .chain(Setting::ABLATIONS)
            .find(|s| s.key() == key)
            .ok_or_else(|| serde::de::Error::custom(format!("unknown setting `{key}`")))
    }
}

impl Setting {
    /// The ablations, in the table's order.
    pub const ABLATIONS: [Setting; 3] = [Setting::PaperColumn, Setting::PlainLeastSquares, Setting::ContinuousState];

    /// The key in file names and the CSV table.
    pub fn key(self) -> &'static str {
        match self {
            Setting::Recna => "recna",
            Setting::PaperColumn => "paper-behaviour-column",
            Setting::PlainLeastSquares => "plain-least-squares",
            Setting::ContinuousState => "continuous-state",
        }
    }

    /// The label in the Markdown table.
    pub fn label(self) -> &'static str {
        match self {
            Setting::Recna => "RECNA",
            Setting::PaperColumn => "paper's behaviour column (±0.2)",
            Setting::PlainLeastSquares => "plain least squares (ridge 1e-8)",
            Setting::ContinuousState => "one state through both stages",
        }
    }

    /// The flags of this setting, from RECNA's.
    pub fn args(self, base: &ReservoirArgs) -> ReservoirArgs {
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

/// One trained reservoir.
#[derive(Clone, Copy, Debug)]
pub struct Job {
    /// Its settings.
    pub setting: Setting,
    /// Units.
    pub size: usize,
    /// Reservoir seed (and evaluation seed).
    pub seed: u64,
}

/// The checked plan.
#[derive(Debug)]
pub struct Plan {
    /// The jobs, in the table's order.
    pub jobs: Vec<Job>,
    /// The jobs run together (indices into `jobs`, each once): those of one
    /// W (the same size, seed and spectral radius: RECNA and its ablations,
    /// the paper's behaviour column included, whose input weights alone
    /// differ), whose spectral radius is found once, harvested once for
    /// settings that differ only in the ridge, and evaluated in lockstep
    /// (four runs a pass over W). `--shard` shares out the groups.
    pub groups: Vec<Vec<usize>>,
    /// The largest size, also evaluated in the generalization arenas.
    pub largest: usize,
    /// The evaluation protocol.
    pub protocol: ProtocolConfig,
}

/// Bytes of one evaluated run's record (and its JSON) for `eval_steps`.
fn record_bytes(eval_steps: usize, switch_every: usize) -> u64 {
    let phases = count(eval_steps / switch_every.max(1) + 1);
    count(std::mem::size_of::<super::run::RunRecord>())
        .saturating_add(phases.saturating_mul(count(std::mem::size_of::<PhaseSummary>()) + 200))
        .saturating_add(1024)
}

impl Plan {
    /// Checks the flags and the memory the plan needs, and lists the jobs.
    pub fn new(a: &ReproduceArgs) -> Result<Plan> {
        ensure!(!a.sizes.is_empty(), "--sizes must name at least one size");
        ensure!(a.runs > 0, "--runs must be at least 1");
        ensure!(a.stage_steps > 0, "--stage-steps must be at least 1");
        ensure!(a.eval_steps > 0, "--eval-steps must be at least 1");
        ensure!(a.start_poses > 0, "--start-poses must be at least 1");
        for &size in &a.sizes {
            a.reservoir.params(size, 1).validate().with_context(|| format!("--sizes {size}"))?;
        }
        let largest = *a.sizes.iter().max().expect("non-empty");
        let protocol = ProtocolConfig { steps: a.eval_steps, ..Default::default() };
        let settings = if a.no_paper_rows { 0 } else { Setting::ABLATIONS.len() };
        let runs = count(a.runs);
        let jobs = count(a.sizes.len() + settings).saturating_mul(runs);
        let evals_per_job = count(1 + a.general_arenas.len());
        let arenas = count(1 + a.extra_demo_arenas.len());
        // The data: collected, copied into the demonstrations, its CSV text,
        // and parsed back (as `recna train` would read it).
        let rows = count(a.stage_steps).saturating_mul(2).saturating_mul(arenas);
        let threads = count(rayon::current_num_threads());
        let kept = count(a.sizes.len() + settings).saturating_mul(evals_per_job);
        // A group's runs are evaluated together: at most RECNA and the
        // ablations at one size and seed (one W).
        let in_flight = threads.saturating_mul(count(1 + settings)).saturating_mul(evals_per_job);
        Need::default()
            .add("--stage-steps", rows, sample_bytes() + 2 * count(std::mem::size_of::<Sample>()))
            .add("--conditioning-steps", count(a.conditioning_steps).saturating_mul(arenas), CURVE_BYTES_PER_STEP)
            .add("--runs", jobs.saturating_mul(evals_per_job), record_bytes(a.eval_steps, protocol.switch_every))
            .add("--eval-steps", count(a.eval_steps).saturating_mul(kept + in_flight), trajectory_row_bytes())
            .add("--sizes", threads, reservoir_bytes(largest).unwrap_or(u64::MAX))
            .check()?;
        let mut list = Vec::new();
        for &size in &a.sizes {
            for k in 1..=runs {
                list.push(Job { setting: Setting::Recna, size, seed: k });
            }
        }
        if !a.no_paper_rows {
            for k in 1..=runs {
                for setting in Setting::ABLATIONS {
                    list.push(Job { setting, size: largest, seed: k });
                }
            }
        }
        let w_of = |j: &Job| {
            let p = j.setting.args(&a.reservoir).params(j.size, j.seed);
            (p.size, p.seed, p.spectral_radius.to_bits())
        };
        let mut groups: Vec<Vec<usize>> = Vec::new();
        for (i, job) in list.iter().enumerate() {
            match groups.iter_mut().find(|g| w_of(&list[g[0]]) == w_of(job)) {
                Some(g) => g.push(i),
                None => groups.push(vec![i]),
            }
        }
        Ok(Plan { jobs: list, groups, largest, protocol })
    }

    /// Evaluations of `job`: the training arena, and the generalization
    /// arenas for the largest size.
    pub fn evals(&self, job: &Job, general: usize) -> usize {
        if job.size == self.largest {
            1 + general
        } else {
            1
        }
    }
}
