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

/// The input vector of one step: distances, colour codes and the value of
/// the behaviour input (0 for EE, 1 for TS).
pub fn input_vector(distance: &[f64; N_SENSORS], colour: &[f64; N_SENSORS], behavior: f64) -> [f32; N_INPUTS] {
    let mut u = [0.0f32; N_INPUTS];
    for i in 0..N_SENSORS {
        u[i] = distance[i] as f32;
        u[N_SENSORS + i] = colour[i] as f32;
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
        let u = input_vector(&d, &c, 1.0);
        assert_eq!(u[3], 0.03f32);
        assert_eq!(u[N_SENSORS + 3], -0.3f32);
        assert_eq!(u[BEHAVIOR_INPUT], 1.0);
    }
}
