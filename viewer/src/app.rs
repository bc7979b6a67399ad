//! The viewer's driver: it owns the core's simulator, a RECNA controller and
//! the two teachers, steps them, and keeps what the screen shows (trail,
//! switch marks, a sliding window of reservoir states and outputs). It has
//! no simulation of its own and no GPU code.

use recna::collect::{condition, CollectConfig};
use recna::controller::{Behavior, Controller};
use recna::geometry::Vec2;
use recna::model::Model;
use recna::recna::{Recna, N_PROBES};
use recna::robot::{Hit, SensorFrame, N_SENSORS};
use recna::teacher::{Drive, Teacher};
use recna::world::World;
use recna::{Arena, Fnv1a};
use std::collections::VecDeque;
use std::sync::Arc;

/// The paper's pause at a behaviour switch, steps.
pub const SWITCH_PAUSE_STEPS: usize = 15;
/// The paper's protocol: switch every so many steps.
pub const PROTOCOL_PHASE_STEPS: u64 = 5_000;
/// Steps kept in the plots' sliding window.
pub const PLOT_WINDOW: usize = 2_000;
/// Most trail points kept.
const TRAIL_LIMIT: usize = 60_000;

/// Who turns the robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Driver {
    Recna,
    Teacher,
}

/// One step of the plots' history.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlotSample {
    pub probes: [f32; N_PROBES],
    /// RECNA's turn, degrees.
    pub recna_turn: f64,
    /// The selected teacher's turn on the same frame, degrees.
    pub teacher_turn: f64,
    pub behavior: Behavior,
    pub held: bool,
}

/// A trail point: where the robot was and which behaviour was selected.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrailPoint {
    pub position: Vec2,
    pub behavior: Behavior,
}

/// Everything the viewer drives.
pub struct App {
    pub arena: Arc<Arena>,
    model: Model,
    seed: u64,
    world: World,
    recna: Recna,
    ee_teacher: Teacher,
    ts_teacher: Teacher,
    pub behavior: Behavior,
    pub driver: Driver,
    pub paused: bool,
    pub steps_per_frame: usize,
    pub protocol: bool,
    pub show_rays: bool,
    pub show_trail: bool,
    pause_left: usize,
    frame: SensorFrame,
    pub trail: Vec<TrailPoint>,
    pub switch_marks: Vec<Vec2>,
    pub history: VecDeque<PlotSample>,
    /// Steps since the start; the step at which each plotted sample was taken
    /// is `steps - history.len() + k`.
    pub steps: u64,
    /// FNV-1a over the bits of (x, y) before every step: the same figure
    /// `recna eval` reports as `trajectory_hash` for the same run.
    trajectory_hash: Fnv1a,
}

fn conditioned(arena: &Arc<Arena>, drive: Drive, seed: u64) -> anyhow::Result<Teacher> {
    let cfg = CollectConfig { seed, ..Default::default() };
    Ok(condition(arena, drive, &cfg)?.0)
}

