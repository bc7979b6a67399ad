//! `recna bench`: wall-clock figures for the speed targets, as a table.

use anyhow::Result;
use recna::collect::{collect, CollectConfig};
use recna::dataset::Dataset;
use recna::episode::Driver;
use recna::protocol::{evaluate, evaluate_many, ProtocolConfig};
use recna::recna::Recna;
use recna::reservoir::{Reservoir, ReservoirParams};
use recna::training::{train, train_reference_f64, TrainParams};
use recna::{Arena, World};
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

fn best_of<T>(reps: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..reps {
        let t0 = Instant::now();
        let v = f();
        best = best.min(t0.elapsed().as_secs_f64());
        last = Some(v);
    }
    (best, last.expect("reps > 0"))
}

pub fn run(quick: bool) -> Result<()> {
    let reps = if quick { 1 } else { 3 };
    let arena = Arc::new(Arena::load(Path::new("assets/arenas/e1.json"))?);
    println!("| benchmark | best of {reps} (s) | notes |");
    println!("|---|---:|---|");
    let cfg = CollectConfig::default();
    let (t, c) = best_of(reps, || collect(&arena, &cfg));
    let c = c?;
    println!("| collect E1 (2 x 30,000 conditioning + 45,000 recorded steps) | {t:.3} | target < 2 s |");
    let data = Dataset::from_csv(&c.dataset.to_csv(), "bench")?;
    let sizes: &[usize] = if quick { &[100, 600] } else { &[100, 200, 400, 600, 1000, 2000] };
    for &n in sizes {
        let res = Reservoir::generate(ReservoirParams::recna(n, 1))?;
        let (t, fit) = best_of(reps, || train(&res, &data, &TrainParams::default()));
        let (_, report) = fit?;
        let target = match n {
            100 => "target <= 0.05 s",
            600 => "target <= 0.5 s",
            _ => "",
        };
        let mut note = format!("NMSE {:.4}; {target}", report.nmse);
        if n <= 600 && !quick {
            let (_, r64) = train_reference_f64(&res, &data, &TrainParams::default())?;
            note = format!(
                "NMSE {:.4} (f64 reference {:.4}, diff {:.1e}); {target}",
                report.nmse,
                r64.nmse,
                (report.nmse - r64.nmse).abs()
            );
        }
        println!("| train n_r = {n}, 45,000 samples (harvest + solve) | {t:.3} | {note} |");
    }
    let res = Reservoir::generate(ReservoirParams::recna(600, 1))?;
    for frac in [4usize, 2] {
        // The first 1/frac of each stage, so that both behaviours are in.
        let stages: Vec<&[_]> = data.samples.chunk_by(|a, b| a.behavior == b.behavior).collect();
        let part = Dataset { samples: stages.iter().flat_map(|s| s[..s.len() / frac].iter().cloned()).collect() };
        let (t, _) = best_of(reps, || train(&res, &part, &TrainParams::default()));
        println!("| train n_r = 600, {} samples | {t:.3} | |", part.samples.len());
    }
    let (readout, _) = train(&res, &data, &TrainParams::default())?;
    for two_threads in [true, false] {
        let (t, _) = best_of(reps, || {
            let world = World::new(arena.clone(), Default::default(), 1).expect("arena checked");
            let mut recna = Recna::new(res.clone(), &readout);
            if two_threads {
                recna.use_two_threads();
            }
            evaluate(world, recna, &ProtocolConfig::default(), 1)
        });
        let how = if two_threads { "update on both cores, as `recna eval`; target <= 0.5 s" } else { "one core" };
        println!("| eval n_r = 600, 20,000 closed-loop steps | {t:.3} | {how} |");
    }
    // Four runs of one model in lockstep on one core (noise seeds 1-4), as
    // `reproduce` and `generalize` run a model's arenas: time per run.
    let (t, _) = best_of(reps, || {
        let runs = (1..=4)
            .map(|seed| {
                let world = World::new(arena.clone(), Default::default(), seed).expect("arena checked");
                (world, Driver::Recna(Box::new(Recna::new(res.clone(), &readout))), seed)
            })
            .collect();
        evaluate_many(runs, &ProtocolConfig::default())
    });
    println!(
        "| eval n_r = 600, 20,000 closed-loop steps, four runs in lockstep on one core (per run) | {:.3} | |",
        t / 4.0
    );
    let gen_sizes: &[usize] = if quick { &[600] } else { &[600, 1000, 2000] };
    for &n in gen_sizes {
        let (t, res) = best_of(reps, || Reservoir::generate(ReservoirParams::recna(n, 1)));
        let res = res?;
        let mut note = "once per model, not training".to_string();
        if !quick {
            // Over draws, not seed 1 alone: one generation of each of seeds
            // 1-8 (a draw whose Arnoldi restarts drift takes a fresh start).
            let mut times = (1..=8)
                .map(|seed| {
                    let (t, drawn) = best_of(1, || Reservoir::generate(ReservoirParams::recna(n, seed)));
                    drawn.map(|_| t)
                })
                .collect::<Result<Vec<f64>, _>>()?;
            times.sort_by(f64::total_cmp);
            let median = (times[3] + times[4]) / 2.0;
            let over_seeds = format!("seeds 1-8: median {median:.3} s, slowest {:.3} s", times[7]);
            // The dense reference: the scaled f32 W's spectral radius.
            let w: Vec<f64> = res.w_rows().into_iter().flatten().map(f64::from).collect();
            let t0 = Instant::now();
            let dense = recna::reservoir::spectral_radius_dense(&w, n);
            note = format!(
                "{over_seeds}; seed 1's dense Schur {:.3} s, its spectral radius of the scaled f32 W {dense:.12} (target 0.9)",
                t0.elapsed().as_secs_f64()
            );
        }
        println!("| generate n_r = {n}, seed 1 (draw + Arnoldi spectral radius) | {t:.3} | {note} |");
    }
    memory_floors(reps, quick);
    Ok(())
}

