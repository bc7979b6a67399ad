use super::*;
use crate::arena::Arena;
use crate::controller::Controller;
use crate::model::Model;
use crate::reservoir::{Reservoir, ReservoirParams};
use crate::robot::SensorFrame;
use crate::training::{FitReport, Readout, TrainParams};
use std::sync::{Arc, Mutex};

/// What the protocol asked of a controller.
#[derive(Default)]
struct SpyLog {
    acts: Vec<Behavior>,
    holds: Vec<(usize, Behavior)>,
    t: usize,
}

/// Records what the protocol asked of it into a shared log.
struct Spy(Arc<Mutex<SpyLog>>);

impl Controller for Spy {
    fn act(&mut self, _: &SensorFrame, b: Behavior) -> f64 {
        let mut log = self.0.lock().unwrap();
        log.acts.push(b);
        log.t += 1;
        0.5
    }
    fn hold(&mut self, _: &SensorFrame, b: Behavior) {
        let mut log = self.0.lock().unwrap();
        let t = log.t;
        log.holds.push((t, b));
        log.t += 1;
    }
}

fn episode(driver: impl Controller + Send + 'static, cfg: &ProtocolConfig) -> Episode {
    let world = World::new(e1(), Default::default(), 1).unwrap();
    Episode::new(world, Driver::Custom(Box::new(driver)), cfg.schedule())
}

fn e1() -> Arc<Arena> {
    let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/arenas/e1.json");
    Arc::new(Arena::load(&p).unwrap())
}

#[test]
fn behaviour_switches_every_phase_with_a_held_pause() {
    let cfg = ProtocolConfig::default();
    let log = Arc::new(Mutex::new(SpyLog::default()));
    let rows = run_protocol(&mut episode(Spy(log.clone()), &cfg), cfg.steps);
    let spy = log.lock().unwrap();
    assert_eq!(rows.len(), 20_000);
    assert_eq!(spy.holds.len(), 3 * 15, "three switches, 15 held steps each");
    for (k, start) in [5000usize, 10000, 15000].iter().enumerate() {
        let expect = if k % 2 == 0 { Behavior::Ts } else { Behavior::Ee };
        for t in *start..start + 15 {
            assert!(rows[t].held, "step {t} held");
            assert_eq!(rows[t].behavior, expect);
            assert_eq!((rows[t].x, rows[t].y), (rows[*start].x, rows[*start].y), "robot still at {t}");
        }
        assert!(!rows[start + 15].held);
        assert!(spy.holds.contains(&(*start, expect)), "the controller ran on the new input at {start}");
    }
    assert_eq!(rows[4999].behavior, Behavior::Ee);
    assert_eq!(rows[19_999].behavior, Behavior::Ts);
    let summary = summarise(&rows, &cfg, "E1", 1, "custom", None);
    assert_eq!(summary.phases.len(), 4);
    // A constant 0.5 degree turn circles through the corridor; it is not stuck.
    assert_eq!(summary.phases.iter().map(|p| p.steps).sum::<usize>(), 20_000);
}

#[test]
fn a_robot_spinning_on_the_spot_is_stuck() {
    struct Spin;
    impl Controller for Spin {
        fn act(&mut self, _: &SensorFrame, _: Behavior) -> f64 {
            15.0
        }
    }
    let cfg = ProtocolConfig { steps: 5000, ..Default::default() };
    let rows = run_protocol(&mut episode(Spin, &cfg), cfg.steps);
    let s = summarise(&rows, &cfg, "E1", 1, "custom", None);
    assert!(s.phases[0].stuck);
    assert!(!s.correct);
}

#[test]
fn model_round_trips_and_evaluation_is_deterministic() {
    let reservoir = Reservoir::generate(ReservoirParams::recna(30, 3)).unwrap();
    let weights: Vec<f64> = (0..31).map(|k| ((k * 37) % 11) as f64 / 100.0 - 0.05).collect();
    let fit = FitReport { samples: 10, nmse: 0.5, ridge_used: 0.0 };
    let model =
        Model::new(reservoir, Readout::of_states(weights), &fit, &TrainParams::default(), "E1", 0.1, "00".into());
    let back = Model::from_json(&model.to_json(), "m.json").unwrap();
    assert_eq!(back.file, model.file);
    assert_eq!(back.reservoir.checksum(), model.reservoir.checksum());
    let cfg = ProtocolConfig { steps: 6000, ..Default::default() };
    let run = |m: &Model| {
        let world = World::new(e1(), Default::default(), 4).unwrap();
        evaluate(world, Recna::new(m.reservoir.clone(), &m.readout), &cfg, 4).summary
    };
    assert_eq!(run(&model).trajectory_hash, run(&back).trajectory_hash);
}

