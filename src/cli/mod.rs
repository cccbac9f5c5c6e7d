//! Clap types and the dispatch; one file per subcommand, each with `run`.

mod bench;
mod ingest;
mod inspect;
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
    Bench(bench::Args),
}

/// Runs the chosen subcommand.
pub fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Ingest(args) => ingest::run(args),
        Command::Inspect(args) => inspect::run(args),
        Command::Vocab(args) => vocab::run(args),
        Command::Bench(args) => bench::run(args),
    }
}
