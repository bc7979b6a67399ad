//! What drives the robot: a controller maps a sensor frame and the selected
//! behaviour to a turn, and hears back what the step did.

use crate::robot::SensorFrame;
use crate::world::StepOutcome;
use serde::{Deserialize, Serialize};

/// The two behaviours; the number is the value of RECNA's behaviour input.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Behavior {
    /// Environment Exploration (input 0).
    Ee,
    /// Target Seeking (input 1).
    Ts,
}

impl Behavior {
    pub fn input(self) -> f64 {
        match self {
            Behavior::Ee => 0.0,
            Behavior::Ts => 1.0,
        }
    }

    pub fn index(self) -> usize {
        match self {
            Behavior::Ee => 0,
            Behavior::Ts => 1,
        }
    }

    pub fn from_index(i: usize) -> Option<Behavior> {
        match i {
            0 => Some(Behavior::Ee),
            1 => Some(Behavior::Ts),
            _ => None,
        }
    }

    pub fn other(self) -> Behavior {
        match self {
            Behavior::Ee => Behavior::Ts,
            Behavior::Ts => Behavior::Ee,
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Behavior::Ee => "EE",
            Behavior::Ts => "TS",
        }
    }
}

impl std::str::FromStr for Behavior {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "ee" | "0" => Ok(Behavior::Ee),
            "ts" | "1" => Ok(Behavior::Ts),
            _ => Err(format!("unknown behavior `{s}` (expected ee or ts)")),
        }
    }
}

/// A closed-loop robot controller.
pub trait Controller {
    /// The turn in degrees (left positive) for this frame and behaviour.
    fn act(&mut self, frame: &SensorFrame, behavior: Behavior) -> f64;
    /// What the last step did (teachers use it for the reflex and learning).
    fn observe(&mut self, _outcome: &crate::world::StepOutcome) {}
    /// A step with the robot held still: the controller sees the frame and
    /// behaviour but its command is not executed.
    fn hold(&mut self, frame: &SensorFrame, behavior: Behavior) {
        let _ = self.act(frame, behavior);
    }
}

/// A pair of teachers, one per behaviour, as one controller.
pub struct TeacherPair {
    pub ee: crate::teacher::Teacher,
    pub ts: crate::teacher::Teacher,
}

impl Controller for TeacherPair {
    fn act(&mut self, frame: &SensorFrame, behavior: Behavior) -> f64 {
        match behavior {
            Behavior::Ee => self.ee.act(frame),
            Behavior::Ts => self.ts.act(frame),
        }
    }

    fn observe(&mut self, outcome: &StepOutcome) {
        self.ee.observe(outcome);
        self.ts.observe(outcome);
    }
}
