//! Data collection: condition the two INASY teachers from naive, freeze them,
//! then record stage 1 (EE teacher, behaviour input 0) and stage 2 (TS
//! teacher, behaviour input 1) in one arena, as the paper's section IV does.

use crate::arena::{Arena, ArenaError, Pose};
use crate::controller::Behavior;
use crate::dataset::{Dataset, Sample};
use crate::episode::{Driver, Episode, Schedule};
use crate::geometry::Vec2;
use crate::rng::Rng;
use crate::robot::RobotConfig;
use crate::teacher::{Drive, Teacher, TeacherParams};
use crate::world::World;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// How a collection runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CollectConfig {
    /// Recorded steps in each stage (the paper: 22,500).
    pub steps_per_stage: usize,
    /// Conditioning steps for each teacher before recording, each teacher
    /// starting naive from the arena's start pose.
    pub conditioning_steps: usize,
    /// The robot (Table I) used in every phase.
    pub robot: RobotConfig,
    /// Hyper-parameters of both teachers.
    pub teacher: TeacherParams,
    /// The run's seed: the sensor noise of each phase (the two conditionings
    /// and the two recorded stages) and the random start poses derive from
    /// it, each on its own stream.
    pub seed: u64,
    /// Start poses per recorded stage: 1 is the paper's single run from the
    /// arena's start; k > 1 splits each stage into k stretches, the later ones
    /// starting from seeded random free poses (an extension for more varied
    /// demonstrations; the teacher and reservoir state carry on).
    #[serde(default = "one")]
    pub start_poses: usize,
    /// Standard deviation (degrees) of Gaussian noise added to the turn the
    /// recording teacher executes, while the turn it intended is recorded
    /// (DART: Laskey et al., 2017). 0 is the paper's plain recording.
    #[serde(default)]
    pub turn_noise_deg: f64,
}

fn one() -> usize {
    1
}

impl Default for CollectConfig {
    fn default() -> Self {
        Self {
            steps_per_stage: 22_500,
            conditioning_steps: 30_000,
            robot: RobotConfig::default(),
            teacher: TeacherParams::default(),
            seed: 1,
            start_poses: 1,
            turn_noise_deg: 0.0,
        }
    }
}

/// Captures and collisions in each block of steps (the learning curve).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// Steps per block (1,000 for the conditioning curves).
    pub block_steps: usize,
    /// Targets captured in each block, block 0 first.
    pub captures: Vec<u64>,
    /// New obstacle contacts (collisions) in each block.
    pub collisions: Vec<u64>,
}

impl Curve {
    fn new(block_steps: usize) -> Self {
        Self { block_steps, ..Default::default() }
    }

    fn record(&mut self, step: usize, captured: bool, collided: bool) {
        let b = step / self.block_steps;
        if self.captures.len() <= b {
            self.captures.resize(b + 1, 0);
            self.collisions.resize(b + 1, 0);
        }
        self.captures[b] += u64::from(captured);
        self.collisions[b] += u64::from(collided);
    }
}

/// Totals for one recorded stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageStats {
    /// Steps recorded in the stage.
    pub steps: usize,
    /// Targets captured over the stage.
    pub captures: u64,
    /// Collisions (new obstacle contacts) over the stage.
    pub collisions: u64,
}

/// Everything a collection produces.
#[derive(Clone, Debug)]
pub struct Collection {
    /// The recorded samples: stage 1 (EE, steps `0..n`), then stage 2 (TS,
    /// steps `n..2n`), `n` being [`CollectConfig::steps_per_stage`].
    pub dataset: Dataset,
    /// The conditioned EE teacher, frozen (learning off), as it was at the
    /// end of stage 1.
    pub ee_teacher: Teacher,
    /// The conditioned TS teacher, frozen, as it was at the end of stage 2.
    pub ts_teacher: Teacher,
    /// The EE teacher's learning curve while conditioning, per 1,000 steps.
    pub ee_curve: Curve,
    /// The TS teacher's learning curve while conditioning, per 1,000 steps.
    pub ts_curve: Curve,
    /// Totals of stage 1 (EE).
    pub ee_stats: StageStats,
    /// Totals of stage 2 (TS).
    pub ts_stats: StageStats,
}

