//! `mtdata activity`: Cf/Cs activations and their principal components.

use std::path::PathBuf;

use anyhow::bail;
use mtdata_run::ops::activity::ActivityRequest;

use super::outputs::{self, Force};
use super::run_dir::RunOnData;

/// Export a run's context activity on a dataset, step by step, with principal components.
///
/// One row per frame, in the dataset schema (sequence, step, stamp_ns, time_s, command),
/// then the Cf units fast.0..F-1, the Cs units slow.0..S-1 and the first principal
/// components fast_pc.0.. and slow_pc.0.. (PCA by SVD, fitted over all chosen sequences
/// together, so sequences share the axes). Row k holds the state from which frame k is
/// predicted: row 0 is the initial state (Cf 0, Cs tanh p), row k the state after frame
/// k - 1. The explained variance of each component is in the `mtdata.activity` metadata.
///
/// Example: mtdata activity run c1.parquet -o act.parquet
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct ActivityArgs {
    #[command(flatten)]
    on: RunOnData,
    /// Only these sequences (repeat or comma-separate); default all.
    #[arg(long, value_delimiter = ',', value_name = "ID")]
    sequence: Vec<String>,
    /// Principal components per layer.
    #[arg(long, default_value_t = 3, value_name = "K")]
    components: usize,
    /// Mixing ratio of the pass (default: the one the model was trained at).
    #[arg(long, value_name = "A")]
    alpha: Option<f64>,
    /// The Parquet file to write.
    #[arg(short, long, value_name = "OUT.parquet")]
    output: PathBuf,
    #[command(flatten)]
    force: Force,
    /// Print what was written as JSON on stdout.
    #[arg(long)]
    json: bool,
}

pub fn run(args: ActivityArgs) -> anyhow::Result<()> {
    if args.components == 0 {
        bail!("--components must be at least 1");
    }
    let path = args.on.dataset()?;
    let output = outputs::parquet(&args.output, &[&args.on.run, &path], args.force)?;
    let (run, dataset) = args.on.open_at(&path)?;
    let request = ActivityRequest {
        sequences: args.sequence.clone(),
        components: args.components,
        alpha: args.alpha,
    };
    let activity = run.activity(&dataset, &path, &request)?;
    activity.dataset.write(&output)?;
    if args.json {
        let json = serde_json::json!({
            "output": args.output,
            "sequences": activity.dataset.sequences.len(),
            "fast_units": activity.fast_units,
            "fast_explained": activity.fast_explained,
            "slow_units": activity.slow_units,
            "slow_explained": activity.slow_explained,
        });
        println!("{json:#}");
        return Ok(());
    }
    let pct = |ratios: &[f64]| {
        ratios
            .iter()
            .map(|r| format!("{:.1}%", r * 100.0))
            .collect::<Vec<_>>()
            .join(" ")
    };
    super::report::done(format!(
        "wrote {}: {}, Cf {} units (PCs {}), Cs {} units (PCs {})",
        args.output.display(),
        super::report::plural(activity.dataset.sequences.len(), "sequence", "sequences"),
        activity.fast_units,
        pct(&activity.fast_explained),
        activity.slow_units,
        pct(&activity.slow_explained)
    ));
    Ok(())
}
