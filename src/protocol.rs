//! The paper's evaluation protocol (section IV, Fig. 5): a closed-loop run
//! of 20,000 steps in which the behaviour alternates EE, TS, EE, TS every
//! 5,000 steps; at each switch the robot is held still for 15 steps while the
//! controller runs on the new behaviour input.
//!
//! A run is *correct* when every EE phase has no capture, every TS phase at
//! least one, and the robot is never stuck. *Stuck*: in some block of
//! `stuck_window` consecutive moving steps (outside pauses) of one phase, all
//! positions fit in a box of diagonal below `stuck_diagonal_du` (pinned
//! against a wall, or spinning on the spot).

use crate::controller::{Behavior, Controller};
use crate::recna::{Recna, N_PROBES};
use crate::world::World;
use crate::Fnv1a;
use serde::{Deserialize, Serialize};

/// Protocol settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProtocolConfig {
    pub steps: usize,
    pub switch_every: usize,
    pub pause_steps: usize,
    pub first: Behavior,
    pub stuck_window: usize,
    pub stuck_diagonal_du: f64,
}

impl Default for ProtocolConfig {
    fn default() -> Self {
        Self {
            steps: 20_000,
            switch_every: 5_000,
            pause_steps: 15,
            first: Behavior::Ee,
            stuck_window: 1_000,
            stuck_diagonal_du: 10.0,
        }
    }
}

impl ProtocolConfig {
    /// The behaviour selected at step `t`.
    pub fn behavior_at(&self, t: usize) -> Behavior {
        if (t / self.switch_every.max(1)).is_multiple_of(2) {
            self.first
        } else {
            self.first.other()
        }
    }

    /// Whether step `t` is one of the held steps after a switch.
    pub fn is_pause(&self, t: usize) -> bool {
        let e = self.switch_every.max(1);
        t >= e && t % e < self.pause_steps
    }
}

/// One step of a protocol run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajectoryRow {
    pub step: usize,
    pub x: f64,
    pub y: f64,
    pub heading_deg: f64,
    pub behavior: Behavior,
    pub turn_deg: f64,
    pub held: bool,
    pub captured: bool,
    pub collided: bool,
    pub probes: [f32; N_PROBES],
}

/// Totals of one phase.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseSummary {
    pub behavior: Behavior,
    pub first_step: usize,
    pub steps: usize,
    pub captures: u64,
    pub collisions: u64,
    pub stuck: bool,
}

/// What `summary.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    pub arena: String,
    pub steps: usize,
    pub seed: u64,
    pub phases: Vec<PhaseSummary>,
    pub captures: u64,
    pub collisions: u64,
    pub correct: bool,
    /// FNV-1a over the bits of (x, y) at every step.
    pub trajectory_hash: String,
    pub probe_units: [usize; N_PROBES],
}

/// A finished run.
#[derive(Clone, Debug)]
pub struct Run {
    pub summary: RunSummary,
    pub trajectory: Vec<TrajectoryRow>,
}

/// Runs the protocol with any controller; `probe` reads the plotted units.
pub fn run_protocol<C: Controller>(
    world: &mut World,
    controller: &mut C,
    cfg: &ProtocolConfig,
    mut probe: impl FnMut(&C) -> [f32; N_PROBES],
) -> Vec<TrajectoryRow> {
    let mut rows = Vec::with_capacity(cfg.steps);
    for t in 0..cfg.steps {
        let behavior = cfg.behavior_at(t);
        let pose = world.pose();
        let frame = world.sense();
        let held = cfg.is_pause(t);
        let (turn, out) = if held {
            controller.hold(&frame, behavior);
            world.hold();
            (0.0, Default::default())
        } else {
            let turn = controller.act(&frame, behavior);
            let out = world.step(turn);
            controller.observe(&out);
            (turn.clamp(-world.config().max_turn_deg, world.config().max_turn_deg), out)
        };
        rows.push(TrajectoryRow {
            step: t,
            x: pose.position.x,
            y: pose.position.y,
            heading_deg: pose.heading_rad.to_degrees(),
            behavior,
            turn_deg: turn,
            held,
            captured: out.captured,
            collided: out.collided,
            probes: probe(controller),
        });
    }
    rows
}

/// Runs RECNA through the protocol and summarises.
pub fn evaluate(world: &mut World, recna: &mut Recna, cfg: &ProtocolConfig, seed: u64) -> Run {
    let trajectory = run_protocol(world, recna, cfg, Recna::probe_values);
    let summary = summarise(&trajectory, cfg, &world.arena().name, seed, recna.probes());
    Run { summary, trajectory }
}

/// Whether a block of moving positions fits in a box smaller than the limit.
fn is_stuck(rows: &[TrajectoryRow], cfg: &ProtocolConfig) -> bool {
    let moving: Vec<&TrajectoryRow> = rows.iter().filter(|r| !r.held).collect();
    moving.chunks(cfg.stuck_window.max(1)).filter(|c| c.len() == cfg.stuck_window).any(|c| {
        let (mut lo_x, mut lo_y, mut hi_x, mut hi_y) =
            (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        for r in c {
            lo_x = lo_x.min(r.x);
            hi_x = hi_x.max(r.x);
            lo_y = lo_y.min(r.y);
            hi_y = hi_y.max(r.y);
        }
        ((hi_x - lo_x).powi(2) + (hi_y - lo_y).powi(2)).sqrt() < cfg.stuck_diagonal_du
    })
}

/// The per-phase and total figures of a trajectory.
pub fn summarise(
    rows: &[TrajectoryRow],
    cfg: &ProtocolConfig,
    arena: &str,
    seed: u64,
    probe_units: [usize; N_PROBES],
) -> RunSummary {
    let mut phases = Vec::new();
    let e = cfg.switch_every.max(1);
    for (k, chunk) in rows.chunks(e).enumerate() {
        phases.push(PhaseSummary {
            behavior: cfg.behavior_at(k * e),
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
            }
    });
    let mut h = Fnv1a::default();
    for r in rows {
        h.write_f64(r.x);
        h.write_f64(r.y);
    }
    RunSummary {
        arena: arena.into(),
        steps: rows.len(),
        seed,
        captures: phases.iter().map(|p| p.captures).sum(),
        collisions: phases.iter().map(|p| p.collisions).sum(),
        phases,
        correct,
        trajectory_hash: h.hex(),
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
        for p in &r.probes {
            let _ = write!(out, ",{p:.6}");
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests;
