//! `recna teachers`: the teacher pair as a controller of its own, measured
//! like RECNA. For each noise seed the pair is conditioned from naive (in the
//! conditioning arena, with that seed), then run through the paper's
//! protocol in every suite arena (the files given, and generated arenas by
//! generator seed); the naive pair (no learning, all weights zero) runs in
//! the conditioning arena beside it. Runs go in parallel; every run's seeds
//! depend only on its place in the suite, so the tables do not depend on the
//! thread count.

use crate::args::{TeacherChoiceArgs, TeacherParamArgs};
use crate::commands::load_arena;
use crate::stats::{mean_interval, proportion_interval, Interval};
use crate::table;
use anyhow::{ensure, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use recna::arena::generate::{generate, GeneratorConfig};
use recna::arena::Arena;
use recna::collect::{collect, condition, CollectConfig, StageStats};
use recna::controller::{Behavior, TeacherPair};
use recna::episode::Driver;
use recna::model::TeacherChoiceInfo;
use recna::protocol::{evaluate_driver, evaluate_many, ProtocolConfig, RunSummary};
use recna::teacher::{Drive, Teacher, TeacherParams};
use recna::World;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;

/// `recna teachers`.
#[derive(clap::Args, Clone, Debug)]
pub struct TeachersArgs {
    /// The results folder (`table.md`, `table.csv`, `runs.json`).
    #[arg(long)]
    pub out: PathBuf,
    /// Noise seeds 1..=N; seed s also conditions the pair of run s.
    #[arg(long, default_value_t = 10)]
    pub seeds: u64,
    /// Where the teachers are conditioned.
    #[arg(long, default_value = "assets/arenas/e1.json")]
    pub condition_arena: PathBuf,
    /// Arena files of the suite (comma separated).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "assets/arenas/e1.json,assets/arenas/e2.json,assets/arenas/e3.json"
    )]
    pub arenas: Vec<PathBuf>,
    /// Generated arenas of the suite, by generator seed: FIRST-LAST (the
    /// test set is 3000-3019; see `assets/arenas/README.md`).
    #[arg(long, value_parser = parse_range)]
    pub generated: Option<(u64, u64)>,
    /// Steps of each protocol run.
    #[arg(long, default_value_t = ProtocolConfig::default().steps)]
    pub steps: usize,
    #[command(flatten)]
    pub teacher: TeacherParamArgs,
}

/// `FIRST-LAST` (or one seed) of generator seeds, at most 10,000.
pub(crate) fn parse_range(s: &str) -> Result<(u64, u64), String> {
    let (a, b) = s.split_once('-').unwrap_or((s, s));
    let p = |v: &str| v.trim().parse::<u64>().map_err(|e| format!("`{v}` is not a seed: {e}"));
    let (a, b) = (p(a)?, p(b)?);
    if a > b {
        return Err(format!("`{s}`: the first seed is above the last"));
    }
    if b - a >= 10_000 {
        return Err(format!("`{s}`: at most 10,000 generated arenas"));
    }
    Ok((a, b))
}

/// The teacher pair chosen for a data seed ([`choose_teachers`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TeacherChoice {
    /// The collect seed whose pair records the demonstrations.
    pub seed: u64,
    /// Each candidate's collect seed, strict-correct and correct runs, in order.
    pub scores: Vec<(u64, usize, usize)>,
    /// Runs each candidate had (the selection arenas).
    pub runs: usize,
}

impl TeacherChoice {
    /// What the model file records of it (`None`: no choice was made).
    pub fn info(&self, data_seed: u64, a: &TeacherChoiceArgs) -> Option<TeacherChoiceInfo> {
        (a.teacher_candidates > 1).then_some(TeacherChoiceInfo {
            data_seed,
            candidates: a.teacher_candidates,
            select_arenas: [a.teacher_select_arenas.0, a.teacher_select_arenas.1],
            collect_seed: self.seed,
        })
    }

    /// One line a candidate: its scores, the chosen one marked.
    pub fn lines(&self, data_seed: u64) -> Vec<String> {
        self.scores
            .iter()
            .map(|&(seed, strict, correct)| {
                let mark = if seed == self.seed { " (chosen)" } else { "" };
                format!(
                    "data seed {data_seed}: teacher candidate {seed}: {strict} strict, {correct} correct of {}{mark}",
                    self.runs
                )
            })
            .collect()
    }
}