/// Pinned fingerprints: a change of generator, sampler, scaling or state
/// update shows up here (and the same values must come out of the wasm build).
#[test]
fn pinned_reservoir_checksum() {
    let r = Reservoir::generate(ReservoirParams::recna(100, 1)).unwrap();
    assert_eq!(r.checksum(), PINNED_100_1);
}

const PINNED_100_1: &str = "1ef149cc171198f4";

/// With the state update split over two threads, the run is the same run.
#[test]
fn two_threaded_update_gives_the_same_run() {
    let reservoir = Reservoir::generate(ReservoirParams::recna(300, 2)).unwrap();
    let n = reservoir.size();
    let weights: Vec<f64> = (0..=n).map(|i| ((i * 37 % 11) as f64 - 5.0) / 50.0).collect();
    let cfg = ProtocolConfig { steps: 5100, ..Default::default() };
    let run = |two: bool| {
        let world = World::new(e1(), Default::default(), 3).unwrap();
        let mut recna = Recna::new(reservoir.clone(), &Readout::of_states(weights.clone()));
        if two {
            recna.use_two_threads();
        }
        evaluate(world, recna, &cfg, 3)
    };
    let (one, two) = (run(false), run(true));
    assert_eq!(one.summary.trajectory_hash, two.summary.trajectory_hash);
    assert_eq!(one.trajectory.last().unwrap().probes, two.trajectory.last().unwrap().probes);
}

/// A row at `(x, y)`, moving.
fn at(step: usize, x: f64, y: f64) -> TrajectoryRow {
    TrajectoryRow {
        step,
        x,
        y,
        heading_deg: 0.0,
        behavior: Behavior::Ee,
        turn_deg: 0.0,
        held: false,
        captured: false,
        collided: false,
        probes: None,
    }
}

/// The stuck check slides: a robot parked from step 600 to 1,700 of a phase
/// is stuck although no block 0-999, 1000-1999 holds it.
#[test]
fn the_stuck_check_looks_at_every_window() {
    let cfg = ProtocolConfig { steps: 3000, switch_every: 3000, ..Default::default() };
    let rows: Vec<TrajectoryRow> = (0..3000)
        .map(|t| {
            let parked = (600..1700).contains(&t);
            let x = if parked { 50.0 } else { (t as f64) * 0.28 };
            at(t, x, 10.0)
        })
        .collect();
    let s = summarise(&rows, &cfg, "E1", 1, "custom", None);
    assert!(s.phases[0].stuck, "parked for 1,100 moving steps");
    // Parked for 990 steps only: never stuck.
    let rows: Vec<TrajectoryRow> =
        (0..3000).map(|t| at(t, if (600..1590).contains(&t) { 50.0 } else { t as f64 * 0.28 }, 10.0)).collect();
    assert!(!summarise(&rows, &cfg, "E1", 1, "custom", None).phases[0].stuck);
}

#[test]
fn window_spans_match_a_direct_computation() {
    let mut rng = crate::rng::Rng::seed_from_u64(9);
    let xs: Vec<f64> = (0..500).map(|_| rng.uniform() * 10.0).collect();
    for w in [1, 2, 7, 100, 500] {
        let fast = window_spans(&xs, w);
        assert_eq!(fast.len(), xs.len() - w + 1);
        for (i, span) in fast.iter().enumerate() {
            let win = &xs[i..i + w];
            let direct = win.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - win.iter().copied().fold(f64::INFINITY, f64::min);
            assert_eq!(*span, direct, "window {w} at {i}");
        }
    }
}

#[test]
fn strict_is_correct_with_at_most_one_collision() {
    let cfg = ProtocolConfig { steps: 2000, switch_every: 1000, ..Default::default() };
    let mut rows: Vec<TrajectoryRow> = (0..2000).map(|t| at(t, t as f64 * 0.28, 10.0)).collect();
    for r in &mut rows[1000..] {
        r.behavior = Behavior::Ts;
    }
    rows[1500].captured = true;
    rows[100].collided = true;
    let s = summarise(&rows, &cfg, "E1", 1, "custom", None);
    assert!(s.correct && s.strict);
    rows[200].collided = true;
    let s = summarise(&rows, &cfg, "E1", 1, "custom", None);
    assert!(s.correct && !s.strict, "two collisions");
}

