//! Clap types and the dispatch; one file per subcommand, each with `run`.

mod activity;
mod bench;
mod demo;
mod demo_case2;
mod demo_claims;
mod doctor;
mod eval;
mod export;
mod generate;
mod import;
mod ingest;
mod inspect;
mod model_args;
mod outputs;
mod plot;
mod recognize;
mod run_dir;
mod synth;
mod train;
mod vocab;

use clap::{Parser, Subcommand};

/// Turn robot recordings into aligned, fixed-rate training sequences for
/// multiple-time-scale recurrent networks (MTRNN, MTGRU).
#[derive(Debug, Parser)]
#[command(
    name = "mtdata",
    version,
    propagate_version = true,
    max_term_width = 100
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    Ingest(ingest::Args),
    Inspect(inspect::Args),
    Vocab(vocab::Args),
    Synth(synth::Args),
    Train(train::Args),
    Eval(eval::Args),
    Generate(generate::Args),
    Recognize(recognize::Args),
    Activity(activity::Args),
    Plot(plot::Args),
    Demo(demo::Args),
    Export(export::Args),
    Import(import::Args),
    Doctor(doctor::Args),
    Bench(bench::Args),
}

/// Runs the chosen subcommand.
pub fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Ingest(args) => ingest::run(args),
        Command::Inspect(args) => inspect::run(args),
        Command::Vocab(args) => vocab::run(args),
        Command::Synth(args) => synth::run(args),
        Command::Train(args) => train::run(args),
        Command::Eval(args) => eval::run(args),
        Command::Generate(args) => generate::run(args),
        Command::Recognize(args) => recognize::run(args),
        Command::Activity(args) => activity::run(args),
        Command::Plot(args) => plot::run(args),
        Command::Demo(args) => demo::run(args),
        Command::Export(args) => export::run(args),
        Command::Import(args) => import::run(args),
        Command::Doctor(args) => doctor::run(args),
        Command::Bench(args) => bench::run(args),
    }
}