/// Chooses the teacher pair of data seed `data_seed`: with
/// `--teacher-candidates K`, the pairs of collect seeds `data_seed + 1000 k`
/// (k < K), conditioned in `arena`, each run through the protocol (its own
/// collect seed as the noise seed, `steps` steps) in the generated selection
/// arenas; the most strict-correct runs (correct, at most one collision) wins,
/// ties going to the most correct, then the first. With K = 1 the data
/// seed's own pair, and nothing is run. The candidates run in parallel; the
/// choice does not depend on the thread count.
pub fn choose_teachers(
    arena: &Arc<Arena>,
    data_seed: u64,
    a: &TeacherChoiceArgs,
    steps: usize,
) -> Result<TeacherChoice> {
    a.validate()?;
    if a.teacher_candidates <= 1 {
        return Ok(TeacherChoice { seed: data_seed, scores: Vec::new(), runs: 0 });
    }
    let (first, last) = a.teacher_select_arenas;
    let select: Vec<Arc<Arena>> = (first..=last)
        .map(|g| Ok(Arc::new(generate(g, &GeneratorConfig::default()).with_context(|| format!("arena {g}"))?)))
        .collect::<Result<_>>()?;
    let seeds = (0..a.teacher_candidates)
        .map(|k| {
            data_seed.checked_add(1000 * k).with_context(|| {
                format!("data seed {data_seed}: candidate {k}'s collect seed (+ 1000 k) is beyond 2^64")
            })
        })
        .collect::<Result<Vec<u64>>>()?;
    let protocol = ProtocolConfig { steps, ..Default::default() };
    let scores = seeds
        .par_iter()
        .map(|&seed| {
            let pair = pair_of(arena, seed, TeacherParams::default(), false)?;
            let runs = select
                .iter()
                .map(|g| {
                    Ok((
                        World::new(g.clone(), Default::default(), seed)?,
                        Driver::Teachers(Box::new(pair.clone())),
                        seed,
                    ))
                })
                .collect::<Result<Vec<_>>>()?;
            let summaries: Vec<RunSummary> = evaluate_many(runs, &protocol).into_iter().map(|r| r.summary).collect();
            let strict = summaries.iter().filter(|s| s.strict).count();
            Ok((seed, strict, summaries.iter().filter(|s| s.correct).count()))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(TeacherChoice { seed: best(&scores), scores, runs: select.len() })
}

/// The collect seed of the best score (collect seed, strict-correct runs,
/// correct runs): the most strict-correct, ties to the most correct, then to
/// the first.
fn best(scores: &[(u64, usize, usize)]) -> u64 {
    // `max_by_key` keeps the last of equals, so go backwards.
    scores.iter().rev().max_by_key(|&&(_, strict, correct)| (strict, correct)).expect("at least one candidate").0
}

/// Naive or conditioned.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
enum Pair {
    Naive,
    Conditioned,
}

/// One protocol run of the suite.
#[derive(Clone, Debug, Serialize)]
struct Record {
    pair: Pair,
    seed: u64,
    summary: RunSummary,
}

/// What one arena's runs add up to.
#[derive(Clone, Debug, Serialize)]
struct Row {
    pair: Pair,
    arena: String,
    runs: usize,
    correct: Interval,
    /// Correct with at most one collision.
    strict: Interval,
    collisions: Interval,
    /// Collisions plus target touches in EE phases, a run.
    ee_failures: Interval,
    /// Target captures per 1,000 steps of the TS phases.
    ts_captures_per_1000: Interval,
    /// TS phases with at least one capture, of all TS phases.
    ts_phases_with_capture: (usize, usize),
}

fn pair_of(arena: &Arc<Arena>, seed: u64, teacher: TeacherParams, naive: bool) -> Result<TeacherPair> {
    if naive {
        return Ok(TeacherPair {
            ee: Teacher::naive(Drive::Explore, teacher).frozen(),
            ts: Teacher::naive(Drive::SeekTargets, teacher).frozen(),
        });
    }
    let cfg = CollectConfig { seed, teacher, ..Default::default() };
    Ok(TeacherPair { ee: condition(arena, Drive::Explore, &cfg)?.0, ts: condition(arena, Drive::SeekTargets, &cfg)?.0 })
}

fn row(pair: Pair, arena: &str, runs: &[&RunSummary]) -> Row {
    let f = |g: &dyn Fn(&RunSummary) -> f64| mean_interval(&runs.iter().map(|s| g(s)).collect::<Vec<_>>());
    let phases =
        |s: &RunSummary, b: Behavior| s.phases.iter().filter(move |p| p.behavior == b).cloned().collect::<Vec<_>>();
    let ts_phases: Vec<_> = runs.iter().flat_map(|s| phases(s, Behavior::Ts)).collect();
    Row {
        pair,
        arena: arena.into(),
        runs: runs.len(),
        correct: proportion_interval(runs.iter().filter(|s| s.correct).count(), runs.len()),
        strict: proportion_interval(runs.iter().filter(|s| s.strict).count(), runs.len()),
        collisions: f(&|s| s.collisions as f64),
        ee_failures: f(&|s| phases(s, Behavior::Ee).iter().map(|p| (p.collisions + p.captures) as f64).sum()),
        ts_captures_per_1000: f(&|s| {
            let ts = phases(s, Behavior::Ts);
            let steps: usize = ts.iter().map(|p| p.steps).sum();
            let captures: u64 = ts.iter().map(|p| p.captures).sum();
            if steps == 0 {
                0.0
            } else {
                1000.0 * captures as f64 / steps as f64
            }
        }),
        ts_phases_with_capture: (ts_phases.iter().filter(|p| p.captures > 0).count(), ts_phases.len()),
    }
}

/// Runs the suite and writes its tables.
pub fn run(a: &TeachersArgs) -> Result<()> {
    ensure!(a.seeds > 0, "--seeds must be at least 1");
    ensure!(a.steps > 0, "--steps must be at least 1");
    ensure!(a.seeds <= 10_000, "--seeds: at most 10,000");
    let teacher = a.teacher.params()?;
    let cond = load_arena(&a.condition_arena)?;
    let mut arenas: Vec<Arc<Arena>> = a.arenas.iter().map(|p| load_arena(p)).collect::<Result<_>>()?;
    if let Some((first, last)) = a.generated {
        for s in first..=last {
            let g = generate(s, &GeneratorConfig::default()).with_context(|| format!("generating arena {s}"))?;
            arenas.push(Arc::new(g));
        }
    }
    ensure!(!arenas.is_empty(), "--arenas: the suite has no arena");
    let protocol = ProtocolConfig { steps: a.steps, ..Default::default() };
    let seeds: Vec<u64> = (1..=a.seeds).collect();
    let bar = ProgressBar::new(a.seeds * (arenas.len() as u64 + 1));
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} runs {elapsed}").expect("a valid template"));
    let per_seed: Vec<Vec<(usize, Record)>> = seeds
        .par_iter()
        .map(|&seed| -> Result<Vec<(usize, Record)>> {
            let mut out = Vec::new();
            let naive = pair_of(&cond, seed, teacher, true)?;
            let world = World::new(cond.clone(), Default::default(), seed)?;
            let summary = evaluate_driver(world, Driver::Teachers(Box::new(naive)), &protocol, seed).summary;
            out.push((usize::MAX, Record { pair: Pair::Naive, seed, summary }));
            bar.inc(1);
            let pair = pair_of(&cond, seed, teacher, false)?;
            for (k, arena) in arenas.iter().enumerate() {
                let world = World::new(arena.clone(), Default::default(), seed)?;
                let driver = Driver::Teachers(Box::new(pair.clone()));
                let summary = evaluate_driver(world, driver, &protocol, seed).summary;
                out.push((k, Record { pair: Pair::Conditioned, seed, summary }));
                bar.inc(1);
            }
            Ok(out)
        })
        .collect::<Result<_>>()?;
    bar.finish_and_clear();
    let records: Vec<(usize, Record)> = per_seed.into_iter().flatten().collect();
    let pick = |k: usize| records.iter().filter(move |(j, _)| *j == k).map(|(_, r)| &r.summary).collect::<Vec<_>>();
    let mut rows = vec![row(Pair::Naive, &cond.name, &pick(usize::MAX))];
    for (k, arena) in arenas.iter().enumerate() {
        rows.push(row(Pair::Conditioned, &arena.name, &pick(k)));
    }
    let generated: Vec<_> =
        records.iter().filter(|(k, _)| *k >= a.arenas.len() && *k != usize::MAX).map(|(_, r)| &r.summary).collect();
    if !generated.is_empty() {
        rows.push(row(Pair::Conditioned, "all generated", &generated));
    }
    // The recorded stages of `recna collect`, for each data seed, against the bars.
    let stages: Vec<Stages> = seeds
        .par_iter()
        .map(|&seed| -> Result<Stages> {
            let c = collect(&cond, &CollectConfig { seed, teacher, ..Default::default() })?;
            Ok(Stages { seed, ee: c.ee_stats, ts: c.ts_stats })
        })
        .collect::<Result<_>>()?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let mut md = markdown(&rows, a, &cond.name);
    stages_markdown(&mut md, &stages, &cond.name);
    println!("{md}");
    let runs: Vec<&Record> = records.iter().map(|(_, r)| r).collect();
    let json = serde_json::json!({ "rows": rows, "stages": stages, "runs": runs });
    table::write_suite(&a.out, &md, &csv(&rows), &json)?;
    println!("wrote {0}/table.md, table.csv and runs.json", a.out.display());
    Ok(())
}

fn markdown(rows: &[Row], a: &TeachersArgs, cond: &str) -> String {
    let headers = [
        "Pair",
        "Arena",
        "Runs",
        "Correct (95 % CI)",
        "Strict (≤ 1 collision)",
        "Collisions a run",
        "EE collisions + target touches a run",
        "TS captures per 1,000 TS steps",
        "TS phases with a capture",
    ];
    let cells: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                format!("{:?}", r.pair),
                r.arena.clone(),
                r.runs.to_string(),
                r.correct.show_percent(),
                r.strict.show_percent(),
                r.collisions.show(2),
                r.ee_failures.show(2),
                r.ts_captures_per_1000.show(2),
                format!("{} of {}", r.ts_phases_with_capture.0, r.ts_phases_with_capture.1),
            ]
        })
        .collect();
    let mut s = table::markdown(&headers, "llrrrrrrr", &cells);
    let _ = writeln!(
        s,
        "\nThe pair conditioned from naive in {cond} with noise seed s (s = 1..={}), then run through the protocol ({} steps, a switch every 5,000) with noise seed s in each arena; the naive pair (weights zero, no learning) in {cond}. Means with Student's t 95 % intervals; correct with Wilson's. The teachers' attraction gate {}, the EE teacher's stimulus generalization {} and the TS teacher's approach range {} (`--attraction-gate`, `--explore-generalization`, `--approach-range`).",
        a.seeds, a.steps, a.teacher.attraction_gate, a.teacher.explore_generalization, a.teacher.approach_range
    );
    s
}

