use super::*;
use crate::reservoir::ReservoirParams;
use crate::rng::Rng;
use crate::robot::{ContactSide, N_SENSORS};

/// A small synthetic dataset whose turn is a known function of the inputs.
fn synthetic(n: usize, seed: u64) -> Dataset {
    let mut rng = Rng::seed_from_u64(seed);
    let samples = (0..n)
        .map(|t| {
            let mut distance = [0.0; N_SENSORS];
            let mut colour = [0.0; N_SENSORS];
            for i in 0..N_SENSORS {
                distance[i] = rng.uniform();
                colour[i] = [-1.0, 0.0, 1.0][(rng.next_u64() % 3) as usize];
            }
            let turn = 10.0 * (distance[3] - distance[13]) + 2.0 * colour[8];
            Sample::bare(t as u64, u8::from(t >= n / 2), distance, colour, turn.clamp(-15.0, 15.0))
        })
        .collect();
    Dataset { samples }
}

/// Rows of M (states with a 1 for the bias) and targets, by plain state
/// updates, independent of the harvest: the state restarts at each change
/// of behaviour when `reset`, and the first `washout` rows of each run of
/// the state are left out.
fn rows_of_m(reservoir: &Reservoir, data: &Dataset, reset: bool, washout: usize) -> Vec<(Vec<f64>, f64)> {
    let mut rows = Vec::new();
    let mut x = reservoir.zero_state();
    let mut scratch = Vec::new();
    let mut since_reset = 0;
    for (t, s) in data.samples.iter().enumerate() {
        if reset && t > 0 && s.behavior != data.samples[t - 1].behavior {
            x = reservoir.zero_state();
            since_reset = 0;
        }
        reservoir.update(&mut x, &input_of(s, reservoir.params.input_coding()), &mut scratch);
        since_reset += 1;
        if since_reset > washout {
            let mut m: Vec<f64> = x[..reservoir.size()].iter().map(|&v| f64::from(v)).collect();
            m.push(1.0);
            rows.push((m, s.turn_deg / TURN_SCALE_DEG));
        }
    }
    rows
}

/// Least squares by Householder QR on the explicit M, independent of the
/// normal equations.
fn qr_least_squares(rows: &[(Vec<f64>, f64)]) -> Vec<f64> {
    let n1 = rows[0].0.len();
    let m = nalgebra::DMatrix::<f64>::from_fn(rows.len(), n1, |t, j| rows[t].0[j]);
    let y = nalgebra::DVector::<f64>::from_fn(rows.len(), |t, _| rows[t].1);
    let qr = m.qr();
    let qty = qr.q().transpose() * y;
    let r = qr.r();
    r.solve_upper_triangular(&qty).unwrap().iter().copied().collect()
}

fn params(ridge: f64, washout: usize, reset_each_stage: bool) -> TrainParams {
    TrainParams {
        ridge,
        washout,
        reset_each_stage,
        single_thread: false,
        output_gain: 1.0,
        contact_after: 0,
        contact_side: ContactSide::Step,
    }
}

#[test]
fn readout_matches_an_independent_qr_solve() {
    let r = Reservoir::generate(ReservoirParams::recna(40, 11)).unwrap();
    let data = synthetic(3000, 5);
    readout_matches_qr(&r, &data);
}

/// The fit reads targets as its reservoir's `target_input` says (the
/// reference's states too), and the fit differs from the paper's coding.
#[test]
fn the_fit_reads_targets_at_the_reservoirs_target_input() {
    let data = synthetic(3000, 5);
    let strong = Reservoir::generate(ReservoirParams { target_input: 4.0, ..ReservoirParams::recna(40, 11) }).unwrap();
    readout_matches_qr(&strong, &data);
    let paper = Reservoir::generate(ReservoirParams::recna(40, 11)).unwrap();
    let (a, _) = train(&strong, &data, &TrainParams::default()).unwrap();
    let (b, _) = train(&paper, &data, &TrainParams::default()).unwrap();
    assert_ne!(a.weights, b.weights);
}

