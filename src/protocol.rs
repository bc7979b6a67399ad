//! The paper's evaluation protocol (section IV, Fig. 5): a closed-loop run
//! of 20,000 steps in which the behaviour alternates EE, TS, EE, TS every
//! 5,000 steps; at each switch the robot is held still for 15 steps while the
//! controller runs on the new behaviour input.
//!
//! A run is *correct* when every EE phase has no capture, every TS phase at
//! least one, and the robot is never stuck. *Stuck*: in some window of
//! `stuck_window` consecutive moving steps (outside pauses) of one phase,
//! every window checked, sliding one step at a time, all positions fit in a
//! box of diagonal below `stuck_diagonal_du` (pinned against a wall, or
//! spinning on the spot). *Strict*: correct, and at most one collision in
//! the run.

use crate::controller::Behavior;
use crate::episode::{Driver, Episode, Schedule, StepRow, TrajectoryHash, SWITCH_PAUSE_STEPS};
use crate::recna::{Recna, N_PROBES};
use crate::world::World;
use serde::{Deserialize, Serialize};

/// Protocol settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProtocolConfig {
    /// Length of the run, steps (the paper: 20,000).
    pub steps: usize,
    /// Steps per phase: the behaviour switches at every multiple of this
    /// (the paper: 5,000); also the length of the phases summarised.
    pub switch_every: usize,
    /// Steps the robot is held still at each switch (the paper: 15); they
    /// count towards the new phase.
    pub pause_steps: usize,
    /// The behaviour of the first phase (the paper: EE).
    pub first: Behavior,
    /// Moving steps per block of the stuck test (default 1,000).
    pub stuck_window: usize,
    /// A block whose positions fit in a box of diagonal below this, d.u., is
    /// stuck (default 10).
    pub stuck_diagonal_du: f64,
}

impl Default for ProtocolConfig {
    fn default() -> Self {
        Self {
            steps: 20_000,
            switch_every: 5_000,
            pause_steps: SWITCH_PAUSE_STEPS,
            first: Behavior::Ee,
            stuck_window: 1_000,
            stuck_diagonal_du: 10.0,
        }
    }
}

impl ProtocolConfig {
    /// The behaviour schedule of this protocol.
    pub fn schedule(&self) -> Schedule {
        Schedule::alternating(self.first, self.switch_every, self.pause_steps)
    }
}

/// One step of a protocol run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryRow {
    /// The step's index, from 0.
    pub step: usize,
    /// Position before the step, x in d.u.
    pub x: f64,
    /// Position before the step, y in d.u.
    pub y: f64,
    /// Heading before the step, degrees counter-clockwise from +x.
    pub heading_deg: f64,
    /// The behaviour selected for the step.
    pub behavior: Behavior,
    /// The turn the robot made, degrees, left positive: the command clamped
    /// to the robot's limit (±15° by default; 0 on a held step).
    pub turn_deg: f64,
    /// The robot was held still (the pause after a switch).
    pub held: bool,
    /// A target was captured this step.
    pub captured: bool,
    /// A new contact with an obstacle began this step.
    pub collided: bool,
    /// The probed reservoir units after the step (Fig. 6); `None` when no
    /// RECNA drove or labelled the run (empty cells in the CSV).
    pub probes: Option<[f32; N_PROBES]>,
}

/// Totals of one phase.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseSummary {
    /// The behaviour selected in the phase (that of its first step).
    pub behavior: Behavior,
    /// Index of the phase's first step (a multiple of
    /// [`ProtocolConfig::switch_every`]).
    pub first_step: usize,
    /// Steps in the phase, the held ones included (the last phase may be
    /// short).
    pub steps: usize,
    /// Targets captured in the phase: 0 for a correct EE phase, at least 1
    /// for a correct TS phase.
    pub captures: u64,
    /// Collisions (new obstacle contacts) in the phase.
    pub collisions: u64,
    /// The robot got stuck in the phase (see the module docs).
    pub stuck: bool,
}

/// Most collisions a *strict* run may have.
pub const STRICT_MAX_COLLISIONS: u64 = 1;

