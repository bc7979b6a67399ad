//! The products W v of one Arnoldi run on two cores, with one helper thread
//! for the whole run: the helper sums the upper half of the rows of every
//! product, the calling thread the lower half, and between products (the
//! Gram-Schmidt steps and the restarts, on the calling thread) the helper
//! spins, yielding now and then. A thread spawned for each product cost
//! 70-100 µs on the 2-core VM, 5-20 % of a generation at 1,000-2,000 units
//! (550-870 products).
//!
//! Each row is summed by [`rows`] whichever thread takes it, so the bits are
//! those of one thread. A panic on either thread reaches the caller: the
//! other thread stops waiting ([`crate::two_threads`]'s poison flag).

use super::kernels::{rows, Entry};
use crate::two_threads::{spin_until, Poison, SharedBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// What the two threads share. The step protocol (see [`SharedBuf`]): the
/// calling thread writes `x` only while the helper waits for `started` to
/// move, and publishes it with its Release store of `started`; during a
/// product both threads only read `x`, and the helper alone writes `upper`,
/// which it publishes with its Release store of `finished`.
struct Shared<'w, T> {
    w: &'w [T],
    /// The rows the calling thread sums: `0..half`.
    half: usize,
    /// The vector of the product in progress.
    x: SharedBuf<f64>,
    /// The helper's rows of the product: `half..n`.
    upper: SharedBuf<f64>,
    /// Products started (by the calling thread) and finished (by the helper).
    started: AtomicUsize,
    finished: AtomicUsize,
    /// Set when the run is over: the helper returns.
    quit: AtomicBool,
    /// Raised when either thread panics.
    poison: Poison,
}

/// Runs `body` with a product `y = W x` for the square row-major `w` that
/// sums its rows on two threads. The helper spins for as long as `body`
/// runs, between products too: meant for a machine whose other core is
/// free, as the spawn for each product it replaces was.
pub(super) fn with_two_cores<T: Entry, R>(w: &[T], n: usize, body: impl FnOnce(&dyn Fn(&[f64], &mut [f64])) -> R) -> R {
    assert_eq!(w.len(), n * n, "with_two_cores: w must be n × n");
    let half = n / 2;
    let shared = Shared {
        w,
        half,
        x: SharedBuf::new(vec![0.0; n]),
        upper: SharedBuf::new(vec![0.0; n - half]),
        started: AtomicUsize::new(0),
        finished: AtomicUsize::new(0),
        quit: AtomicBool::new(false),
        poison: Poison::default(),
    };
    std::thread::scope(|s| {
        s.spawn(|| shared.serve());
        let _guard = shared.poison.guard();
        let result = body(&|x, y| shared.product(x, y));
        shared.quit.store(true, Ordering::Release);
        result
    })
}

impl<T: Entry> Shared<'_, T> {
    /// The helper's loop: the upper rows of each product, until `quit`.
    fn serve(&self) {
        let _guard = self.poison.guard();
        let n = self.x.len();
        let mut done = 0;
        loop {
            let next = || self.started.load(Ordering::Acquire) > done || self.quit.load(Ordering::Acquire);
            if spin_until(&self.poison, next).is_err() || self.started.load(Ordering::Acquire) == done {
                // The calling thread panicked, or the run is over.
                return;
            }
            // SAFETY: product `done + 1` has started: the calling thread
            // wrote `x` before its Release store of `started` (acquired
            // above) and writes it again only after `finished` reaches
            // `done + 1`; `upper` is the helper's alone until then.
            let (x, upper) = unsafe { (self.x.read(), self.upper.write(0..n - self.half)) };
            rows(&self.w[self.half * n..], x, upper);
            done += 1;
            self.finished.store(done, Ordering::Release);
        }
    }

    /// y = W x, the lower rows here and the upper ones on the helper.
    fn product(&self, x: &[f64], y: &mut [f64]) {
        let n = self.x.len();
        assert!(x.len() == n && y.len() == n, "a product of {} × {} with {} into {}", n, n, x.len(), y.len());
        let k = self.started.load(Ordering::Relaxed) + 1;
        // Each call waits for its own product, so this holds at once, unless
        // an earlier call panicked (and `body` caught it) before its wait.
        self.wait_finished(k - 1);
        // SAFETY: the helper has finished every product started (acquired
        // above), so it reads neither buffer until the Release store below.
        unsafe { self.x.write(0..n) }.copy_from_slice(x);
        self.started.store(k, Ordering::Release);
        let (lower, rest) = y.split_at_mut(self.half);
        rows(&self.w[..self.half * n], x, lower);
        self.wait_finished(k);
        // SAFETY: product k is finished (its Release store of `finished`
        // acquired above) and the next has not started.
        rest.copy_from_slice(unsafe { self.upper.read() });
    }

    /// Waits until the helper has finished `k` products (acquiring its
    /// writes); panics if the helper panicked.
    fn wait_finished(&self, k: usize) {
        if spin_until(&self.poison, || self.finished.load(Ordering::Acquire) == k).is_err() {
            panic!("the helper thread of the spectral radius's products panicked");
        }
    }
}
