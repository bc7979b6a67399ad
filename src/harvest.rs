//! Driving a reservoir through recorded input sequences (the harvest of
//! training), each from x(0) = 0 (on one thread, [`harvest_lanes_serial`]
//! also from a given state: a run that goes on from another's end).
//!
//! Sequences go two at a time ([`harvest_pair`]): the recorded EE and TS
//! stages are two sequences of equal length, and updating both in one pass
//! reads each row of W once for two states, which halves the memory traffic
//! that bounds the update. On two cores the units are split between the
//! threads (each reads the whole previous states and writes its half of the
//! new ones; a spinning barrier keeps them in step), and each thread visits
//! one of the two sequences, so the visitors' work (the Gram products of
//! training) is shared too. Below
//! [`SPLIT_UNITS_FROM`] (256) units a
//! step is too short to be worth a barrier, and each thread runs one
//! sequence on its own.
//!
//! A panic on either thread (in a visitor, say) reaches the caller as that
//! panic: the other thread stops waiting at the barrier (see
//! [`crate::two_threads`]) and the helper's panic is re-raised on the
//! calling thread.
//!
//! Each unit's arithmetic is the same in every path (one thread or two,
//! paired or alone), so all give the same bits, and each visitor sees its
//! sequence's states in order.

use crate::reservoir::{Reservoir, N_INPUTS};
use crate::two_threads::{split_point, Poison, SharedBuf, SpinBarrier, SPLIT_UNITS_FROM};
use std::thread::ScopedJoinHandle;

/// Whether to use two threads (re-exported from [`crate::two_threads`],
/// where it lives with the rest of the two-thread machinery).
pub use crate::two_threads::two_cores_available;

/// Harvests sequences `a` and `b` (either may be empty), each from x(0) = 0:
/// calls `visit_a(t, x_a(t+1))` for each input of `a`, in order, on the
/// calling thread, and `visit_b` likewise for `b`, on a helper thread when
/// `two_threads`. The states are the same bits whatever `two_threads`.
pub fn harvest_pair<A, B>(
    reservoir: &Reservoir,
    a: &[[f32; N_INPUTS]],
    b: &[[f32; N_INPUTS]],
    mut visit_a: A,
    mut visit_b: B,
    two_threads: bool,
) where
    A: FnMut(usize, &[f32]),
    B: FnMut(usize, &[f32]) + Send,
{
    if !two_threads {
        harvest_pair_serial(reservoir, a, b, visit_a, visit_b);
    } else if reservoir.size() >= SPLIT_UNITS_FROM {
        harvest_pair_split(reservoir, a, b, visit_a, visit_b);
    } else if b.is_empty() {
        harvest_serial(reservoir, a, visit_a);
    } else {
        // Neither thread waits for the other: a panic on one lets the other
        // finish its sequence, then reaches the caller.
        std::thread::scope(|s| {
            let helper = s.spawn(|| harvest_serial(reservoir, b, &mut visit_b));
            harvest_serial(reservoir, a, &mut visit_a);
            rejoin(helper);
        });
    }
}

/// One sequence on the calling thread.
pub fn harvest_serial(reservoir: &Reservoir, inputs: &[[f32; N_INPUTS]], mut visit: impl FnMut(usize, &[f32])) {
    let n = reservoir.size();
    let mut x = reservoir.zero_state();
    let mut scratch = Vec::new();
    for (t, u) in inputs.iter().enumerate() {
        reservoir.update(&mut x, u, &mut scratch);
        visit(t, &x[..n]);
    }
}

/// One sequence of [`harvest_lanes_serial`]: its reservoir, its inputs, and
/// the state it starts from (None: x(0) = 0; else the first `size` units of
/// a state, the rest of the reservoir's stride zero).
pub type Lane<'a> = (&'a Reservoir, &'a [[f32; N_INPUTS]], Option<&'a [f32]>);