fn readout_matches_qr(r: &Reservoir, data: &Dataset) {
    for (reset, washout) in [(true, 0), (false, 0), (true, 30)] {
        let (fit, report) = train(r, data, &params(0.0, washout, reset)).unwrap();
        let rows = rows_of_m(r, data, reset, washout);
        assert_eq!(report.samples, rows.len());
        let reference = qr_least_squares(&rows);
        let worst = fit.weights.iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let scale = reference.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(worst < 1e-3 * scale.max(1.0), "reset {reset} washout {washout}: worst {worst} scale {scale}");
        assert!(report.nmse > 0.0 && report.nmse < 1.0, "nmse {}", report.nmse);
    }
}

#[test]
fn nmse_from_normal_equations_equals_direct_residuals() {
    let r = Reservoir::generate(ReservoirParams::recna(30, 2)).unwrap();
    let data = synthetic(1000, 6);
    let (fit, report) = train(&r, &data, &TrainParams::default()).unwrap();
    let rows = rows_of_m(&r, &data, true, 0);
    let sse: f64 = rows
        .iter()
        .map(|(m, y)| {
            let pred: f64 = m.iter().zip(&fit.weights).map(|(a, b)| a * b).sum();
            (y - pred) * (y - pred)
        })
        .sum();
    let mean = rows.iter().map(|r| r.1).sum::<f64>() / rows.len() as f64;
    let var = rows.iter().map(|r| (r.1 - mean) * (r.1 - mean)).sum::<f64>() / rows.len() as f64;
    let direct = sse / rows.len() as f64 / var;
    assert!((direct - report.nmse).abs() < 1e-6, "direct {direct} vs {}", report.nmse);
}

/// One thread (four runs a pass over W, freed lanes refilled) or two (units split or a
/// thread per stage): the same bits.
#[test]
fn fit_has_the_same_bits_on_one_thread_or_two() {
    // Six runs of the state (three of each behaviour), of 450, 250 and 150.
    let mut data = synthetic(900, 3);
    data.samples.extend(synthetic(500, 4).samples);
    data.samples.extend(synthetic(300, 5).samples);
    for n in [60, 270] {
        let r = Reservoir::generate(ReservoirParams::recna(n, 9)).unwrap();
        let (one, _) = train(&r, &data, &TrainParams { single_thread: true, ..TrainParams::default() }).unwrap();
        let (two, _) = train(&r, &data, &TrainParams::default()).unwrap();
        let bits = |w: &[f64]| w.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&one.weights), bits(&two.weights), "n = {n}");
    }
}

#[test]
fn fast_fit_agrees_with_the_f64_reference() {
    let r = Reservoir::generate(ReservoirParams::recna(60, 4)).unwrap();
    let data = synthetic(4000, 8);
    for reset in [true, false] {
        let p = params(0.05, 10, reset);
        let (_, fast) = train(&r, &data, &p).unwrap();
        let (_, slow) = train_reference_f64(&r, &data, &p).unwrap();
        assert_eq!(fast.samples, slow.samples);
        assert!((fast.nmse - slow.nmse).abs() < 1e-3, "fast {} slow {}", fast.nmse, slow.nmse);
    }
}

#[test]
fn bad_training_parameters_are_refused() {
    let r = Reservoir::generate(ReservoirParams::recna(10, 1)).unwrap();
    let data = synthetic(50, 1);
    assert!(matches!(train(&r, &data, &params(-1.0, 0, true)), Err(TrainError::BadRidge(_))));
    assert!(matches!(train(&r, &data, &params(0.0, 25, true)), Err(TrainError::WashoutTooLong { .. })));
}

