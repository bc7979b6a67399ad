//! The machinery shared by the two-threaded state updates (the training
//! harvest in [`crate::harvest`], the closed-loop [`crate::split_update`]):
//! where the units are split, when splitting pays, spin waits (the waits are
//! microseconds, too short for the OS), the buffers both threads touch, and
//! a poison flag so that a panic on either thread reaches the caller instead
//! of leaving the other thread spinning for ever.
//!
//! A thread that may be waited on holds a `Poison::guard` for as long as
//! it works; if it panics, the guard's drop raises the flag, every spin wait
//! on the other thread sees it and returns `Poisoned`, and that thread
//! stops waiting (and re-raises or reports the panic).

use std::cell::UnsafeCell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// From this many units a state update is long enough to be worth splitting
/// over two threads (a barrier costs about a microsecond); below it, each
/// thread runs a sequence of its own, or one thread does the work.
pub const SPLIT_UNITS_FROM: usize = 256;

/// Whether to use two threads: the machine has two cores or more, and this
/// is not wasm.
pub fn two_cores_available() -> bool {
    !cfg!(target_arch = "wasm32") && std::thread::available_parallelism().map(|p| p.get() >= 2).unwrap_or(false)
}

/// Where `n` units are split: the calling thread updates units
/// `0..split_point(n)`, the helper the rest. About half, rounded up to a
/// multiple of 4 units (matvec's row block for one state).
pub(crate) fn split_point(n: usize) -> usize {
    (n / 2).div_ceil(4) * 4
}

/// The other thread panicked: a spin wait gave up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Poisoned;

/// A flag raised when either thread panics.
#[derive(Debug, Default)]
pub(crate) struct Poison(AtomicBool);

impl Poison {
    /// Whether a thread has panicked.
    pub(crate) fn is_set(&self) -> bool {
        self.0.load(Ordering::Acquire)
    }

    /// Raises the flag.
    pub(crate) fn raise(&self) {
        self.0.store(true, Ordering::Release);
    }

    /// A guard that raises the flag if it is dropped while its thread
    /// panics: held by each thread for as long as the other may wait on it.
    pub(crate) fn guard(&self) -> PoisonOnPanic<'_> {
        PoisonOnPanic(self)
    }
}

/// Raises its [`Poison`] when dropped by a panicking thread.
#[derive(Debug)]
pub(crate) struct PoisonOnPanic<'a>(&'a Poison);

impl Drop for PoisonOnPanic<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.raise();
        }
    }
}

/// Spins until `cond` holds, yielding to the OS now and then; gives up with
/// [`Poisoned`] once `poison` is raised. The flag is read only while `cond`
/// fails, so the wait costs no more than before when nothing panics.
pub(crate) fn spin_until(poison: &Poison, cond: impl Fn() -> bool) -> Result<(), Poisoned> {
    let mut spins = 0u32;
    while !cond() {
        if poison.is_set() {
            return Err(Poisoned);
        }
        spins = spins.wrapping_add(1);
        if spins.is_multiple_of(4096) {
            std::thread::yield_now();
        } else {
            std::hint::spin_loop();
        }
    }
    Ok(())
}

/// A two-party barrier that spins.
#[derive(Debug, Default)]
pub(crate) struct SpinBarrier {
    arrived: AtomicUsize,
    generation: AtomicUsize,
}

impl SpinBarrier {
    /// Waits for the other party. Everything either thread wrote before its
    /// `wait` is visible to both after it (the last to arrive releases the
    /// generation, the first acquires it; the first's writes reach the last
    /// through `arrived`). Gives up with [`Poisoned`] once `poison` is
    /// raised.
    pub(crate) fn wait(&self, poison: &Poison) -> Result<(), Poisoned> {
        let gen = self.generation.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) == 1 {
            self.arrived.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::Release);
            Ok(())
        } else {
            spin_until(poison, || self.generation.load(Ordering::Acquire) != gen)
        }
    }
}

