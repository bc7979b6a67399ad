//! INASY teachers: reactive controllers that learn by classical conditioning,
//! after SINAR/INASY and the reactive and adaptive layers of Verschure's
//! Distributed Adaptive Control (DAC).
//!
//! **Innate (the reactive layer).** Only contact triggers anything:
//! - a collision (the body is blocked, the contact at bearing c) is an
//!   aversive unconditioned stimulus (US); its unconditioned response (UR)
//!   is a turn away from the contact at full rate for a few steps;
//! - touching a target (bearing b) is aversive for the EE teacher (UR: turn
//!   away from it, as for a collision) and appetitive for the TS teacher
//!   (the target is captured; UR: orienting towards b);
//! - with nothing learned the robot goes straight.
//!
//! **Learned (the adaptive layer).** Every association from the distance and
//! colour readings to turning: conditioned-stimulus (CS) features of each
//! sensor drive 17 motor units (one per sensor direction) through weights
//! that start at zero. At a US moment the UR activates the motor units
//! around its direction, and the weights from the features in an eligibility
//! trace (what was seen over the last few steps, compared with a slow
//! background) to the active units grow by a covariance Hebbian rule with
//! soft bounds. The conditioned response steers towards the most driven
//! motor unit. Equations and measured quality: `docs/teacher.md`.

use crate::robot::{sensor_bearing_deg, Hit, SensorFrame, N_SENSORS};
use crate::world::StepOutcome;
use serde::{Deserialize, Serialize};

/// Which teacher: what a target means to it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Drive {
    /// Environment Exploration: touching a target is aversive, like a
    /// collision, so it learns to avoid blue and yellow alike.
    Explore,
    /// Target Seeking: touching a target is appetitive.
    SeekTargets,
}

/// Number of conditioned-stimulus features per sensor.
const FEATURES_PER_SENSOR: usize = 3;
/// Total number of conditioned-stimulus features.
pub const N_FEATURES: usize = FEATURES_PER_SENSOR * N_SENSORS;
/// Number of motor units: one per sensor direction, at the same bearings.
pub const N_MOTOR: usize = N_SENSORS;

/// The teacher's hyper-parameters (see docs/teacher.md). None of them maps
/// a reading to a turn: they shape perception (the features), the learning
/// rule, the innate reflex and how a motor unit's bearing becomes a turn.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TeacherParams {
    /// Length scale of the "near" features, in reading units (0.03 = 9 d.u.).
    pub near_scale: f64,
    /// Decay a step of the per-sensor running mean of the distance readings
    /// the features are computed from (perceptual smoothing against the
    /// sensor noise; 0 = raw readings).
    pub reading_smoothing: f64,
    /// Eligibility trace decay a step.
    pub trace_decay: f64,
    /// Decay a step of the features' running mean (the background).
    pub baseline_decay: f64,
    /// Learning rate of the conditioning rule.
    pub learning_rate: f64,
    /// Width (standard deviation, degrees) of the bump of motor units the
    /// unconditioned response activates around its direction.
    pub ur_width_deg: f64,
    /// Turn commanded a step, as a fraction of the winning motor unit's
    /// bearing (clamped to ±15° by the robot).
    pub steer_gain: f64,
    /// Least drive of the winning motor unit for the robot to steer; below
    /// it the robot goes straight.
    pub drive_threshold: f64,
    /// The reflex turn after a contact, degrees.
    pub reflex_turn_deg: f64,
    /// Steps the reflex turn lasts after a contact.
    pub reflex_steps: u32,
}

impl Default for TeacherParams {
    fn default() -> Self {
        Self {
            near_scale: 0.03,
            reading_smoothing: 0.8,
            trace_decay: 0.9,
            baseline_decay: 0.999,
            learning_rate: 0.1,
            ur_width_deg: 11.25,
            steer_gain: 0.5,
            drive_threshold: 0.05,
            reflex_turn_deg: 15.0,
            reflex_steps: 4,
        }
    }
}

