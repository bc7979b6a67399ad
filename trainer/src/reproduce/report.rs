//! The results of `recna reproduce`: the table (Markdown, CSV, JSON), the
//! kept trajectories and the figures.

use super::plan::Setting;
use super::run::{KeptTrajectory, Outcome, RunRecord};
use crate::args::ReservoirArgs;
use crate::figures::{roughness, save, Figure};
use anyhow::{Context, Result};
use rayon::prelude::*;
use recna::arena::Arena;
use recna::collect::{Collection, StageStats};
use recna::dataset::Dataset;
use recna::io::write_atomic;
use recna::protocol::{trajectory_csv, TrajectoryRow};
use recna::Behavior;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

/// One table row: the means of the runs of one setting, arena and size.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    setting: Setting,
    arena: String,
    size: usize,
    runs: usize,
    nmse: f64,
    train_seconds: f64,
    captures: f64,
    collisions: f64,
    correct_percent: f64,
}

/// What the report is about.
pub struct Subject<'a> {
    /// The teacher data collected in the training arena.
    pub collection: &'a Collection,
    /// The demonstrations trained on.
    pub data: &'a Dataset,
    /// Their arenas' names, `+`-joined.
    pub demo_name: &'a str,
    /// The training arena.
    pub train_arena: &'a Arena,
    /// The generalization arenas.
    pub general: &'a [Arc<Arena>],
    /// The largest size.
    pub largest: usize,
    /// RECNA's flags.
    pub reservoir: &'a ReservoirArgs,
}

/// Writes the trajectories, the figures and the tables into `out`.
pub fn write(out: &Path, cx: &Subject, outcome: &Outcome) -> Result<()> {
    let rows = table(&outcome.records);
    let c = cx.collection;
    // The trajectories' CSV files on one side, the figures on the other;
    // one write a file (a name given twice, such as an arena listed twice,
    // holds its last run, as writing them one after another left it).
    let mut files: Vec<(String, &KeptTrajectory)> = Vec::new();
    for k in &outcome.kept {
        let name = format!("trajectory-{}-{}-{}.csv", k.setting.key(), k.size, k.arena.to_lowercase());
        match files.iter_mut().find(|(n, _)| *n == name) {
            Some(file) => file.1 = k,
            None => files.push((name, k)),
        }
    }
    let (written, md) = rayon::join(
        || files.par_iter().try_for_each(|(name, k)| write_atomic(&out.join(name), trajectory_csv(&k.rows).as_bytes())),
        || {
            let mut md = markdown(&rows, &c.ee_stats, &c.ts_stats, cx.demo_name, cx.reservoir);
            figures(out, cx, &outcome.kept, &mut md).map(|()| md)
        },
    );
    written?;
    let md = md?;
    println!("\n{md}");
    write_atomic(&out.join("table.md"), md.as_bytes())?;
    write_atomic(&out.join("table.csv"), csv_table(&rows).as_bytes())?;
    write_atomic(
        &out.join("table.json"),
        serde_json::to_string_pretty(&serde_json::json!({ "rows": rows, "runs": outcome.records }))?.as_bytes(),
    )?;
    println!("wrote {0}/table.md, table.csv, table.json and {0}/figures/", out.display());
    Ok(())
}

fn figures(out: &Path, cx: &Subject, kept: &[KeptTrajectory], md: &mut String) -> Result<()> {
    let dir = out.join("figures");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let largest = cx.largest;
    let find = |arena: &str| kept.iter().find(|k| k.setting == Setting::Recna && k.size == largest && k.arena == arena);
    let c = cx.collection;
    save(&dir, "teacher-curves", &Figure::Curves { ee: &c.ee_curve, ts: &c.ts_curve })?;
    let train_arena = cx.train_arena;
    let stage = |b: u8| -> Vec<TrajectoryRow> {
        c.dataset.samples.iter().filter(|s| s.behavior == b).map(TrajectoryRow::from).collect()
    };
    let title = format!("Fig. 4: the conditioned teachers in {}", train_arena.name);
    save(&dir, "fig4-teachers", &Figure::Teachers { title: &title, arena: train_arena, ee: &stage(0), ts: &stage(1) })?;
    if let Some(k) = find(&train_arena.name) {
        let t = &k.rows;
        let title = format!("Fig. 5: RECNA {largest} units in {}", train_arena.name);
        save(&dir, "fig5-e1", &Figure::Trajectory { title: &title, arena: train_arena, rows: t })?;
        save(&dir, "fig6-states", &Figure::States { rows: t, probes: k.probes })?;
        let teacher: Vec<f64> =
            cx.data.samples.iter().filter(|s| s.behavior == 0).take(3000).map(|s| s.turn_deg).collect();
        let recna: Vec<f64> =
            t.iter().filter(|r| r.behavior == Behavior::Ee && !r.held).take(3000).map(|r| r.turn_deg).collect();
        save(&dir, "fig8-outputs", &Figure::Outputs { teacher: &teacher, recna: &recna })?;
        let _ = writeln!(
            md,
            "\nTurning output over 3,000 EE steps (Fig. 8), mean |change per step|: teacher {:.2} deg, RECNA ({largest} units, seed 1) {:.2} deg.",
            roughness(&teacher),
            roughness(&recna)
        );
    }
    for g in cx.general {
        if let Some(k) = find(&g.name) {
            let title = format!("Fig. 7: RECNA {largest} units (trained in {}) in {}", cx.demo_name, g.name);
            save(
                &dir,
                &format!("fig7-{}", g.name.to_lowercase()),
                &Figure::Trajectory { title: &title, arena: g, rows: &k.rows },
            )?;
        }
    }
    Ok(())
}