/// The floors that memory sets: W's bytes read, half on each core, as
/// often as a training or a generation reads them, at the rate this
/// machine streams a buffer of W's size. The kernels read W no faster than
/// that, so where the floor is above a target no kernel meets it.
fn memory_floors(reps: usize, quick: bool) {
    // (what, bytes of W, the reads timed, the jobs: (their reads, what they are)).
    type Case = (&'static str, usize, usize, &'static [(usize, &'static str)]);
    let cases: &[Case] = &[
        ("f32 W of 600 units", 600 * 608 * 4, 22_500, &[(22_500, "training at 600 units (22,500 paired steps)")]),
        (
            "f32 W of 2,000 units",
            2000 * 2000 * 4,
            1_125,
            &[
                (22_500, "training at 2,000 units (22,500 paired steps)"),
                // Above 1,000 units the spectral radius's products read W
                // rounded to f32 (669 products on average at 2,000 units over
                // reservoir seeds 1-60).
                (670, "generation at 2,000 units (about 670 products)"),
            ],
        ),
    ];
    for &(what, bytes, reads, jobs) in if quick { &cases[..1] } else { cases } {
        let words: Vec<u32> = (0..bytes / 4).map(|i| i as u32).collect();
        let (a, b) = words.split_at(words.len() / 2);
        let (t, _) = best_of(reps, || {
            std::thread::scope(|s| {
                let other = s.spawn(|| read_times(b, reads));
                read_times(a, reads) ^ other.join().expect("no panic")
            })
        });
        let rate = (bytes * reads) as f64 / t;
        let floors: Vec<String> = jobs
            .iter()
            .map(|&(job_reads, job)| format!("{job} reads it for at least {:.3} s", (bytes * job_reads) as f64 / rate))
            .collect();
        println!(
            "| memory: read the {what} ({:.1} MB, half on each core) {} times | {t:.3} | {:.0} GB/s: {} |",
            bytes as f64 / 1e6,
            thousands(reads),
            rate / 1e9,
            floors.join("; ")
        );
    }
}

/// `n` with a comma between thousands (22,500).
fn thousands(n: usize) -> String {
    if n >= 1000 {
        format!("{},{:03}", n / 1000, n % 1000)
    } else {
        n.to_string()
    }
}

/// Reads every word of `words` `times` times (a wrapping sum, which the
/// compiler vectorises), so that nothing is skipped.
fn read_times(words: &[u32], times: usize) -> u32 {
    let mut total = 0u32;
    for _ in 0..times {
        let words = std::hint::black_box(words);
        total = words.iter().fold(total, |acc, &w| acc.wrapping_add(w));
    }
    total
}