impl App {
    /// Sets up a run. The teachers are conditioned in `teacher_arena` (E1, as
    /// for the training data) from `seed`; the robot runs in `arena`.
    pub fn new(model: Model, arena: Arc<Arena>, teacher_arena: &Arc<Arena>, seed: u64) -> anyhow::Result<App> {
        let world = World::new(arena.clone(), Default::default(), seed)?;
        let recna = Recna::new(model.reservoir.clone(), &model.readout);
        let ee_teacher = conditioned(teacher_arena, Drive::Explore, seed)?;
        let ts_teacher = conditioned(teacher_arena, Drive::SeekTargets, seed)?;
        let frame = world.sense_exact();
        Ok(App {
            arena,
            model,
            seed,
            world,
            recna,
            ee_teacher,
            ts_teacher,
            behavior: Behavior::Ee,
            driver: Driver::Recna,
            paused: false,
            steps_per_frame: 10,
            protocol: false,
            show_rays: true,
            show_trail: true,
            pause_left: 0,
            frame,
            trail: Vec::new(),
            switch_marks: Vec::new(),
            history: VecDeque::with_capacity(PLOT_WINDOW),
            steps: 0,
            trajectory_hash: Fnv1a::default(),
        })
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    pub fn recna(&self) -> &Recna {
        &self.recna
    }

    /// The last sensor frame (what the rays show).
    pub fn frame(&self) -> &SensorFrame {
        &self.frame
    }

    /// Whether the robot is in the pause after a switch.
    pub fn holding(&self) -> bool {
        self.pause_left > 0
    }

    /// Back to the start pose, x(0) = 0, empty trail; keeps the settings.
    pub fn reset(&mut self) {
        self.world = World::new(self.arena.clone(), Default::default(), self.seed).expect("arena was checked at start");
        self.recna.reset();
        self.ee_teacher.reset_state();
        self.ts_teacher.reset_state();
        self.frame = self.world.sense_exact();
        self.trail.clear();
        self.switch_marks.clear();
        self.history.clear();
        self.pause_left = 0;
        self.steps = 0;
        self.trajectory_hash = Fnv1a::default();
        self.behavior = Behavior::Ee;
    }

    /// The trajectory hash so far (16 hex digits).
    pub fn trajectory_hash(&self) -> String {
        self.trajectory_hash.hex()
    }

    /// Switches EE/TS, with the paper's 15-step pause.
    pub fn switch_behavior(&mut self) {
        self.set_behavior(self.behavior.other());
    }

    pub fn set_behavior(&mut self, b: Behavior) {
        if b != self.behavior {
            self.behavior = b;
            self.pause_left = SWITCH_PAUSE_STEPS;
            self.switch_marks.push(self.world.pose().position);
        }
    }

    /// One simulation step.
    pub fn step(&mut self) {
        if self.protocol && self.steps > 0 && self.steps.is_multiple_of(PROTOCOL_PHASE_STEPS) {
            self.switch_behavior();
        }
        let pose = self.world.pose();
        self.trajectory_hash.write_f64(pose.position.x);
        self.trajectory_hash.write_f64(pose.position.y);
        let frame = self.world.sense();
        let behavior = self.behavior;
        let held = self.pause_left > 0;
        let (recna_turn, teacher_turn) = if held {
            self.recna.hold(&frame, behavior);
            self.world.hold();
            self.pause_left -= 1;
            (0.0, 0.0)
        } else {
            let r = self.recna.act(&frame, behavior);
            let t = match behavior {
                Behavior::Ee => self.ee_teacher.act(&frame),
                Behavior::Ts => self.ts_teacher.act(&frame),
            };
            let turn = if self.driver == Driver::Recna { r } else { t };
            let out = self.world.step(turn);
            self.ee_teacher.observe(&out);
            self.ts_teacher.observe(&out);
            (r, t)
        };
        self.frame = frame;
        self.steps += 1;
        if self.trail.len() == TRAIL_LIMIT {
            self.trail.drain(..TRAIL_LIMIT / 2);
        }
        self.trail.push(TrailPoint { position: self.world.pose().position, behavior });
        if self.history.len() == PLOT_WINDOW {
            self.history.pop_front();
        }
        let clamp = |v: f64| v.clamp(-15.0, 15.0);
        self.history.push_back(PlotSample {
            probes: self.recna.probe_values(),
            recna_turn: clamp(recna_turn),
            teacher_turn: clamp(teacher_turn),
            behavior,
            held,
        });
    }

    /// A frame's worth of steps (none when paused).
    pub fn advance(&mut self) {
        if !self.paused {
            for _ in 0..self.steps_per_frame {
                self.step();
            }
        }
    }

    /// Each ray from the current pose to what it hits (noiseless geometry;
    /// the noise shows in the plots), with the hit.
    pub fn rays(&self) -> [(Vec2, Vec2, Hit); N_SENSORS] {
        let cfg = self.world.config();
        let exact = self.world.sense_exact();
        std::array::from_fn(|i| {
            let (o, d) = self.world.sensor_ray(i);
            let len = cfg.radius_du + exact.distance[i] * cfg.sensor_range_du;
            (o, o.plus(d.scale(len)), exact.hit[i])
        })
    }
}
