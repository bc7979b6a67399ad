//! The viewer's driver: it holds one core [`Episode`] (RECNA and the
//! conditioned teacher pair, one driving and the other labelling the same
//! frames, under an on-demand or the paper's schedule) and keeps only what
//! the screen shows: the trail, switch marks, a sliding window of reservoir
//! states and turns, the speed. It has no simulation loop of its own and no
//! GPU code.

use crate::heatmap::Heatmap;
use crate::state_map::StateMap;
use recna::collect::{condition, CollectConfig};
use recna::controller::{Behavior, TeacherPair};
use recna::dataset::{Dataset, Sample};
use recna::episode::{Driver, Episode, Schedule, StepRow};
use recna::geometry::Vec2;
use recna::model::Model;
use recna::protocol::ProtocolConfig;
use recna::recna::{Recna, N_PROBES};
use recna::robot::{Hit, SensorFrame, N_SENSORS};
use recna::teacher::Drive;
use recna::world::World;
use recna::Arena;
use std::collections::VecDeque;
use std::sync::Arc;

/// Steps kept in the plots' sliding window.
pub const PLOT_WINDOW: usize = 2_000;
/// Most trail points kept.
const TRAIL_LIMIT: usize = 60_000;

/// Who turns the robot (the other one labels: it is asked what it would do).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DriverKind {
    /// RECNA drives; the selected teacher's turn is plotted beside it.
    Recna,
    /// The selected teacher drives; RECNA runs on the same frames.
    Teacher,
}

/// One step of the plots' history.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlotSample {
    /// The probed units' states after the step.
    pub probes: [f32; N_PROBES],
    /// RECNA's turn, degrees (while a person drives: the person's).
    pub recna_turn: f64,
    /// The selected teacher's turn on the same frame, degrees.
    pub teacher_turn: f64,
    /// The selected behaviour.
    pub behavior: Behavior,
    /// The robot was held (the pause after a switch).
    pub held: bool,
}

/// A trail point: where the robot was and which behaviour was selected.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrailPoint {
    /// The robot's position after the step.
    pub position: Vec2,
    /// The behaviour selected during the step.
    pub behavior: Behavior,
}

/// A recorded demonstration: what was executed while recording (moving
/// steps only), labelled with the behaviour selected at each step.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// Who drove: `recna`, `teacher` or `person`; `file` for an uploaded CSV.
    pub source: &'static str,
    /// The rows, in the `recna collect` CSV's layout.
    pub samples: Vec<Sample>,
    /// Targets captured while recording.
    pub captures: u64,
    /// Collisions while recording.
    pub collisions: u64,
}

impl Recording {
    /// The behaviour of the recording, if it is one: `ee`, `ts`, `taught`
    /// (the third) or `mixed` (none yet: `empty`).
    pub fn behavior(&self) -> &'static str {
        let has = |b: u8| self.samples.iter().any(|s| s.behavior == b);
        match [has(0), has(1), has(2)] {
            [true, false, false] => "ee",
            [false, true, false] => "ts",
            [false, false, true] => "taught",
            [false, false, false] => "empty",
            _ => "mixed",
        }
    }
}

/// The recordings as one `recna collect` CSV (steps numbered on through all
/// of them), which `recna train` reads.
pub fn recordings_csv(recordings: &[Recording]) -> String {
    let samples = recordings
        .iter()
        .flat_map(|r| r.samples.iter())
        .enumerate()
        .map(|(k, s)| Sample { step: k as u64, ..*s })
        .collect();
    Dataset { samples }.to_csv()
}

/// Everything the viewer drives.
pub struct App {
    /// The arena the robot runs in.
    pub arena: Arc<Arena>,
    model: Model,
    seed: u64,
    episode: Episode,
    /// No steps while paused.
    pub paused: bool,
    /// Steps per drawn frame.
    pub steps_per_frame: usize,
    /// Draw the sensor rays.
    pub show_rays: bool,
    /// Draw the trail.
    pub show_trail: bool,
    frame: SensorFrame,
    /// Where the robot has been.
    pub trail: Vec<TrailPoint>,
    /// Where each behaviour switch happened.
    pub switch_marks: Vec<Vec2>,
    /// The plots' sliding window; the step at which sample `k` was taken is
    /// `steps() - history.len() + k`.
    pub history: VecDeque<PlotSample>,
    /// A person drives (the keyboard): `person_turn_deg` is executed every
    /// step while RECNA and the teachers ride along on the same frames.
    pub person: bool,
    /// The person's turn, degrees (left positive; clamped to ±15° by the robot).
    pub person_turn_deg: f64,
    /// Where the person points (arena units; the page's mouse or finger held
    /// down): while set, each step turns toward it, as far as the robot can
    /// turn, in place of `person_turn_deg`.
    pub person_aim: Option<Vec2>,
    /// The demonstration being recorded, if any.
    pub recording: Option<Recording>,
    /// The finished recordings.
    pub recordings: Vec<Recording>,
    /// Keep and draw the state map (off by default: it costs a copy of the
    /// state a step and a principal-component fit every 200 steps).
    pub show_state_map: bool,
    /// The reservoir's recent states and their two principal components.
    pub state_map: StateMap,
    /// Keep and draw the heatmap of all units (off by default: a copy of the
    /// state a step).
    pub show_heatmap: bool,
    /// All units' recent states.
    pub heatmap: Heatmap,
    /// The name of a third behaviour, taught by demonstration (input −1):
    /// the model's, or one the page adds to demonstrate it.
    pub taught_name: Option<String>,
}

