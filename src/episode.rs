//! The closed-loop runner: one robot in a [`World`], a [`Driver`] that turns
//! it, an optional second driver asked what it would do (a labeller), and a
//! [`Schedule`] of behaviours, stepped together. Everything that moves the
//! robot goes through [`Episode::step`]: the paper's evaluation protocol
//! (`protocol`), the teachers' conditioning and recording (`collect`), the
//! viewer and the web page.
//!
//! One step: the schedule picks the behaviour (and whether the robot is held
//! in the pause after a switch); the world is sensed once (one draw of sensor
//! noise); on a held step every driver sees the frame through
//! [`Controller::hold`] and the robot stays still; otherwise the driver's turn
//! is executed, the labeller's turn on the same frame is recorded beside it,
//! and both hear what the step did. The step returns a [`StepRow`].
//!
//! The label mode is what imitation that corrects its own mistakes needs
//! (DAgger): RECNA drives, and the teacher pair says on every frame what it
//! would have done.
//!
//! ```
//! use recna::collect::{condition, CollectConfig};
//! use recna::controller::{Behavior, TeacherPair};
//! use recna::episode::{Driver, Episode, Schedule};
//! use recna::model::Model;
//! use recna::recna::Recna;
//! use recna::teacher::Drive;
//! use recna::{Arena, World};
//! use std::sync::Arc;
//!
//! let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
//! let e1 = Arc::new(Arena::load(&root.join("assets/arenas/e1.json"))?);
//! let model = Model::load(&root.join("assets/models/recna-100.json"))?;
//! let cfg = CollectConfig { conditioning_steps: 2_000, ..Default::default() };
//! let teachers = TeacherPair {
//!     ee: condition(&e1, Drive::Explore, &cfg)?.0,
//!     ts: condition(&e1, Drive::SeekTargets, &cfg)?.0,
//! };
//! let recna = Recna::new(model.reservoir.clone(), &model.readout);
//! let world = World::new(e1, Default::default(), 1)?;
//! let mut episode = Episode::new(world, Driver::Recna(Box::new(recna)), Schedule::single(Behavior::Ts))
//!     .with_labeller(Driver::Teachers(Box::new(teachers)));
//! let rows: Vec<_> = (0..500).map(|_| episode.step()).collect();
//! // Each row holds RECNA's executed turn and the teacher's label on the same frame.
//! assert!(rows.iter().all(|r| r.turn_deg.abs() <= 15.0 && r.label_deg.is_some()));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::arena::{ArenaError, Pose};
use crate::controller::{Behavior, Controller, TeacherPair};
use crate::dataset::Sample;
use crate::recna::{Recna, N_PROBES};
use crate::robot::SensorFrame;
use crate::teacher::Teacher;
use crate::world::{StepOutcome, World};
use crate::Fnv1a;

/// Steps the robot is held still after a behaviour switch (the paper's 15).
pub const SWITCH_PAUSE_STEPS: usize = 15;

/// Which behaviour is selected at each step, and when the robot is held.
///
/// A switch (scheduled, or asked for with [`Schedule::request`]) holds the
/// robot for `pause_steps` steps while the controllers run on the new
/// behaviour input.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    behavior: Behavior,
    /// Switch to the other behaviour at every multiple of this step (the
    /// paper's protocol); `None`: only on request.
    switch_every: Option<usize>,
    pause_steps: usize,
    pause_left: usize,
}

impl Schedule {
    /// The paper's protocol: start with `first`, switch every `switch_every`
    /// steps, hold `pause_steps` steps at each switch.
    pub fn alternating(first: Behavior, switch_every: usize, pause_steps: usize) -> Schedule {
        Schedule { behavior: first, switch_every: Some(switch_every.max(1)), pause_steps, pause_left: 0 }
    }

    /// One behaviour throughout, never held (a recorded stage, conditioning).
    pub fn single(behavior: Behavior) -> Schedule {
        Schedule { behavior, switch_every: None, pause_steps: 0, pause_left: 0 }
    }

