//! Criterion benchmarks of the speed targets (`cargo bench -p recna`): the
//! state update, training at 100 and 600 units on the 45,000 recorded samples
//! of E1, a closed-loop evaluation, and generating a reservoir of 2,000
//! units. `recna bench` prints the same figures
//! as a table in one run; these give confidence intervals. `sense+step`
//! measures one simulator step among 10, 1,000 and 10,000 obstacles (the
//! grid), next to the brute-force queries it replaced.

use criterion::{criterion_group, criterion_main, Criterion};
use recna::arena::{ArenaSpec, BoxSpec, DiscSpec, ObstacleSpec, StartSpec, TargetSpec};
use recna::collect::{collect, CollectConfig};
use recna::dataset::Dataset;
use recna::protocol::{evaluate, ProtocolConfig};
use recna::recna::Recna;
use recna::reservoir::{Reservoir, ReservoirParams, N_INPUTS};
use recna::rng::Rng;
use recna::robot::{cast_brute, N_SENSORS};
use recna::training::{train, TrainParams};
use recna::{Arena, World};
use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;

fn e1() -> Arc<Arena> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/arenas/e1.json");
    Arc::new(Arena::load(&path).expect("the shipped E1 arena loads"))
}

fn benches(c: &mut Criterion) {
    let arena = e1();
    let data: Dataset = collect(&arena, &CollectConfig::default()).expect("E1 collects").dataset;
    let r600 = Reservoir::generate(ReservoirParams::recna(600, 1)).expect("valid parameters");
    let r100 = Reservoir::generate(ReservoirParams::recna(100, 1)).expect("valid parameters");

    let mut x = r600.zero_state();
    let u = [0.5f32; N_INPUTS];
    let mut scratch = Vec::new();
    c.bench_function("update n_r = 600 (one step, one core)", |b| {
        b.iter(|| r600.update(black_box(&mut x), black_box(&u), &mut scratch))
    });

    let mut group = c.benchmark_group("train 45,000 samples");
    group.sample_size(10);
    group.bench_function("n_r = 100 (target <= 0.05 s)", |b| {
        b.iter(|| train(&r100, &data, &TrainParams::default()).expect("trains"))
    });
    group.bench_function("n_r = 600 (target <= 0.5 s)", |b| {
        b.iter(|| train(&r600, &data, &TrainParams::default()).expect("trains"))
    });
    group.finish();

    let (readout, _) = train(&r600, &data, &TrainParams::default()).expect("trains");
    let mut group = c.benchmark_group("eval n_r = 600, 20,000 steps");
    group.sample_size(10);
    group.bench_function("update on both cores (target <= 0.5 s)", |b| {
        b.iter(|| {
            let world = World::new(arena.clone(), Default::default(), 1).expect("arena checked");
            let mut recna = Recna::new(r600.clone(), &readout);
            recna.use_two_threads();
            evaluate(world, recna, &ProtocolConfig::default(), 1)
        })
    });
    group.finish();

    // Generation at 2,000 units: the draw and the spectral radius (above
    // 1,000 units, of W rounded to f32). Seed 1, and the draws of seeds 1-8
    // in turn (one an iteration), since a draw's restarts set its time.
    let mut group = c.benchmark_group("generate n_r = 2,000");
    group.sample_size(10);
    group.bench_function("seed 1 (target < 0.5 s)", |b| {
        b.iter(|| Reservoir::generate(ReservoirParams::recna(2000, 1)).expect("valid parameters"))
    });
    let mut seed = 0;
    group.bench_function("seeds 1-8 in turn (target < 0.5 s)", |b| {
        b.iter(|| {
            seed = seed % 8 + 1;
            Reservoir::generate(ReservoirParams::recna(2000, seed)).expect("valid parameters")
        })
    });
    group.finish();
}

/// A walled 3,000 x 3,000 d.u. room with `n` random boxes of 5-20 d.u. and
/// a clear patch around the start at the centre.
fn crowded_room(n: usize) -> Arc<Arena> {
    let size = 3000.0;
    let mut rng = Rng::seed_from_u64(n as u64);
    let mut obstacles = vec![
        ObstacleSpec::Box(BoxSpec { min: [-10.0, -10.0], max: [size + 10.0, 0.0] }),
        ObstacleSpec::Box(BoxSpec { min: [-10.0, size], max: [size + 10.0, size + 10.0] }),
        ObstacleSpec::Box(BoxSpec { min: [-10.0, 0.0], max: [0.0, size] }),
        ObstacleSpec::Box(BoxSpec { min: [size, 0.0], max: [size + 10.0, size] }),
    ];
    let c = size / 2.0;
    while obstacles.len() < n {
        let (x, y) = (rng.uniform() * (size - 20.0), rng.uniform() * (size - 20.0));
        let (w, h) = (5.0 + rng.uniform() * 15.0, 5.0 + rng.uniform() * 15.0);
        if (x + w > c - 30.0 && x < c + 30.0) && (y + h > c - 30.0 && y < c + 30.0) {
            continue;
        }
        obstacles.push(ObstacleSpec::Box(BoxSpec { min: [x, y], max: [x + w, y + h] }));
    }
    let spec = ArenaSpec {
        name: format!("crowded-{n}"),
        description: String::new(),
        start: StartSpec { x: c, y: c, heading_deg: 0.0 },
        obstacles,
        targets: vec![TargetSpec::Disc(DiscSpec { center: [c + 20.0, c + 20.0], radius: 3.0 })],
    };
    Arc::new(Arena::from_spec(&spec, "crowded.json").expect("the crowded room is valid"))
}

fn sense_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("sense+step");
    group.measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    for n in [10, 1_000, 10_000] {
        let arena = crowded_room(n);
        let mut world = World::new(arena.clone(), Default::default(), 1).expect("start is clear");
        group.bench_function(format!("{n} obstacles, grid"), |b| {
            b.iter(|| {
                let f = world.sense();
                black_box(world.step(if f.distance[8] < 0.1 { 15.0 } else { 2.0 }))
            })
        });
        // The same queries by brute force, as every step did before the grid.
        let world = World::new(arena.clone(), Default::default(), 1).expect("start is clear");
        group.bench_function(format!("{n} obstacles, brute-force queries"), |b| {
            b.iter(|| {
                for i in 0..N_SENSORS {
                    let (o, d) = world.sensor_ray(i);
                    black_box(cast_brute(&arena, world.targets_present(), o, d, world.config()));
                }
                let p = world.pose().position;
                black_box(arena.obstacle_distance_brute(p));
                black_box(arena.obstacle_distance_brute(p));
            })
        });
    }
    group.finish();
}

criterion_group!(core, sense_step, benches);
criterion_main!(core);
