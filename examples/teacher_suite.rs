//! Evaluation harness for the INASY teachers (issue 10).
//!
//! Conditions the teacher pair with the project's curriculum
//! ([`recna::collect::condition`]) for a seed, then runs the pair through the
//! paper's protocol (20,000 steps, switch every 5,000, 15-step pause) over
//! ten noise seeds in each arena, and prints per arena: correct runs, mean
//! collisions a run, EE target touches, TS captures per 1,000 TS steps. It
//! also runs the naive pair (learning off, weights zero) in E1.
//!
//! `cargo run --release -p recna --example teacher_suite -- [SEED] [RUNS]`
//! (defaults: conditioning seed 1, 10 noise seeds 1..=10).
//!
//! `cargo run --release -p recna --example teacher_suite -- bars` instead
//! prints the recorded stages' quality bars (`collect` in E1) for data seeds
//! 1..=10.
//!
//! Tuning knobs (environment): `RECNA_TEACHER` (JSON of teacher parameters
//! to override), `SUITE_STARTS` / `SUITE_STEPS` (conditioning start poses /
//! steps a stage), `SUITE_CURRICULUM` (extra conditioning arena files),
//! `SUITE_ARENAS` (the arenas after E1; see `main`).

use recna::arena::generate::{generate, GeneratorConfig};
use recna::collect::{collect, condition_in, curriculum, CollectConfig};
use recna::controller::{Behavior, TeacherPair};
use recna::episode::{Driver, Episode};
use recna::protocol::{run_protocol, summarise, ProtocolConfig};
use recna::teacher::{Drive, Teacher};
use recna::{Arena, World};
use std::path::Path;
use std::sync::Arc;

/// Totals over the runs in one arena.
#[derive(Default)]
struct Tally {
    runs: usize,
    correct: usize,
    collisions: u64,
    ee_collisions: u64,
    ee_touches: u64,
    ts_captures: u64,
    ts_steps: u64,
    ts_phases: usize,
    ts_phases_with_capture: usize,
    stuck: usize,
}

fn run_pair(arena: &Arc<Arena>, pair: &TeacherPair, noise_seed: u64) -> Tally {
    let cfg = ProtocolConfig::default();
    let world = World::new(arena.clone(), Default::default(), noise_seed).expect("arena start is clear");
    let mut p = pair.clone();
    p.ee.reset_state();
    p.ts.reset_state();
    let mut episode = Episode::new(world, Driver::Teachers(Box::new(p)), cfg.schedule());
    let rows = run_protocol(&mut episode, cfg.steps);
    let s = summarise(&rows, &cfg, &arena.name, noise_seed, "teachers", None);
    let mut t = Tally { runs: 1, correct: usize::from(s.correct), collisions: s.collisions, ..Default::default() };
    for ph in &s.phases {
        t.stuck += usize::from(ph.stuck);
        match ph.behavior {
            Behavior::Ee => {
                t.ee_collisions += ph.collisions;
                t.ee_touches += ph.captures;
            }
            Behavior::Ts => {
                t.ts_captures += ph.captures;
                t.ts_steps += ph.steps as u64;
                t.ts_phases += 1;
                t.ts_phases_with_capture += usize::from(ph.captures >= 1);
            }
        }
    }
    t
}

fn add(a: &mut Tally, b: &Tally) {
    a.runs += b.runs;
    a.correct += b.correct;
    a.collisions += b.collisions;
    a.ee_collisions += b.ee_collisions;
    a.ee_touches += b.ee_touches;
    a.ts_captures += b.ts_captures;
    a.ts_steps += b.ts_steps;
    a.ts_phases += b.ts_phases;
    a.ts_phases_with_capture += b.ts_phases_with_capture;
    a.stuck += b.stuck;
}

fn report(label: &str, t: &Tally) {
    println!(
        "| {label} | {}/{} ({:.0} %) | {:.2} | {:.2} | {} | {} | {:.2} | {}/{} | {} |",
        t.correct,
        t.runs,
        100.0 * t.correct as f64 / t.runs as f64,
        t.collisions as f64 / t.runs as f64,
        t.ee_collisions as f64 / t.runs as f64,
        t.ee_collisions,
        t.ee_touches,
        1000.0 * t.ts_captures as f64 / t.ts_steps.max(1) as f64,
        t.ts_phases_with_capture,
        t.ts_phases,
        t.stuck,
    );
}