#[test]
fn constant_or_single_targets_are_refused() {
    let r = Reservoir::generate(ReservoirParams::recna(20, 1)).unwrap();
    let mut data = synthetic(300, 2);
    for s in &mut data.samples {
        s.turn_deg = 4.0;
    }
    let e = train(&r, &data, &params(0.02, 0, true)).unwrap_err();
    assert!(matches!(e, TrainError::ConstantTarget { samples: 300 }), "{e}");
    assert!(e.to_string().contains("turn"), "{e}");
    let one = Dataset { samples: synthetic(10, 3).samples[..1].to_vec() };
    assert!(matches!(train(&r, &one, &params(0.02, 0, true)), Err(TrainError::ConstantTarget { samples: 1 })));
    // Varied targets still fit.
    assert!(train(&r, &synthetic(300, 2), &params(0.02, 0, true)).is_ok());
}

#[test]
fn doubtful_data_gives_warnings() {
    let params = params(0.02, 0, true);
    assert_eq!(data_warnings(&synthetic(300, 4), &params, 20), vec![]);
    let mut data = synthetic(300, 4);
    data.samples[7].turn_deg = 40.0;
    data.samples[9].turn_deg = -20.0;
    for s in &mut data.samples {
        s.behavior = 1;
    }
    let w = data_warnings(&data, &params, 400);
    assert_eq!(
        w,
        vec![
            DataWarning::TurnOutOfRange { count: 2, largest_deg: 40.0, limit_deg: TURN_SCALE_DEG },
            DataWarning::OneBehavior { behavior: 1 },
            DataWarning::FewSamples { samples: 300, units: 400, washout: 0 },
        ]
    );
    // A contact input with no sample blocked that long.
    let contact = TrainParams { contact_after: 41, ..params };
    let stretches = with_blocked_stretches(synthetic(500, 4));
    assert_eq!(data_warnings(&stretches, &contact, 20), vec![DataWarning::NoContact { after_steps: 41 }]);
    assert_eq!(data_warnings(&stretches, &TrainParams { contact_after: 40, ..params }, 20), vec![]);
}

#[test]
fn progress_counts_every_sample_then_solves() {
    use std::sync::Mutex;
    let r = Reservoir::generate(ReservoirParams::recna(20, 1)).unwrap();
    let data = synthetic(1000, 5);
    let seen = Mutex::new(Vec::new());
    let fit = train_with_progress(&r, &data, &params(0.02, 0, true), &|p| seen.lock().unwrap().push(p)).unwrap();
    assert_eq!(fit, train(&r, &data, &params(0.02, 0, true)).unwrap(), "progress changes nothing");
    let seen = seen.into_inner().unwrap();
    assert_eq!(seen.last(), Some(&TrainProgress::Solve));
    let done: Vec<usize> = seen
        .iter()
        .filter_map(|p| if let TrainProgress::Harvest { done, .. } = p { Some(*done) } else { None })
        .collect();
    assert_eq!(done.iter().max(), Some(&1000), "{done:?}");
    assert!(done.len() >= 3, "{done:?}");
}

/// A third behaviour shares the one behaviour input (−1): trained on the
/// same sensor readings with a different constant turn for each behaviour,
/// the readout gives each behaviour its own turn.
#[test]
fn a_taught_third_behaviour_gets_its_own_turn() {
    use crate::controller::Behavior;
    let base = synthetic(1500, 9);
    let turns = [(0u8, 0.0), (1, 6.0), (2, -9.0)];
    let mut samples = Vec::new();
    for (b, turn) in turns {
        for s in &base.samples {
            let mut s = s.clone();
            s.behavior = b;
            s.turn_deg = turn;
            s.step = samples.len() as u64;
            samples.push(s);
        }
    }
    let data = Dataset { samples };
    let r = Reservoir::generate(ReservoirParams::recna(120, 3)).unwrap();
    let (readout, _) = train(&r, &data, &TrainParams::default()).unwrap();
    let recna = crate::recna::Recna::new(r, &readout);
    for (b, turn) in turns {
        let behavior = Behavior::from_index(usize::from(b)).unwrap();
        let mut run = recna.clone();
        run.reset();
        let mut mean = 0.0;
        for s in &base.samples[..400] {
            let frame = crate::robot::SensorFrame {
                distance: s.distance,
                hit: s.colour.map(|c| match c {
                    -1.0 => crate::robot::Hit::Obstacle,
                    1.0 => crate::robot::Hit::Target,
                    _ => crate::robot::Hit::Nothing,
                }),
                touch: s.touch,
            };
            mean += crate::controller::Controller::act(&mut run, &frame, behavior) / 400.0;
        }
        assert!((mean - turn).abs() < 2.0, "{behavior:?}: mean turn {mean:.2}, trained on {turn}");
    }
}

