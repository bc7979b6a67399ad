//! The reservoir's input layout, in one place: 17 distance readings, 17
//! colour codes and the behaviour input, 35 values, named `d0..d16`,
//! `c0..c16`, `behavior`. The closed loop (`recna`), training (`training`)
//! and the model file (`model`) all build and name inputs through here.

use crate::robot::N_SENSORS;

/// Number of inputs: 17 distances, 17 colours, 1 behaviour.
pub const N_INPUTS: usize = 2 * N_SENSORS + 1;
/// Index of the behaviour input.
pub const BEHAVIOR_INPUT: usize = N_INPUTS - 1;

/// The input names, in order: `d0..d16`, `c0..c16`, `behavior`.
pub fn input_names() -> Vec<String> {
    let mut v: Vec<String> = (0..N_SENSORS).map(|i| format!("d{i}")).collect();
    v.extend((0..N_SENSORS).map(|i| format!("c{i}")));
    v.push("behavior".into());
    v
}

/// The colour input of a sensor that sees a target in the paper's coding
/// (obstacle −1, nothing 0, target 1): [`input_vector`] with `target_input`
/// 1 gives the colour codes unchanged.
pub const PAPER_TARGET_INPUT: f64 = 1.0;
/// The target input of the default generalization pipeline (`recna fit`,
/// `recna generalize`): a target reads 4, so that a single ray's sight of a
/// distant target moves the reservoir as much as a nearby wall does. Chosen
/// on the validation arenas (README, "Methods"); `recna train` and Table III
/// keep the paper's 1.
pub const PIPELINE_TARGET_INPUT: f64 = 4.0;
/// The distance cap of the default generalization pipeline before the
/// proximity coding (2026-12-21; `recna fit --distance-cap 0.35` asks for
/// it): a reading above 0.35 (105 d.u.) reads 0.35. In E1,
/// the demonstrations' arena, 95 % of the readings are below 0.375 and 99 %
/// below 0.5 (180 x 120 d.u.), so a reading the demonstrations never showed,
/// a far wall across an open room, reads as a far wall of E1. It was chosen
/// on the validation arenas (README, "Methods") and is the cap of the
/// pipeline's models before the proximity coding.
pub const PIPELINE_DISTANCE_CAP: f64 = 0.35;

/// The distance input's cap in the paper's coding: 1, no cap (a reading
/// goes from 0, touching, to 1, nothing within the sensors' 300 d.u.).
pub const PAPER_DISTANCE_CAP: f64 = 1.0;

/// The paper's distance coding: the reading itself (no proximity coding).
pub const PAPER_PROXIMITY: f64 = 0.0;

/// The proximity length of the teachers' near-obstacle features,
/// exp(−d / 0.05) (0.05 reading units = 15 d.u.; `docs/teacher.md`): a
/// distance input that reads exp(−d / 0.05) reads what the teachers
/// respond to, 1 touching and all but 0 beyond 60 d.u. (e⁻⁴ = 0.018). The
/// teachers' default `near_scale` is this constant.
pub const TEACHER_PROXIMITY: f64 = 0.05;

/// The proximity length of the default generalization pipeline (`recna
/// fit`, `recna generalize`): a distance input reads exp(−d / 0.02), the
/// form of the teachers' near-obstacle features ([`TEACHER_PROXIMITY`])
/// shorter (6 d.u.), so that open floor, which E1's 45 d.u. corridors never
/// show, reads as what the demonstrations show far off: nearly nothing. The
/// coding and the contact input after 2 blocked steps were chosen on the
/// validation arenas with λ = 0.05, then λ among 0.02, 0.03, 0.05 and 0.1
/// (0.03, the one whose E1 runs were all correct with at most one
/// collision), then 0.02 with the contact input reading the blocked
/// streak's first side ([`crate::training::PIPELINE_CONTACT_SIDE`]), which
/// frees 0.02's one E1 run pinned in a corner and is the best of them on
/// validation (README, "Methods"). `recna train` and Table III keep the
/// paper's readings.
pub const PIPELINE_PROXIMITY: f64 = 0.02;

/// How RECNA reads its sensors: the paper's codes, or the default
/// pipeline's (beyond the paper; README, "Methods").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputCoding {
    /// What a colour sensor that sees a target gives
    /// ([`crate::reservoir::ReservoirParams::target_input`]).
    pub target_input: f64,
    /// The largest distance input: a reading above it reads as it
    /// ([`crate::reservoir::ReservoirParams::distance_cap`]); 1 is no cap.
    pub distance_cap: f64,
    /// The proximity coding's length λ: a distance input reads
    /// exp(−d / λ), 1 touching and near 0 far off, instead of d
    /// ([`crate::reservoir::ReservoirParams::proximity`]); 0, the paper's
    /// coding, reads d (capped at `distance_cap`).
    pub proximity: f64,
}

impl InputCoding {
    /// The paper's codes: targets 1, distances as read.
    pub const PAPER: InputCoding =
        InputCoding { target_input: PAPER_TARGET_INPUT, distance_cap: PAPER_DISTANCE_CAP, proximity: PAPER_PROXIMITY };
}

