//! A closed-loop state update split over two threads: for a controller that
//! steps one state at a time (an evaluation run), a helper thread updates
//! the upper half of the units while the calling thread updates the lower
//! half, each reading the whole previous state. Each unit's arithmetic is
//! that of [`Reservoir::update`], so the states are the same bits.
//!
//! Between steps the helper spins (yielding now and then) waiting for the
//! next one: meant for runs that keep stepping, such as `recna eval`, not for
//! a controller that sits idle, and not for runs that already keep every
//! core busy (`recna reproduce` runs one evaluation per core).

use crate::harvest::spin_until;
use crate::reservoir::{Reservoir, N_INPUTS};
use std::cell::UnsafeCell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

/// What the two threads share.
struct Shared {
    /// The input of the step in progress.
    u: UnsafeCell<[f32; N_INPUTS]>,
    /// The state the step reads (length: the reservoir's stride).
    x: UnsafeCell<Vec<f32>>,
    /// The helper's units of the new state.
    upper: UnsafeCell<Vec<f32>>,
    /// Steps started (by the calling thread) and finished (by the helper).
    started: AtomicUsize,
    finished: AtomicUsize,
    quit: AtomicBool,
}

// SAFETY: `u` and `x` are written only by the calling thread while the helper
// waits for `started` to move (the Release store of `started` publishes them,
// the helper's Acquire load sees them), and read by both during a step;
// `upper` is written only by the helper during a step and read by the calling
// thread after `finished` shows the step done (Release/Acquire again).
unsafe impl Sync for Shared {}

/// The helper thread and the calling thread's half of the work.
pub struct SplitUpdate {
    shared: Arc<Shared>,
    split: usize,
    size: usize,
    lower: Vec<f32>,
    scratch: Vec<f32>,
    helper: Option<std::thread::JoinHandle<()>>,
}

impl SplitUpdate {
    /// Starts a helper thread for `reservoir` (which it keeps a copy of).
    pub fn new(reservoir: &Reservoir) -> SplitUpdate {
        let n = reservoir.size();
        let split = (n / 2).div_ceil(4) * 4;
        let shared = Arc::new(Shared {
            u: UnsafeCell::new([0.0; N_INPUTS]),
            x: UnsafeCell::new(reservoir.zero_state()),
            upper: UnsafeCell::new(vec![0.0; n - split]),
            started: AtomicUsize::new(0),
            finished: AtomicUsize::new(0),
            quit: AtomicBool::new(false),
        });
        let (link, res) = (shared.clone(), reservoir.clone());
        let helper = std::thread::spawn(move || {
            let mut scratch = vec![0.0f32; 2 * (n - split)];
            let mut seen = 0;
            loop {
                spin_until(|| link.started.load(Ordering::Acquire) != seen);
                seen = link.started.load(Ordering::Acquire);
                if link.quit.load(Ordering::Acquire) {
                    return;
                }
                // SAFETY: between `started` moving and this thread's Release
                // of `finished`, the calling thread only reads `u` and `x` and
                // does not touch `upper` (see `Shared`).
                unsafe {
                    res.update_rows(&*link.x.get(), &*link.u.get(), split..n, &mut *link.upper.get(), &mut scratch);
                }
                link.finished.store(seen, Ordering::Release);
            }
        });
        SplitUpdate {
            shared,
            split,
            size: n,
            lower: vec![0.0; split],
            scratch: vec![0.0; 2 * split],
            helper: Some(helper),
        }
    }

    /// [`Reservoir::update`] of `x` (length: the stride) for input `u`, the
    /// units shared between the two threads.
    pub fn update(&mut self, reservoir: &Reservoir, x: &mut [f32], u: &[f32; N_INPUTS]) {
        let (n, split) = (self.size, self.split);
        assert_eq!(reservoir.size(), n, "the reservoir this helper was started for");
        let sh = &*self.shared;
        let step = sh.started.load(Ordering::Relaxed) + 1;
        // SAFETY: the helper is waiting for `started` to move (it finished
        // the previous step, which this thread waited for), so nothing reads
        // `u` or `x` while they are written here.
        unsafe {
            (*sh.x.get()).copy_from_slice(x);
            *sh.u.get() = *u;
        }
        sh.started.store(step, Ordering::Release);
        // SAFETY: during the step both threads only read `u` and `x`.
        unsafe {
            reservoir.update_rows(&*sh.x.get(), &*sh.u.get(), 0..split, &mut self.lower, &mut self.scratch);
        }
        spin_until(|| sh.finished.load(Ordering::Acquire) == step);
        x[..split].copy_from_slice(&self.lower);
        // SAFETY: the helper finished this step and waits for the next one.
        x[split..n].copy_from_slice(unsafe { &*sh.upper.get() });
    }
}

impl Drop for SplitUpdate {
    fn drop(&mut self) {
        self.shared.quit.store(true, Ordering::Release);
        self.shared.started.fetch_add(1, Ordering::Release);
        if let Some(h) = self.helper.take() {
            let _ = h.join();
        }
    }
}

impl std::fmt::Debug for SplitUpdate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SplitUpdate").field("size", &self.size).field("split", &self.split).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reservoir::ReservoirParams;

    #[test]
    fn split_update_gives_the_bits_of_one_thread() {
        for (n, leak) in [(300, 1.0), (257, 0.6)] {
            let r = Reservoir::generate(ReservoirParams { leak_rate: leak, ..ReservoirParams::recna(n, 6) }).unwrap();
            let mut split = SplitUpdate::new(&r);
            let (mut a, mut b) = (r.zero_state(), r.zero_state());
            let mut scratch = Vec::new();
            for t in 0..300 {
                let u: [f32; N_INPUTS] = std::array::from_fn(|k| ((t * 11 + k * 5) % 13) as f32 / 13.0);
                r.update(&mut a, &u, &mut scratch);
                split.update(&r, &mut b, &u);
                assert!(a.iter().zip(&b).all(|(p, q)| p.to_bits() == q.to_bits()), "n = {n}, t = {t}");
            }
        }
    }
}