/// A buffer both threads touch without locks, under a step protocol that
/// its users keep:
///
/// - within a step, each element is either only read (by any thread) or
///   written by exactly one thread, which then holds the only slice of it;
/// - between steps, the handover goes through a Release store and an
///   Acquire load ([`SpinBarrier::wait`], or the step counters of
///   [`crate::split_update`]), so every write happens before every read of
///   the next step.
///
/// The accessors are `unsafe` because the compiler cannot check this: each
/// call site names the step of the protocol that makes it sound.
pub(crate) struct SharedBuf<T>(Box<[UnsafeCell<T>]>);

// SAFETY: the elements are only reached through `read` and `write`, whose
// callers keep the step protocol above: no element is written while another
// slice of it lives, and the Release/Acquire handover between steps orders
// each write before the other thread's reads. With `T: Send` the values may
// be handed between the threads that way.
unsafe impl<T: Send> Sync for SharedBuf<T> {}

impl<T> SharedBuf<T> {
    /// A buffer holding `values`.
    pub(crate) fn new(values: Vec<T>) -> SharedBuf<T> {
        SharedBuf(values.into_iter().map(UnsafeCell::new).collect())
    }

    /// The number of elements.
    pub(crate) fn len(&self) -> usize {
        self.0.len()
    }

    /// The whole buffer, read-only.
    ///
    /// SAFETY: nothing may write any element while the slice lives.
    pub(crate) unsafe fn read(&self) -> &[T] {
        // SAFETY: `UnsafeCell<T>` has the layout of `T`; no writer, as the
        // caller promises.
        unsafe { std::slice::from_raw_parts(self.0.as_ptr().cast::<T>(), self.0.len()) }
    }

    /// Elements `range`, writable.
    ///
    /// SAFETY: no other slice of these elements may live while this one
    /// does.
    #[allow(clippy::mut_from_ref)]
    pub(crate) unsafe fn write(&self, range: std::ops::Range<usize>) -> &mut [T] {
        let cells = &self.0[range];
        // SAFETY: the cells permit writes through a shared reference, and
        // the caller promises that this is the only slice of them.
        unsafe { std::slice::from_raw_parts_mut(UnsafeCell::raw_get(cells.as_ptr()), cells.len()) }
    }
}

impl<T> std::fmt::Debug for SharedBuf<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SharedBuf").field("len", &self.len()).finish()
    }
}

/// The message of a panic payload, for reporting a panic caught on another
/// thread.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> &str {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s
    } else {
        "(a panic payload that is not a string)"
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Runs `body` on a thread of its own under `catch_unwind` and returns
    /// its panic message, or `None` if it returned; fails the test if it has
    /// not finished within 20 s (a hang), instead of hanging the test run.
    pub(crate) fn panic_within_20_s(body: impl FnOnce() + Send + 'static) -> Option<String> {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(body));
            let _ = tx.send(result.err().map(|p| panic_message(&*p).to_owned()));
        });
        match rx.recv_timeout(std::time::Duration::from_secs(20)) {
            Ok(message) => message,
            Err(_) => panic!("hung: no result within 20 s"),
        }
    }

    #[test]
    fn a_guard_raises_the_flag_only_when_its_thread_panics() {
        let poison = Poison::default();
        drop(poison.guard());
        assert!(!poison.is_set(), "dropped without a panic");
        let result = std::thread::scope(|s| {
            s.spawn(|| {
                let _guard = poison.guard();
                panic!("on purpose");
            })
            .join()
        });
        assert!(result.is_err());
        assert!(poison.is_set(), "dropped by a panicking thread");
    }

    #[test]
    fn a_spin_wait_gives_up_when_poisoned() {
        let poison = Poison::default();
        assert_eq!(spin_until(&poison, || true), Ok(()));
        let message = panic_within_20_s(move || {
            let barrier = SpinBarrier::default();
            std::thread::scope(|s| {
                s.spawn(|| {
                    let _guard = poison.guard();
                    panic!("the other party");
                });
                // The other party never arrives: without the flag this spins
                // for ever.
                assert_eq!(barrier.wait(&poison), Err(Poisoned));
                assert_eq!(spin_until(&poison, || false), Err(Poisoned));
            });
        });
        // The scope re-raises the helper's panic after the waits gave up.
        assert!(message.is_some_and(|m| m.contains("a scoped thread panicked")));
    }
}
