//! `mtdata import`: other formats (LeRobot v3.0) to datasets.

use std::io::Write;
use std::path::PathBuf;

use mtdata_lerobot as lerobot;
use mtdata_vocab::Vocab;

use super::outputs::{self, Force};

/// Import a dataset from another format
#[derive(Debug, clap::Args)]
pub struct ImportArgs {
    #[command(subcommand)]
    format: ImportFormat,
}

#[derive(Debug, clap::Subcommand)]
enum ImportFormat {
    Lerobot(ImportLerobotArgs),
}

/// Read a LeRobot v3.0 dataset folder into an mtdata dataset
///
/// Each episode becomes a sequence `episode_000000`, ... with its task as the command.
/// observation.state becomes the channels (named from info.json's names). When every task
/// parses with the vocab (verb and noun), `command.verb` and `command.noun` come first, as in
/// icub43, so the result trains MTRNN/MTGRU; otherwise the tasks that do not parse are listed
/// and the dataset has no command columns. action is dropped when it is the next state or the
/// delta to it, and kept as action.* channels otherwise. Values are LeRobot's float32.
///
/// Example: mtdata import lerobot lr/ -o back.parquet
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
struct ImportLerobotArgs {
    /// The LeRobot dataset folder (it has meta/info.json).
    #[arg(value_name = "DIR")]
    input: PathBuf,
    /// The dataset to write.
    #[arg(short, long, value_name = "DATASET.parquet")]
    output: PathBuf,
    /// A vocab TOML file that encodes the tasks (default: the shipped Table III).
    #[arg(long, value_name = "FILE")]
    vocab: Option<PathBuf>,
    #[command(flatten)]
    force: Force,
    /// Print what was read and written as JSON on stdout.
    #[arg(long)]
    json: bool,
}

pub fn run(args: ImportArgs) -> anyhow::Result<()> {
    let ImportFormat::Lerobot(args) = args.format;
    let mut inputs = vec![args.input.as_path()];
    inputs.extend(args.vocab.as_deref());
    let output = outputs::parquet(&args.output, &inputs, args.force)?;
    let vocab = match &args.vocab {
        Some(path) => Some(Vocab::load(path)?),
        None => None,
    };
    let summary = lerobot::import(&args.input, vocab)?;
    summary.dataset.write(&output)?;
    for (task, why) in &summary.unparsed {
        super::report::note(format!(
            "task \"{task}\" does not encode ({why}); no command columns written"
        ));
    }
    if args.json {
        let json = serde_json::json!({
            "output": args.output,
            "sequences": summary.dataset.sequences.len(),
            "rows": summary.frames,
            "channels": summary.dataset.channels,
            "tasks": summary.tasks,
            "unparsed": summary.unparsed.iter().map(|(t, why)| serde_json::json!({"task": t, "why": why})).collect::<Vec<_>>(),
            "action": summary.action,
        });
        println!("{json:#}");
        return Ok(());
    }
    if super::report::quiet() {
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "wrote {}: {}, {} rows, {} channels; {} task(s); action: {}",
        args.output.display(),
        super::report::plural(summary.dataset.sequences.len(), "sequence", "sequences"),
        summary.frames,
        summary.dataset.channels.len(),
        summary.tasks.len(),
        match summary.action {
            "next" => "the next state, dropped",
            "delta" => "the delta to the next state, dropped",
            "kept" => "kept as action.* channels",
            _ => "none",
        }
    )?;
    Ok(())
}