/// Five runs of the state (EE, TS, EE, TS, EE) of different lengths.
fn five_runs() -> Dataset {
    let mut samples = Vec::new();
    for (k, n) in [400, 300, 520, 260, 333].into_iter().enumerate() {
        let part = synthetic(2 * n, 10 + k as u64);
        samples.extend(part.samples.into_iter().filter(|s| s.behavior == (k % 2) as u8));
    }
    with_blocked_stretches(Dataset { samples })
}

/// `data` with blocked stretches of 40 steps every 400 (the touch sensor's
/// count rising 1..=40, the side alternating between stretches), in which
/// the turn is 12° away from the contact.
fn with_blocked_stretches(mut data: Dataset) -> Dataset {
    for (t, s) in data.samples.iter_mut().enumerate() {
        if t % 400 < 40 {
            let side = if t / 400 % 2 == 0 { 1 } else { -1 };
            s.touch = crate::robot::Touch { blocked_steps: (t % 400) as u32 + 1, side, streak_side: side };
            s.turn_deg = -12.0 * f64::from(side);
        }
    }
    data
}

/// The least-squares fit of a contact input read after 10 blocked steps
/// (on `side`) to what the states' `weights` leave, on the explicit rows
/// of M: (Σ c (y − m·w), Σ c²), whose quotient is its weight.
fn contact_fit(r: &Reservoir, data: &Dataset, weights: &[f64], side: ContactSide) -> (f64, f64) {
    let (mut num, mut den) = (0.0, 0.0);
    for ((m, y), s) in rows_of_m(r, data, true, 0).iter().zip(&data.samples) {
        let c = f64::from(s.touch.contact_input(10, side));
        if c != 0.0 {
            let fitted: f64 = m.iter().zip(weights).map(|(a, b)| a * b).sum();
            (num, den) = (num + c * (y - fitted), den + c * c);
        }
    }
    (num, den)
}

/// The contact input's weight is the least-squares fit of c to what the
/// readout of the states leaves (checked on the explicit rows of M); the
/// states' weights and the report are the fit's without it, bit for bit;
/// the gain leaves it alone; K = 0 gives none.
#[test]
fn the_contact_weight_fits_what_the_states_leave() {
    let data = with_blocked_stretches(synthetic(2000, 8));
    let r = Reservoir::generate(ReservoirParams::recna(30, 3)).unwrap();
    let base = params(0.02, 0, true);
    let (plain, plain_report) = train(&r, &data, &base).unwrap();
    assert_eq!(plain.contact, None);
    let with = TrainParams { contact_after: 10, ..base };
    let (readout, report) = train(&r, &data, &with).unwrap();
    assert_eq!((&readout.weights, report), (&plain.weights, plain_report));
    let c = readout.contact.expect("a contact input");
    assert_eq!(c.after_steps, 10);
    let (num, den) = contact_fit(&r, &data, &readout.weights, ContactSide::Step);
    assert_eq!(den, 31.0 * 5.0, "31 steps of each of 5 stretches are blocked for 10 or more");
    assert!((c.weight - num / den).abs() < 1e-9, "{} against {}", c.weight, num / den);
    assert!(c.weight < -0.3, "turns away from the contact: {}", c.weight);
    let (gained, _) = train(&r, &data, &TrainParams { output_gain: 2.0, ..with }).unwrap();
    assert_eq!(gained.contact, readout.contact);
    assert_eq!(gained.weights[7].to_bits(), (readout.weights[7] * 2.0).to_bits());
}