/// One data seed's recorded stages.
#[derive(Clone, Debug, Serialize)]
struct Stages {
    seed: u64,
    ee: StageStats,
    ts: StageStats,
}

/// The stage bars of a demonstration: EE no target touch and at most 5
/// collisions; TS at least 1 capture per 1,000 steps and at most 5 collisions.
fn meets_bars(s: &Stages) -> bool {
    s.ee.captures == 0
        && s.ee.collisions <= 5
        && s.ts.captures as f64 * 1000.0 >= s.ts.steps as f64
        && s.ts.collisions <= 5
}

fn stages_markdown(md: &mut String, stages: &[Stages], arena: &str) {
    let _ = writeln!(
        md,
        "\nThe recorded stages (`recna collect --arena {arena} --seed S`, {} steps a stage):\n\n| Data seed | EE target touches | EE collisions | TS captures | TS collisions | Bars met |\n|---:|---:|---:|---:|---:|---|",
        stages.first().map_or(0, |s| s.ee.steps)
    );
    for s in stages {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} |",
            s.seed,
            s.ee.captures,
            s.ee.collisions,
            s.ts.captures,
            s.ts.collisions,
            if meets_bars(s) { "yes" } else { "no" }
        );
    }
    let met = stages.iter().filter(|s| meets_bars(s)).count();
    let _ = writeln!(
        md,
        "\nBars (EE: no target touch, at most 5 collisions; TS: at least 1 capture per 1,000 steps, at most 5 collisions) met for {met} of {} seeds.",
        stages.len()
    );
}

