//! The heatmap: every unit's state over the last [`STEPS`] steps, one row a
//! unit (unit 0 at the top) and one column a step (the newest on the
//! right), blue for −1, white for 0, red for +1, so the whole reservoir's
//! response to a switch shows at once. GPU-free; the scene turns it into an
//! image.

use std::collections::VecDeque;

/// Steps kept (the image's width).
pub const STEPS: usize = 300;

/// The last steps' states of all units.
#[derive(Clone, Debug, Default)]
pub struct Heatmap {
    states: VecDeque<Vec<f32>>,
}

/// The diverging colour of a state in [−1, 1] (RdBu's ends and white),
/// sRGB with alpha.
pub fn colour(x: f32) -> [u8; 4] {
    const NEG: [f32; 3] = [33.0, 102.0, 172.0];
    const POS: [f32; 3] = [178.0, 24.0, 43.0];
    let t = if x.is_finite() { x.clamp(-1.0, 1.0) } else { 0.0 };
    let end = if t < 0.0 { NEG } else { POS };
    let a = t.abs();
    let mix = |k: usize| (255.0 + (end[k] - 255.0) * a).round() as u8;
    [mix(0), mix(1), mix(2), 255]
}

impl Heatmap {
    /// Keeps the state after a step.
    pub fn push(&mut self, state: &[f32]) {
        if self.states.len() == STEPS {
            self.states.pop_front();
        }
        self.states.push_back(state.to_vec());
    }

    /// Forgets everything (a reset).
    pub fn clear(&mut self) {
        self.states.clear();
    }

    /// Steps kept.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Whether nothing is kept.
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// The image, `STEPS` columns by one row a unit, row-major RGBA; steps
    /// not yet taken are white on the left. `None` before the first step.
    pub fn image(&self) -> Option<(u32, u32, Vec<u8>)> {
        let units = self.states.back()?.len();
        let mut rgba = vec![255u8; STEPS * units * 4];
        let offset = STEPS - self.states.len();
        for (k, state) in self.states.iter().enumerate() {
            for (u, &x) in state.iter().enumerate() {
                let at = (u * STEPS + offset + k) * 4;
                rgba[at..at + 4].copy_from_slice(&colour(x));
            }
        }
        Some((STEPS as u32, units as u32, rgba))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_run_from_blue_through_white_to_red() {
        assert_eq!(colour(0.0), [255, 255, 255, 255]);
        assert_eq!(colour(-1.0), [33, 102, 172, 255]);
        assert_eq!(colour(1.0), [178, 24, 43, 255]);
        assert_eq!(colour(2.0), colour(1.0), "clamped");
        assert_eq!(colour(f32::NAN), colour(0.0));
        let half = colour(0.5);
        assert!(half[0] > 200 && half[1] < 160, "half-way to red: {half:?}");
    }

    #[test]
    fn the_image_has_a_row_a_unit_and_the_newest_step_on_the_right() {
        let mut h = Heatmap::default();
        assert!(h.image().is_none());
        for step in 0..STEPS + 5 {
            // Unit 0 is +1 at even steps and −1 at odd ones; unit 1 always 0.
            h.push(&[if step % 2 == 0 { 1.0 } else { -1.0 }, 0.0]);
        }
        assert_eq!(h.len(), STEPS);
        let (w, rows, rgba) = h.image().unwrap();
        assert_eq!((w as usize, rows), (STEPS, 2));
        let px = |u: usize, col: usize| &rgba[(u * STEPS + col) * 4..(u * STEPS + col) * 4 + 4];
        // The last step pushed was STEPS + 4, even: red, in the last column.
        assert_eq!(px(0, STEPS - 1), colour(1.0));
        assert_eq!(px(0, STEPS - 2), colour(-1.0));
        assert_eq!(px(1, 7), colour(0.0));
        h.clear();
        h.push(&[1.0]);
        let (_, _, rgba) = h.image().unwrap();
        assert_eq!(&rgba[..4], &[255, 255, 255, 255], "steps not yet taken are white");
        assert_eq!(&rgba[(STEPS - 1) * 4..], &colour(1.0));
    }
}
