//! `mtdata generate`: a closed-loop rollout from a training sequence's slow state.

use std::path::PathBuf;

use mtdata_run::ops::generate::Rollout;

use super::outputs::{self, Force};
use super::run_dir::RunOnData;

/// Generate a trajectory in closed loop from a training sequence's learned slow state
/// and its first frame.
///
/// The network's own predictions are its next inputs (alpha 1); with --alpha below 1 the
/// recording is mixed in while it lasts. --command TEXT pins the command channels to the
/// vocab's encoding of TEXT at every step, so the same start can be driven by another
/// command. The output is a dataset in data units (frame 0 the recorded first frame, then
/// the predictions; pinned channels keep their value), with the sequence's id, so
/// `mtdata eval`, `plot` and `inspect` read it like any other.
///
/// The recording and the vocab come from DATASET, else from the training dataset recorded
/// in RUN/source.json.
///
/// Example: mtdata generate run --sequence seq1 --steps 200 -o gen.parquet
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct GenerateArgs {
    #[command(flatten)]
    on: RunOnData,
    /// The training sequence whose slow state and first frame start the rollout.
    #[arg(long, value_name = "ID")]
    sequence: String,
    /// Frames to produce, the first included (default: the sequence's length).
    #[arg(long, value_name = "N")]
    steps: Option<usize>,
    /// Mixing ratio: 1 is pure closed loop.
    #[arg(long, default_value_t = 1.0, value_name = "A")]
    alpha: f64,
    /// Drive the command channels with this command's encoding.
    #[arg(long, value_name = "TEXT")]
    command: Option<String>,
    /// The Parquet file to write.
    #[arg(short, long, value_name = "OUT.parquet")]
    output: PathBuf,
    #[command(flatten)]
    force: Force,
    /// Print what was written as JSON on stdout.
    #[arg(long)]
    json: bool,
}

pub fn run(args: GenerateArgs) -> anyhow::Result<()> {
    let path = args.on.dataset()?;
    let output = outputs::parquet(&args.output, &[&args.on.run, &path], args.force)?;
    let (run, dataset) = args.on.open_at(&path)?;
    let rollout = Rollout {
        sequence: args.sequence.clone(),
        steps: args.steps,
        alpha: args.alpha,
        command: args.command.clone(),
    };
    let generated = run.generate(&dataset, &path, &rollout)?;
    generated.write(&output)?;
    let steps = generated.sequences[0].stamp_ns.len();
    if args.json {
        let json = serde_json::json!({
            "output": args.output,
            "sequence": args.sequence,
            "frames": steps,
            "alpha": args.alpha,
            "command": args.command,
            "channels": generated.channels,
        });
        println!("{json:#}");
        return Ok(());
    }
    if super::report::quiet() {
        return Ok(());
    }
    super::report::done(format!(
        "wrote {}: {} frames of `{}` from its learned slow state, alpha {}{}",
        args.output.display(),
        steps,
        args.sequence,
        args.alpha,
        args.command
            .as_ref()
            .map_or(String::new(), |c| format!(", command \"{c}\""))
    ));
    Ok(())
}
