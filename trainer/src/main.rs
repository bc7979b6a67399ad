//! `recna`: the headless trainer. Collects teacher demonstrations, trains
//! reservoirs, writes models, runs the paper's evaluation protocol,
//! reproduces Table III and benchmarks itself.

mod args;
mod bench;
mod commands;
mod figures;
mod generalize;
mod memory;
mod reproduce;
mod schedule;
mod shard;
mod stats;
mod table;
mod teachers;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "recna", version, about = "RECNA: one echo state network, two robot behaviours (headless trainer)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Condition the two INASY teachers, then record stage 1 (EE) and stage 2 (TS) as CSV.
    Collect(args::CollectArgs),
    /// Train a reservoir's readout on collected data and write the model.
    Train(args::TrainArgs),
    /// The whole default pipeline in one command: condition the teachers in an arena, record their demonstrations there, train, run DAgger rounds there (5 rounds from 10 start poses each; `--dagger-rounds 0`: the paper's one-shot fit), write the model.
    Fit(args::FitArgs),
    /// Run the paper's protocol (EE, TS, EE, TS; 15-step pause at each switch).
    Eval(args::EvalArgs),
    /// Generate a random walled arena (boxes, convex polygons, a start, two reachable targets) as JSON.
    Arena(args::ArenaArgs),
    /// Write a model's full matrices (w, w_in, bias, readout) as JSON for other tools.
    ExportReservoir(args::ExportArgs),
    /// Reproduce Table III (and the generalization runs) into a results folder.
    Reproduce(reproduce::ReproduceArgs),
    /// Generalization: RECNA trained on E1 demonstrations, run in E1, E2, E3 and generated validation or test arenas, over data and reservoir seeds.
    Generalize(generalize::GeneralizeArgs),
    /// Measure the teacher pair: naive vs conditioned, through the protocol over noise seeds in a suite of arenas.
    Teachers(teachers::TeachersArgs),
    /// Benchmark collection, training, evaluation and the whole commands; prints a table (`--out DIR`: also as JSON and Markdown).
    Bench(bench::BenchArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Collect(a) => commands::collect(a),
        Command::Train(a) => commands::train(a),
        Command::Fit(a) => commands::fit(a),
        Command::Eval(a) => commands::eval(a),
        Command::Arena(a) => commands::arena(a),
        Command::ExportReservoir(a) => commands::export(a),
        Command::Reproduce(a) => reproduce::run(a),
        Command::Teachers(a) => teachers::run(a),
        Command::Generalize(a) => generalize::run(a),
        Command::Bench(a) => bench::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Cli, Command};
    use clap::{CommandFactory, Parser};

    /// Every argument of every command has an id of its own, flattened
    /// structs included (clap's own check of this runs in debug builds
    /// only): two `arenas` fields once shared one id, and `--dagger-arenas
    /// 1000` was parsed as `--arenas`.
    #[test]
    fn argument_ids_are_unique_in_every_command() {
        for sub in Cli::command().get_subcommands() {
            let mut ids: Vec<&str> = sub.get_arguments().map(|a| a.get_id().as_str()).collect();
            ids.sort_unstable();
            let n = ids.len();
            ids.dedup();
            assert_eq!(ids.len(), n, "`recna {}` has an argument id twice", sub.get_name());
        }
        let cli = Cli::try_parse_from(["recna", "generalize", "--dagger-arenas", "1000,1001", "--out", "g"]).unwrap();
        let Command::Generalize(a) = cli.command else { panic!("not generalize") };
        assert_eq!((a.dagger.arenas, a.arenas), (vec![1000, 1001], 20));
    }
}
