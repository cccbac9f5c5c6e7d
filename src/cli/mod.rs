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
    which: Which,
}

#[derive(Debug, Subcommand)]
enum Which {
    Ingest(ingest::IngestArgs),
    Inspect(inspect::InspectArgs),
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
}

/// Runs the chosen subcommand.
pub fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.which {
        Which::Ingest(args) => ingest::run(args),
        Which::Inspect(args) => inspect::run(args),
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
