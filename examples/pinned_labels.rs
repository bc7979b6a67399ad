//! What the teachers would do where RECNA is pinned: runs a model through the
//! paper's protocol in an arena with the teacher pair labelling every frame
//! (the runner's label mode, as DAgger does), finds the longest stretch in
//! which the robot does not move, and prints the teachers' turns there.
//!
//! ```sh
//! recna arena --seed 3004 --out g3004.json
//! cargo run --release --example pinned_labels -- assets/models/recna-600.json g3004.json
//! ```
//!
//! The teachers are conditioned in E1 from seed 1 (the shipped models' data
//! seed); the run's sensor noise is seed 1, as `recna eval --seed 1`.

use recna::collect::{condition, CollectConfig};
use recna::controller::TeacherPair;
use recna::protocol::ProtocolConfig;
use recna::teacher::Drive;
use std::path::Path;
use std::process::ExitCode;
use std::sync::Arc;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [model, arena] = args.as_slice() else {
        eprintln!("usage: pinned_labels MODEL.json ARENA.json");
        return ExitCode::FAILURE;
    };
    match run(Path::new(model), Path::new(arena)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(model: &Path, arena: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let e1 = Arc::new(recna::Arena::load(Path::new("assets/arenas/e1.json"))?);
    let cfg = CollectConfig { seed: 1, ..Default::default() };
    let pair =
        TeacherPair { ee: condition(&e1, Drive::Explore, &cfg)?.0, ts: condition(&e1, Drive::SeekTargets, &cfg)?.0 };
    let model = recna::model::Model::load(model)?;
    let world = recna::World::new(Arc::new(recna::Arena::load(arena)?), Default::default(), 1)?;
    let driver = recna::recna::Recna::new(model.reservoir.clone(), &model.readout);
    // Moving steps only (the switch pauses are left out), each labelled with
    // the selected behaviour's teacher's turn.
    let single = recna::imitation::RolloutStarts::SINGLE;
    let rows = recna::imitation::labelled_rollout(world, driver, pair, &ProtocolConfig::default(), 0, single)?;
    // The longest run of rows at one position (to 1e-6 d.u.).
    let (mut best, mut start) = ((0, 0), 0);
    for i in 1..=rows.len() {
        let same =
            i < rows.len() && (rows[i].x - rows[start].x).abs() < 1e-6 && (rows[i].y - rows[start].y).abs() < 1e-6;
        if !same {
            if i - start > best.1 - best.0 {
                best = (start, i);
            }
            start = i;
        }
    }
    let pinned = &rows[best.0..best.1];
    println!("{} labelled moving steps; the robot stays at one place for {} of them", rows.len(), pinned.len());
    if pinned.is_empty() {
        return Ok(());
    }
    let p = &pinned[0];
    println!("from step {} at ({:.2}, {:.2})", p.step, p.x, p.y);
    let labels: Vec<f64> = pinned.iter().map(|s| s.turn_deg).collect();
    let mean = labels.iter().sum::<f64>() / labels.len() as f64;
    let hard = labels.iter().filter(|t| t.abs() >= 10.0).count();
    println!("the teachers' turn there: mean {mean:.2} deg, at least 10 deg on {hard} of {} steps", labels.len());
    Ok(())
}
