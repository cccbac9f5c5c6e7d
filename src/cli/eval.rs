//! `mtdata eval`: per-sequence RMSE of a trained run on a dataset.

use std::io::Write;
use std::path::PathBuf;

use mtdata_dataset::dataset::Dataset;
use mtdata_learner::{Model, evaluate};
use mtdata_run::learn::{predictions_dataset, train_data_for};

use super::outputs::{self, Force};
use super::run_dir::WeightsArg;

/// Report per-sequence RMSE of a trained run on a dataset, in open loop (alpha = 0: the
/// input is always the recording) and at the alpha it was trained with (its own
/// predictions mixed into the input), in model units and in data units.
///
/// Sequences the model was trained on start from their learned slow state; others start
/// from 0 (use `mtdata recognize` to infer one).
///
/// Example: mtdata eval run c1.parquet --predictions pred.parquet
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// A run folder written by `mtdata train`.
    #[arg(value_name = "RUN")]
    run: PathBuf,
    /// The dataset to evaluate on (it must have the model's channels).
    #[arg(value_name = "DATASET")]
    dataset: PathBuf,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Also write the predictions at the trained alpha, in data units, as a dataset.
    #[arg(long, value_name = "OUT.parquet")]
    predictions: Option<PathBuf>,
    #[command(flatten)]
    force: Force,
    #[command(flatten)]
    weights: WeightsArg,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let predictions = args
        .predictions
        .as_deref()
        .map(|out| outputs::parquet(out, &[&args.run, &args.dataset], args.force))
        .transpose()?;
    let model = Model::load(&args.weights.model_file(&args.run))?;
    let dataset = Dataset::read(&args.dataset)?;
    let data = train_data_for(&dataset, &args.dataset, &model.channels)?;
    let trained = evaluate(&model, &data, model.alpha)?;
    let open = evaluate(&model, &data, 0.0)?;
    let kind = model.network.spec().kind.as_str();
    if let Some(out) = &predictions {
        // The source's description of its rows still holds for the predictions.
        let meta = mtdata_dataset::meta::Meta {
            predictions: Some(serde_json::json!({
                "run": args.run,
                "dataset": args.dataset,
                "alpha": model.alpha,
                "model": kind,
            })),
            ..dataset.meta.carried_over(false)
        };
        predictions_dataset(&dataset, &data, &trained, meta).write(out)?;
    }
    let mut out = std::io::stdout().lock();
    if args.json {
        let sequences: Vec<serde_json::Value> = trained
            .iter()
            .zip(&open)
            .map(|(t, o)| {
                serde_json::json!({
                    "sequence": t.sequence,
                    "trained_sequence": t.slow_init_row.is_some(),
                    "rmse": t.rmse,
                    "rmse_open_loop": o.rmse,
                    "rmse_data": t.rmse_data,
                    "rmse_data_open_loop": o.rmse_data,
                })
            })
            .collect();
        let mean = |f: fn(&mtdata_learner::SequenceEval) -> f64,
                    e: &[mtdata_learner::SequenceEval]| {
            e.iter().map(f).sum::<f64>() / e.len().max(1) as f64
        };
        let json = serde_json::json!({
            "model": kind,
            "alpha": model.alpha,
            "channels": model.channels,
            "sequences": sequences,
            "mean_rmse": mean(|e| e.rmse, &trained),
            "mean_rmse_open_loop": mean(|e| e.rmse, &open),
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&json)?)?;
        return Ok(());
    }
    writeln!(
        out,
        "{} on {} ({} channels); RMSE per element, model units [data units]",
        kind,
        args.dataset.display(),
        model.channels.len()
    )?;
    let width = trained
        .iter()
        .map(|e| e.sequence.len())
        .max()
        .unwrap_or(8)
        .max(8);
    writeln!(
        out,
        "  {:<width$}  {:>22}  {:>22}",
        "sequence",
        format!("alpha {}", model.alpha),
        "open loop (alpha 0)"
    )?;
    for (t, o) in trained.iter().zip(&open) {
        let note = if t.slow_init_row.is_none() {
            "  (not a training sequence: slow state 0)"
        } else {
            ""
        };
        writeln!(
            out,
            "  {:<width$}  {:>9.5} [{:>10.5}]  {:>9.5} [{:>10.5}]{note}",
            t.sequence, t.rmse, t.rmse_data, o.rmse, o.rmse_data
        )?;
    }
    Ok(())
}