/// Sequences on the calling thread, each from its start state (x(0) = 0
/// unless given), up to four at a time in one pass over W: calls `visit(k, t,
/// x_k(t+1))` for each input t of sequence k (`seqs[k].1`), in order within
/// each sequence. Sequence k's input term, bias and leak are its reservoir's
/// (`seqs[k].0`; all have one W, [`Reservoir::shares_w`]: the runs of one fit,
/// or the fits of several input weightings of one W). The longest start
/// first, and a lane that a sequence leaves takes the next one, so that each
/// pass over W serves four states while four sequences remain (three ride a
/// four-state pass, two a paired one): the same bits as [`harvest_serial`]
/// of each (from the same start).
///
/// Panics if the reservoirs' W differ, or a start state is not `size` long.
pub fn harvest_lanes_serial(seqs: &[Lane], mut visit: impl FnMut(usize, usize, &[f32])) {
    struct Running {
        seq: usize,
        t: usize,
        x: Vec<f32>,
        y: Vec<f32>,
    }
    let Some(&(w, _, _)) = seqs.first() else { return };
    assert!(seqs.iter().all(|(r, _, _)| r.shares_w(w)), "harvest_lanes_serial: the reservoirs have different W");
    let n = w.size();
    let mut order: Vec<usize> = (0..seqs.len()).filter(|&k| !seqs[k].1.is_empty()).collect();
    order.sort_by_key(|&k| std::cmp::Reverse(seqs[k].1.len()));
    let mut queue = order.into_iter();
    let mut lanes: Vec<Running> = Vec::with_capacity(4);
    let mut spare = w.zero_state();
    let mut scratch = vec![0.0f32; 4 * n];
    loop {
        while lanes.len() < 4 {
            let Some(seq) = queue.next() else { break };
            let mut x = w.zero_state();
            if let Some(start) = seqs[seq].2 {
                assert_eq!(start.len(), n, "harvest_lanes_serial: a start state of {} units", start.len());
                x[..n].copy_from_slice(start);
            }
            lanes.push(Running { seq, t: 0, x, y: w.zero_state() });
        }
        if lanes.is_empty() {
            return;
        }
        let fin: Vec<&Reservoir> = lanes.iter().map(|l| seqs[l.seq].0).collect();
        let u: Vec<&[f32; N_INPUTS]> = lanes.iter().map(|l| &seqs[l.seq].1[l.t]).collect();
        let (x, mut y): (Vec<&[f32]>, Vec<&mut [f32]>) = lanes.iter_mut().map(|l| (&l.x[..], &mut l.y[..n])).unzip();
        match (&fin[..], &u[..], &x[..], &mut y[..]) {
            ([f0, f1, f2, f3], [u0, u1, u2, u3], [x0, x1, x2, x3], [y0, y1, y2, y3]) => w.update_rows_quad(
                [f0, f1, f2, f3],
                [x0, x1, x2, x3],
                [u0, u1, u2, u3],
                0..n,
                [y0, y1, y2, y3],
                &mut scratch,
            ),
            // The third state twice (its copy dropped): the pass is bound by
            // reading W, so the spare state costs little.
            ([f0, f1, f2], [u0, u1, u2], [x0, x1, x2], [y0, y1, y2]) => w.update_rows_quad(
                [f0, f1, f2, f2],
                [x0, x1, x2, x2],
                [u0, u1, u2, u2],
                0..n,
                [y0, y1, y2, &mut spare[..n]],
                &mut scratch,
            ),
            ([f0, f1], [u0, u1], [x0, x1], [y0, y1]) => {
                w.update_rows_pair([f0, f1], [x0, x1], [u0, u1], 0..n, [y0, y1], &mut scratch)
            }
            ([f0], [u0], [x0], [y0]) => f0.update_rows(x0, u0, 0..n, y0, &mut scratch),
            _ => unreachable!("one to four lanes"),
        }
        for lane in &mut lanes {
            std::mem::swap(&mut lane.x, &mut lane.y);
            visit(lane.seq, lane.t, &lane.x[..n]);
            lane.t += 1;
        }
        lanes.retain(|l| l.t < seqs[l.seq].1.len());
    }
}

