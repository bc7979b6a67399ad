use super::*;
use std::path::PathBuf;

fn arena(name: &str) -> Arc<Arena> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("assets/arenas/{name}.json"));
    Arc::new(Arena::load(&path).unwrap())
}

/// The teachers' quality bars (issue 10's stage bars) over the 22,500
/// recorded steps of each stage in E1, for every data seed 1-10.
#[test]
fn teachers_meet_the_quality_bars_in_e1() {
    let e1 = arena("e1");
    for seed in 1..=10u64 {
        let c = collect(&e1, &CollectConfig { seed, ..Default::default() }).unwrap();
        let (ee, ts) = (c.ee_stats, c.ts_stats);
        eprintln!("seed {seed}: EE {ee:?} TS {ts:?}");
        assert_eq!(ee.captures, 0, "seed {seed}: EE captured");
        assert!(ee.collisions <= 5, "seed {seed}: EE collisions {}", ee.collisions);
        assert!(ts.captures as f64 >= ts.steps as f64 / 1000.0, "seed {seed}: TS captures {}", ts.captures);
        assert!(ts.collisions <= 5, "seed {seed}: TS collisions {}", ts.collisions);
        // The conditioning phase learned something: the first 1,000 steps of
        // a naive robot collide more than the last 1,000.
        let first = c.ee_curve.collisions[0] + c.ts_curve.collisions[0];
        let last = c.ee_curve.collisions.last().unwrap() + c.ts_curve.collisions.last().unwrap();
        assert!(first > last, "seed {seed}: collisions {first} then {last}");
    }
}

/// E1-conditioned teachers in E2: TS captures in every 5,000-step stretch,
/// EE never.
#[test]
fn e1_teachers_behave_in_e2() {
    let (e1, e2) = (arena("e1"), arena("e2"));
    let cfg = CollectConfig::default();
    let (mut ee, _) = condition(&e1, Drive::Explore, &cfg).unwrap();
    let (mut ts, _) = condition(&e1, Drive::SeekTargets, &cfg).unwrap();
    let mut rows = Vec::new();
    let ee_stats = record(&e2, &mut ee, Behavior::Ee, 20_000, 0, &cfg, &mut rows).unwrap();
    assert_eq!(ee_stats.captures, 0);
    rows.clear();
    record(&e2, &mut ts, Behavior::Ts, 20_000, 0, &cfg, &mut rows).unwrap();
    for (k, chunk) in rows.chunks(5000).enumerate() {
        let n = chunk.iter().filter(|s| s.captured).count();
        eprintln!("TS in E2, steps {}..{}: {n} captures", k * 5000, (k + 1) * 5000);
        assert!(n >= 1, "no capture in stretch {k}");
    }
}

#[test]
fn same_seed_same_bytes() {
    let e1 = arena("e1");
    let cfg = CollectConfig { steps_per_stage: 3000, conditioning_steps: 5000, seed: 7, ..Default::default() };
    let a = collect(&e1, &cfg).unwrap().dataset.to_csv();
    let b = collect(&e1, &cfg).unwrap().dataset.to_csv();
    assert_eq!(a, b);
    let c = collect(&e1, &CollectConfig { seed: 8, ..cfg }).unwrap().dataset.to_csv();
    assert_ne!(a, c);
    // And the CSV reads back to the same text.
    let back = crate::dataset::Dataset::from_csv(&a, "a.csv").unwrap();
    assert_eq!(back.to_csv(), a);
}

/// DART: the executed turn is perturbed, the intended one recorded. The
/// first frame is the same as without noise, so is its recorded turn; the
/// path then leaves the plain recording's; the recorded turns stay within
/// the robot's ±15°, and the noise is the same for the same seed.
#[test]
fn noise_injected_recording_keeps_the_intended_turn() {
    let e1 = arena("e1");
    let plain = CollectConfig { steps_per_stage: 2000, conditioning_steps: 3000, seed: 3, ..Default::default() };
    let noisy = CollectConfig { turn_noise_deg: 5.0, ..plain };
    let a = collect(&e1, &plain).unwrap().dataset.samples;
    let b = collect(&e1, &noisy).unwrap().dataset.samples;
    assert_eq!(a[0].turn_deg, b[0].turn_deg);
    assert_ne!((a[500].x, a[500].y), (b[500].x, b[500].y));
    assert!(b.iter().all(|s| s.turn_deg.abs() <= 15.0));
    // The recorded turn is not the executed one: the heading changes by
    // something else than the recorded turn.
    let executed_differs = b.windows(2).filter(|w| w[0].behavior == w[1].behavior).any(|w| {
        let turned = (w[1].heading_deg - w[0].heading_deg + 540.0).rem_euclid(360.0) - 180.0;
        (turned - w[0].turn_deg).abs() > 0.5
    });
    assert!(executed_differs);
    let plain_heading_is_the_turn = a.windows(2).take(200).all(|w| {
        let turned = (w[1].heading_deg - w[0].heading_deg + 540.0).rem_euclid(360.0) - 180.0;
        (turned - w[0].turn_deg).abs() < 1e-6
    });
    assert!(plain_heading_is_the_turn, "without noise the recorded turn is the executed one");
    assert_eq!(collect(&e1, &noisy).unwrap().dataset.samples, b);
}