    /// Switches on demand (the viewer's T key, the page's switch), each with
    /// the paper's pause.
    pub fn on_demand(behavior: Behavior) -> Schedule {
        Schedule { behavior, switch_every: None, pause_steps: SWITCH_PAUSE_STEPS, pause_left: 0 }
    }

    /// Turns the periodic switching on (every `switch_every` steps) or off,
    /// keeping the current behaviour and pause.
    pub fn set_switch_every(&mut self, switch_every: Option<usize>) {
        self.switch_every = switch_every.map(|e| e.max(1));
    }

    /// The period of the scheduled switches, if any.
    pub fn switch_every(&self) -> Option<usize> {
        self.switch_every
    }

    /// The behaviour selected now (for the next step).
    pub fn behavior(&self) -> Behavior {
        self.behavior
    }

    /// Whether the next step is held (the pause after a switch).
    pub fn holding(&self) -> bool {
        self.pause_left > 0
    }

    /// Selects `behavior` from the next step; a change starts the pause.
    /// Returns whether it was a change.
    pub fn request(&mut self, behavior: Behavior) -> bool {
        if behavior == self.behavior {
            return false;
        }
        self.behavior = behavior;
        self.pause_left = self.pause_steps;
        true
    }

    /// The behaviour of step `t` and whether it is held; advances the pause.
    fn begin_step(&mut self, t: usize) -> (Behavior, bool) {
        if let Some(e) = self.switch_every {
            if t > 0 && t.is_multiple_of(e) {
                self.request(self.behavior.other());
            }
        }
        let held = self.pause_left > 0;
        self.pause_left = self.pause_left.saturating_sub(1);
        (self.behavior, held)
    }
}

/// A fixed sequence of turns (a recorded or a person's demonstration): one
/// turn for each moving step, then 0.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Replay {
    turns: Vec<f64>,
    next: usize,
}

impl Replay {
    /// Plays `turns` (degrees, left positive) in order.
    pub fn new(turns: Vec<f64>) -> Replay {
        Replay { turns, next: 0 }
    }

    /// Turns not yet played.
    pub fn remaining(&self) -> usize {
        self.turns.len() - self.next
    }
}

impl Controller for Replay {
    fn act(&mut self, _: &SensorFrame, _: Behavior) -> f64 {
        let turn = self.turns.get(self.next).copied().unwrap_or(0.0);
        self.next = (self.next + 1).min(self.turns.len());
        turn
    }

    fn hold(&mut self, _: &SensorFrame, _: Behavior) {}
}

/// What turns the robot, or is asked what it would do.
pub enum Driver {
    /// A trained reservoir.
    Recna(Box<Recna>),
    /// The teacher pair: the EE teacher while EE is selected, the TS teacher
    /// while TS is.
    Teachers(Box<TeacherPair>),
    /// One teacher, whatever the behaviour (a recorded stage, conditioning).
    Teacher(Box<Teacher>),
    /// A fixed sequence of turns.
    Replay(Replay),
    /// Any other controller (tests, extensions).
    Custom(Box<dyn Controller + Send>),
}

impl std::fmt::Debug for Driver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Driver({})", self.kind())
    }
}

impl Driver {
    /// What kind of driver this is, as written in a run's summary: `recna`,
    /// `teachers`, `teacher`, `replay` or `custom`.
    pub fn kind(&self) -> &'static str {
        match self {
            Driver::Recna(_) => "recna",
            Driver::Teachers(_) => "teachers",
            Driver::Teacher(_) => "teacher",
            Driver::Replay(_) => "replay",
            Driver::Custom(_) => "custom",
        }
    }

    /// The reservoir, when this driver is RECNA.
    pub fn as_recna(&self) -> Option<&Recna> {
        match self {
            Driver::Recna(r) => Some(r),
            _ => None,
        }
    }

    /// The reservoir, mutably, when this driver is RECNA.
    pub fn as_recna_mut(&mut self) -> Option<&mut Recna> {
        match self {
            Driver::Recna(r) => Some(r),
            _ => None,
        }
    }

    /// Back to the start of a run: RECNA's state to x(0) = 0, the teachers'
    /// short-term state (trace, reflex) cleared, a replay rewound. Learned
    /// weights stay.
    pub fn reset(&mut self) {
        match self {
            Driver::Recna(r) => r.reset(),
            Driver::Teachers(p) => {
                p.ee.reset_state();
                p.ts.reset_state();
            }
            Driver::Teacher(t) => t.reset_state(),
            Driver::Replay(r) => r.next = 0,
            Driver::Custom(_) => {}
        }
    }

    fn controller(&mut self) -> &mut dyn Controller {
        match self {
            Driver::Recna(r) => r.as_mut(),
            Driver::Teachers(p) => p.as_mut(),
            Driver::Teacher(t) => t.as_mut(),
            Driver::Replay(r) => r,
            Driver::Custom(c) => c.as_mut(),
        }
    }
}

