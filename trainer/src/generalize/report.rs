//! The suite's tables (Markdown, CSV, JSON) and figure, from every job's
//! runs in job order: one unsharded run and a merge of shards write the same.

use super::{Evaluated, GeneralizeArgs, Job, Method, Record, RANDOMIZED_ARENAS};
use crate::figures::{save, Figure};
use crate::stats::{mean_interval, proportion_interval, Interval};
use crate::table;
use anyhow::{Context, Result};
use recna::arena::Arena;
use recna::protocol::{RunSummary, TrajectoryRow};
use serde::Serialize;
use std::fmt::Write as _;
use std::sync::Arc;

/// One (size, arena) row.
#[derive(Clone, Debug, Serialize)]
struct Row {
    method: Method,
    size: usize,
    arena: String,
    runs: usize,
    correct: Interval,
    strict: Interval,
    captures: Interval,
    collisions: Interval,
}

fn row(method: Method, size: usize, arena: &str, runs: &[&RunSummary]) -> Row {
    let f = |g: &dyn Fn(&RunSummary) -> f64| mean_interval(&runs.iter().map(|s| g(s)).collect::<Vec<_>>());
    Row {
        method,
        size,
        arena: arena.into(),
        runs: runs.len(),
        correct: proportion_interval(runs.iter().filter(|s| s.correct).count(), runs.len()),
        strict: proportion_interval(runs.iter().filter(|s| s.strict).count(), runs.len()),
        captures: f(&|s| s.captures as f64),
        collisions: f(&|s| s.collisions as f64),
    }
}