fn suite(label: &str, arena: &Arc<Arena>, pair: &TeacherPair, runs: u64) -> Tally {
    let mut total = Tally::default();
    for noise in 1..=runs {
        add(&mut total, &run_pair(arena, pair, noise));
    }
    report(label, &total);
    total
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let seed: u64 = args.get(1).filter(|a| *a != "bars").map(|s| s.parse()).transpose()?.unwrap_or(1);
    let runs: u64 = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(10);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let load = |n: &str| -> Result<Arc<Arena>, Box<dyn std::error::Error>> {
        Ok(Arc::new(Arena::load(&root.join(format!("assets/arenas/{n}.json")))?))
    };
    let e1 = load("e1")?;
    let bars = args.get(1).is_some_and(|a| a == "bars");
    let seed: u64 = if bars { 1 } else { seed };
    let mut cfg = CollectConfig { seed, ..Default::default() };
    // Tuning: RECNA_TEACHER='{"near_scale": 0.03}' overrides teacher
    // parameters; SUITE_ARENAS=e1 limits the run to the conditioning arena.
    if let Ok(n) = std::env::var("SUITE_STARTS") {
        cfg.conditioning_starts = n.parse()?;
    }
    if let Ok(n) = std::env::var("SUITE_GEN") {
        cfg.curriculum_generated = n.parse()?;
    }
    if let Ok(n) = std::env::var("SUITE_STEPS") {
        cfg.conditioning_steps = n.parse()?;
    }
    if let Ok(json) = std::env::var("RECNA_TEACHER") {
        cfg.teacher = serde_json::from_str(&json)?;
    }
    if bars {
        return stage_bars(&e1, &cfg);
    }
    // SUITE_ARENAS: the arenas after E1, comma-separated: e2, e3, e1m (E1
    // mirrored), or a path to an arena file (default "e2,e3"; "" for E1 only).
    let names = std::env::var("SUITE_ARENAS").unwrap_or_else(|_| "e2,e3".into());
    let t0 = std::time::Instant::now();
    // The project's curriculum (E1, then E1 mirrored), then any arena files
    // named in SUITE_CURRICULUM (comma-separated paths).
    let mut stages = curriculum(&e1, &cfg)?;
    for path in std::env::var("SUITE_CURRICULUM").unwrap_or_default().split(',').filter(|p| !p.is_empty()) {
        stages.push(Arc::new(Arena::load(Path::new(path))?));
    }
    let stage_names: Vec<&str> = stages.iter().map(|a| a.name.as_str()).collect();
    println!("curriculum: {} steps in each of {stage_names:?}", cfg.conditioning_steps);
    let (ee, ee_curve) = condition_in(&stages, Drive::Explore, &cfg)?;
    let (ts, ts_curve) = condition_in(&stages, Drive::SeekTargets, &cfg)?;
    eprintln!("conditioned in {:.1} s", t0.elapsed().as_secs_f64());
    println!("conditioning seed {seed}: learning curves per {} steps", ee_curve.block_steps);
    println!("EE collisions {:?}", ee_curve.collisions);
    println!("EE touches    {:?}", ee_curve.captures);
    println!("TS collisions {:?}", ts_curve.collisions);
    println!("TS captures   {:?}", ts_curve.captures);
    println!();
    println!(
        "| pair, arena | correct | collisions/run | EE-phase collisions/run | EE collisions | EE touches | TS captures/1000 TS steps | TS phases with a capture | stuck phases |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|");
    let naive = TeacherPair {
        ee: Teacher::naive(Drive::Explore, cfg.teacher).frozen(),
        ts: Teacher::naive(Drive::SeekTargets, cfg.teacher).frozen(),
    };
    let n = suite("naive, E1", &e1, &naive, runs);
    let pair = TeacherPair { ee, ts };
    let c = suite("conditioned, E1", &e1, &pair, runs);
    for name in names.split(',').filter(|n| !n.is_empty()) {
        let a = match name {
            "e1m" => {
                let mut m = e1.mirrored_x(0.5 * (e1.bounds_min.x + e1.bounds_max.x));
                m.name = "E1 mirrored".into();
                Arc::new(m)
            }
            n if n.contains('/') => Arc::new(Arena::load(Path::new(n))?),
            n if n.starts_with("gen:") => {
                // gen:FIRST-LAST, a range of generated arenas pooled in one row.
                let (a, b) = n[4..].split_once('-').ok_or("gen:FIRST-LAST")?;
                let (a, b): (u64, u64) = (a.parse()?, b.parse()?);
                let mut total = Tally::default();
                for s in a..=b {
                    let g = Arc::new(generate(s, &GeneratorConfig::default())?);
                    for noise in 1..=runs {
                        add(&mut total, &run_pair(&g, &pair, noise));
                    }
                }
                report(&format!("conditioned, generated {a}-{b}"), &total);
                continue;
            }
            n => load(n)?,
        };
        suite(&format!("conditioned, {}", a.name), &a, &pair, runs);
    }
    let bad = |t: &Tally| (t.ee_collisions + t.ee_touches) as f64;
    println!();
    println!(
        "E1 EE-phase (collisions + touches): naive {} vs conditioned {} (ratio {:.1}); conditioned TS phases with a capture {}/{}",
        bad(&n),
        bad(&c),
        bad(&n) / bad(&c).max(1.0),
        c.ts_phases_with_capture,
        c.ts_phases
    );
    eprintln!("total {:.1} s", t0.elapsed().as_secs_f64());
    Ok(())
}

/// The recorded stages' bars (EE: no target touch, at most 5 collisions; TS:
/// at least 1 capture per 1,000 steps, at most 5 collisions) for data seeds
/// 1..=10 in E1.
fn stage_bars(e1: &Arc<Arena>, cfg: &CollectConfig) -> Result<(), Box<dyn std::error::Error>> {
    println!("| data seed | EE touches | EE collisions | TS captures | TS collisions | bars met |");
    println!("|---:|---:|---:|---:|---:|---|");
    let mut pass = 0;
    for seed in 1..=10 {
        let c = collect(e1, &CollectConfig { seed, ..*cfg })?;
        let (ee, ts) = (c.ee_stats, c.ts_stats);
        let ok = ee.captures == 0
            && ee.collisions <= 5
            && ts.captures as f64 >= ts.steps as f64 / 1000.0
            && ts.collisions <= 5;
        pass += usize::from(ok);
        println!(
            "| {seed} | {} | {} | {} | {} | {} |",
            ee.captures,
            ee.collisions,
            ts.captures,
            ts.collisions,
            if ok { "yes" } else { "no" }
        );
    }
    println!("bars met for {pass}/10 data seeds");
    Ok(())
}