/// A conditioning teacher. Weights start at zero (naive); `learning` says
/// whether US moments change them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Teacher {
    /// What a target means to this teacher: the EE teacher (`Explore`)
    /// or the TS teacher (`SeekTargets`).
    pub drive: Drive,
    /// Its hyper-parameters.
    pub params: TeacherParams,
    /// Learned weights from the features to the motor units, in [0, 1],
    /// [`N_MOTOR`] × [`N_FEATURES`], row `j` (motor unit `j`, bearing of
    /// sensor `j`) holding `N_FEATURES` entries: blue near for sensors
    /// 0..17, then yellow near, then yellow at any range.
    pub weights: Vec<f64>,
    /// Whether collisions and target contacts change `weights`: on while
    /// conditioning, off once [`Teacher::frozen`] (as it is while it drives
    /// the recorded stages).
    pub learning: bool,
    #[serde(skip)]
    trace: Vec<f64>,
    /// Slow running mean of the features: the background a US is compared with.
    #[serde(skip)]
    baseline: Vec<f64>,
    #[serde(skip)]
    features: Vec<f64>,
    /// Steps seen since the last reset (for the background's bias correction).
    #[serde(skip)]
    seen: u64,
    /// Smoothed distance readings (None until the first frame).
    #[serde(skip)]
    readings: Option<[f64; N_SENSORS]>,
    /// Direction of a reflex to start on the next step (+1 left, -1 right).
    #[serde(skip)]
    pending_reflex: Option<f64>,
    /// Steps of reflex turning left, and its direction (+1 left, -1 right).
    #[serde(skip)]
    reflex: (u32, f64),
}

/// The direction away from a contact at bearing `c` (radians): the contact
/// put 90° to the side, in degrees within [-90, 90].
fn away_deg(c_rad: f64) -> f64 {
    let c = c_rad.to_degrees();
    let side = if c >= 0.0 { 1.0 } else { -1.0 };
    (c - side * 90.0).clamp(-90.0, 90.0)
}

impl Teacher {
    /// A naive teacher with learning on: every weight zero.
    pub fn naive(drive: Drive, params: TeacherParams) -> Teacher {
        Teacher {
            drive,
            params,
            weights: vec![0.0; N_MOTOR * N_FEATURES],
            learning: true,
            trace: vec![0.0; N_FEATURES],
            baseline: vec![0.0; N_FEATURES],
            features: vec![0.0; N_FEATURES],
            seen: 0,
            readings: None,
            pending_reflex: None,
            reflex: (0, 0.0),
        }
    }

    /// Freezes the weights (no more learning) and clears the trace.
    pub fn frozen(mut self) -> Teacher {
        self.learning = false;
        self.reset_state();
        self
    }

    /// Forgets the short-term state (trace, background, reflex), keeping the
    /// weights.
    pub fn reset_state(&mut self) {
        self.trace = vec![0.0; N_FEATURES];
        self.baseline = vec![0.0; N_FEATURES];
        self.features = vec![0.0; N_FEATURES];
        self.seen = 0;
        self.readings = None;
        self.pending_reflex = None;
        self.reflex = (0, 0.0);
    }

    /// Conditioned-stimulus features of a frame: for each sensor, blue near,
    /// yellow near (exp(-d / near_scale)) and yellow at any range (1 - d),
    /// d the smoothed reading.
    fn compute_features(&mut self, frame: &SensorFrame) {
        let a = self.params.reading_smoothing;
        let r = self.readings.get_or_insert(frame.distance);
        for (ri, d) in r.iter_mut().zip(&frame.distance) {
            *ri = a * *ri + (1.0 - a) * d;
        }
        let r = *r;
        for (i, &d) in r.iter().enumerate() {
            let near = libm::exp(-d / self.params.near_scale);
            let (blue, yellow) = match frame.hit[i] {
                Hit::Obstacle => (1.0, 0.0),
                Hit::Target => (0.0, 1.0),
                Hit::Nothing => (0.0, 0.0),
            };
            self.features[i] = blue * near;
            self.features[N_SENSORS + i] = yellow * near;
            self.features[2 * N_SENSORS + i] = yellow * (1.0 - d);
        }
    }

    /// The drive of each motor unit for the current features, Σ_k w_jk f_k.
    pub fn motor_drive(&self) -> [f64; N_MOTOR] {
        let mut u = [0.0; N_MOTOR];
        for (j, uj) in u.iter_mut().enumerate() {
            let row = &self.weights[j * N_FEATURES..(j + 1) * N_FEATURES];
            *uj = row.iter().zip(&self.features).map(|(w, f)| w * f).sum();
        }
        u
    }