/// One step of an episode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRow {
    /// The step's index, from 0.
    pub step: usize,
    /// The pose before the step.
    pub pose: Pose,
    /// What the sensors read before the step (with noise).
    pub frame: SensorFrame,
    /// The selected behaviour.
    pub behavior: Behavior,
    /// The turn the robot made, degrees: the driver's command clamped to the
    /// robot's limit (0 for a held step or a non-finite command).
    pub turn_deg: f64,
    /// The labeller's turn on the same frame, clamped likewise (`None`
    /// without a labeller, 0 on a held step).
    pub label_deg: Option<f64>,
    /// The robot was held still (the pause after a switch).
    pub held: bool,
    /// A target was captured.
    pub captured: bool,
    /// A new contact with an obstacle began.
    pub collided: bool,
    /// The probed reservoir units after the step, where the driver or the
    /// labeller is RECNA (the driver's, when both are).
    pub probes: Option<[f32; N_PROBES]>,
}

/// The running trajectory fingerprint: FNV-1a over the bits of (x, y) of
/// the pose before every step. `recna eval` reports it as `trajectory_hash`,
/// and the viewer and the web page show the same figure for the same run.
#[derive(Clone, Copy, Debug, Default)]
pub struct TrajectoryHash(Fnv1a);

impl TrajectoryHash {
    /// Adds one position.
    pub fn push(&mut self, x: f64, y: f64) {
        self.0.write_f64(x);
        self.0.write_f64(y);
    }

    /// The hash as 16 hex digits.
    pub fn hex(&self) -> String {
        self.0.hex()
    }
}

impl StepRow {
    /// The row as a recorded sample (a `recna collect` CSV row) with step
    /// index `step` and the recorded turn `turn_deg` (the executed turn, or
    /// the label when a labeller's turn is what is recorded).
    pub fn sample(&self, step: u64, turn_deg: f64) -> Sample {
        Sample {
            step,
            behavior: self.behavior.index() as u8,
            distance: self.frame.distance,
            colour: self.frame.colour_codes(),
            turn_deg,
            x: self.pose.position.x,
            y: self.pose.position.y,
            heading_deg: self.pose.heading_rad.to_degrees(),
            captured: self.captured,
            collided: self.collided,
            touch: self.frame.touch,
        }
    }
}

/// What [`Episode::begin`] saw.
#[derive(Clone, Copy)]
struct Begun {
    t: usize,
    behavior: Behavior,
    held: bool,
    pose: Pose,
    frame: SensorFrame,
}

/// A robot, its driver, an optional labeller and a behaviour schedule.
pub struct Episode {
    world: World,
    driver: Driver,
    labeller: Option<Driver>,
    schedule: Schedule,
    steps: usize,
    hash: TrajectoryHash,
}

/// Clamps a command as the world does before executing it.
fn applied(turn: f64, max: f64) -> f64 {
    if turn.is_finite() {
        turn.clamp(-max, max)
    } else {
        0.0
    }
}

impl Episode {
    /// An episode from step 0.
    pub fn new(world: World, driver: Driver, schedule: Schedule) -> Episode {
        Episode { world, driver, labeller: None, schedule, steps: 0, hash: TrajectoryHash::default() }
    }

    /// Adds a labeller: a second driver asked, at every step, what it would
    /// do on the frame the robot sees (it never moves the robot).
    pub fn with_labeller(mut self, labeller: Driver) -> Episode {
        self.labeller = Some(labeller);
        self
    }