/// The rows: RECNA's first, then the ablations, each by arena and size.
fn table(records: &[RunRecord]) -> Vec<Row> {
    let mut keys: Vec<(Setting, &str, usize)> = Vec::new();
    for r in records {
        let k = (r.setting, r.arena.as_str(), r.size);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    // Stable: the ablations keep the plan's order within an arena and size.
    keys.sort_by_key(|&(setting, arena, size)| (setting != Setting::Recna, arena, size));
    keys.into_iter()
        .map(|(setting, arena, size)| {
            let rs: Vec<&RunRecord> =
                records.iter().filter(|r| r.setting == setting && r.arena == arena && r.size == size).collect();
            let n = rs.len() as f64;
            let mean = |f: &dyn Fn(&RunRecord) -> f64| rs.iter().map(|r| f(r)).sum::<f64>() / n;
            Row {
                setting,
                arena: arena.to_string(),
                size,
                runs: rs.len(),
                nmse: mean(&|r| r.nmse),
                train_seconds: mean(&|r| r.train_seconds),
                captures: mean(&|r| r.summary.captures as f64),
                collisions: mean(&|r| r.summary.collisions as f64),
                correct_percent: 100.0 * mean(&|r| f64::from(u8::from(r.summary.correct))),
            }
        })
        .collect()
}

fn markdown(rows: &[Row], ee: &StageStats, ts: &StageStats, demos: &str, r: &ReservoirArgs) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| Setting | Arena | No. neurons (n_r) | Training NMSE | Training time (s) | No. target captures | No. collisions | Correct behavior |");
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|---:|");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.3} | {:.3} | {:.1} | {:.1} | {:.0} % |",
            r.setting.label(),
            r.arena,
            r.size,
            r.nmse,
            r.train_seconds,
            r.captures,
            r.collisions,
            r.correct_percent
        );
    }
    let _ = writeln!(
        s,
        "\nMeans over {} runs a row (20,000-step protocol runs unless changed), trained on demonstrations in {demos}. Teacher data in the training arena: EE stage {} captures, {} collisions; TS stage {} captures, {} collisions.",
        rows.first().map_or(0, |r| r.runs),
        ee.captures,
        ee.collisions,
        ts.captures,
        ts.collisions
    );
    let _ = writeln!(
        s,
        "RECNA rows: spectral radius {}, inputs and bias ±{} (p = {} each), behaviour column ±{} (density {}), leak {}, ridge factor {}, state {}.",
        r.spectral_radius,
        r.input_value,
        r.input_probability,
        r.behavior_scale,
        r.behavior_density,
        r.leak_rate,
        r.ridge,
        if r.continuous_state { "through both stages" } else { "from 0 at each stage" }
    );
    if rows.iter().any(|row| row.setting != Setting::Recna) {
        let _ = writeln!(
            s,
            "Training times: one core a reservoir seed, two seeds at a time. RECNA's is its own fit's; plain least squares shares RECNA's harvest (its time: that harvest and its own solve); the behaviour column's and the one-state fit share one harvest, the one-state fit going on from the end of RECNA's first stage (each time: that harvest and its own solve)."
        );
    }
    s
}

fn csv_table(rows: &[Row]) -> String {
    let mut s = String::from("setting,arena,n_r,runs,nmse,train_seconds,captures,collisions,correct_percent\n");
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{:.6},{:.6},{:.3},{:.3},{:.1}",
            r.setting.key(),
            r.arena,
            r.size,
            r.runs,
            r.nmse,
            r.train_seconds,
            r.captures,
            r.collisions,
            r.correct_percent
        );
    }
    s
}
