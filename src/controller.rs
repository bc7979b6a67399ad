//! What drives the robot: a controller maps a sensor frame and the selected
//! behaviour to a turn, and hears back what the step did.

use crate::robot::SensorFrame;
use crate::teacher::Teacher;
use crate::world::StepOutcome;
use serde::{Deserialize, Serialize};

/// The behaviours: the paper's two, and a third one taught by demonstration
/// alone (no teacher knows it; its name is the model file's). All three share
/// RECNA's one behaviour input, whose value says which is selected: 0 for EE,
/// 1 for TS (the paper's encoding) and −1 for the third, so the strong
/// behaviour column drives the units it reaches towards saturation in
/// opposite directions for TS and the third behaviour, and not at all for EE.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Behavior {
    /// Environment Exploration (input 0).
    Ee,
    /// Target Seeking (input 1).
    Ts,
    /// A behaviour taught by demonstration only (input −1; index 2).
    Taught,
}

/// How many behaviours one reservoir's single behaviour input can select.
pub const MAX_BEHAVIORS: usize = 3;

impl Behavior {
    /// The value of RECNA's behaviour input unit: 0.0 for EE, 1.0 for TS,
    /// −1.0 for the taught behaviour.
    pub fn input(self) -> f64 {
        match self {
            Behavior::Ee => 0.0,
            Behavior::Ts => 1.0,
            Behavior::Taught => -1.0,
        }
    }

    /// 0 for EE, 1 for TS, 2 for the taught behaviour: the `behavior` column
    /// of a dataset sample, and the offset of the behaviour's seed streams.
    pub fn index(self) -> usize {
        match self {
            Behavior::Ee => 0,
            Behavior::Ts => 1,
            Behavior::Taught => 2,
        }
    }

    /// The behaviour of [`Behavior::index`] `i`; `None` unless `i` is 0, 1
    /// or 2.
    pub fn from_index(i: usize) -> Option<Behavior> {
        match i {
            0 => Some(Behavior::Ee),
            1 => Some(Behavior::Ts),
            2 => Some(Behavior::Taught),
            _ => None,
        }
    }

    /// The behaviour a switch selects: TS for EE, EE for the others.
    pub fn other(self) -> Behavior {
        match self {
            Behavior::Ee => Behavior::Ts,
            Behavior::Ts | Behavior::Taught => Behavior::Ee,
        }
    }

    /// The paper's abbreviation, `"EE"` or `"TS"`, and `"3rd"` for the
    /// taught behaviour (whose name is the model file's), for reports and
    /// displays.
    pub fn label(self) -> &'static str {
        match self {
            Behavior::Ee => "EE",
            Behavior::Ts => "TS",
            Behavior::Taught => "3rd",
        }
    }
}

impl std::str::FromStr for Behavior {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "ee" | "0" => Ok(Behavior::Ee),
            "ts" | "1" => Ok(Behavior::Ts),
            "taught" | "2" => Ok(Behavior::Taught),
            _ => Err(format!("unknown behavior `{s}` (expected ee, ts or taught)")),
        }
    }
}

/// A closed-loop robot controller.
pub trait Controller {
    /// The turn in degrees (left positive) for this frame and behaviour.
    fn act(&mut self, frame: &SensorFrame, behavior: Behavior) -> f64;
    /// What the last step did (teachers use it for the reflex and learning).
    fn observe(&mut self, _outcome: &StepOutcome) {}
    /// A step with the robot held still: the controller sees the frame and
    /// behaviour but its command is not executed.
    fn hold(&mut self, frame: &SensorFrame, behavior: Behavior) {
        let _ = self.act(frame, behavior);
    }
}

/// A pair of teachers, one per behaviour, as one controller. Both hear
/// every step's outcome (each keeps its own reflex), whichever is selected.
#[derive(Clone, Debug)]
pub struct TeacherPair {
    /// The Environment Exploration teacher.
    pub ee: Teacher,
    /// The Target Seeking teacher.
    pub ts: Teacher,
}

impl Controller for TeacherPair {
    fn act(&mut self, frame: &SensorFrame, behavior: Behavior) -> f64 {
        match behavior {
            Behavior::Ee => self.ee.act(frame),
            // No teacher knows a behaviour taught by demonstration: straight on.
            Behavior::Taught => 0.0,
            Behavior::Ts => self.ts.act(frame),
        }
    }

    fn observe(&mut self, outcome: &StepOutcome) {
        self.ee.observe(outcome);
        self.ts.observe(outcome);
    }

    /// A teacher's state moves only with the robot: a held step leaves it
    /// as it was.
    fn hold(&mut self, _: &SensorFrame, _: Behavior) {}
}

/// One teacher as a controller, whatever the behaviour selected (a recorded
/// stage, conditioning).
impl Controller for Teacher {
    fn act(&mut self, frame: &SensorFrame, _: Behavior) -> f64 {
        Teacher::act(self, frame)
    }

    fn observe(&mut self, outcome: &StepOutcome) {
        Teacher::observe(self, outcome);
    }

    /// As for the pair: a held step leaves the teacher as it was.
    fn hold(&mut self, _: &SensorFrame, _: Behavior) {}
}