/// Two sequences on the calling thread, paired while both last.
fn harvest_pair_serial(
    reservoir: &Reservoir,
    a: &[[f32; N_INPUTS]],
    b: &[[f32; N_INPUTS]],
    mut visit_a: impl FnMut(usize, &[f32]),
    mut visit_b: impl FnMut(usize, &[f32]),
) {
    let n = reservoir.size();
    let both = a.len().min(b.len());
    let (mut xa, mut xb) = (reservoir.zero_state(), reservoir.zero_state());
    let (mut ya, mut yb) = (reservoir.zero_state(), reservoir.zero_state());
    let mut scratch = vec![0.0f32; 2 * n];
    for t in 0..both {
        reservoir.update_rows_pair(
            [reservoir; 2],
            [&xa, &xb],
            [&a[t], &b[t]],
            0..n,
            [&mut ya[..n], &mut yb[..n]],
            &mut scratch,
        );
        std::mem::swap(&mut xa, &mut ya);
        std::mem::swap(&mut xb, &mut yb);
        visit_a(t, &xa[..n]);
        visit_b(t, &xb[..n]);
    }
    for (t, u) in a.iter().enumerate().skip(both) {
        reservoir.update(&mut xa, u, &mut scratch);
        visit_a(t, &xa[..n]);
    }
    for (t, u) in b.iter().enumerate().skip(both) {
        reservoir.update(&mut xb, u, &mut scratch);
        visit_b(t, &xb[..n]);
    }
}

/// Joins a scoped helper, re-raising its panic (with its own payload, not
/// the scope's "a scoped thread panicked").
fn rejoin(helper: ScopedJoinHandle<'_, ()>) {
    if let Err(payload) = helper.join() {
        std::panic::resume_unwind(payload);
    }
}

/// The state buffers shared by the threads: two (step parities) for each of
/// the two sequences, `[sequence][parity]`.
type Buffers = [[SharedBuf<f32>; 2]; 2];

/// One step of the units `rows` of both sequences: step t reads buffer t % 2
/// of each sequence still running and writes those units of buffer
/// (t + 1) % 2.
///
/// SAFETY: no thread writes buffer t % 2 of either sequence during step t,
/// and no other thread writes these units.
unsafe fn split_step(
    reservoir: &Reservoir,
    bufs: &Buffers,
    inputs: [&[[f32; N_INPUTS]]; 2],
    t: usize,
    rows: std::ops::Range<usize>,
    scratch: &mut [f32],
) {
    let (p, q) = (t % 2, (t + 1) % 2);
    let [a, b] = bufs;
    // SAFETY: as the caller promises.
    unsafe {
        match (t < inputs[0].len(), t < inputs[1].len()) {
            (true, true) => reservoir.update_rows_pair(
                [reservoir; 2],
                [a[p].read(), b[p].read()],
                [&inputs[0][t], &inputs[1][t]],
                rows.clone(),
                [a[q].write(rows.clone()), b[q].write(rows)],
                scratch,
            ),
            (true, false) => reservoir.update_rows(a[p].read(), &inputs[0][t], rows.clone(), a[q].write(rows), scratch),
            (false, true) => reservoir.update_rows(b[p].read(), &inputs[1][t], rows.clone(), b[q].write(rows), scratch),
            (false, false) => {}
        }
    }
}

