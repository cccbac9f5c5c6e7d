//! `mtdata generate`: a closed-loop rollout from a training sequence's slow state.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use mtdata_dataset::dataset::{Dataset, Sequence};
use mtdata_learner::{GenerateRequest, Model, generate};
use mtdata_run::analysis::commands::Commands;
use mtdata_run::analysis::source::RunSource;
use mtdata_run::learn::train_data_for;

use super::outputs::{self, Force};
use super::run_dir::WeightsArg;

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
/// The recording and the vocab come from --dataset, else from the dataset recorded in
/// RUN/source.json (written by `mtdata demo`).
///
/// Example: mtdata generate run --sequence seq1 --steps 200 -o gen.parquet
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// A run folder.
    #[arg(value_name = "RUN")]
    run: PathBuf,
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
    /// The training dataset (default: the one in RUN/source.json).
    #[arg(long, value_name = "DATASET")]
    dataset: Option<PathBuf>,
    /// The Parquet file to write.
    #[arg(short, long, value_name = "OUT.parquet")]
    output: PathBuf,
    #[command(flatten)]
    force: Force,
    #[command(flatten)]
    weights: WeightsArg,
}

/// The dataset given, or the run's training dataset.
pub fn source_dataset(run: &Path, given: Option<&Path>) -> anyhow::Result<Option<PathBuf>> {
    if let Some(p) = given {
        return Ok(Some(p.to_path_buf()));
    }
    Ok(RunSource::load(run)?.map(|s| s.dataset))
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let Some(path) = source_dataset(&args.run, args.dataset.as_deref())? else {
        bail!(
            "{} has no source.json naming its training dataset; give it with --dataset",
            args.run.display()
        );
    };
    let output = outputs::parquet(&args.output, &[&args.run, &path], args.force)?;
    let model = Model::load(&args.weights.model_file(&args.run))?;
    let dataset = Dataset::read(&path)?;
    let data = train_data_for(&dataset, &path, &model.channels)?;
    let Some(row) = model.sequences.iter().position(|s| *s == args.sequence) else {
        bail!(
            "`{}` is not a training sequence of {} (they are {}); to start from a new recording, infer its state with `mtdata recognize`",
            args.sequence,
            args.run.display(),
            model.sequences.join(", ")
        );
    };
    let Some(seq) = data.sequences.iter().find(|s| s.id == args.sequence) else {
        bail!("sequence `{}` is not in {}", args.sequence, path.display());
    };
    let mut pinned = Vec::new();
    if let Some(text) = &args.command {
        let commands = Commands::of_dataset(&dataset, &path)?.with_context(|| {
            format!(
                "{} has no command channels to drive with --command",
                path.display()
            )
        })?;
        let Some(idx) = commands.indices(&model.channels) else {
            bail!(
                "the model was not trained on the command channels {}",
                commands.columns.join(", ")
            );
        };
        let values = commands.encode(text)?;
        pinned = idx.into_iter().zip(values).collect();
    }
    let steps = args.steps.unwrap_or(seq.values.nrows());
    let req = GenerateRequest {
        slow_init_row: Some(row),
        recording: seq.values.clone(),
        steps,
        alpha: args.alpha,
        pinned,
    };
    let frames = generate(&model, &req)?;
    let source = dataset.sequences.iter().find(|s| s.id == args.sequence);
    let (t0, dt) = source
        .and_then(|s| {
            Some((
                *s.stamp_ns.first()?,
                s.stamp_ns.get(1)? - s.stamp_ns.first()?,
            ))
        })
        .unwrap_or((0, mtdata_run::learn::SYNTH_STEP_NS));
    let d = model.channels.len();
    let sequence = Sequence {
        id: args.sequence.clone(),
        command: args
            .command
            .clone()
            .or_else(|| source.and_then(|s| s.command.clone())),
        stamp_ns: (0..steps as i64).map(|k| t0 + k * dt).collect(),
        values: (0..steps)
            .flat_map(|t| (0..d).map(move |c| (t, c)))
            .map(|(t, c)| frames[(t, c)])
            .collect(),
    };
    let meta = mtdata_dataset::meta::Meta {
        generated: Some(serde_json::json!({
            "run": args.run,
            "dataset": path,
            "sequence": args.sequence,
            "alpha": args.alpha,
            "steps": steps,
            "command": args.command,
        })),
        ..dataset.meta.carried_over(true)
    };
    Dataset {
        channels: model.channels.clone(),
        sequences: vec![sequence],
        meta,
    }
    .write(&output)?;
    println!(
        "wrote {}: {} frames of `{}` from its learned slow state, alpha {}{}",
        args.output.display(),
        steps,
        args.sequence,
        args.alpha,
        args.command
            .as_ref()
            .map_or(String::new(), |c| format!(", command \"{c}\""))
    );
    Ok(())
}
