//! INASY teachers: reactive controllers that learn by classical conditioning
//! (after SINAR/INASY and Verschure's Distributed Adaptive Control).
//!
//! The robot starts naive, with every association at zero. Its innate
//! behaviour is two reflexes: when the body is blocked by an obstacle it
//! turns away from the contact at full rate, and the seeking teacher turns
//! towards a yellow reading within 18 d.u. Collisions are an innate aversive
//! signal (US-), captures an innate appetitive one (US+). Conditioned
//! stimuli are features of the distance and colour readings; at each US
//! moment the features in an eligibility trace (what was seen over the last
//! few steps) are associated with that US by a saturating Hebbian rule (the
//! exploring teacher's aversion generalized over the sensors). Aversion
//! (turn away from the side where aversive stimuli are seen) and attraction
//! (turn towards appetitive ones) then compete to set the turn, attraction
//! gated by the aversion in its direction. The model and its equations are
//! in `docs/teacher.md`.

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

/// The teacher's hyper-parameters (see docs/teacher.md).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeacherParams {
    /// Length scale of the "near" features, in reading units (0.1 = 30 d.u.).
    pub near_scale: f64,
    /// Eligibility trace decay a step.
    pub trace_decay: f64,
    /// Decay a step of the features' running mean (the background).
    pub baseline_decay: f64,
    /// Learning rate of the conditioning rule.
    pub learning_rate: f64,
    /// Preference for straight ahead in the motor map: the valence a
    /// direction at 90° loses against one straight ahead.
    pub forward_bias: f64,
    /// Turn commanded a step, as a fraction of the winning bearing.
    pub steer_gain: f64,
    /// The reflex turn while blocked, degrees.
    pub reflex_turn_deg: f64,
    /// Steps the reflex turn lasts after a blocked step.
    pub reflex_steps: u32,
    /// Sharpness of the motor map's competition (inverse temperature of a
    /// soft winner-take-all over directions).
    pub competition: f64,
    /// Range of the innate approach reflex of the target-seeking drive, in
    /// reading units (0.06 = 18 d.u.): a yellow reading nearer than this
    /// turns the robot towards it.
    pub approach_range: f64,
    /// Stimulus generalization of the exploring teacher's aversive
    /// conditioning, in sensor steps: at a US- the trace of a feature seen by
    /// sensor k also conditions the same feature of every sensor i, scaled by
    /// exp(-|i - k| / width) (the largest such term applies). Any value not
    /// above 0: each sensor learns alone (the teachers before 2026-12-21).
    /// The default, 10, was chosen on the validation arenas
    /// (`docs/teacher.md`). The seeking teacher's aversion stays per sensor
    /// (its yellow features must stay free to become appetitive).
    #[serde(default)]
    pub explore_generalization: f64,
    /// How much the aversion blocking a direction takes from that
    /// direction's attraction in the motor map: the draw of direction j is
    /// scaled by max(0, 1 - gate block_j). 0: attraction and aversion simply
    /// add (the teachers before 2026-12-21), so a target seen past an
    /// obstacle's corner pulled the robot across it. The default, 3, was
    /// chosen on the validation arenas (`docs/teacher.md`).
    #[serde(default)]
    pub attraction_gate: f64,
}

