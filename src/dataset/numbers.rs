//! The samples as plain numbers, every field exactly: a dataset parsed once
//! handed to another thread or Web Worker (the page's training in shares)
//! without its CSV text, and without parsing it again.

use super::{Dataset, Sample};
use crate::robot::{Touch, N_SENSORS};

/// Numbers a sample takes: step, behaviour, the 17 distances, the 17
/// colours, turn, x, y, heading, captured, collided, and the touch sensor's
/// blocked steps, side and streak side, in that order.
pub const SAMPLE_NUMBERS: usize = 2 + 2 * N_SENSORS + 4 + 2 + 3;

/// Where the fields after the colours start.
const AFTER_COLOURS: usize = 2 + 2 * N_SENSORS;

/// Numbers that are not [`Dataset::to_numbers`]' samples.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[allow(missing_docs)] // fields: `len` the count given; `sample` and `field` 0-based, `lo..=hi` the field's range
pub enum NumbersError {
    /// Not a whole number of samples.
    #[error("{len} numbers are not whole samples of {SAMPLE_NUMBERS}")]
    Length { len: usize },
    /// An integer field that is not an integer in its range.
    #[error("sample {sample}: field {field} is {value}, not an integer in [{lo}, {hi}]")]
    Field { sample: usize, field: usize, value: f64, lo: f64, hi: f64 },
}

impl Dataset {
    /// The samples as numbers, [`SAMPLE_NUMBERS`] each, every field exactly
    /// (the integers are far below 2⁵³).
    pub fn to_numbers(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(self.samples.len() * SAMPLE_NUMBERS);
        for s in &self.samples {
            v.extend([s.step as f64, f64::from(s.behavior)]);
            v.extend(s.distance);
            v.extend(s.colour);
            v.extend([s.turn_deg, s.x, s.y, s.heading_deg]);
            v.extend([f64::from(u8::from(s.captured)), f64::from(u8::from(s.collided))]);
            v.extend([f64::from(s.touch.blocked_steps), f64::from(s.touch.side), f64::from(s.touch.streak_side)]);
        }
        v
    }

    /// [`Dataset::to_numbers`]' samples back, the same bits. The integer
    /// fields are checked (the rest were checked when the data was read).
    pub fn from_numbers(v: &[f64]) -> Result<Dataset, NumbersError> {
        if !v.len().is_multiple_of(SAMPLE_NUMBERS) {
            return Err(NumbersError::Length { len: v.len() });
        }
        let mut samples = Vec::with_capacity(v.len() / SAMPLE_NUMBERS);
        for (sample, f) in v.chunks_exact(SAMPLE_NUMBERS).enumerate() {
            let int = |field: usize, lo: f64, hi: f64| -> Result<f64, NumbersError> {
                let value = f[field];
                if value.fract() == 0.0 && (lo..=hi).contains(&value) {
                    Ok(value)
                } else {
                    Err(NumbersError::Field { sample, field, value, lo, hi })
                }
            };
            let a = AFTER_COLOURS;
            samples.push(Sample {
                step: int(0, 0.0, 9_007_199_254_740_991.0)? as u64,
                behavior: int(1, 0.0, 2.0)? as u8,
                distance: std::array::from_fn(|k| f[2 + k]),
                colour: std::array::from_fn(|k| f[2 + N_SENSORS + k]),
                turn_deg: f[a],
                x: f[a + 1],
                y: f[a + 2],
                heading_deg: f[a + 3],
                captured: int(a + 4, 0.0, 1.0)? == 1.0,
                collided: int(a + 5, 0.0, 1.0)? == 1.0,
                touch: Touch {
                    blocked_steps: int(a + 6, 0.0, f64::from(u32::MAX))? as u32,
                    side: int(a + 7, -1.0, 1.0)? as i8,
                    streak_side: int(a + 8, -1.0, 1.0)? as i8,
                },
            });
        }
        Ok(Dataset { samples })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every field of every sample comes back with its bits, and the
    /// numbers are the fields in the documented order.
    #[test]
    fn samples_come_back_bit_for_bit() {
        let mut samples = crate::dataset::tests::varied_samples(300, 11);
        // Steps far apart, and a streak whose first side is not its last.
        samples.iter_mut().for_each(|s| s.step *= 1_000_003);
        samples[8].touch.streak_side = -samples[8].touch.side;
        let data = Dataset { samples };
        let numbers = data.to_numbers();
        assert_eq!(numbers.len(), 300 * SAMPLE_NUMBERS);
        for k in [7, 8] {
            let (s, f) = (&data.samples[k], &numbers[k * SAMPLE_NUMBERS..(k + 1) * SAMPLE_NUMBERS]);
            assert_eq!((f[0], f[1]), (s.step as f64, f64::from(s.behavior)));
            assert_eq!((&f[2..2 + N_SENSORS], &f[2 + N_SENSORS..AFTER_COLOURS]), (&s.distance[..], &s.colour[..]));
            let flags = [s.captured, s.collided].map(|b| f64::from(u8::from(b)));
            let t = s.touch;
            let tail = [s.turn_deg, s.x, s.y, s.heading_deg, flags[0], flags[1]];
            assert_eq!(f[AFTER_COLOURS..AFTER_COLOURS + 6], tail);
            assert_eq!(
                f[AFTER_COLOURS + 6..],
                [f64::from(t.blocked_steps), f64::from(t.side), f64::from(t.streak_side)]
            );
        }
        let back = Dataset::from_numbers(&numbers).unwrap();
        assert_eq!(back, data);
        let bits = |d: &Dataset| d.to_numbers().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(&data));
        assert_eq!(back.hash_hex(), data.hash_hex());
    }

    #[test]
    fn numbers_that_are_not_samples_are_refused_by_sample_and_field() {
        let data = Dataset { samples: crate::dataset::tests::varied_samples(2, 3) };
        let good = data.to_numbers();
        assert_eq!(Dataset::from_numbers(&good[1..]), Err(NumbersError::Length { len: 2 * SAMPLE_NUMBERS - 1 }));
        for (field, value) in [
            (0, -1.0),
            (0, 0.5),
            (1, 3.0),
            (AFTER_COLOURS + 4, 2.0),
            (AFTER_COLOURS + 7, -2.0),
            (AFTER_COLOURS + 6, f64::NAN),
        ] {
            let mut bad = good.clone();
            bad[SAMPLE_NUMBERS + field] = value;
            match Dataset::from_numbers(&bad) {
                Err(NumbersError::Field { sample: 1, field: f, .. }) => assert_eq!(f, field),
                other => panic!("field {field} = {value}: {other:?}"),
            }
        }
    }
}