/// The two-threaded harvest: the helper thread writes the upper units, the
/// calling thread the lower ones. After the barrier of step t, buffer
/// (t + 1) % 2 of each sequence is complete; the calling thread visits `a`'s
/// and the helper `b`'s, each while the other may already be in step t + 1,
/// which writes only buffers t % 2; the next barrier comes before buffers
/// (t + 1) % 2 are written again.
///
/// If either thread panics, its poison guard raises the flag, the other
/// stops at its next barrier, and the caller gets the panic: the calling
/// thread's own directly (the scope joins the helper first), the helper's
/// through [`rejoin`].
fn harvest_pair_split<A, B>(
    reservoir: &Reservoir,
    a: &[[f32; N_INPUTS]],
    b: &[[f32; N_INPUTS]],
    mut visit_a: A,
    mut visit_b: B,
) where
    A: FnMut(usize, &[f32]),
    B: FnMut(usize, &[f32]) + Send,
{
    let n = reservoir.size();
    let split = split_point(n);
    let (lower, upper) = (0..split, split..n);
    let steps = a.len().max(b.len());
    let bufs: Buffers = std::array::from_fn(|_| std::array::from_fn(|_| SharedBuf::new(reservoir.zero_state())));
    let barrier = SpinBarrier::default();
    let poison = Poison::default();
    let inputs = [a, b];
    std::thread::scope(|s| {
        let (bufs, barrier, poison, upper) = (&bufs, &barrier, &poison, upper.clone());
        let visit_b = &mut visit_b;
        let helper = s.spawn(move || {
            let _guard = poison.guard();
            let mut scratch = vec![0.0f32; 2 * upper.len()];
            for t in 0..steps {
                // SAFETY: buffers t % 2 are only read during step t; this
                // thread alone writes the upper units.
                unsafe { split_step(reservoir, bufs, inputs, t, upper.clone(), &mut scratch) };
                if barrier.wait(poison).is_err() {
                    // The calling thread panicked; the scope re-raises that.
                    return;
                }
                if t < inputs[1].len() {
                    // SAFETY: see the function's docs.
                    visit_b(t, unsafe { &bufs[1][(t + 1) % 2].read()[..n] });
                }
            }
        });
        let _guard = poison.guard();
        let mut scratch = vec![0.0f32; 2 * lower.len()];
        for t in 0..steps {
            // SAFETY: as above, for the lower units.
            unsafe { split_step(reservoir, bufs, inputs, t, lower.clone(), &mut scratch) };
            if barrier.wait(poison).is_err() {
                // The helper panicked: `rejoin` re-raises it.
                break;
            }
            if t < inputs[0].len() {
                // SAFETY: see the function's docs.
                visit_a(t, unsafe { &bufs[0][(t + 1) % 2].read()[..n] });
            }
        }
        rejoin(helper);
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reservoir::ReservoirParams;
    use crate::two_threads::tests::panic_within_20_s;

    fn inputs(len: usize, salt: usize) -> Vec<[f32; N_INPUTS]> {
        (0..len).map(|t| std::array::from_fn(|k| ((t * 13 + k * 7 + salt) % 17) as f32 / 17.0)).collect()
    }

    fn bits(out: &mut Vec<u32>) -> impl FnMut(usize, &[f32]) + Send + '_ {
        let mut next = 0;
        move |t, x| {
            assert_eq!(t, next, "visited in order");
            next += 1;
            out.extend(x.iter().map(|v| v.to_bits()));
        }
    }

    /// One to seven sequences of different lengths (an empty one among
    /// them), on one W with two input weightings, four a pass over W and
    /// lanes refilled as sequences end: each sequence's states are its own
    /// serial harvest's, visited in order.
    #[test]
    fn lanes_give_the_serial_bits() {
        for (n, leak) in [(203, 1.0), (45, 0.6)] {
            let r = Reservoir::generate(ReservoirParams { leak_rate: leak, ..ReservoirParams::recna(n, 6) }).unwrap();
            let paper =
                Reservoir::generate(ReservoirParams { leak_rate: 0.8, ..ReservoirParams::paper(n, 6) }).unwrap();
            let lengths = [300, 420, 257, 0, 300, 90, 511];
            let seqs: Vec<(&Reservoir, Vec<[f32; N_INPUTS]>)> = lengths
                .iter()
                .enumerate()
                .map(|(k, &l)| (if k % 2 == 0 { &r } else { &paper }, inputs(l, l % 7)))
                .collect();
            let want: Vec<Vec<u32>> = seqs
                .iter()
                .map(|(res, s)| {
                    let mut w = Vec::new();
                    harvest_serial(res, s, bits(&mut w));
                    w
                })
                .collect();
            for count in 1..=seqs.len() {
                let used: Vec<Lane> = seqs[..count].iter().map(|(res, s)| (*res, s.as_slice(), None)).collect();
                let mut got = vec![Vec::new(); count];
                let mut next = vec![0; count];
                harvest_lanes_serial(&used, |k, t, x| {
                    assert_eq!(t, next[k], "sequence {k} visited in order");
                    next[k] += 1;
                    got[k].extend(x.iter().map(|v| v.to_bits()));
                });
                assert!(got == want[..count], "n = {n}, {count} sequences");
            }
            // A sequence continued from its 120th state, beside two from 0:
            // the rest of its own serial states.
            let (res, s) = (&seqs[1].0, &seqs[1].1);
            let mut x = res.zero_state();
            let mut scratch = Vec::new();
            for u in &s[..120] {
                res.update(&mut x, u, &mut scratch);
            }
            let used: Vec<Lane> =
                vec![(&r, &seqs[0].1, None), (*res, &s[120..], Some(&x[..n])), (&paper, &seqs[5].1, None)];
            let mut got = vec![Vec::new(); 3];
            harvest_lanes_serial(&used, |k, _, x| got[k].extend(x.iter().map(|v| v.to_bits())));
            assert!(got[1] == want[1][120 * n..] && got[0] == want[0] && got[2] == want[5], "n = {n}, continued");
        }
    }

    /// Paired, split over two threads, a thread per sequence, or alone: every
    /// path gives each sequence the states of its own serial harvest.
    #[test]
    fn every_path_gives_the_serial_bits() {
        // 150 units: a thread per sequence; 203 with a leak and 300: units split.
        for (n, leak) in [(150, 1.0), (203, 0.6), (300, 1.0)] {
            let r = Reservoir::generate(ReservoirParams { leak_rate: leak, ..ReservoirParams::recna(n, 4) }).unwrap();
            let (a, b) = (inputs(400, 0), inputs(257, 5));
            let (mut ref_a, mut ref_b) = (Vec::new(), Vec::new());
            harvest_serial(&r, &a, bits(&mut ref_a));
            harvest_serial(&r, &b, bits(&mut ref_b));
            for two_threads in [false, true] {
                for (a, b, want_a, want_b) in [(&a, &b, &ref_a, &ref_b), (&b, &a, &ref_b, &ref_a)] {
                    let (mut got_a, mut got_b) = (Vec::new(), Vec::new());
                    harvest_pair(&r, a, b, bits(&mut got_a), bits(&mut got_b), two_threads);
                    assert!(got_a == *want_a && got_b == *want_b, "n = {n}, two threads: {two_threads}");
                }
                let mut alone = Vec::new();
                harvest_pair(&r, &a, &[], bits(&mut alone), |_, _| panic!("b is empty"), two_threads);
                assert!(alone == ref_a, "n = {n}, alone, two threads: {two_threads}");
            }
        }
    }

    /// A visitor that panics at step k, on the helper thread (b's, when two
    /// threads) or on the calling thread (a's), reaches the caller as that
    /// panic on every path, rather than leaving the other thread waiting.
    #[test]
    fn a_panicking_visitor_reaches_the_caller() {
        // 150 units: a thread per sequence; 300: units split.
        for n in [150, 300] {
            let r = Reservoir::generate(ReservoirParams::recna(n, 4)).unwrap();
            for two_threads in [false, true] {
                for (in_b, ks) in [(false, [0, 7, 299, 399]), (true, [0, 7, 298, 299])] {
                    for k in ks {
                        let r = r.clone();
                        let message = panic_within_20_s(move || {
                            let (a, b) = (inputs(400, 0), inputs(300, 5));
                            let boom = move |t: usize, _: &[f32]| {
                                if t == k {
                                    panic!("visitor panic at step {k}");
                                }
                            };
                            if in_b {
                                harvest_pair(&r, &a, &b, |_, _| {}, boom, two_threads);
                            } else {
                                harvest_pair(&r, &a, &b, boom, |_, _| {}, two_threads);
                            }
                        });
                        let want = format!("visitor panic at step {k}");
                        assert_eq!(message, Some(want), "n = {n}, two threads: {two_threads}, in b: {in_b}");
                    }
                }
            }
        }
    }
}