/// Runs in lockstep (paired where two share a reservoir) are the runs
/// `evaluate` gives one by one, row for row and bit for bit.
#[test]
fn runs_in_lockstep_are_the_runs_one_by_one() {
    let shared = Reservoir::generate(ReservoirParams::recna(300, 2)).unwrap();
    let other = Reservoir::generate(ReservoirParams::recna(300, 5)).unwrap();
    // The same W as `shared`, other input weights and input coding.
    let inputs = ReservoirParams { target_input: 4.0, distance_cap: 0.35, ..ReservoirParams::paper(300, 2) };
    let paper = Reservoir::generate(inputs).unwrap();
    let readout = |k: usize| {
        let weights = (0..=300).map(|i| ((i * k % 11) as f64 - 5.0) / 50.0).collect();
        Readout::of_states(weights)
    };
    let arena = |name: &str| {
        let path = format!("{}/assets/arenas/{name}.json", env!("CARGO_MANIFEST_DIR"));
        Arc::new(Arena::load(std::path::Path::new(&path)).unwrap())
    };
    // a, b: readouts of one reservoir; c, d: of another. Plan 1 steps four
    // by four: (E1 a, E2 b, E3 a, E1 b), one reservoir, one pass over W;
    // (E1 c, E2 d, E3 c, E2 a), not one reservoir: pairs, the first on one
    // reservoir, the second stepped one after the other; then (E1 c, E3 d,
    // E2 c), one reservoir, three in a pass. Plan 2: (E1 c, E3 d, E2 a),
    // not one reservoir: a pair, then one alone. Plan 3: (E1 a, E2 paper,
    // E3 paper, E1 b), one W with two input weightings: one pass over W.
    let plan1 = [
        ("e1", &shared, 37, 3),
        ("e2", &shared, 13, 4),
        ("e3", &shared, 37, 8),
        ("e1", &shared, 13, 9),
        ("e1", &other, 29, 10),
        ("e2", &other, 31, 11),
        ("e3", &other, 29, 5),
        ("e2", &shared, 37, 6),
        ("e1", &other, 29, 7),
        ("e3", &other, 31, 12),
        ("e2", &other, 29, 13),
    ];
    let plan2 = [("e1", &other, 29, 14), ("e3", &other, 31, 15), ("e2", &shared, 37, 16)];
    let plan3 = [("e1", &shared, 37, 17), ("e2", &paper, 13, 18), ("e3", &paper, 37, 19), ("e1", &shared, 13, 20)];
    let cfg = ProtocolConfig { steps: 5100, ..Default::default() };
    let make = |&(name, reservoir, k, seed): &(&str, &Reservoir, usize, u64)| {
        let recna = Recna::new(reservoir.clone(), &readout(k));
        (World::new(arena(name), Default::default(), seed).unwrap(), recna, seed)
    };
    let mut together = Vec::new();
    for plan in [&plan1[..], &plan2[..], &plan3[..]] {
        let drivers = plan.iter().map(make).map(|(w, recna, seed)| (w, Driver::Recna(Box::new(recna)), seed)).collect();
        let runs = evaluate_many(drivers, &cfg);
        assert_eq!(runs.len(), plan.len());
        for (p, run) in plan.iter().zip(&runs) {
            // The reference: the episode stepped alone, row by row.
            let (world, recna, seed) = make(p);
            let arena = world.arena().name.clone();
            let probes = Some(recna.probes());
            let mut episode = Episode::new(world, Driver::Recna(Box::new(recna)), cfg.schedule());
            let trajectory = run_protocol(&mut episode, cfg.steps);
            let summary = summarise(&trajectory, &cfg, &arena, seed, "recna", probes);
            let alone = Run { summary, trajectory };
            assert_eq!(run.summary.trajectory_hash, alone.summary.trajectory_hash, "{} seed {}", p.0, p.3);
            assert_eq!(serde_json::to_string(&run.summary).unwrap(), serde_json::to_string(&alone.summary).unwrap());
            assert!(run.trajectory == alone.trajectory, "{} seed {}: the trajectories differ", p.0, p.3);
        }
        together.extend(runs);
    }
    // The runs really differ: not all one run.
    assert_ne!(together[0].summary.trajectory_hash, together[1].summary.trajectory_hash);
    assert_ne!(together[0].summary.trajectory_hash, together[3].summary.trajectory_hash);
}