/// With `ContactSide::Streak` the contact input reads the streak's first
/// side: in stretches whose last side flips at every step while the labels
/// turn away from the first contact, its weight is the least-squares fit of
/// those inputs (the states' weights unchanged) and turns away; the last
/// step's side explains nothing there.
#[test]
fn a_streak_side_contact_input_fits_the_streaks_first_side() {
    let mut data = with_blocked_stretches(synthetic(2000, 8));
    for (t, s) in data.samples.iter_mut().enumerate() {
        if s.touch.blocked_steps > 0 {
            s.touch.side = if t % 2 == 0 { 1 } else { -1 };
        }
    }
    let r = Reservoir::generate(ReservoirParams::recna(30, 3)).unwrap();
    let step = TrainParams { contact_after: 10, ..params(0.02, 0, true) };
    let streak = TrainParams { contact_side: ContactSide::Streak, ..step };
    let (by_step, _) = train(&r, &data, &step).unwrap();
    let (by_streak, _) = train(&r, &data, &streak).unwrap();
    assert_eq!(by_streak.weights, by_step.weights);
    let c = by_streak.contact.expect("a contact input");
    assert_eq!(c.side, ContactSide::Streak);
    let (num, den) = contact_fit(&r, &data, &by_streak.weights, ContactSide::Streak);
    assert!((c.weight - num / den).abs() < 1e-9, "{} against {}", c.weight, num / den);
    assert!(c.weight < -0.3, "turns away from the first contact: {}", c.weight);
    let flipping = by_step.contact.unwrap().weight;
    assert!(flipping.abs() < c.weight.abs() / 4.0, "the flipping side explains little: {flipping}");
}

/// Shares of a fit, harvested apart and finished together (in any order,
/// through their numbers or not), are `train`'s fit bit for bit.
#[test]
fn partial_fits_finish_with_the_bits_of_train() {
    let never = |_: TrainProgress| {};
    // 300 units: each pair of runs is split over two threads.
    for (units, data) in [(40, five_runs()), (300, five_runs()), (40, synthetic(900, 3))] {
        let r = Reservoir::generate(ReservoirParams::recna(units, 2)).unwrap();
        let contact = TrainParams { contact_after: 5, ..params(0.02, 0, true) };
        for p in [params(0.02, 0, true), params(1e-8, 7, true), params(0.02, 3, false), contact] {
            let want = train(&r, &data, &p).unwrap();
            assert_eq!(want.0.contact.is_some(), p.contact_after > 0);
            for parts in [1, 2, 3] {
                let mut shares: Vec<PartialFit> =
                    (0..parts).map(|k| partial_fit(&r, &data, &p, k, parts, &never).unwrap()).collect();
                shares.reverse();
                let through_numbers: Vec<PartialFit> =
                    shares.iter().map(|s| PartialFit::from_f64s(&s.to_f64s()).unwrap()).collect();
                assert_eq!(through_numbers, shares, "numbers round-trip");
                assert_eq!(finish_fit(shares, &p).unwrap(), want, "{units} units, {parts} parts, {p:?}");
                assert_eq!(finish_fit(through_numbers, &p).unwrap(), want);
            }
        }
    }
}