impl Default for TeacherParams {
    fn default() -> Self {
        Self {
            near_scale: crate::inputs::TEACHER_PROXIMITY,
            trace_decay: 0.9,
            baseline_decay: 0.999,
            learning_rate: 0.3,
            forward_bias: 0.2,
            steer_gain: 0.5,
            reflex_turn_deg: 15.0,
            reflex_steps: 4,
            competition: 20.0,
            approach_range: 0.06,
            explore_generalization: 10.0,
            attraction_gate: 3.0,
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
    /// Aversive association of each feature, in [0, 1]; [`N_FEATURES`]
    /// entries: blue near for sensors 0..17, then yellow near, then yellow
    /// at any range.
    pub aversive: Vec<f64>,
    /// Appetitive association of each feature, in [0, 1]; laid out as
    /// `aversive`.
    pub appetitive: Vec<f64>,
    /// Whether collisions and captures change `aversive` and `appetitive`:
    /// on while conditioning, off once [`Teacher::frozen`] (as it is while
    /// it drives the recorded stages).
    pub learning: bool,
    #[serde(skip)]
    trace: Vec<f64>,
    /// Slow running mean of the features: the background a US is compared with.
    #[serde(skip)]
    baseline: Vec<f64>,
    #[serde(skip)]
    features: Vec<f64>,
    #[serde(skip)]
    last_contact_bearing_rad: Option<f64>,
    /// Steps of reflex turning left, and its direction (+1 left, -1 right).
    #[serde(skip)]
    reflex: (u32, f64),
}

/// The trace as a US sees it with stimulus generalization of `width`
/// sensor steps: each feature of sensor i takes the largest trace of the same
/// feature over the sensors k, scaled by exp(-|i - k| / width); with a width
/// not above 0 the trace itself.
fn generalized(trace: &[f64], width: f64) -> Vec<f64> {
    // Not above 0 (NaN included): off.
    if width.is_nan() || width <= 0.0 {
        return trace.to_vec();
    }
    let mut out = vec![0.0; trace.len()];
    for (row, out) in trace.chunks(N_SENSORS).zip(out.chunks_mut(N_SENSORS)) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = (0..N_SENSORS).map(|k| row[k] * libm::exp(-(i.abs_diff(k) as f64) / width)).fold(0.0, f64::max);
        }
    }
    out
}

/// How the valence seen by one sensor spreads over the motor map, by
/// distance in sensor steps (the last entry covers all farther ones).
const SPREAD: [f64; 8] = [1.0, 0.95, 0.9, 0.8, 0.65, 0.5, 0.3, 0.0];

impl Teacher {
    /// A naive teacher with learning on.
    pub fn naive(drive: Drive, params: TeacherParams) -> Teacher {
        Teacher {
            drive,
            params,
            aversive: vec![0.0; N_FEATURES],
            appetitive: vec![0.0; N_FEATURES],
            learning: true,
            trace: vec![0.0; N_FEATURES],
            baseline: vec![0.0; N_FEATURES],
            features: vec![0.0; N_FEATURES],
            last_contact_bearing_rad: None,
            reflex: (0, 0.0),
        }
    }

    /// Freezes the weights (no more learning) and clears the trace.
    pub fn frozen(mut self) -> Teacher {
        self.learning = false;
        self.reset_state();
        self
    }

    /// Forgets the short-term state (trace, reflex), keeping the weights.
    pub fn reset_state(&mut self) {
        self.trace = vec![0.0; N_FEATURES];
        self.baseline = vec![0.0; N_FEATURES];
        self.features = vec![0.0; N_FEATURES];
        self.last_contact_bearing_rad = None;
        self.reflex = (0, 0.0);
    }

