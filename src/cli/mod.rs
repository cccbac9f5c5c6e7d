//! Clap types and the dispatch; one file per subcommand, each with `run`.

mod activity;
mod bench;
mod completions;
mod demo;
mod demo_case2;
mod demo_claims;
mod doctor;
mod eval;
mod export;
mod export_onnx;
mod generate;
mod import;
mod ingest;
mod inspect;
mod layouts;
mod manpages;
mod model_args;
mod outputs;
mod plot;
mod recognize;
pub mod report;
mod run_dir;
mod stop;
mod synth;
mod train;
mod vocab;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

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
    which: Which,
    /// Print only errors, warnings and the results asked for (no progress, no summaries).
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    quiet: bool,
    /// Print every detail (each input's streams and notes, the settings used).
    #[arg(short, long, global = true)]
    verbose: bool,
}

#[derive(Debug, Subcommand)]
enum Which {
    Ingest(ingest::IngestArgs),
    Inspect(inspect::InspectArgs),
    Layouts(layouts::LayoutsArgs),
    Vocab(vocab::VocabArgs),
    Synth(synth::SynthArgs),
    Train(train::TrainArgs),
    Eval(eval::EvalArgs),
    Generate(generate::GenerateArgs),
    Recognize(recognize::RecognizeArgs),
    Activity(activity::ActivityArgs),
    Plot(plot::PlotArgs),
    Demo(demo::DemoArgs),
    Export(export::ExportArgs),
    Import(import::ImportArgs),
    Doctor(doctor::DoctorArgs),
    Bench(bench::BenchArgs),
    Completions(completions::CompletionsArgs),
    Manpages(manpages::ManpagesArgs),
}

/// The command line's definition, with every option that takes a value
/// accepting a negative number (`--lr -1` is a value the settings check
/// refuses with a reason, not an unknown flag).
pub fn command() -> clap::Command {
    fn negatives(command: clap::Command) -> clap::Command {
        command
            .mut_args(|arg| {
                if arg.get_action().takes_values() {
                    arg.allow_negative_numbers(true)
                } else {
                    arg
                }
            })
            .mut_subcommands(negatives)
    }
    negatives(Cli::command()).mut_subcommand("train", train::preset_defaults)
}

impl Cli {
    /// Parses the process's arguments with [`command`]; exits with clap's
    /// message on a usage error.
    pub fn from_env() -> Cli {
        let matches = command().get_matches();
        Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit())
    }
}

/// Runs the chosen subcommand.
pub fn dispatch(cli: Cli) -> anyhow::Result<()> {
    report::set_level(match (cli.quiet, cli.verbose) {
        (true, _) => report::Level::Quiet,
        (_, true) => report::Level::Verbose,
        _ => report::Level::Normal,
    });
    match cli.which {
        Which::Ingest(args) => ingest::run(args),
        Which::Inspect(args) => inspect::run(args),
        Which::Layouts(args) => layouts::run(args),
        Which::Vocab(args) => vocab::run(args),
        Which::Synth(args) => synth::run(args),
        Which::Train(args) => train::run(args),
        Which::Eval(args) => eval::run(args),
        Which::Generate(args) => generate::run(args),
        Which::Recognize(args) => recognize::run(args),
        Which::Activity(args) => activity::run(args),
        Which::Plot(args) => plot::run(args),
        Which::Demo(args) => demo::run(args),
        Which::Export(args) => export::run(args),
        Which::Import(args) => import::run(args),
        Which::Doctor(args) => doctor::run(args),
        Which::Bench(args) => bench::run(args),
        Which::Completions(args) => completions::run(args),
        Which::Manpages(args) => manpages::run(args),
    }
}

/// A library message in the CLI's words: each setting it names (see
/// `mtdata_output::setting`) as the flag that sets it. The one place the
/// library's setting names meet the flags.
pub fn flags(message: &str) -> String {
    mtdata_output::setting::render(message, &|name, value| {
        let flag = match (name, value) {
            ("output", _) => "-o".to_owned(),
            ("learn_slow_init", Some("false")) => return "--no-slow-init".to_owned(),
            _ => format!("--{}", name.replace('_', "-")),
        };
        match value {
            Some(v) => format!("{flag} {v}"),
            None => flag,
        }
    })
}