/// A run missing or given twice, shares of other fits and malformed
/// numbers are refused by name, never solved.
#[test]
fn wrong_partial_fits_are_refused() {
    let never = |_: TrainProgress| {};
    let (data, p) = (five_runs(), params(0.02, 0, true));
    let r = Reservoir::generate(ReservoirParams::recna(30, 1)).unwrap();
    let share = |k, parts| partial_fit(&r, &data, &p, k, parts, &never).unwrap();
    let message = |parts: Vec<PartialFit>| finish_fit(parts, &p).unwrap_err().to_string();
    assert_eq!(message(vec![share(0, 2)]), "run 1 of 5 is in 0 of the partial fits, not exactly one");
    assert_eq!(
        message(vec![share(0, 2), share(1, 2), share(1, 2)]),
        "run 1 of 5 is in 2 of the partial fits, not exactly one"
    );
    assert!(message(Vec::new()).contains("no partial fits"));
    let other = Reservoir::generate(ReservoirParams::recna(31, 1)).unwrap();
    let foreign = partial_fit(&other, &data, &p, 1, 2, &never).unwrap();
    assert!(message(vec![share(0, 2), foreign]).contains("different fits (30 and 31 units"));
    let numbers = share(1, 2).to_f64s();
    for (bad, why) in [
        (numbers[..numbers.len() - 1].to_vec(), "numbers"),
        // 65536² wraps to 0 in 32 bits: refused before any allocation.
        ([&[65536.0, 1.0, 1.0][..], &vec![0.0; 98_308]].concat(), "n1 = 65536"),
        ([&[32768.0, 1e8, 1e8][..], &numbers[3..]].concat(), "expected"),
        (vec![31.0, 5.0], "fewer than 3"),
        ([&[31.5][..], &numbers[1..]].concat(), "n1 is 31.5"),
        ([&[31.0, 5.0, f64::NAN][..], &numbers[3..]].concat(), "its runs is NaN"),
        ([&[31.0, 1.0, 2.0][..], &numbers[3..]].concat(), "2 of 1 runs"),
    ] {
        let err = PartialFit::from_f64s(&bad).unwrap_err().to_string();
        assert!(err.starts_with("a partial fit's numbers are malformed") && err.contains(why), "{err}");
    }
    let mut out_of_range = numbers.clone();
    out_of_range[3] = 9.0;
    let share_9 = PartialFit::from_f64s(&out_of_range).unwrap();
    assert!(message(vec![share(0, 2), share_9]).contains("run 9 of 5"));
}