/// What `summary.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// The arena's name (e.g. `"E1"`).
    pub arena: String,
    /// Steps run.
    pub steps: usize,
    /// The seed given to [`evaluate`], recorded for reproduction (`recna
    /// eval` also seeds the world's sensor noise with it).
    pub seed: u64,
    /// One summary per phase of [`ProtocolConfig::switch_every`] steps, in
    /// order.
    pub phases: Vec<PhaseSummary>,
    /// Targets captured over the run (all phases).
    pub captures: u64,
    /// Collisions over the run.
    pub collisions: u64,
    /// Every EE phase without a capture, every TS phase with at least one,
    /// and no phase stuck (see the module docs).
    pub correct: bool,
    /// Correct, and at most [`STRICT_MAX_COLLISIONS`] collision in the run.
    #[serde(default)]
    pub strict: bool,
    /// FNV-1a over the bits of (x, y) at every step.
    pub trajectory_hash: String,
    /// What drove the robot ([`Driver::kind`]: `recna`, `teachers`, ...).
    pub driver: String,
    /// Indices of the probed reservoir units whose states the trajectory
    /// records (`null` when RECNA did not drive).
    pub probe_units: Option<[usize; N_PROBES]>,
}

/// A finished run.
#[derive(Clone, Debug)]
pub struct Run {
    /// The totals, as written to `summary.json`.
    pub summary: RunSummary,
    /// Every step, in order (see [`trajectory_csv`]).
    pub trajectory: Vec<TrajectoryRow>,
}

impl From<&StepRow> for TrajectoryRow {
    fn from(r: &StepRow) -> Self {
        TrajectoryRow {
            step: r.step,
            x: r.pose.position.x,
            y: r.pose.position.y,
            heading_deg: r.pose.heading_rad.to_degrees(),
            behavior: r.behavior,
            turn_deg: r.turn_deg,
            held: r.held,
            captured: r.captured,
            collided: r.collided,
            probes: r.probes,
        }
    }
}

/// A recorded demonstration step as a trajectory row (no reservoir states).
impl From<&crate::dataset::Sample> for TrajectoryRow {
    fn from(s: &crate::dataset::Sample) -> Self {
        TrajectoryRow {
            step: s.step as usize,
            x: s.x,
            y: s.y,
            heading_deg: s.heading_deg,
            behavior: Behavior::from_index(usize::from(s.behavior)).unwrap_or(Behavior::Ts),
            turn_deg: s.turn_deg,
            held: false,
            captured: s.captured,
            collided: s.collided,
            probes: None,
        }
    }
}

/// Runs `steps` steps of an episode (whatever its driver and schedule) and
/// returns its trajectory.
pub fn run_protocol(episode: &mut Episode, steps: usize) -> Vec<TrajectoryRow> {
    (0..steps).map(|_| TrajectoryRow::from(&episode.step())).collect()
}

/// Runs RECNA through the protocol from the world's current pose and
/// x(0) = 0, and summarises.
pub fn evaluate(world: World, recna: Recna, cfg: &ProtocolConfig, seed: u64) -> Run {
    evaluate_driver(world, Driver::Recna(Box::new(recna)), cfg, seed)
}

/// Runs drivers through the protocol in several worlds (each run with its
/// own noise seed): the same runs as [`evaluate_driver`] on each, faster:
/// the runs step in lockstep four by four, and where four, three or two are
/// RECNA on one W (a model in several arenas, readouts of one reservoir, or
/// reservoirs whose input weights alone differ) their state updates are one
/// pass over W
/// ([`Episode::step_together`]). Other drivers step one after the other.
pub fn evaluate_many(runs: Vec<(World, Driver, u64)>, cfg: &ProtocolConfig) -> Vec<Run> {
    let mut episodes = Vec::with_capacity(runs.len());
    let mut about: Vec<(String, Option<[usize; N_PROBES]>, u64)> = Vec::with_capacity(runs.len());
    for (world, driver, seed) in runs {
        about.push((world.arena().name.clone(), driver.as_recna().map(Recna::probes), seed));
        episodes.push(Episode::new(world, driver, cfg.schedule()));
    }
    let mut rows: Vec<Vec<TrajectoryRow>> = episodes.iter().map(|_| Vec::with_capacity(cfg.steps)).collect();
    for _ in 0..cfg.steps {
        for (group, out) in episodes.chunks_mut(4).zip(rows.chunks_mut(4)) {
            Episode::step_together(group, |k, row| out[k].push(TrajectoryRow::from(&row)));
        }
    }
    episodes
        .into_iter()
        .zip(about)
        .zip(rows)
        .map(|((episode, (arena, probes, seed)), trajectory)| {
            let summary = summarise(&trajectory, cfg, &arena, seed, episode.driver().kind(), probes);
            Run { summary, trajectory }
        })
        .collect()
}

/// Runs any driver (RECNA, the teacher pair, ...) through the protocol from
/// the world's current pose, and summarises.
pub fn evaluate_driver(world: World, driver: Driver, cfg: &ProtocolConfig, seed: u64) -> Run {
    evaluate_many(vec![(world, driver, seed)], cfg).pop().expect("one run")
}

