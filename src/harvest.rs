//! Driving a reservoir through a long input sequence (the harvest of
//! training), on one thread or, where the machine has two cores or more, on
//! two: each thread updates half of the units every step, reading the whole
//! previous state, and a spinning barrier keeps them in step. W's rows are
//! split between the two cores' caches, which is what bounds the harvest.
//! Each unit's arithmetic is unchanged, so both paths give the same bits.
//! Below 256 units a step is too short to be worth a barrier.

use crate::reservoir::{Reservoir, N_INPUTS};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Calls `visit(t, x(t+1))` for each input `u(t)` in order, from x(0) = 0.
pub fn harvest(reservoir: &Reservoir, inputs: &[[f32; N_INPUTS]], visit: impl FnMut(usize, &[f32])) {
    let two_cores = !cfg!(target_arch = "wasm32")
        && std::thread::available_parallelism().map(|p| p.get() >= 2).unwrap_or(false)
        && reservoir.size() >= 256;
    if two_cores {
        harvest_two_threads(reservoir, inputs, visit);
    } else {
        harvest_serial(reservoir, inputs, visit);
    }
}

/// The single-threaded harvest.
pub fn harvest_serial(reservoir: &Reservoir, inputs: &[[f32; N_INPUTS]], mut visit: impl FnMut(usize, &[f32])) {
    let n = reservoir.size();
    let mut x = reservoir.zero_state();
    let mut scratch = Vec::new();
    for (t, u) in inputs.iter().enumerate() {
        reservoir.update(&mut x, u, &mut scratch);
        visit(t, &x[..n]);
    }
}

/// A two-party barrier that spins (the wait is a few microseconds).
struct SpinBarrier {
    arrived: AtomicUsize,
    generation: AtomicUsize,
}

impl SpinBarrier {
    fn wait(&self) {
        let gen = self.generation.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) == 1 {
            self.arrived.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::Release);
        } else {
            let mut spins = 0u32;
            while self.generation.load(Ordering::Acquire) == gen {
                spins = spins.wrapping_add(1);
                if spins.is_multiple_of(4096) {
                    std::thread::yield_now();
                } else {
                    std::hint::spin_loop();
                }
            }
        }
    }
}

/// Two state buffers shared by the threads.
struct Buffers {
    ptr: [*mut f32; 2],
    len: usize,
}

// SAFETY: the threads write disjoint unit ranges of one buffer while only
// reading the other, and the barrier orders every write before any read of
// the same buffer (see `harvest_two_threads`).
unsafe impl Sync for Buffers {}

impl Buffers {
    /// The whole buffer `k`, read-only.
    ///
    /// SAFETY: no thread may be writing buffer `k` while the slice lives.
    unsafe fn read(&self, k: usize) -> &[f32] {
        unsafe { std::slice::from_raw_parts(self.ptr[k], self.len) }
    }

    /// Units `rows` of buffer `k`, writable.
    ///
    /// SAFETY: no other slice of these units of buffer `k` may live.
    #[allow(clippy::mut_from_ref)]
    unsafe fn write(&self, k: usize, rows: std::ops::Range<usize>) -> &mut [f32] {
        unsafe { std::slice::from_raw_parts_mut(self.ptr[k].add(rows.start), rows.len()) }
    }
}

/// The two-threaded harvest. Step t reads buffer t % 2 and writes buffer
/// (t + 1) % 2: the helper thread writes the upper units, the calling thread
/// the lower ones; after the barrier the calling thread visits the new state
/// while the helper goes on to step t + 1, which writes the *other* buffer,
/// and the next barrier comes before that buffer is read.
fn harvest_two_threads(reservoir: &Reservoir, inputs: &[[f32; N_INPUTS]], mut visit: impl FnMut(usize, &[f32])) {
    let n = reservoir.size();
    let split = (n / 2).div_ceil(4) * 4;
    let (lower, upper) = (0..split, split..n);
    let mut a = reservoir.zero_state();
    let mut b = reservoir.zero_state();
    let bufs = Buffers { ptr: [a.as_mut_ptr(), b.as_mut_ptr()], len: a.len() };
    let barrier = SpinBarrier { arrived: AtomicUsize::new(0), generation: AtomicUsize::new(0) };
    std::thread::scope(|s| {
        let (bufs, barrier, upper) = (&bufs, &barrier, upper.clone());
        s.spawn(move || {
            let mut scratch = vec![0.0f32; 2 * upper.len()];
            for (t, u) in inputs.iter().enumerate() {
                // SAFETY: buffer t % 2 is only read during step t; this thread
                // alone writes the upper units of buffer (t + 1) % 2.
                unsafe {
                    let x = bufs.read(t % 2);
                    let out = bufs.write((t + 1) % 2, upper.clone());
                    reservoir.update_rows(x, u, upper.clone(), out, &mut scratch);
                }
                barrier.wait();
            }
        });
        let mut scratch = vec![0.0f32; 2 * lower.len()];
        for (t, u) in inputs.iter().enumerate() {
            // SAFETY: as above, for the lower units.
            unsafe {
                let x = bufs.read(t % 2);
                let out = bufs.write((t + 1) % 2, lower.clone());
                reservoir.update_rows(x, u, lower.clone(), out, &mut scratch);
            }
            barrier.wait();
            // SAFETY: after the barrier buffer (t + 1) % 2 is complete, and the
            // helper's step t + 1 writes only buffer t % 2.
            let state = unsafe { &bufs.read((t + 1) % 2)[..n] };
            visit(t, state);
        }
    });
    // `a` and `b`, which the raw pointers point into, live until here, after
    // the scope has joined the helper.
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reservoir::ReservoirParams;

    #[test]
    fn two_threads_give_the_same_bits_as_one() {
        for (n, leak) in [(150, 1.0), (203, 0.6)] {
            let r = Reservoir::generate(ReservoirParams { leak_rate: leak, ..ReservoirParams::recna(n, 4) }).unwrap();
            let inputs: Vec<[f32; N_INPUTS]> =
                (0..500).map(|t| std::array::from_fn(|k| ((t * 13 + k * 7) % 17) as f32 / 17.0)).collect();
            let mut serial = Vec::new();
            harvest_serial(&r, &inputs, |_, x| serial.extend(x.iter().map(|v| v.to_bits())));
            let mut parallel = Vec::new();
            harvest_two_threads(&r, &inputs, |_, x| parallel.extend(x.iter().map(|v| v.to_bits())));
            assert_eq!(serial, parallel, "n = {n}");
        }
    }
}
