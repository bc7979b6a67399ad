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
    /// The whole default pipeline in one command: condition the teachers in an arena, record their demonstrations there, train, run 3 rounds of DAgger there (`--dagger-rounds 0`: the paper's one-shot fit), write the model.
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
    /// Benchmark collection, training and evaluation; prints a table.
    Bench {
        /// Fewer repetitions and sizes (a quick check).
        #[arg(long)]
        quick: bool,
    },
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
        Command::Bench { quick } => bench::run(*quick),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
