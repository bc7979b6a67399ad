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

use crate::reservoir::{Reservoir, N_INPUTS};
use crate::two_threads::{panic_message, spin_until, split_point, Poison, SharedBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

/// What the two threads share. The step protocol (see [`SharedBuf`]): the
/// calling thread writes `u` and `x` only while the helper waits for
/// `started` to move, and publishes them with its Release store of
/// `started`; during a step both threads only read `u` and `x`, and the
/// helper alone writes `upper`, which it publishes with its Release store of
/// `finished`.
struct Shared {
    /// The input of the step in progress (one element).
    u: SharedBuf<[f32; N_INPUTS]>,
    /// The state the step reads (length: the reservoir's stride).
    x: SharedBuf<f32>,
    /// The helper's units of the new state.
    upper: SharedBuf<f32>,
    /// Steps started (by the calling thread) and finished (by the helper).
    started: AtomicUsize,
    finished: AtomicUsize,
    /// Set by the owner's drop: the helper returns at the next step.
    quit: AtomicBool,
    /// Raised if the helper panics, so that the calling thread stops
    /// waiting for it.
    poison: Poison,
    /// The step at which the helper panics, for the tests.
    #[cfg(test)]
    panic_at_step: AtomicUsize,
}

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
    /// The helper runs until this is dropped.
    pub fn new(reservoir: &Reservoir) -> SplitUpdate {
        let n = reservoir.size();
        let split = split_point(n);
        let shared = Arc::new(Shared {
            u: SharedBuf::new(vec![[0.0; N_INPUTS]]),
            x: SharedBuf::new(reservoir.zero_state()),
            upper: SharedBuf::new(vec![0.0; n - split]),
            started: AtomicUsize::new(0),
            finished: AtomicUsize::new(0),
            quit: AtomicBool::new(false),
            poison: Poison::default(),
            #[cfg(test)]
            panic_at_step: AtomicUsize::new(usize::MAX),
        });
        let (link, res) = (shared.clone(), reservoir.clone());
        let helper = std::thread::spawn(move || {
            let _guard = link.poison.guard();
            let mut scratch = vec![0.0f32; n - split];
            let mut seen = 0;
            loop {
                // Only this thread raises the flag, so the wait ends with a
                // new step (or the owner's quit).
                if spin_until(&link.poison, || link.started.load(Ordering::Acquire) != seen).is_err() {
                    return;
                }
                seen = link.started.load(Ordering::Acquire);
                if link.quit.load(Ordering::Acquire) {
                    return;
                }
                #[cfg(test)]
                if seen == link.panic_at_step.load(Ordering::Relaxed) {
                    panic!("injected helper panic at step {seen}");
                }
                // SAFETY: between `started` moving and this thread's Release
                // of `finished`, the calling thread only reads `u` and `x` and
                // does not touch `upper` (see `Shared`).
                unsafe {
                    res.update_rows(
                        link.x.read(),
                        &link.u.read()[0],
                        split..n,
                        link.upper.write(0..n - split),
                        &mut scratch,
                    );
                }
                link.finished.store(seen, Ordering::Release);
            }
        });
        SplitUpdate { shared, split, size: n, lower: vec![0.0; split], scratch: vec![0.0; split], helper: Some(helper) }
    }

    /// [`Reservoir::update`] of `x` (length: the stride) for input `u`, the
    /// units shared between the two threads.
    ///
    /// # Panics
    ///
    /// If the helper thread has panicked (this step or before), with its
    /// panic's message; and if `reservoir` is not the size of the one this
    /// was started for.
    pub fn update(&mut self, reservoir: &Reservoir, x: &mut [f32], u: &[f32; N_INPUTS]) {
        let (n, split) = (self.size, self.split);
        assert_eq!(reservoir.size(), n, "the reservoir this helper was started for");
        if self.shared.poison.is_set() {
            self.helper_panicked();
        }
        let sh = &*self.shared;
        let step = sh.started.load(Ordering::Relaxed) + 1;
        // SAFETY: the helper is waiting for `started` to move (it finished
        // the previous step, which this thread waited for), so nothing reads
        // `u` or `x` while they are written here.
        unsafe {
            sh.x.write(0..sh.x.len()).copy_from_slice(x);
            sh.u.write(0..1)[0] = *u;
        }
        sh.started.store(step, Ordering::Release);
        // SAFETY: during the step both threads only read `u` and `x`.
        unsafe {
            reservoir.update_rows(sh.x.read(), &sh.u.read()[0], 0..split, &mut self.lower, &mut self.scratch);
        }
        if spin_until(&sh.poison, || sh.finished.load(Ordering::Acquire) == step).is_err() {
            self.helper_panicked();
        }
        x[..split].copy_from_slice(&self.lower);
        // SAFETY: the helper finished this step and waits for the next one.
        x[split..n].copy_from_slice(unsafe { sh.upper.read() });
    }

    /// Panics on the calling thread because the helper did, with the
    /// helper's message the first time (its thread is joined then).
    #[cold]
    fn helper_panicked(&mut self) -> ! {
        match self.helper.take().map(std::thread::JoinHandle::join) {
            Some(Err(payload)) => {
                panic!("the split update's helper thread panicked: {}", panic_message(&*payload))
            }
            _ => panic!("the split update's helper thread panicked (reported by an earlier update)"),
        }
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
    use crate::two_threads::tests::panic_within_20_s;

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

    fn input(t: usize) -> [f32; N_INPUTS] {
        std::array::from_fn(|k| ((t * 11 + k * 5) % 13) as f32 / 13.0)
    }

    /// A helper that panics at step 5 makes that update panic on the calling
    /// thread with the helper's message (not spin for ever), and every later
    /// update panic too; dropping the owner then returns.
    #[test]
    fn a_helper_panic_reaches_the_caller() {
        let r = Reservoir::generate(ReservoirParams::recna(300, 6)).unwrap();
        let message = panic_within_20_s(move || {
            let mut split = SplitUpdate::new(&r);
            split.shared.panic_at_step.store(5, Ordering::Relaxed);
            let (mut a, mut b) = (r.zero_state(), r.zero_state());
            let mut scratch = Vec::new();
            for t in 1..5 {
                r.update(&mut a, &input(t), &mut scratch);
                split.update(&r, &mut b, &input(t));
                assert!(a.iter().zip(&b).all(|(p, q)| p.to_bits() == q.to_bits()), "t = {t}");
            }
            let step = |split: &mut SplitUpdate, x: &mut Vec<f32>| {
                let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| split.update(&r, x, &input(5))));
                caught.err().map(|p| crate::two_threads::panic_message(&*p).to_owned())
            };
            assert_eq!(
                step(&mut split, &mut b).as_deref(),
                Some("the split update's helper thread panicked: injected helper panic at step 5")
            );
            assert_eq!(
                step(&mut split, &mut b).as_deref(),
                Some("the split update's helper thread panicked (reported by an earlier update)")
            );
            drop(split);
        });
        assert_eq!(message, None);
    }

    /// Dropping the owner stops the helper (the drop joins it), whether or
    /// not it has stepped.
    #[test]
    fn dropping_the_owner_stops_the_helper() {
        let r = Reservoir::generate(ReservoirParams::recna(300, 6)).unwrap();
        let message = panic_within_20_s(move || {
            drop(SplitUpdate::new(&r));
            let mut split = SplitUpdate::new(&r);
            let mut x = r.zero_state();
            for t in 0..10 {
                split.update(&r, &mut x, &input(t));
            }
            drop(split);
        });
        assert_eq!(message, None);
    }
}