/// Seeds of the sensor-noise streams, one per phase, derived from the run seed.
fn phase_seed(seed: u64, phase: u64) -> u64 {
    seed.wrapping_mul(0x9e37_79b9_7f4a_7c15).wrapping_add(phase)
}

/// Conditions a naive teacher of `drive` for `steps` steps, learning on.
pub fn condition(arena: &Arc<Arena>, drive: Drive, cfg: &CollectConfig) -> Result<(Teacher, Curve), ArenaError> {
    condition_with_progress(arena, drive, cfg, &mut |_| {})
}

/// [`condition`], calling `progress(steps done)` after every 1,000 steps
/// (the curve's blocks) and at the end.
pub fn condition_with_progress(
    arena: &Arc<Arena>,
    drive: Drive,
    cfg: &CollectConfig,
    progress: &mut dyn FnMut(usize),
) -> Result<(Teacher, Curve), ArenaError> {
    let phase = match drive {
        Drive::Explore => 1,
        Drive::SeekTargets => 2,
    };
    let world = World::new(arena.clone(), cfg.robot, phase_seed(cfg.seed, phase))?;
    let teacher = Teacher::naive(drive, cfg.teacher);
    let behavior = match drive {
        Drive::Explore => Behavior::Ee,
        Drive::SeekTargets => Behavior::Ts,
    };
    let mut episode = Episode::new(world, Driver::Teacher(Box::new(teacher)), Schedule::single(behavior));
    let mut curve = Curve::new(1000);
    for step in 0..cfg.conditioning_steps {
        let row = episode.step();
        curve.record(step, row.captured, row.collided);
        if (step + 1) % curve.block_steps == 0 {
            progress(step + 1);
        }
    }
    progress(cfg.conditioning_steps);
    match episode.into_drivers().0 {
        Driver::Teacher(t) => Ok((t.frozen(), curve)),
        _ => unreachable!("the episode was built with a teacher"),
    }
}

/// Runs a frozen teacher for `steps` steps from the arena's start pose and
/// records what it saw and did (the teacher's short-term state is reset
/// first; its weights are kept).
pub fn record(
    arena: &Arc<Arena>,
    teacher: &mut Teacher,
    behavior: Behavior,
    steps: usize,
    first_step: u64,
    cfg: &CollectConfig,
    out: &mut Vec<Sample>,
) -> Result<StageStats, ArenaError> {
    let world = World::new(arena.clone(), cfg.robot, phase_seed(cfg.seed, 10 + behavior.index() as u64))?;
    teacher.reset_state();
    let own = Driver::Teacher(Box::new(teacher.clone()));
    let mut episode = if cfg.turn_noise_deg > 0.0 {
        // The noisy copy drives; the same teacher, seeing the same frames and
        // outcomes, labels each frame with the turn it intended.
        let noise = Rng::stream(cfg.seed, crate::rng::streams::TURN_NOISE + behavior.index() as u64);
        let noisy = NoisyTeacher { teacher: teacher.clone(), noise, sd_deg: cfg.turn_noise_deg };
        Episode::new(world, Driver::Custom(Box::new(noisy)), Schedule::single(behavior)).with_labeller(own)
    } else {
        Episode::new(world, own, Schedule::single(behavior))
    };
    let mut stats = StageStats { steps, ..Default::default() };
    let stretch = steps.div_ceil(cfg.start_poses.max(1)).max(1);
    let mut poses = Rng::stream(cfg.seed, crate::rng::streams::START_POSES + behavior.index() as u64);
    for k in 0..steps {
        if k > 0 && k % stretch == 0 {
            episode.place(random_free_pose(arena, &cfg.robot, &mut poses)?)?;
        }
        let row = episode.step();
        stats.captures += u64::from(row.captured);
        stats.collisions += u64::from(row.collided);
        out.push(row.sample(first_step + k as u64, row.label_deg.unwrap_or(row.turn_deg)));
    }
    let (driver, labeller) = episode.into_drivers();
    if let Driver::Teacher(t) = labeller.unwrap_or(driver) {
        *teacher = *t;
    }
    Ok(stats)
}

/// A recording teacher whose executed turn is perturbed (DART); it hears the
/// outcomes as the teacher itself would.
struct NoisyTeacher {
    teacher: Teacher,
    noise: Rng,
    sd_deg: f64,
}