    /// The turn (degrees, left positive) for this frame.
    pub fn act(&mut self, frame: &SensorFrame) -> f64 {
        self.compute_features(frame);
        let decay = self.params.trace_decay;
        let slow = self.params.baseline_decay;
        self.seen += 1;
        // The background is the running mean of the features with the
        // start-up bias removed: the plain mean of the steps seen until
        // they are about 1 / (1 - slow) many.
        let rate = (1.0 / self.seen as f64).max(1.0 - slow);
        for ((t, b), f) in self.trace.iter_mut().zip(&mut self.baseline).zip(&self.features) {
            *t = decay * *t + (1.0 - decay) * f;
            *b += rate * (f - *b);
        }
        if let Some(dir) = self.pending_reflex.take() {
            self.reflex = (self.params.reflex_steps, dir);
        }
        if self.reflex.0 > 0 {
            // Unconditioned response: turn away at full rate.
            self.reflex.0 -= 1;
            return self.reflex.1 * self.params.reflex_turn_deg;
        }
        self.conditioned_turn()
    }

    /// The conditioned response: steer towards the most driven motor unit
    /// (its bearing refined by its two neighbours' drives); straight when no
    /// unit is driven above the threshold.
    fn conditioned_turn(&self) -> f64 {
        let u = self.motor_drive();
        let (best, top) =
            u.iter().copied().enumerate().fold(
                (N_MOTOR / 2, f64::NEG_INFINITY),
                |acc, (j, v)| {
                    if v > acc.1 {
                        (j, v)
                    } else {
                        acc
                    }
                },
            );
        if top < self.params.drive_threshold {
            return 0.0;
        }
        let (mut num, mut den) = (0.0, 0.0);
        let lo = best.saturating_sub(1);
        for (j, uj) in u.iter().enumerate().take(best + 2).skip(lo) {
            let w = uj.max(0.0);
            num += w * sensor_bearing_deg(j);
            den += w;
        }
        self.params.steer_gain * num / den
    }

    /// Tells the teacher what its last command did: starts the reflex and,
    /// when learning, conditions the features in the trace on the US.
    pub fn observe(&mut self, outcome: &StepOutcome) {
        let mut urs: [Option<f64>; 2] = [None, None];
        if outcome.blocked {
            if let Some(c) = outcome.contact_bearing_rad {
                let away = away_deg(c);
                self.pending_reflex = Some(if away >= 0.0 { 1.0 } else { -1.0 });
                if outcome.collided {
                    urs[0] = Some(away);
                }
            }
        }
        if outcome.captured {
            if let Some(b) = outcome.capture_bearing_rad {
                match self.drive {
                    Drive::Explore => {
                        let away = away_deg(b);
                        self.pending_reflex.get_or_insert(if away >= 0.0 { 1.0 } else { -1.0 });
                        urs[1] = Some(away);
                    }
                    Drive::SeekTargets => urs[1] = Some(b.to_degrees().clamp(-90.0, 90.0)),
                }
            }
        }
        if !self.learning {
            return;
        }
        for phi in urs.into_iter().flatten() {
            self.condition(phi);
        }
    }

    /// One conditioning step at a US whose unconditioned response points to
    /// `phi_deg`: motor unit j is active by a_j = exp(-(β_j - φ)² / 2σ²),
    /// and with c_k = e_k - b_k (trace minus background), w_jk grows by
    /// η a_j c_k (1 - w_jk) when c_k > 0 and shrinks by η a_j |c_k| w_jk
    /// otherwise, so w stays in [0, 1].
    fn condition(&mut self, phi_deg: f64) {
        let eta = self.params.learning_rate;
        let s = self.params.ur_width_deg.max(1e-9);
        for j in 0..N_MOTOR {
            let z = (sensor_bearing_deg(j) - phi_deg) / s;
            let a = libm::exp(-0.5 * z * z);
            if a < 1e-3 {
                continue;
            }
            let row = &mut self.weights[j * N_FEATURES..(j + 1) * N_FEATURES];
            for ((w, e), b) in row.iter_mut().zip(&self.trace).zip(&self.baseline) {
                let c = e - b;
                *w += if c > 0.0 { eta * a * c * (1.0 - *w) } else { eta * a * c * *w };
            }
        }
    }
}

#[cfg(test)]
mod tests;
