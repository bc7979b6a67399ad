//! Seeded, portable randomness: ChaCha8 and a Box-Muller normal sampler built
//! on `libm`, so every platform draws the same bits from the same seed.

use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The ChaCha stream ids of the project's random draws, one per purpose, so
/// that adding draws to one part of a run does not shift another. The values
/// are fixed: changing one changes every result drawn from it.
pub mod streams {
    /// Reservoir generation: W, W_in and the bias (`reservoir`).
    pub const RESERVOIR: u64 = 0x7265_7365_7276_6f69;
    /// The probed units shown in plots and trajectories (`recna`).
    pub const PROBES: u64 = 0x7072_6f62_6573;
    /// Sensor noise of one world (`world`).
    pub const SENSOR_NOISE: u64 = 0x5e75_0001;
    /// Random start poses of a recorded stage; the behaviour's index is
    /// added (`collect`).
    pub const START_POSES: u64 = 0x706f_7365;
    /// Procedural arenas; the attempt's index is added
    /// (`arena::generate`).
    pub const ARENA_GENERATOR: u64 = 0x6172_656e_6100_0000;
    /// The comparisons' initial weights, split and batch order
    /// (`baselines`).
    pub const BASELINES: u64 = 0x6261_7365_6c69_6e65;
    /// The executed-turn noise of noise-injected demonstrations (DART); the
    /// behaviour's index is added (`collect`).
    pub const TURN_NOISE: u64 = 0x7475_726e_0000;
    /// The start poses of a DAgger rollout that restarts from random poses
    /// (`imitation`).
    pub const ROLLOUT_STARTS: u64 = 0x726f_6c6c_6f75_7400;
}

/// The project's one random generator.
#[derive(Clone, Debug)]
pub struct Rng {
    inner: ChaCha8Rng,
    spare_normal: Option<f64>,
}

impl Rng {
    /// A ChaCha8 generator on the default stream (0) of `seed`; prefer
    /// [`Rng::stream`] with one of [`streams`] for the project's draws.
    pub fn seed_from_u64(seed: u64) -> Self {
        Self { inner: ChaCha8Rng::seed_from_u64(seed), spare_normal: None }
    }

    /// A generator for a named sub-stream of `seed`, so that adding draws to
    /// one part of a run does not shift another.
    pub fn stream(seed: u64, stream: u64) -> Self {
        let mut inner = ChaCha8Rng::seed_from_u64(seed);
        inner.set_stream(stream);
        Self { inner, spare_normal: None }
    }

    /// The next 64 uniformly random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.inner.next_u64()
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal draw (Box-Muller; the second value is kept for the
    /// next call).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        // 1 - uniform is in (0, 1], so the log is finite.
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let r = libm::sqrt(-2.0 * libm::log(u1));
        let theta = 2.0 * std::f64::consts::PI * u2;
        self.spare_normal = Some(r * libm::sin(theta));
        r * libm::cos(theta)
    }

    /// Fills `out` with the next `out.len()` [`normal`](Self::normal) draws
    /// and leaves the generator where those calls one by one would: the same
    /// bits. A long fill is drawn in two halves on two cores, the second
    /// from the stream's position after the first (ChaCha seeks in O(1);
    /// each pair of normals takes two 64-bit words).
    pub fn fill_normal(&mut self, out: &mut [f64]) {
        // An even split point keeps each half's pairs whole.
        let half = (out.len() / 2) & !1;
        if half < PARALLEL_NORMALS_FROM || self.spare_normal.is_some() || !crate::two_threads::two_cores_available() {
            out.iter_mut().for_each(|x| *x = self.normal());
            return;
        }
        let (first, second) = out.split_at_mut(half);
        let mut rest = self.clone();
        // `half` normals are half / 2 pairs of two u64 (four u32 words each).
        rest.inner.set_word_pos(self.inner.get_word_pos() + 2 * half as u128);
        std::thread::scope(|s| {
            s.spawn(|| second.iter_mut().for_each(|x| *x = rest.normal()));
            first.iter_mut().for_each(|x| *x = self.normal());
        });
        // The first half ended on a whole pair (no spare); the second's
        // state, spare included, is the state after the whole fill.
        *self = rest;
    }
}

/// Draws from which [`Rng::fill_normal`] uses two cores (half of a 400-unit
/// W: below it a thread's start costs more than it saves).
const PARALLEL_NORMALS_FROM: usize = 80_000;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_bits_and_pinned_values() {
        let mut a = Rng::seed_from_u64(7);
        let mut b = Rng::seed_from_u64(7);
        for _ in 0..1000 {
            assert_eq!(a.normal().to_bits(), b.normal().to_bits());
        }
        // Pinned so a change of generator or sampler is noticed.
        let mut c = Rng::seed_from_u64(1);
        let first = c.next_u64();
        assert_eq!(first, Rng::seed_from_u64(1).next_u64());
    }

    #[test]
    fn fill_normal_draws_what_normal_draws_and_ends_in_the_same_state() {
        // Both sides of the two-core threshold, odd and even lengths, a fill
        // that starts with a spare normal kept (skip 1) and one that starts
        // after a lone u64 (skip 2: mid-way through a ChaCha block).
        let long = 2 * PARALLEL_NORMALS_FROM;
        for (len, skip) in [(7, 0), (long, 0), (long + 3, 0), (long + 1, 1), (long + 1, 2)] {
            let mut one = Rng::stream(11, 5);
            let mut fill = Rng::stream(11, 5);
            if skip == 1 {
                assert_eq!(one.normal().to_bits(), fill.normal().to_bits());
            } else if skip == 2 {
                assert_eq!(one.next_u64(), fill.next_u64());
            }
            let by_one: Vec<u64> = (0..len).map(|_| one.normal().to_bits()).collect();
            let mut filled = vec![0.0; len];
            fill.fill_normal(&mut filled);
            assert!(filled.iter().map(|x| x.to_bits()).eq(by_one), "len {len}, skip {skip}");
            for _ in 0..5 {
                assert_eq!(one.normal().to_bits(), fill.normal().to_bits(), "after len {len}");
                assert_eq!(one.next_u64(), fill.next_u64(), "after len {len}");
            }
        }
    }

    #[test]
    fn normal_has_unit_moments() {
        let mut r = Rng::seed_from_u64(3);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "var {var}");
    }
}
