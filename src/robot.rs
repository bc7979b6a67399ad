//! The robot of the paper's Table I and its sensors: 17 distance and 17
//! colour sensors spread over the front, from -90° (right) to +90° (left).

use crate::arena::Arena;
use crate::geometry::Vec2;
use serde::{Deserialize, Serialize};

/// Number of sensor directions (each holds a distance and a colour sensor).
pub const N_SENSORS: usize = 17;

/// Angular spacing of the sensors, degrees.
pub const SENSOR_SPACING_DEG: f64 = 11.25;

/// The bearing of sensor `i` relative to the heading, degrees; positive is to
/// the left (counter-clockwise). Sensor 0 looks right (-90°), sensor 8 ahead,
/// sensor 16 left (+90°).
pub fn sensor_bearing_deg(i: usize) -> f64 {
    -90.0 + SENSOR_SPACING_DEG * i as f64
}

/// What a ray hit, with the numeric code the colour sensor reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Hit {
    /// Nothing within range: code 0.
    Nothing,
    /// A blue obstacle: code -1.
    Obstacle,
    /// A yellow target: code +1.
    Target,
}

impl Hit {
    /// The colour sensor's reading for this hit.
    pub fn code(self) -> f64 {
        match self {
            Hit::Nothing => 0.0,
            Hit::Obstacle => -1.0,
            Hit::Target => 1.0,
        }
    }
}

/// Physical parameters of the robot (Table I), all configurable.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// Body radius, d.u. (the paper gives none; see docs/teacher.md).
    pub radius_du: f64,
    /// Constant forward speed, d.u. a step (Table I: 0.28).
    pub speed_du: f64,
    /// Distance sensors saturate beyond this, d.u. (Table I: 300).
    pub sensor_range_du: f64,
    /// Standard deviation of the Gaussian noise on a distance reading, in
    /// reading units (Table I: N(0, 0.01), a variance, so 0.1).
    pub noise_std: f64,
    /// Largest heading change a step, degrees (the paper: 15).
    pub max_turn_deg: f64,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self { radius_du: 3.0, speed_du: 0.28, sensor_range_du: 300.0, noise_std: 0.1, max_turn_deg: 15.0 }
    }
}

/// One step's readings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorFrame {
    /// Distance readings in [0, 1]: 0 touching, 1 nothing within range.
    pub distance: [f64; N_SENSORS],
    /// What each ray hit.
    pub hit: [Hit; N_SENSORS],
    /// The touch sensor (not one of the paper's inputs: the reservoir never
    /// reads it; a readout may, see [`Touch::contact_input`]).
    pub touch: Touch,
}

/// The touch sensor: how many steps in a row the robot has been blocked, and
/// on which side of its heading the contact of the last blocked step, and of
/// the streak's first, was.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Touch {
    /// Consecutive blocked steps up to this frame (0: the last step moved).
    pub blocked_steps: u32,
    /// +1 for a contact on the left (bearing ≥ 0), -1 on the right; 0 when
    /// `blocked_steps` is 0.
    pub side: i8,
    /// The side of the first blocked step of this streak (0 when
    /// `blocked_steps` is 0). In a corner `side` can flip from one wall to
    /// the other at every step; this one holds.
    pub streak_side: i8,
}

/// Which side a readout's contact input reads (beyond the paper).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactSide {
    /// The side of the last blocked step's contact (the readout before
    /// 2026-12-21, late, and the default).
    #[default]
    Step,
    /// The side of the blocked streak's first contact, held while the robot
    /// stays blocked.
    Streak,
}

impl ContactSide {
    /// Whether this is the default, [`ContactSide::Step`] (model files leave
    /// it out).
    pub fn is_step(&self) -> bool {
        *self == ContactSide::Step
    }
}

impl Touch {
    /// The contact input a readout with `after_steps` reads: the contact's
    /// side (of the last blocked step, or of the streak's first) once the
    /// robot has been blocked for at least `after_steps` steps in a row, else
    /// 0 (and always 0 for `after_steps` = 0: no contact input).
    pub fn contact_input(self, after_steps: u32, side: ContactSide) -> f32 {
        if after_steps > 0 && self.blocked_steps >= after_steps {
            f32::from(match side {
                ContactSide::Step => self.side,
                ContactSide::Streak => self.streak_side,
            })
        } else {
            0.0
        }
    }

    /// The sensor after one more blocked step whose contact is on `side`.
    pub fn blocked_again(self, side: i8) -> Touch {
        Touch {
            blocked_steps: self.blocked_steps.saturating_add(1),
            side,
            streak_side: if self.blocked_steps > 0 { self.streak_side } else { side },
        }
    }
}

impl SensorFrame {
    /// Colour readings as their numeric codes.
    pub fn colour_codes(&self) -> [f64; N_SENSORS] {
        self.hit.map(Hit::code)
    }
}

/// Casts one ray from the robot centre and returns the noiseless reading and
/// what it hit. `targets_present[k]` says whether target `k` is in the arena.
/// Looks only at the arena's grid cells along the ray, out to the sensor
/// range; bit-identical to [`cast_brute`].
pub fn cast(arena: &Arena, targets_present: &[bool], origin: Vec2, dir: Vec2, cfg: &RobotConfig) -> (f64, Hit) {
    let (range, radius) = (cfg.sensor_range_du, cfg.radius_du);
    // Any hit beyond `limit` reads as nothing, so the walk may stop there: the
    // relative margin keeps `t - radius >= range` true after rounding.
    let limit = if range.is_finite() && range > 0.0 && radius.is_finite() && radius >= 0.0 {
        (range + radius) * (1.0 + 1e-9)
    } else {
        f64::NAN
    };
    let h = arena.ray_hits(targets_present, origin, dir, limit);
    // The same precedence as the brute-force loop: edges first, a target
    // only when strictly nearer.
    let (mut best, mut hit) = (f64::INFINITY, Hit::Nothing);
    if h.obstacle_t < best {
        best = h.obstacle_t;
        hit = Hit::Obstacle;
    }
    if h.target_t < best {
        best = h.target_t;
        hit = Hit::Target;
    }
    reading(best, hit, cfg)
}

fn reading(best: f64, hit: Hit, cfg: &RobotConfig) -> (f64, Hit) {
    let gap = best - cfg.radius_du;
    if gap >= cfg.sensor_range_du {
        (1.0, Hit::Nothing)
    } else {
        ((gap / cfg.sensor_range_du).clamp(0.0, 1.0), hit)
    }
}

/// [`cast`] by looking at every edge and target: the reference the grid is
/// tested against.
pub fn cast_brute(arena: &Arena, targets_present: &[bool], origin: Vec2, dir: Vec2, cfg: &RobotConfig) -> (f64, Hit) {
    let mut best = f64::INFINITY;
    let mut hit = Hit::Nothing;
    for s in &arena.segments {
        if let Some(t) = s.ray_hit(origin, dir) {
            if t < best {
                best = t;
                hit = Hit::Obstacle;
            }
        }
    }
    for (t, _) in arena.targets.iter().zip(targets_present).filter(|(_, &p)| p) {
        if let Some(d) = t.ray_hit(origin, dir) {
            if d < best {
                best = d;
                hit = Hit::Target;
            }
        }
    }
    reading(best, hit, cfg)
}