    /// The simulator.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The driver.
    pub fn driver(&self) -> &Driver {
        &self.driver
    }

    /// The driver, mutably.
    pub fn driver_mut(&mut self) -> &mut Driver {
        &mut self.driver
    }

    /// The labeller, if any.
    pub fn labeller(&self) -> Option<&Driver> {
        self.labeller.as_ref()
    }

    /// Swaps the driver and the labeller (the viewer's "teacher drives"
    /// toggle); does nothing without a labeller.
    pub fn swap_driver_and_labeller(&mut self) {
        if let Some(l) = &mut self.labeller {
            std::mem::swap(&mut self.driver, l);
        }
    }

    /// The reservoir, whether it drives or labels.
    pub fn recna(&self) -> Option<&Recna> {
        self.driver.as_recna().or_else(|| self.labeller.as_ref().and_then(Driver::as_recna))
    }

    /// The reservoir, mutably, whether it drives or labels.
    pub fn recna_mut(&mut self) -> Option<&mut Recna> {
        match (&mut self.driver, &mut self.labeller) {
            (Driver::Recna(r), _) => Some(r),
            (_, Some(Driver::Recna(r))) => Some(r),
            _ => None,
        }
    }

    /// The schedule.
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// The schedule, mutably (switches on demand).
    pub fn schedule_mut(&mut self) -> &mut Schedule {
        &mut self.schedule
    }

    /// Steps run so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The trajectory hash so far.
    pub fn trajectory_hash(&self) -> String {
        self.hash.hex()
    }

    /// Moves the robot to `pose` (checked for clearance), keeping the
    /// drivers' state and the step count.
    pub fn place(&mut self, pose: Pose) -> Result<(), ArenaError> {
        let world = self.world.clone().with_pose(pose)?;
        self.world = world;
        Ok(())
    }

    /// Starts over in `world` at step 0 with `schedule`: the drivers reset
    /// (see [`Driver::reset`]), the hash cleared.
    pub fn restart(&mut self, world: World, schedule: Schedule) {
        self.world = world;
        self.schedule = schedule;
        self.driver.reset();
        if let Some(l) = &mut self.labeller {
            l.reset();
        }
        self.steps = 0;
        self.hash = TrajectoryHash::default();
    }

    /// Takes the drivers back (driver, labeller).
    pub fn into_drivers(self) -> (Driver, Option<Driver>) {
        (self.driver, self.labeller)
    }

    /// One step (see the module's doc); returns its row and what the world
    /// did (a default outcome for a held step).
    pub fn step_outcome(&mut self) -> (StepRow, StepOutcome) {
        self.step_overridden(None)
    }

    /// One step in which `turn_deg` is executed instead of the driver's
    /// turn (a person at the keyboard): the driver and the labeller still
    /// act on the frame and hear the outcome, so their state follows the
    /// robot; the row's turn is the executed one (clamped), its label the
    /// labeller's. A held step holds whatever the override.
    pub fn step_with_turn(&mut self, turn_deg: f64) -> StepRow {
        self.step_overridden(Some(turn_deg)).0
    }

    fn step_overridden(&mut self, turn_override: Option<f64>) -> (StepRow, StepOutcome) {
        let begun = self.begin();
        let own = if begun.held {
            self.driver.controller().hold(&begun.frame, begun.behavior);
            0.0
        } else {
            self.driver.controller().act(&begun.frame, begun.behavior)
        };
        self.finish(begun, own, turn_override)
    }

    /// A step's first half, up to the driver: the schedule's behaviour, the
    /// pose (hashed) and the sensors' frame.
    fn begin(&mut self) -> Begun {
        let t = self.steps;
        let (behavior, held) = self.schedule.begin_step(t);
        let pose = self.world.pose();
        self.hash.push(pose.position.x, pose.position.y);
        let frame = self.world.sense();
        Begun { t, behavior, held, pose, frame }
    }

