//! `recna`: the headless trainer.
use recna::collect::{collect, CollectConfig};
use std::sync::Arc;
fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let arena = Arc::new(recna::Arena::load(std::path::Path::new(&args[1]))?);
    let mut base = CollectConfig::default();
    if let Some(j) = args.get(2) {
        base.teacher = serde_json::from_str(j)?;
    }
    let mut tot = [0u64; 5];
    for seed in 1..=8u64 {
        let cfg = CollectConfig { seed, ..base };
        let c = collect(&arena, &cfg)?;
        // corridor coverage of EE: quadrants visited
        let mut q = [false; 4];
        for s in c.dataset.samples.iter().filter(|s| s.behavior == 0) {
            if s.x < 45.0 {
                q[0] = true
            }
            if s.x > 135.0 {
                q[1] = true
            }
            if s.y > 75.0 {
                q[2] = true
            }
            if s.y < 45.0 {
                q[3] = true
            }
        }
        if std::env::var("DIAG").is_ok()
            && seed == std::env::var("DIAG").unwrap().parse::<u64>().unwrap()
        {
            diag(&c);
            dump(&c);
            dbg_weights(&c.ts_teacher);
            for s in c.dataset.samples.iter().skip(22500).step_by(700) {
                print!("({:.0},{:.0}) ", s.x, s.y);
            }
            println!();
        }
        let cov = q.iter().filter(|&&b| b).count() as u64;
        println!(
            "seed {seed}: EE capt {} coll {} cov {}  TS capt {} coll {}",
            c.ee_stats.captures,
            c.ee_stats.collisions,
            cov,
            c.ts_stats.captures,
            c.ts_stats.collisions
        );
        tot[0] += c.ee_stats.captures;
        tot[1] += c.ee_stats.collisions;
        tot[2] += cov;
        tot[3] += c.ts_stats.captures;
        tot[4] += c.ts_stats.collisions;
    }
    println!("TOTAL {:?}", tot);
    Ok(())
}
#[allow(dead_code)]
pub fn diag(c: &recna::collect::Collection) {
    let s = &c.dataset.samples;
    let mut last = 0;
    for (i, x) in s
        .iter()
        .enumerate()
        .filter(|(_, x)| x.behavior == 1 && x.collided)
    {
        if i - last > 50 {
            println!(
                "coll at {} ({:.1},{:.1}) h {:.0}",
                x.step, x.x, x.y, x.heading_deg
            );
        }
        last = i;
    }
}
#[allow(dead_code)]
pub fn dump(c: &recna::collect::Collection) {
    std::fs::write("/tmp/traj.csv", c.dataset.to_csv()).unwrap();
}
#[allow(dead_code)]
fn dbg_weights(t: &recna::teacher::Teacher) {
    let f = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.2}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    for k in 0..3 {
        println!("  av[{k}] {}", f(&t.aversive[k * 17..(k + 1) * 17]));
    }
    for k in 0..3 {
        println!("  ap[{k}] {}", f(&t.appetitive[k * 17..(k + 1) * 17]));
    }
}