/// Whether some window of `stuck_window` consecutive moving steps (every
/// window, sliding one step at a time) has all its positions in a box of
/// diagonal below `stuck_diagonal_du`. Linear time: the window's extremes
/// come from monotonic queues.
fn is_stuck(rows: &[TrajectoryRow], cfg: &ProtocolConfig) -> bool {
    let w = cfg.stuck_window.max(1);
    let moving: Vec<(f64, f64)> = rows.iter().filter(|r| !r.held).map(|r| (r.x, r.y)).collect();
    if moving.len() < w {
        return false;
    }
    let xs: Vec<f64> = moving.iter().map(|p| p.0).collect();
    let ys: Vec<f64> = moving.iter().map(|p| p.1).collect();
    let (wx, wy) = (window_spans(&xs, w), window_spans(&ys, w));
    wx.iter().zip(&wy).any(|(dx, dy)| (dx * dx + dy * dy).sqrt() < cfg.stuck_diagonal_du)
}

/// max - min of every window of `w` consecutive values (`xs.len() - w + 1`
/// of them), by two monotonic queues of indices.
fn window_spans(xs: &[f64], w: usize) -> Vec<f64> {
    use std::collections::VecDeque;
    let (mut lo, mut hi) = (VecDeque::<usize>::new(), VecDeque::<usize>::new());
    let mut spans = Vec::with_capacity(xs.len().saturating_sub(w) + 1);
    for (i, &x) in xs.iter().enumerate() {
        while lo.back().is_some_and(|&j| xs[j] >= x) {
            lo.pop_back();
        }
        lo.push_back(i);
        while hi.back().is_some_and(|&j| xs[j] <= x) {
            hi.pop_back();
        }
        hi.push_back(i);
        if i + 1 >= w {
            let first = i + 1 - w;
            while lo.front().is_some_and(|&j| j < first) {
                lo.pop_front();
            }
            while hi.front().is_some_and(|&j| j < first) {
                hi.pop_front();
            }
            spans.push(xs[hi[0]] - xs[lo[0]]);
        }
    }
    spans
}

/// The per-phase and total figures of a trajectory.
pub fn summarise(
    rows: &[TrajectoryRow],
    cfg: &ProtocolConfig,
    arena: &str,
    seed: u64,
    driver: &str,
    probe_units: Option<[usize; N_PROBES]>,
) -> RunSummary {
    let mut phases = Vec::new();
    let e = cfg.switch_every.max(1);
    for (k, chunk) in rows.chunks(e).enumerate() {
        phases.push(PhaseSummary {
            behavior: chunk[0].behavior,
            first_step: k * e,
            steps: chunk.len(),
            captures: chunk.iter().filter(|r| r.captured).count() as u64,
            collisions: chunk.iter().filter(|r| r.collided).count() as u64,
            stuck: is_stuck(chunk, cfg),
        });
    }
    let correct = phases.iter().all(|p| {
        !p.stuck
            && match p.behavior {
                Behavior::Ee => p.captures == 0,
                Behavior::Ts => p.captures >= 1,
                // The paper's protocol never selects it; it has no criterion.
                Behavior::Taught => true,
            }
    });
    let mut h = TrajectoryHash::default();
    for r in rows {
        h.push(r.x, r.y);
    }
    let collisions = phases.iter().map(|p| p.collisions).sum();
    RunSummary {
        arena: arena.into(),
        steps: rows.len(),
        seed,
        captures: phases.iter().map(|p| p.captures).sum(),
        collisions,
        phases,
        correct,
        strict: correct && collisions <= STRICT_MAX_COLLISIONS,
        trajectory_hash: h.hex(),
        driver: driver.into(),
        probe_units,
    }
}

/// The trajectory as CSV: step, x, y, heading, behavior, turn, captured,
/// collided, held, s0..s5 (the probed units' states).
pub fn trajectory_csv(rows: &[TrajectoryRow]) -> String {
    use std::fmt::Write as _;
    let mut out = String::from("step,x,y,heading,behavior,turn,captured,collided,held");
    for k in 0..N_PROBES {
        let _ = write!(out, ",s{k}");
    }
    out.push('\n');
    for r in rows {
        let _ = write!(
            out,
            "{},{:.6},{:.6},{:.6},{},{:.6},{},{},{}",
            r.step,
            r.x,
            r.y,
            r.heading_deg,
            r.behavior.index(),
            r.turn_deg,
            u8::from(r.captured),
            u8::from(r.collided),
            u8::from(r.held)
        );
        match &r.probes {
            Some(probes) => {
                for p in probes {
                    let _ = write!(out, ",{p:.6}");
                }
            }
            None => out.push_str(&",".repeat(N_PROBES)),
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests;