    /// Conditioned-stimulus features of a frame: for each sensor, blue near,
    /// yellow near (exp(-d / near_scale)) and yellow at any range (1 - d).
    fn compute_features(&mut self, frame: &SensorFrame) {
        for i in 0..N_SENSORS {
            let d = frame.distance[i];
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

    /// The turn (degrees, left positive) for this frame.
    pub fn act(&mut self, frame: &SensorFrame) -> f64 {
        self.compute_features(frame);
        let decay = self.params.trace_decay;
        let slow = self.params.baseline_decay;
        for ((t, b), f) in self.trace.iter_mut().zip(&mut self.baseline).zip(&self.features) {
            *t = decay * *t + (1.0 - decay) * f;
            *b = slow * *b + (1.0 - slow) * f;
        }
        if let Some(b) = self.last_contact_bearing_rad.take() {
            // Innate reflex: turn away from the contact at full rate, for a
            // few steps after the body is free again.
            let away = if b > 0.0 { -1.0 } else { 1.0 };
            self.reflex = (self.params.reflex_steps, away);
        }
        if self.reflex.0 > 0 {
            self.reflex.0 -= 1;
            return self.reflex.1 * self.params.reflex_turn_deg;
        }
        if self.drive == Drive::SeekTargets {
            // Innate approach reflex: turn towards the nearest yellow reading
            // within the proximal range.
            let nearest = (0..N_SENSORS)
                .filter(|&i| frame.hit[i] == Hit::Target && frame.distance[i] < self.params.approach_range)
                .min_by(|&a, &b| frame.distance[a].total_cmp(&frame.distance[b]));
            if let Some(i) = nearest {
                return sensor_bearing_deg(i).clamp(-self.params.reflex_turn_deg, self.params.reflex_turn_deg);
            }
        }
        self.motor_map_turn()
    }

    /// The motor map: each sensor direction gets the net valence of what is
    /// seen there (attraction, gated by the aversion that blocks it, minus
    /// aversion spread to its neighbours) biased to straight ahead; a
    /// winner-take-all picks the direction to steer to, and the turn is a
    /// fixed fraction of its bearing.
    fn motor_map_turn(&self) -> f64 {
        // Opponent valences: each feature's net association decides whether
        // it attracts or repels.
        let mut attraction = [0.0; N_SENSORS];
        let mut aversion = [0.0; N_SENSORS];
        for (k, f) in self.features.iter().enumerate() {
            let net = self.appetitive[k] - self.aversive[k];
            if net > 0.0 {
                attraction[k % N_SENSORS] += net * f;
            } else {
                aversion[k % N_SENSORS] -= net * f;
            }
        }
        let mut map = [0.0; N_SENSORS];
        for (j, slot) in map.iter_mut().enumerate() {
            // An aversive stimulus blocks the directions around it (the
            // body is wide); an attractive one draws only its own.
            let mut block = 0.0f64;
            let mut draw = 0.0;
            for k in 0..N_SENSORS {
                let w = SPREAD[j.abs_diff(k).min(SPREAD.len() - 1)];
                block = block.max(w * aversion[k]);
                if j == k {
                    draw += attraction[k];
                }
            }
            // What is blocked draws less: the gate (0: none).
            let draw = draw * (1.0 - self.params.attraction_gate * block).max(0.0);
            let b = sensor_bearing_deg(j);
            *slot = draw - block - self.params.forward_bias * b.abs() / 90.0;
        }
        // Soft winner-take-all: a population vector weighted by exp(beta u).
        let top = map.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (mut num, mut den) = (0.0, 0.0);
        for (j, u) in map.iter().enumerate() {
            let w = libm::exp(self.params.competition * (u - top));
            num += w * sensor_bearing_deg(j);
            den += w;
        }
        self.params.steer_gain * num / den
    }

    /// Tells the teacher what its last command did: sets the reflex and, when
    /// learning, conditions the features in the trace on the US.
    pub fn observe(&mut self, outcome: &StepOutcome) {
        if outcome.blocked {
            self.last_contact_bearing_rad = outcome.contact_bearing_rad;
        }
        if !self.learning {
            return;
        }
        let eta = self.params.learning_rate;
        let width = match self.drive {
            Drive::Explore => self.params.explore_generalization,
            Drive::SeekTargets => 0.0,
        };
        if outcome.collided {
            Self::condition_aversive(&mut self.aversive, &generalized(&self.trace, width), eta);
        }
        if outcome.captured {
            match self.drive {
                Drive::Explore => Self::condition_aversive(&mut self.aversive, &generalized(&self.trace, width), eta),
                Drive::SeekTargets => {
                    Self::condition_appetitive(&mut self.appetitive, &self.trace, &self.baseline, eta)
                }
            }
        }
    }

    /// Aversive (fear-like) conditioning: fast and unselective, a Hebbian
    /// step with a soft bound, w += eta * e * (1 - w).
    fn condition_aversive(w: &mut [f64], trace: &[f64], eta: f64) {
        for (wk, e) in w.iter_mut().zip(trace) {
            *wk += eta * e * (1.0 - *wk);
        }
    }

    /// Appetitive conditioning: selective, a covariance Hebbian step with soft bounds: the features that were more
    /// present than usual just before the US gain association, those less
    /// present lose it; `w` stays in [0, 1].
    fn condition_appetitive(w: &mut [f64], trace: &[f64], baseline: &[f64], eta: f64) {
        for ((wk, e), b) in w.iter_mut().zip(trace).zip(baseline) {
            let c = e - b;
            *wk += if c > 0.0 { eta * c * (1.0 - *wk) } else { eta * c * *wk };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn touch() -> StepOutcome {
        StepOutcome { captured: true, ..Default::default() }
    }

    /// A frame that shows a yellow target to sensor 8 (straight ahead) alone.
    fn target_ahead() -> SensorFrame {
        let mut f =
            SensorFrame { distance: [1.0; N_SENSORS], hit: [Hit::Nothing; N_SENSORS], touch: Default::default() };
        f.distance[8] = 0.01;
        f.hit[8] = Hit::Target;
        f
    }

    /// The gate: a target seen 45° to the left just past an obstacle's near
    /// reading (a corner) draws a seeking teacher that has learned both
    /// associations to the left without the gate, across the corner; with
    /// it, the blocked direction draws nothing and the robot turns away.
    #[test]
    fn the_gate_keeps_attraction_out_of_blocked_directions() {
        let mut frame =
            SensorFrame { distance: [1.0; N_SENSORS], hit: [Hit::Nothing; N_SENSORS], touch: Default::default() };
        (frame.distance[12], frame.hit[12]) = (0.2, Hit::Target);
        (frame.distance[11], frame.hit[11]) = (0.02, Hit::Obstacle);
        let turn = |gate: f64, frame: &SensorFrame| {
            let mut t =
                Teacher::naive(Drive::SeekTargets, TeacherParams { attraction_gate: gate, ..Default::default() });
            t.appetitive[2 * N_SENSORS + 12] = 1.0;
            t.aversive[11] = 1.0;
            t.frozen().act(frame)
        };
        assert!(turn(0.0, &frame) > 1.0, "{}", turn(0.0, &frame));
        assert!(turn(3.0, &frame) < -1.0, "{}", turn(3.0, &frame));
        // Where nothing blocks it, the gate changes nothing.
        frame.hit[11] = Hit::Nothing;
        assert_eq!(turn(0.0, &frame), turn(3.0, &frame));
    }

    /// With generalization, one target touch seen straight ahead makes yellow
    /// aversive to the exploring teacher at every sensor (the far ends at
    /// exp(-8 / width) of the centre); without, at the sensor that saw it
    /// alone. Blue, not in the trace, stays neutral.
    #[test]
    fn exploring_aversion_generalizes_over_sensors() {
        for width in [0.0, 10.0, 100.0] {
            let params = TeacherParams { explore_generalization: width, ..Default::default() };
            let mut t = Teacher::naive(Drive::Explore, params);
            for _ in 0..20 {
                t.act(&target_ahead());
            }
            t.observe(&touch());
            let near_yellow = &t.aversive[N_SENSORS..2 * N_SENSORS];
            assert!(near_yellow[8] > 0.15, "{near_yellow:?}");
            if width == 0.0 {
                assert!(near_yellow.iter().enumerate().all(|(i, &w)| (i == 8) == (w > 0.0)), "{near_yellow:?}");
            } else {
                let edge = near_yellow[8] * libm::exp(-8.0 / width);
                assert!((near_yellow[0] - edge).abs() < 1e-12 && (near_yellow[16] - edge).abs() < 1e-12);
            }
            assert!(t.aversive[..N_SENSORS].iter().all(|&w| w == 0.0));
        }
    }

    /// The seeking teacher's collisions condition per sensor whatever the
    /// width: its yellow features stay free to become appetitive.
    #[test]
    fn seeking_aversion_stays_per_sensor() {
        let params = TeacherParams { explore_generalization: 100.0, ..Default::default() };
        let mut t = Teacher::naive(Drive::SeekTargets, params);
        for _ in 0..20 {
            t.act(&target_ahead());
        }
        t.observe(&StepOutcome { collided: true, ..Default::default() });
        let near_yellow = &t.aversive[N_SENSORS..2 * N_SENSORS];
        assert!(near_yellow[8] > 0.15 && near_yellow.iter().enumerate().all(|(i, &w)| i == 8 || w == 0.0));
    }

    /// The largest generalized term applies, not their sum: with two sensors
    /// tracing yellow, each other sensor takes the larger of the two scaled
    /// traces.
    #[test]
    fn generalization_takes_the_largest_term() {
        let mut trace = vec![0.0; N_FEATURES];
        trace[N_SENSORS + 2] = 0.5;
        trace[N_SENSORS + 10] = 0.8;
        let g = generalized(&trace, 10.0);
        let at = |i: usize, k: usize, e: f64| e * libm::exp(-(i.abs_diff(k) as f64) / 10.0);
        for i in 0..N_SENSORS {
            assert_eq!(g[N_SENSORS + i], at(i, 2, 0.5).max(at(i, 10, 0.8)), "sensor {i}");
        }
        assert_eq!(g[N_SENSORS + 2], 0.5f64.max(at(2, 10, 0.8)));
        assert!(g[..N_SENSORS].iter().chain(&g[2 * N_SENSORS..]).all(|&v| v == 0.0));
        assert_eq!(generalized(&trace, f64::NAN), trace, "NaN is off, not a silent zero");
    }
}
