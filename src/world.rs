//! The simulator: one robot in an arena, stepped by a controller's turn.
//!
//! A step turns the robot by the (clamped) command, then moves it forward at
//! constant speed unless that would make its body overlap an obstacle, in
//! which case it stays where it is (a collision, counted once per new
//! contact). Touching a present target captures it: the target disappears
//! and every other absent target is put back, so one is always present.

use crate::arena::{Arena, ArenaError, Pose};
use crate::geometry::Vec2;
use crate::rng::Rng;
use crate::robot::{cast, sensor_bearing_deg, Hit, RobotConfig, SensorFrame, Touch, N_SENSORS};
use std::sync::Arc;

/// What one step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepOutcome {
    /// A target was touched (and removed) this step.
    pub captured: bool,
    /// This step started a new contact with an obstacle.
    pub collided: bool,
    /// The forward move was refused (the body would have overlapped).
    pub blocked: bool,
    /// Bearing of the obstacle contact, radians from the heading (left +),
    /// when blocked.
    pub contact_bearing_rad: Option<f64>,
    /// Bearing of the captured target's centre, radians from the heading.
    pub capture_bearing_rad: Option<f64>,
}

/// The simulator state.
#[derive(Clone, Debug)]
pub struct World {
    arena: Arc<Arena>,
    config: RobotConfig,
    pose: Pose,
    targets_present: Vec<bool>,
    in_contact: bool,
    touch: Touch,
    steps: u64,
    captures: u64,
    collisions: u64,
    noise: Rng,
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::PI;
    let mut a = a % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    } else if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

impl World {
    /// A robot at the arena's start pose; sensor noise drawn from `seed`.
    pub fn new(arena: Arc<Arena>, config: RobotConfig, seed: u64) -> Result<World, ArenaError> {
        arena.check_start_clearance(config.radius_du)?;
        let n = arena.targets.len();
        Ok(World {
            pose: arena.start,
            arena,
            config,
            targets_present: vec![true; n],
            in_contact: false,
            touch: Touch::default(),
            steps: 0,
            captures: 0,
            collisions: 0,
            noise: Rng::stream(seed, crate::rng::streams::SENSOR_NOISE),
        })
    }

    /// Same world, robot placed at `pose` (checked for clearance).
    pub fn with_pose(mut self, pose: Pose) -> Result<World, ArenaError> {
        self.arena.check_clearance_at(pose.position, self.config.radius_du)?;
        self.pose = pose;
        self.touch = Touch::default();
        Ok(self)
    }

    /// The arena (shared: worlds on one arena hold a single copy).
    pub fn arena(&self) -> &Arc<Arena> {
        &self.arena
    }

    /// The robot's physical parameters (Table I).
    pub fn config(&self) -> &RobotConfig {
        &self.config
    }

    /// Where the robot is now (the pose the next step starts from).
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// For each of the arena's targets (same order), whether it is present;
    /// a captured one is absent until another is captured.
    pub fn targets_present(&self) -> &[bool] {
        &self.targets_present
    }

    /// Steps taken since the world was made, held steps included.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Targets captured since the world was made.
    pub fn captures(&self) -> u64 {
        self.captures
    }

    /// Collisions since the world was made: new contacts, a blocked stretch
    /// along a wall counting once.
    pub fn collisions(&self) -> u64 {
        self.collisions
    }

    /// Whether the robot is in contact: blocked on some step and not yet
    /// more than one step's length clear of every obstacle since.
    pub fn in_contact(&self) -> bool {
        self.in_contact
    }

    /// The ray of sensor `i` as (origin, unit direction).
    pub fn sensor_ray(&self, i: usize) -> (Vec2, Vec2) {
        let a = self.pose.heading_rad + sensor_bearing_deg(i).to_radians();
        (self.pose.position, Vec2::from_angle(a))
    }

    /// Noiseless readings at the current pose.
    pub fn sense_exact(&self) -> SensorFrame {
        let mut frame = SensorFrame { distance: [1.0; N_SENSORS], hit: [Hit::Nothing; N_SENSORS], touch: self.touch };
        for i in 0..N_SENSORS {
            let (o, d) = self.sensor_ray(i);
            let (r, h) = cast(&self.arena, &self.targets_present, o, d, &self.config);
            frame.distance[i] = r;
            frame.hit[i] = h;
        }
        frame
    }

    /// Readings at the current pose with Gaussian noise on each distance,
    /// clamped to [0, 1]. Draws `N_SENSORS` normals from the noise stream.
    pub fn sense(&mut self) -> SensorFrame {
        let mut frame = self.sense_exact();
        for d in &mut frame.distance {
            let z = self.noise.normal();
            *d = (*d + self.config.noise_std * z).clamp(0.0, 1.0);
        }
        frame
    }

    /// One step: turn by `turn_deg` (clamped to the robot's limit; a
    /// non-finite command counts as 0), then move forward if free.
    pub fn step(&mut self, turn_deg: f64) -> StepOutcome {
        let max = self.config.max_turn_deg;
        let turn = if turn_deg.is_finite() { turn_deg.clamp(-max, max) } else { 0.0 };
        self.pose.heading_rad = wrap_angle(self.pose.heading_rad + turn.to_radians());
        let ahead = self.pose.position.plus(Vec2::from_angle(self.pose.heading_rad).scale(self.config.speed_du));
        let mut out = StepOutcome::default();
        if self.clearance(ahead) < self.config.radius_du {
            out.blocked = true;
            out.collided = !self.in_contact;
            let bearing = self.bearing_to(self.closest_obstacle_point(ahead));
            out.contact_bearing_rad = Some(bearing);
            self.touch = self.touch.blocked_again(if bearing >= 0.0 { 1 } else { -1 });
            if out.collided {
                self.collisions += 1;
            }
            self.in_contact = true;
        } else {
            self.touch = Touch::default();
            self.pose.position = ahead;
            // A contact lasts until the body is more than one step clear, so
            // grazing along a wall is one collision, not one per step.
            self.in_contact = self.in_contact && self.clearance(ahead) < self.config.radius_du + self.config.speed_du;
        }
        self.steps += 1;
        self.check_capture(&mut out);
        out
    }

    /// A step in which the robot stays still (the pause at a behaviour
    /// switch): no turn, no move, no capture.
    pub fn hold(&mut self) {
        self.steps += 1;
    }

    fn clearance(&self, p: Vec2) -> f64 {
        self.arena.obstacle_distance(p)
    }

    fn closest_obstacle_point(&self, p: Vec2) -> Vec2 {
        self.arena.closest_obstacle_point(p)
    }

    fn bearing_to(&self, p: Vec2) -> f64 {
        let v = p.minus(self.pose.position);
        wrap_angle(libm::atan2(v.y, v.x) - self.pose.heading_rad)
    }

    fn check_capture(&mut self, out: &mut StepOutcome) {
        let p = self.pose.position;
        let r = self.config.radius_du;
        let touched = (0..self.targets_present.len())
            .find(|&k| self.targets_present[k] && self.arena.targets[k].distance_to(p) <= r);
        if let Some(k) = touched {
            self.targets_present[k] = false;
            for (j, present) in self.targets_present.iter_mut().enumerate() {
                if j != k {
                    *present = true;
                }
            }
            self.captures += 1;
            out.captured = true;
            out.capture_bearing_rad = Some(self.bearing_to(self.arena.targets[k].center()));
        }
    }
}

#[cfg(test)]
mod tests;
