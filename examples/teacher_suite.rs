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

use recna::collect::{condition, CollectConfig};
use recna::controller::{Behavior, TeacherPair};
use recna::episode::{Driver, Episode};
use recna::protocol::{run_protocol, summarise, ProtocolConfig};
use recna::recna::N_PROBES;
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
    let s = summarise(&rows, &cfg, &arena.name, noise_seed, [0; N_PROBES]);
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
    let seed: u64 = args.get(1).map(|s| s.parse()).transpose()?.unwrap_or(1);
    let runs: u64 = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(10);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let load = |n: &str| -> Result<Arc<Arena>, Box<dyn std::error::Error>> {
        Ok(Arc::new(Arena::load(&root.join(format!("assets/arenas/{n}.json")))?))
    };
    let e1 = load("e1")?;
    let mut cfg = CollectConfig { seed, ..Default::default() };
    // Tuning: RECNA_TEACHER='{"near_scale": 0.03}' overrides teacher
    // parameters; SUITE_ARENAS=e1 limits the run to the conditioning arena.
    if let Ok(json) = std::env::var("RECNA_TEACHER") {
        cfg.teacher = serde_json::from_str(&json)?;
    }
    let only_e1 = std::env::var("SUITE_ARENAS").is_ok_and(|v| v == "e1");
    let t0 = std::time::Instant::now();
    let (ee, ee_curve) = condition(&e1, Drive::Explore, &cfg)?;
    let (ts, ts_curve) = condition(&e1, Drive::SeekTargets, &cfg)?;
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
    let others: &[&str] = if only_e1 { &[] } else { &["e2", "e3"] };
    for name in others {
        let a = load(name)?;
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