/// The teacher pair conditioned from naive in `arena` with `seed` (the
/// collect defaults: the same teachers `recna collect` records).
pub fn conditioned_teachers(arena: &Arc<Arena>, seed: u64) -> anyhow::Result<TeacherPair> {
    let cfg = CollectConfig { seed, ..Default::default() };
    Ok(TeacherPair { ee: condition(arena, Drive::Explore, &cfg)?.0, ts: condition(arena, Drive::SeekTargets, &cfg)?.0 })
}

/// The schedule of a fresh run from `first`: the paper's protocol, or
/// switches on demand.
fn schedule(protocol: bool, first: Behavior) -> Schedule {
    if protocol {
        ProtocolConfig { first, ..Default::default() }.schedule()
    } else {
        Schedule::on_demand(first)
    }
}

impl App {
    /// Sets up a run. The teachers are conditioned in `teacher_arena` (E1, as
    /// for the training data) from `seed`; the robot runs in `arena`.
    pub fn new(model: Model, arena: Arc<Arena>, teacher_arena: &Arc<Arena>, seed: u64) -> anyhow::Result<App> {
        let teachers = conditioned_teachers(teacher_arena, seed)?;
        App::with_teachers(model, arena, teachers, seed)
    }

    /// Sets up a run with teachers conditioned already (see
    /// [`conditioned_teachers`]; conditioning takes seconds, so the page
    /// keeps one pair across model and arena changes). `seed` is the sensor
    /// noise's.
    pub fn with_teachers(model: Model, arena: Arc<Arena>, teachers: TeacherPair, seed: u64) -> anyhow::Result<App> {
        let world = World::new(arena.clone(), Default::default(), seed)?;
        let recna = Recna::new(model.reservoir.clone(), &model.readout);
        let frame = world.sense_exact();
        let episode = Episode::new(world, Driver::Recna(Box::new(recna)), schedule(false, Behavior::Ee))
            .with_labeller(Driver::Teachers(Box::new(teachers)));
        let taught_name = model.behavior_name(2).map(String::from);
        Ok(App {
            arena,
            model,
            seed,
            episode,
            paused: false,
            steps_per_frame: 10,
            show_rays: true,
            show_trail: true,
            frame,
            trail: Vec::new(),
            switch_marks: Vec::new(),
            history: VecDeque::with_capacity(PLOT_WINDOW),
            person: false,
            person_turn_deg: 0.0,
            person_aim: None,
            recording: None,
            recordings: Vec::new(),
            show_state_map: false,
            state_map: StateMap::default(),
            show_heatmap: false,
            heatmap: Heatmap::default(),
            taught_name,
        })
    }

    /// Whether a third, taught behaviour exists (the model's or added).
    pub fn has_taught_behavior(&self) -> bool {
        self.taught_name.is_some()
    }

    /// A behaviour's name for display: EE, TS or the taught one's.
    pub fn behavior_name(&self, b: Behavior) -> String {
        match (b, &self.taught_name) {
            (Behavior::Taught, Some(name)) => name.clone(),
            _ => b.label().to_string(),
        }
    }

    /// The model RECNA runs.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The simulator.
    pub fn world(&self) -> &World {
        self.episode.world()
    }

    /// The reservoir controller (driving or labelling).
    pub fn recna(&self) -> &Recna {
        self.episode.recna().expect("the viewer's episode always holds RECNA")
    }

    /// The last sensor frame (what the rays show).
    pub fn frame(&self) -> &SensorFrame {
        &self.frame
    }

    /// Steps since the start.
    pub fn steps(&self) -> u64 {
        self.episode.steps() as u64
    }

    /// The behaviour selected now.
    pub fn behavior(&self) -> Behavior {
        self.episode.schedule().behavior()
    }

    /// Whether the robot is in the pause after a switch.
    pub fn holding(&self) -> bool {
        self.episode.schedule().holding()
    }

    /// Who drives.
    pub fn driver(&self) -> DriverKind {
        match self.episode.driver() {
            Driver::Recna(_) => DriverKind::Recna,
            _ => DriverKind::Teacher,
        }
    }

    /// Lets RECNA or the teachers drive from the next step (the other labels).
    pub fn set_driver(&mut self, kind: DriverKind) {
        if kind != self.driver() {
            self.episode.swap_driver_and_labeller();
        }
    }

    /// Whether the paper's protocol switches the behaviour every 5,000 steps.
    pub fn protocol(&self) -> bool {
        self.episode.schedule().switch_every().is_some()
    }

