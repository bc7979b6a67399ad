//! Criterion benchmarks of the speed targets (`cargo bench -p recna`): the
//! state update, training at 100 and 600 units on the 45,000 recorded samples
//! of E1, and a closed-loop evaluation. `recna bench` prints the same figures
//! as a table in one run; these give confidence intervals.

use criterion::{criterion_group, criterion_main, Criterion};
use recna::collect::{collect, CollectConfig};
use recna::dataset::Dataset;
use recna::protocol::{evaluate, ProtocolConfig};
use recna::recna::Recna;
use recna::reservoir::{Reservoir, ReservoirParams, N_INPUTS};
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
            let mut world = World::new(arena.clone(), Default::default(), 1).expect("arena checked");
            let mut recna = Recna::new(r600.clone(), &readout);
            recna.use_two_threads();
            evaluate(world, recna, &ProtocolConfig::default(), 1)
        })
    });
    group.finish();
}

criterion_group!(core, benches);
criterion_main!(core);