fn csv(rows: &[Row]) -> String {
    let headers = [
        "pair",
        "arena",
        "runs",
        "correct",
        "correct_lo",
        "correct_hi",
        "strict",
        "collisions",
        "collisions_lo",
        "collisions_hi",
        "ee_failures",
        "ts_captures_per_1000",
        "ts_phases_with_capture",
        "ts_phases",
    ];
    let f = |v: f64| format!("{v:.4}");
    let cells: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                format!("{:?}", r.pair),
                r.arena.clone(),
                r.runs.to_string(),
                f(r.correct.mean),
                f(r.correct.lo),
                f(r.correct.hi),
                f(r.strict.mean),
                f(r.collisions.mean),
                f(r.collisions.lo),
                f(r.collisions.hi),
                f(r.ee_failures.mean),
                f(r.ts_captures_per_1000.mean),
                r.ts_phases_with_capture.0.to_string(),
                r.ts_phases_with_capture.1.to_string(),
            ]
        })
        .collect();
    table::csv(&headers, &cells)
}

#[cfg(test)]
mod tests {
    use super::{best, parse_range};

    /// Most strict-correct runs first, then most correct, then the first.
    #[test]
    fn the_best_candidate_is_the_first_of_the_most_strict_then_correct() {
        assert_eq!(best(&[(1, 5, 9), (1001, 8, 8), (2001, 6, 10)]), 1001);
        assert_eq!(best(&[(1, 8, 8), (1001, 8, 9), (2001, 8, 9)]), 1001, "ties on strict go to the most correct");
        assert_eq!(best(&[(1, 3, 3), (1001, 7, 9), (2001, 7, 9)]), 1001, "full ties go to the first");
        assert_eq!(best(&[(4, 2, 2)]), 4);
    }

    #[test]
    fn ranges_parse_and_bad_ones_are_refused() {
        assert_eq!(parse_range("3000-3019"), Ok((3000, 3019)));
        assert_eq!(parse_range("7"), Ok((7, 7)));
        assert!(parse_range("9-3").is_err());
        assert!(parse_range("a-3").is_err());
        assert!(parse_range("0-99999").is_err());
    }
}