/// The input vector of one step: distances, colour codes and the value of
/// the behaviour input (0 for EE, 1 for TS). A colour code above 0 (a
/// target) is multiplied by `coding.target_input`; obstacles (−1) and
/// nothing (0) read as they are. A distance above `coding.distance_cap`
/// reads as the cap (with the cap at 1, every reading as it is, the
/// sensors' noise included); with a proximity length λ > 0 a distance d
/// reads exp(−d / λ) instead (`libm`'s `exp`, so that every platform
/// rounds it the same; a model with a proximity length has no cap).
pub fn input_vector(
    distance: &[f64; N_SENSORS],
    colour: &[f64; N_SENSORS],
    behavior: f64,
    coding: InputCoding,
) -> [f32; N_INPUTS] {
    let mut u = [0.0f32; N_INPUTS];
    let capped = coding.distance_cap < PAPER_DISTANCE_CAP;
    let proximity = coding.proximity > 0.0;
    for i in 0..N_SENSORS {
        let d = distance[i];
        u[i] = if proximity {
            libm::exp(-d / coding.proximity) as f32
        } else if capped && d > coding.distance_cap {
            coding.distance_cap as f32
        } else {
            d as f32
        };
        let c = colour[i];
        u[N_SENSORS + i] = if c > 0.0 { (c * coding.target_input) as f32 } else { c as f32 };
    }
    u[BEHAVIOR_INPUT] = behavior as f32;
    u
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_vector_agree_on_the_layout() {
        let names = input_names();
        assert_eq!(names.len(), N_INPUTS);
        assert_eq!(names[0], "d0");
        assert_eq!(names[N_SENSORS], "c0");
        assert_eq!(names[BEHAVIOR_INPUT], "behavior");
        let d: [f64; N_SENSORS] = std::array::from_fn(|i| i as f64 / 100.0);
        let c: [f64; N_SENSORS] = std::array::from_fn(|i| -(i as f64) / 10.0);
        let u = input_vector(&d, &c, 1.0, InputCoding::PAPER);
        assert_eq!(u[3], 0.03f32);
        assert_eq!(u[N_SENSORS + 3], -0.3f32);
        assert_eq!(u[BEHAVIOR_INPUT], 1.0);
    }

    #[test]
    fn target_input_scales_targets_only() {
        let d = [0.5; N_SENSORS];
        // Sensor 0 sees an obstacle, 1 nothing, 2 a target.
        let mut c = [-1.0; N_SENSORS];
        c[1] = 0.0;
        c[2] = 1.0;
        let paper = input_vector(&d, &c, 0.0, InputCoding::PAPER);
        let strong = input_vector(&d, &c, 0.0, InputCoding { target_input: 4.0, ..InputCoding::PAPER });
        assert_eq!(paper[N_SENSORS..N_SENSORS + 3], [-1.0, 0.0, 1.0]);
        assert_eq!(strong[N_SENSORS..N_SENSORS + 3], [-1.0, 0.0, 4.0]);
        assert_eq!(paper[..N_SENSORS], strong[..N_SENSORS]);
        assert_eq!(paper[N_SENSORS + 3..], strong[N_SENSORS + 3..]);
    }

    #[test]
    fn the_distance_cap_caps_distances_only() {
        let d: [f64; N_SENSORS] = std::array::from_fn(|i| i as f64 / 16.0 + if i == 16 { 0.02 } else { 0.0 });
        let c = [1.0; N_SENSORS];
        let paper = input_vector(&d, &c, 1.0, InputCoding::PAPER);
        let capped = input_vector(&d, &c, 1.0, InputCoding { distance_cap: 0.35, ..InputCoding::PAPER });
        for i in 0..N_SENSORS {
            // The paper's coding keeps every reading, 1.02 (noise) included.
            assert_eq!(paper[i], d[i] as f32);
            assert_eq!(capped[i], d[i].min(0.35) as f32, "sensor {i}");
        }
        assert_eq!(paper[N_SENSORS..], capped[N_SENSORS..]);
    }

    #[test]
    fn the_proximity_coding_reads_distances_as_the_teachers_do() {
        let d: [f64; N_SENSORS] = std::array::from_fn(|i| i as f64 / 16.0);
        let c = [-1.0; N_SENSORS];
        let coding = InputCoding { proximity: TEACHER_PROXIMITY, ..InputCoding::PAPER };
        let near = input_vector(&d, &c, 1.0, coding);
        assert_eq!(near[0], 1.0, "touching reads 1");
        for i in 0..N_SENSORS {
            assert_eq!(near[i], libm::exp(-d[i] / 0.05) as f32, "sensor {i}");
            if i > 0 {
                assert!(near[i] < near[i - 1], "nearer reads more");
            }
        }
        // 75 d.u. (0.25) and beyond read all but 0.
        assert!(near[4] < 0.01 && near[16] < 1e-8, "{} {}", near[4], near[16]);
        let paper = input_vector(&d, &c, 1.0, InputCoding::PAPER);
        assert_eq!(paper[N_SENSORS..], near[N_SENSORS..], "colours and behaviour as before");
    }
}