/// Builds the suite's tables and figure from every job's runs, in job order.
pub(super) fn report(
    a: &GeneralizeArgs,
    jobs: &[Job],
    records: &[Evaluated],
    arenas: &[Arc<Arena>],
    train_name: &str,
) -> Result<()> {
    let files = a.eval_arenas.len();
    let first = a.set.first_seed();
    let mut rows = Vec::new();
    let mut groups: Vec<(Method, usize)> = Vec::new();
    for &(m, n, _, _) in jobs {
        if !groups.contains(&(m, n)) {
            groups.push((m, n));
        }
    }
    for &(method, size) in &groups {
        let pick = |keep: &dyn Fn(usize) -> bool| {
            records
                .iter()
                .filter(|(k, rec, _)| rec.method == method && rec.size == size && keep(*k))
                .map(|(_, rec, _)| &rec.summary)
                .collect::<Vec<_>>()
        };
        for (k, arena) in arenas.iter().enumerate().take(files) {
            rows.push(row(method, size, &arena.name, &pick(&|j| j == k)));
        }
        if a.arenas > 0 {
            let label = format!("{} generated ({:?}, {}-{})", a.arenas, a.set, first, first + a.arenas - 1);
            rows.push(row(method, size, &label, &pick(&|j| j >= files)));
        }
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let md = markdown(&rows, a, train_name);
    println!("{md}");
    let runs: Vec<&Record> = records.iter().map(|(_, r, _)| r).collect();
    let (m0, n0) = groups[0];
    let per_arena: Vec<Row> = (0..arenas.len())
        .map(|k| {
            let summaries: Vec<&RunSummary> = records
                .iter()
                .filter(|(j, rec, _)| *j == k && rec.method == m0 && rec.size == n0)
                .map(|(_, rec, _)| &rec.summary)
                .collect();
            row(m0, n0, &arenas[k].name, &summaries)
        })
        .collect();
    let json = serde_json::json!({ "set": a.set, "rows": rows, "per_arena": per_arena, "runs": runs });
    table::write_suite(&a.out, &md, &csv(&rows), &json)?;
    let kept: Vec<(&Arena, &[TrajectoryRow])> =
        records.iter().filter_map(|(k, _, t)| t.as_deref().map(|t| (arenas[*k].as_ref(), t))).skip(files).collect();
    if !kept.is_empty() {
        let dir = a.out.join("figures");
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let who = if n0 > 0 { format!("{} {n0} units", m0.name()) } else { m0.name().to_string() };
        let title = format!("{who} (data seed 1, seed 1) in the {:?} arenas", a.set);
        save(&dir, "arena-grid", &Figure::Grid { title: &title, panels: &kept })?;
    }
    println!("wrote {0}/table.md, table.csv, runs.json and figures/", a.out.display());
    Ok(())
}

fn markdown(rows: &[Row], a: &GeneralizeArgs, train: &str) -> String {
    let headers = [
        "Method",
        "n_r",
        "Arena",
        "Runs",
        "Correct (95 % CI)",
        "Strict (≤ 1 collision)",
        "Captures a run",
        "Collisions a run",
    ];
    let size = |n: usize| if n == 0 { "–".to_string() } else { n.to_string() };
    let cells: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                r.method.name().to_string(),
                size(r.size),
                r.arena.clone(),
                r.runs.to_string(),
                r.correct.show_percent(),
                r.strict.show_percent(),
                r.captures.show(1),
                r.collisions.show(2),
            ]
        })
        .collect();
    let mut s = table::markdown(&headers, "lrlrrrrr", &cells);
    let _ = writeln!(
        s,
        "\nEvery method learns from demonstrations in {train} only (data seeds 1..={}, seeds 1..={} for each: the reservoir's or the network's draw, and the run's sensor noise), each controller run through the protocol ({} steps) with noise seed = its seed. Means with Student's t 95 % intervals; correct and strict with Wilson's. Methods:",
        a.data_seeds, a.reservoir_seeds, a.steps
    );
    for m in &a.methods {
        let what = match m {
            Method::OneShot => "the paper's one-shot fit of RECNA on the recorded stages".to_string(),
            Method::Dagger => {
                let d = &a.dagger;
                let arenas = match d.arenas.as_slice() {
                    [] => train.to_string(),
                    seeds => format!(
                        "the generated training arenas {} (beyond the paper)",
                        seeds.iter().map(|s| s.to_string()).collect::<Vec<_>>().join(", ")
                    ),
                };
                match d.starts {
                    1 => format!("one-shot, then {} rounds of DAgger in {arenas}", d.rounds),
                    n => {
                        format!("one-shot, then {} rounds of DAgger in {arenas} from {n} start poses a round", d.rounds)
                    }
                }
            }
            Method::Dart => format!("RECNA on noise-injected stages (DART, executed turn + N(0, {}°²))", a.turn_noise),
            Method::Varied => "RECNA on stages twice as long, each from 5 start poses".into(),
            Method::Randomized => format!(
                "RECNA on the stages plus stages in generated arenas {}-{} (beyond the paper)",
                RANDOMIZED_ARENAS.start,
                RANDOMIZED_ARENAS.end - 1
            ),
            Method::PaperLiteral => {
                "the paper's behaviour column, plain least squares and one state through both stages".into()
            }
            Method::NoRecurrence => "RECNA with W = 0 (no memory)".into(),
            Method::LinearInputs => "a linear readout of the 35 inputs, no reservoir".into(),
            Method::Mlp1 => "an MLP, one hidden layer of 64 tanh units (Adam, early stopping)".into(),
            Method::Mlp2 => "an MLP, two hidden layers of 64 tanh units (Adam, early stopping)".into(),
            Method::Teachers => "the teacher pair that recorded the demonstrations (the ceiling)".into(),
        };
        let _ = writeln!(s, "- `{}`: {what}.", m.name());
    }
    if a.methods.iter().any(|m| m.fits_reservoir_pipeline()) {
        let coding = a.reservoir.pipeline_params(1, 1).input_coding();
        let v = coding.target_input;
        let t = a.reservoir.pipeline_train_params();
        let (g, k) = (t.output_gain, t.contact_after);
        let mut also = Vec::new();
        if a.methods.contains(&Method::PaperLiteral) {
            also.push("the paper-literal row's read 1, with a gain of 1 and no contact input");
        }
        if a.methods.iter().any(|m| matches!(m, Method::LinearInputs | Method::Mlp1 | Method::Mlp2)) {
            also.push("the comparisons (linear, MLPs) read the paper's codes");
        }
        let also = if also.is_empty() { String::new() } else { format!("; {}", also.join(", ")) };
        let contact = if k == 0 {
            "no contact input (`--contact-after 0`, the paper's readout)".to_string()
        } else if t.contact_side == recna::robot::ContactSide::Streak {
            format!(
                "a contact input after {k} blocked steps, the side of the streak's first contact (`--contact-after`, \
                 `--contact-side streak`; the paper has none)"
            )
        } else {
            format!("a contact input after {k} blocked steps (`--contact-after`; the paper has none)")
        };
        // Said only with a cap or a proximity coding, so that a table without
        // either reads as before.
        let cap = if coding.distance_cap < recna::inputs::PAPER_DISTANCE_CAP {
            format!(
                ", its distance inputs are capped at {} (`--distance-cap`; the paper's readings go to 1)",
                coding.distance_cap
            )
        } else if coding.proximity > 0.0 {
            format!(
                ", its distance inputs read exp(-d / {}) (`--proximity`, the form of the teachers' near-obstacle features; the \
                 paper's read d)",
                coding.proximity
            )
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "\nRECNA's colour inputs read a target as {v} (`--target-input`; the paper's code is 1){cap}, its solved \
             readout of the states is multiplied by {g} (`--output-gain`; the paper's least squares is 1), and it \
             reads {contact}{also}."
        );
    }
    let t = &a.teachers;
    if t.teacher_candidates > 1 {
        let (first, last) = t.teacher_select_arenas;
        let _ = writeln!(
            s,
            "\nThe teacher pair of each data seed d (the recording, the labels, the `teachers` row) is the best of {} \
             (collect seeds d + 1000 k), by strict-correct protocol runs in the training arenas {first}-{last}.",
            t.teacher_candidates
        );
    }
    s
}

fn csv(rows: &[Row]) -> String {
    let headers = [
        "method",
        "n_r",
        "arena",
        "runs",
        "correct",
        "correct_lo",
        "correct_hi",
        "strict",
        "captures",
        "collisions",
        "collisions_lo",
        "collisions_hi",
    ];
    let cells: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                r.method.name().to_string(),
                r.size.to_string(),
                r.arena.clone(),
                r.runs.to_string(),
                format!("{:.4}", r.correct.mean),
                format!("{:.4}", r.correct.lo),
                format!("{:.4}", r.correct.hi),
                format!("{:.4}", r.strict.mean),
                format!("{:.3}", r.captures.mean),
                format!("{:.3}", r.collisions.mean),
                format!("{:.3}", r.collisions.lo),
                format!("{:.3}", r.collisions.hi),
            ]
        })
        .collect();
    table::csv(&headers, &cells)
}
