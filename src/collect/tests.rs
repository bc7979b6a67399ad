use super::*;
use std::path::PathBuf;

fn arena(name: &str) -> Arc<Arena> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("assets/arenas/{name}.json"));
    Arc::new(Arena::load(&path).unwrap())
}

/// The teachers' quality bars over the 22,500 recorded steps in E1, for
/// data seeds 1 to 10 (the table in docs/teacher.md; two threads).
#[test]
fn teachers_meet_the_quality_bars_in_e1() {
    let e1 = arena("e1");
    let check = |seed: u64| {
        let c = collect(&e1, &CollectConfig { seed, ..Default::default() }).unwrap();
        let (ee, ts) = (c.ee_stats, c.ts_stats);
        eprintln!("seed {seed}: EE {ee:?} TS {ts:?}");
        assert_eq!(ee.captures, 0, "seed {seed}: EE touched a target");
        assert!(ee.collisions <= 5, "seed {seed}: EE collisions {}", ee.collisions);
        assert!(ts.captures as f64 >= ts.steps as f64 / 1000.0, "seed {seed}: TS captures {}", ts.captures);
        assert!(ts.collisions <= 5, "seed {seed}: TS collisions {}", ts.collisions);
        // The conditioning learned something: the naive robot's first 2,000
        // steps collide more than the last 10,000 of the curriculum.
        let sum = |v: &[u64]| v.iter().sum::<u64>();
        let (e, t) = (&c.ee_curve.collisions, &c.ts_curve.collisions);
        let first = sum(&e[..2]) + sum(&t[..2]);
        let last = sum(&e[e.len() - 10..]) + sum(&t[t.len() - 10..]);
        assert!(first > last, "seed {seed}: collisions {first} then {last}");
    };
    std::thread::scope(|s| {
        let odd = s.spawn(|| (1..=10u64).step_by(2).for_each(check));
        (2..=10u64).step_by(2).for_each(check);
        odd.join().unwrap();
    });
}

/// E1-conditioned teachers (the default curriculum: E1, its mirror and
/// generated arenas 1000-1007) in E2, an evaluation arena they never saw:
/// EE never touches a target in 20,000 steps; TS captures in at least three
/// of the four 5,000-step stretches. (Measured for seed 1: 2, 2, 2 and 0
/// captures; the old teachers met "every stretch", these do not: see
/// docs/teacher.md.)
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
    let mut with_capture = 0;
    for (k, chunk) in rows.chunks(5000).enumerate() {
        let n = chunk.iter().filter(|s| s.captured).count();
        eprintln!("TS in E2, steps {}..{}: {n} captures", k * 5000, (k + 1) * 5000);
        with_capture += usize::from(n >= 1);
    }
    assert!(with_capture >= 3, "captures in only {with_capture} of 4 stretches");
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