impl crate::controller::Controller for NoisyTeacher {
    fn act(&mut self, frame: &crate::robot::SensorFrame, _: Behavior) -> f64 {
        self.teacher.act(frame) + self.sd_deg * self.noise.normal()
    }

    fn observe(&mut self, outcome: &crate::world::StepOutcome) {
        self.teacher.observe(outcome);
    }

    fn hold(&mut self, _: &crate::robot::SensorFrame, _: Behavior) {}
}

/// A pose whose body is at least 5 d.u. clear of every obstacle and target,
/// with a uniform heading, drawn only where the robot can get to from the
/// arena's start: a uniformly chosen cell of [`Arena::reachable_cells`]
/// (cells of half the margin, so no wall passes between neighbours), then a
/// uniform point in it, checked for clearance. Gives up with
/// [`ArenaError::NoFreePose`] when no cell is reachable or after 10,000 draws.
pub fn random_free_pose(arena: &Arena, robot: &RobotConfig, rng: &mut Rng) -> Result<Pose, ArenaError> {
    let margin = robot.radius_du + 5.0;
    let fail = |why: &str| ArenaError::NoFreePose { source_name: arena.source_name.clone(), why: why.into() };
    let mut reach = arena.reachable_cells(margin, margin / 2.0);
    if reach.cells.is_empty() {
        // The start itself is less than `margin` from a wall (a generated
        // arena may start the robot in a corridor): the places `margin`
        // clear that the body can get to through narrower passages.
        reach = arena.reachable_cells(robot.radius_du + 1.0, margin / 2.0);
        reach.cells.retain(|&c| arena.obstacle_distance(c) >= margin);
    }
    if reach.cells.is_empty() {
        return Err(fail(&format!("no place {margin} d.u. clear of the obstacles is reachable from the start")));
    }
    for _ in 0..10_000 {
        let k = ((rng.uniform() * reach.cells.len() as f64) as usize).min(reach.cells.len() - 1);
        let c = reach.cells[k];
        let h = reach.cell_du / 2.0;
        let p = Vec2::new(c.x - h + rng.uniform() * reach.cell_du, c.y - h + rng.uniform() * reach.cell_du);
        let heading_rad = (rng.uniform() * 2.0 - 1.0) * std::f64::consts::PI;
        if arena.obstacle_distance(p) >= margin
            && !arena.inside_obstacle(p)
            && arena.targets.iter().all(|t| t.distance_to(p) >= margin)
        {
            return Ok(Pose { position: p, heading_rad });
        }
    }
    Err(fail(&format!("10,000 draws found no place {margin} d.u. clear of every obstacle and target")))
}

/// Conditioning, then the two recorded stages. Each teacher's conditioning
/// and stage use worlds and streams of their own, so the EE teacher's and
/// the TS teacher's run side by side where there are two cores (the same
/// bits as one after the other; an EE error is still the one reported).
pub fn collect(arena: &Arc<Arena>, cfg: &CollectConfig) -> Result<Collection, ArenaError> {
    let n = cfg.steps_per_stage;
    let stage = |drive: Drive, behavior: Behavior, first_step: u64| {
        let (mut teacher, curve) = condition(arena, drive, cfg)?;
        let mut samples = Vec::with_capacity(n);
        let stats = record(arena, &mut teacher, behavior, n, first_step, cfg, &mut samples)?;
        Ok::<_, ArenaError>((teacher, curve, samples, stats))
    };
    let (ee, ts) = if crate::two_threads::two_cores_available() {
        std::thread::scope(|s| {
            let ts = s.spawn(|| stage(Drive::SeekTargets, Behavior::Ts, n as u64));
            let ee = stage(Drive::Explore, Behavior::Ee, 0);
            (ee, ts.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)))
        })
    } else {
        (stage(Drive::Explore, Behavior::Ee, 0), stage(Drive::SeekTargets, Behavior::Ts, n as u64))
    };
    let (ee_teacher, ee_curve, mut samples, ee_stats) = ee?;
    let (ts_teacher, ts_curve, ts_samples, ts_stats) = ts?;
    samples.extend(ts_samples);
    Ok(Collection { dataset: Dataset { samples }, ee_teacher, ts_teacher, ee_curve, ts_curve, ee_stats, ts_stats })
}

#[cfg(test)]
mod tests;