#[test]
fn one_harvest_for_several_ridges_gives_each_ridges_fit() {
    let data = synthetic(1200, 5);
    let reservoir = Reservoir::generate(ReservoirParams::recna(40, 3)).unwrap();
    for reset in [true, false] {
        let base = params(0.02, 10, reset);
        let ridges = [0.02, 1e-8, 0.5];
        let solves = std::sync::atomic::AtomicUsize::new(0);
        let fits = train_ridges(&reservoir, &data, &base, &ridges, &|p| {
            if p == TrainProgress::Solve {
                solves.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
        })
        .unwrap();
        assert_eq!(solves.into_inner(), ridges.len());
        for (&ridge, (readout, report)) in ridges.iter().zip(&fits) {
            let (want, want_report) = train(&reservoir, &data, &TrainParams { ridge, ..base }).unwrap();
            let bits = |r: &Readout| r.weights.iter().map(|w| w.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(readout), bits(&want), "ridge {ridge}, reset {reset}");
            assert_eq!(report.ridge_used.to_bits(), want_report.ridge_used.to_bits());
        }
    }
    assert!(train_ridges(&reservoir, &data, &params(0.02, 0, true), &[0.02, -1.0], &|_| {}).is_err());
    assert!(train_ridges(&reservoir, &data, &params(0.02, 0, true), &[], &|_| {}).unwrap().is_empty());
}

/// Fits of two input weightings of one W, restarted at each stage or one
/// state throughout, harvested together four runs a pass over W, and a
/// one-state fit that goes on from the end of a first-stage run of the
/// first group instead of driving it again: each is its own `train_ridges`
/// (and so `train`) fit, bit for bit; the solves are announced fit by fit;
/// a bad ridge in any fit is refused.
#[test]
fn fits_harvested_together_are_each_fits_own() {
    let data = synthetic(1200, 5);
    let recna = Reservoir::generate(ReservoirParams::recna(40, 3)).unwrap();
    let paper = Reservoir::generate(ReservoirParams::paper(40, 3)).unwrap();
    let first = [(&recna, params(0.02, 0, true), vec![0.02]), (&paper, params(0.02, 10, true), vec![0.02, 0.5])];
    let then = [
        // Goes on from `first[0]`'s first stage (the same reservoir, washout and contact input).
        (&recna, params(0.02, 0, false), vec![1e-8, 0.5]),
        // Another washout, another reservoir: harvested from 0.
        (&recna, params(0.02, 10, false), vec![0.02]),
        (&paper, params(0.02, 0, false), vec![0.02]),
        (&paper, params(0.02, 10, true), vec![]),
    ];
    let count = |solves: &std::sync::atomic::AtomicUsize, p: TrainProgress| {
        if p == TrainProgress::Solve {
            solves.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
    };
    let (first_solves, then_solves) = (Default::default(), Default::default());
    let driven = std::sync::Mutex::new(Vec::new());
    let (got_first, got_then) = train_together(&data, &first, &then, &|p| count(&first_solves, p), &|p| {
        if let TrainProgress::Harvest { done, total } = p {
            driven.lock().unwrap().push((done, total));
        }
        count(&then_solves, p)
    })
    .unwrap();
    assert_eq!((first_solves.into_inner(), then_solves.into_inner()), (3, 4));
    let driven = driven.into_inner().unwrap();
    assert_eq!(driven[0].0, 0, "the second harvest is announced as it begins");
    let first_stage = data.samples.chunk_by(|a, b| a.behavior == b.behavior).next().unwrap().len();
    let (done, total) = *driven.last().unwrap();
    let driven_samples = 3 * data.samples.len() - first_stage;
    assert_eq!((done, total), (driven_samples, driven_samples), "one first stage not driven again");
    let bits = |r: &Readout| r.weights.iter().map(|w| w.to_bits()).collect::<Vec<_>>();
    let fits: Vec<_> = first.iter().chain(&then).collect();
    let got: Vec<_> = got_first.iter().chain(&got_then).collect();
    for ((reservoir, base, ridges), fit) in fits.iter().zip(&got) {
        let want = train_ridges(reservoir, &data, base, ridges, &|_| {}).unwrap();
        assert_eq!(fit.len(), want.len());
        for ((readout, report), (w, w_report)) in fit.iter().zip(&want) {
            let what = (reservoir.params.behavior_scale, base.reset_each_stage, base.washout);
            assert_eq!(bits(readout), bits(w), "{what:?}");
            assert_eq!(report.nmse.to_bits(), w_report.nmse.to_bits());
        }
    }
    // The fits differ: not one fit seven times.
    assert_ne!(bits(&got[0][0].0), bits(&got[1][0].0));
    assert_ne!(bits(&got[0][0].0), bits(&got[2][0].0));
    assert_ne!(bits(&got[2][0].0), bits(&got[3][0].0));
    let bad = [(&paper, params(0.02, 0, true), vec![-1.0])];
    assert!(train_together(&data, &first, &bad, &|_| {}, &|_| {}).is_err());
    assert!(train_together(&data, &bad, &[], &|_| {}, &|_| {}).is_err());
}

/// The output gain multiplies the solved readout, bias included, and
/// nothing else: the same least-squares fit and report; the shares' path
/// (the web page's) applies it too; a gain outside (0, 10] is refused by name.
#[test]
fn the_output_gain_multiplies_the_solved_readout() {
    let data = synthetic(800, 9);
    let reservoir = Reservoir::generate(ReservoirParams::recna(30, 4)).unwrap();
    let base = params(0.02, 0, true);
    let (plain, plain_report) = train(&reservoir, &data, &base).unwrap();
    let gained = TrainParams { output_gain: 1.5, ..base };
    let (readout, report) = train(&reservoir, &data, &gained).unwrap();
    assert_eq!(readout.weights.len(), plain.weights.len());
    for (g, p) in readout.weights.iter().zip(&plain.weights) {
        assert_eq!(g.to_bits(), (p * 1.5).to_bits());
    }
    assert_ne!(readout.weights[30], plain.weights[30], "the bias too");
    assert_eq!(report, plain_report);
    let share = partial_fit(&reservoir, &data, &gained, 0, 1, &|_| {}).unwrap();
    let (shared, _) = finish_fit(vec![share], &gained).unwrap();
    assert_eq!(shared, readout);
    for bad in [0.0, -1.0, 10.5, f64::NAN, f64::INFINITY] {
        let e = train(&reservoir, &data, &TrainParams { output_gain: bad, ..base }).unwrap_err();
        assert!(e.to_string().contains("output_gain"), "{bad}: {e}");
    }
}