    /// Turns the paper's periodic switching on or off (from the current
    /// step; [`App::reset`] starts a protocol run from step 0).
    pub fn set_protocol(&mut self, on: bool) {
        let every = on.then(|| ProtocolConfig::default().switch_every);
        self.episode.schedule_mut().set_switch_every(every);
    }

    /// Back to the start pose, x(0) = 0, empty trail, EE selected; keeps the
    /// settings (driver, protocol, speed).
    pub fn reset(&mut self) {
        self.reset_with(Behavior::Ee);
    }

    /// As [`App::reset`], starting with `behavior` selected (no pause).
    pub fn reset_with(&mut self, behavior: Behavior) {
        let world = World::new(self.arena.clone(), Default::default(), self.seed).expect("arena was checked at start");
        self.frame = world.sense_exact();
        self.episode.restart(world, schedule(self.protocol(), behavior));
        self.trail.clear();
        self.switch_marks.clear();
        self.history.clear();
        self.state_map.clear();
        self.heatmap.clear();
    }

    /// The trajectory hash so far (16 hex digits): the figure `recna eval`
    /// reports for the same run.
    pub fn trajectory_hash(&self) -> String {
        self.episode.trajectory_hash()
    }

    /// Switches EE/TS, with the paper's 15-step pause.
    pub fn switch_behavior(&mut self) {
        self.set_behavior(self.behavior().other());
    }

    /// Selects `b` (a change starts the pause and leaves a switch mark).
    pub fn set_behavior(&mut self, b: Behavior) {
        if self.episode.schedule_mut().request(b) {
            self.switch_marks.push(self.world().pose().position);
        }
    }

    /// The turn toward `aim`, degrees (left positive), within the robot's
    /// ±15°: where the pointer is, the robot heads.
    pub fn turn_toward(&self, aim: Vec2) -> f64 {
        let pose = self.world().pose();
        let v = aim.minus(pose.position);
        let bearing = recna::world::wrap_angle(v.y.atan2(v.x) - pose.heading_rad).to_degrees();
        let max = self.world().config().max_turn_deg;
        bearing.clamp(-max, max)
    }

    /// One simulation step.
    pub fn step(&mut self) {
        let before = self.behavior();
        let row = if self.person {
            let turn = self.person_aim.map_or(self.person_turn_deg, |aim| self.turn_toward(aim));
            self.episode.step_with_turn(turn)
        } else {
            self.episode.step()
        };
        if row.behavior != before {
            self.switch_marks.push(row.pose.position);
        }
        if let Some(rec) = &mut self.recording {
            // The pause after a switch is not a demonstration.
            if !row.held {
                rec.samples.push(row.sample(rec.samples.len() as u64, row.turn_deg));
                rec.captures += u64::from(row.captured);
                rec.collisions += u64::from(row.collided);
            }
        }
        self.record(&row);
    }

    /// Starts recording what is executed from the next step (the driver's or
    /// the person's turns, labelled with the selected behaviour); a
    /// recording in progress is finished first.
    pub fn start_recording(&mut self) {
        self.stop_recording();
        let source = if self.person {
            "person"
        } else {
            match self.driver() {
                DriverKind::Recna => "recna",
                DriverKind::Teacher => "teacher",
            }
        };
        self.recording = Some(Recording { source, samples: Vec::new(), captures: 0, collisions: 0 });
    }

    /// Finishes the recording in progress (kept unless it is empty).
    pub fn stop_recording(&mut self) {
        if let Some(rec) = self.recording.take() {
            if !rec.samples.is_empty() {
                self.recordings.push(rec);
            }
        }
    }

    /// Keeps what the screen shows of one step.
    fn record(&mut self, row: &StepRow) {
        self.frame = row.frame;
        if self.show_state_map || self.show_heatmap {
            let recna = self.episode.recna().expect("the viewer's episode always holds RECNA");
            let state = &recna.state()[..recna.reservoir().size()];
            if self.show_state_map {
                self.state_map.push(state, row.behavior);
            }
            if self.show_heatmap {
                self.heatmap.push(state);
            }
        }
        if self.trail.len() == TRAIL_LIMIT {
            self.trail.drain(..TRAIL_LIMIT / 2);
        }
        self.trail.push(TrailPoint { position: self.world().pose().position, behavior: row.behavior });
        if self.history.len() == PLOT_WINDOW {
            self.history.pop_front();
        }
        let label = row.label_deg.unwrap_or(0.0);
        let (recna_turn, teacher_turn) = match self.driver() {
            DriverKind::Recna => (row.turn_deg, label),
            DriverKind::Teacher => (label, row.turn_deg),
        };
        self.history.push_back(PlotSample {
            probes: row.probes.unwrap_or_default(),
            recna_turn,
            teacher_turn,
            behavior: row.behavior,
            held: row.held,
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
        let cfg = self.world().config();
        let exact = self.world().sense_exact();
        std::array::from_fn(|i| {
            let (o, d) = self.world().sensor_ray(i);
            let len = cfg.radius_du + exact.distance[i] * cfg.sensor_range_du;
            (o, o.plus(d.scale(len)), exact.hit[i])
        })
    }
}