    /// A step's second half, after the driver has acted (or held) on the
    /// frame and commanded `own`: the labeller, the world, what both hear.
    fn finish(&mut self, begun: Begun, own: f64, turn_override: Option<f64>) -> (StepRow, StepOutcome) {
        let Begun { t, behavior, held, pose, frame } = begun;
        let max = self.world.config().max_turn_deg;
        let (turn_deg, label_deg, outcome) = if held {
            if let Some(l) = &mut self.labeller {
                l.controller().hold(&frame, behavior);
            }
            self.world.hold();
            (0.0, self.labeller.as_ref().map(|_| 0.0), StepOutcome::default())
        } else {
            let turn = turn_override.unwrap_or(own);
            let label = self.labeller.as_mut().map(|l| applied(l.controller().act(&frame, behavior), max));
            let outcome = self.world.step(turn);
            self.driver.controller().observe(&outcome);
            if let Some(l) = &mut self.labeller {
                l.controller().observe(&outcome);
            }
            (applied(turn, max), label, outcome)
        };
        self.steps += 1;
        let row = StepRow {
            step: t,
            pose,
            frame,
            behavior,
            turn_deg,
            label_deg,
            held,
            captured: outcome.captured,
            collided: outcome.collided,
            probes: self.recna().map(Recna::probe_values),
        };
        (row, outcome)
    }

    /// One step of each episode of `eps` (each row handed to `row` with the
    /// episode's index), the same bits as stepping each in turn. Where four,
    /// three or two are driven by RECNA on one W (other input weights,
    /// readouts, worlds and schedules allowed: [`Recna::shares_w`]), their
    /// state updates are one pass over W
    /// ([`Recna::step_quad`], [`Recna::step_triple`], [`Recna::step_pair`]);
    /// otherwise they step in pairs, or one after the other.
    pub fn step_together(eps: &mut [Episode], mut row: impl FnMut(usize, StepRow)) {
        if let [a, b, c, d] = eps {
            if let Some(rows) = Self::step_shared([a, b, c, d], Recna::step_quad) {
                rows.into_iter().enumerate().for_each(|(k, r)| row(k, r));
                return;
            }
        }
        if let [a, b, c] = eps {
            if let Some(rows) = Self::step_shared([a, b, c], Recna::step_triple) {
                rows.into_iter().enumerate().for_each(|(k, r)| row(k, r));
                return;
            }
        }
        for (p, pair) in eps.chunks_mut(2).enumerate() {
            match pair {
                [a, b] => match Self::step_shared([a, b], Recna::step_pair) {
                    Some([ra, rb]) => {
                        row(2 * p, ra);
                        row(2 * p + 1, rb);
                    }
                    None => {
                        row(2 * p, a.step());
                        row(2 * p + 1, b.step());
                    }
                },
                [a] => row(2 * p, a.step()),
                _ => unreachable!("chunks of at most two"),
            }
        }
    }

    /// One step of `S` episodes whose drivers are RECNA on one W,
    /// their state updates done together by `update`; None (nothing
    /// stepped) when they are not.
    fn step_shared<const S: usize>(
        mut eps: [&mut Episode; S],
        update: impl FnOnce([&mut Recna; S], [(&SensorFrame, Behavior); S]) -> [f64; S],
    ) -> Option<[StepRow; S]> {
        let first = eps[0].driver.as_recna()?;
        if !eps.iter().all(|e| e.driver.as_recna().is_some_and(|r| r.shares_w(first))) {
            return None;
        }
        let begun: [Begun; S] = std::array::from_fn(|k| eps[k].begin());
        let turns = {
            let recnas = eps.each_mut().map(|e| e.driver.as_recna_mut().expect("checked above"));
            update(recnas, std::array::from_fn(|k| (&begun[k].frame, begun[k].behavior)))
        };
        // RECNA holds as it acts (its state moves on the frame); a held
        // step's command is not executed.
        Some(std::array::from_fn(|k| {
            let own = if begun[k].held { 0.0 } else { turns[k] };
            eps[k].finish(begun[k], own, None).0
        }))
    }

    /// One step; returns its row.
    pub fn step(&mut self) -> StepRow {
        self.step_outcome().0
    }
}

#[cfg(test)]
mod tests;
