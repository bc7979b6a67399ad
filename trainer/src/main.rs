//! `recna`: the headless trainer. Collects teacher demonstrations, trains
//! reservoirs, writes models, runs the paper's evaluation protocol,
//! reproduces Table III and benchmarks itself.

mod bench;
mod commands;
mod figures;
mod reproduce;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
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
    Collect {
        #[arg(long)]
        arena: PathBuf,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Recorded steps per stage.
        #[arg(long, default_value_t = 22_500)]
        steps: usize,
        /// Conditioning steps per teacher.
        #[arg(long, default_value_t = 30_000)]
        conditioning_steps: usize,
        #[arg(long)]
        out: PathBuf,
        /// Start poses per recorded stage (1 = the paper's single run).
        #[arg(long, default_value_t = 1)]
        start_poses: usize,
        /// Also write the conditioning curves (collisions and captures per 1,000 steps) as JSON.
        #[arg(long)]
        curves: Option<PathBuf>,
    },
    /// Train a reservoir's readout on collected data and write the model.
    Train {
        /// Collected data (CSV); several files (repeated or comma separated)
        /// are concatenated in order, each stage a run of the state.
        #[arg(long, required = true, value_delimiter = ',')]
        data: Vec<PathBuf>,
        /// Reservoir size n_r.
        #[arg(long, default_value_t = 600)]
        reservoir: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        params: commands::ReservoirArgs,
    },
    /// Run the paper's protocol (EE, TS, EE, TS; 15-step pause at each switch).
    Eval {
        #[arg(long)]
        model: PathBuf,
        #[arg(long)]
        arena: PathBuf,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long, default_value_t = 20_000)]
        steps: usize,
        #[arg(long)]
        out: PathBuf,
    },
    /// Write a model's full matrices (w, w_in, bias, readout) as JSON for other tools.
    ExportReservoir {
        #[arg(long)]
        model: PathBuf,
        #[arg(long)]
        out: PathBuf,
    },
    /// Reproduce Table III (and the generalization runs) into a results folder.
    Reproduce {
        #[arg(long, default_value = "results")]
        out: PathBuf,
        #[command(flatten)]
        opts: reproduce::ReproduceArgs,
    },
    /// Benchmark collection, training and evaluation; prints a table.
    Bench {
        /// Fewer repetitions and sizes (a quick check).
        #[arg(long)]
        quick: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Collect { arena, seed, steps, conditioning_steps, start_poses, out, curves } => {
            commands::collect(&arena, seed, steps, conditioning_steps, start_poses, &out, curves.as_deref())
        }
        Command::Train { data, reservoir, seed, out, params } => commands::train(&data, reservoir, seed, &params, &out),
        Command::Eval { model, arena, seed, steps, out } => commands::eval(&model, &arena, seed, steps, &out),
        Command::ExportReservoir { model, out } => commands::export(&model, &out),
        Command::Reproduce { out, opts } => reproduce::run(&out, &opts),
        Command::Bench { quick } => bench::run(quick),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
