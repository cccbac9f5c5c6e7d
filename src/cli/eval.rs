//! `mtdata eval`: per-sequence RMSE of a trained run on a dataset.

use std::io::Write;
use std::path::PathBuf;

use super::outputs::{self, Force};
use super::run_dir::RunOnData;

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
pub struct EvalArgs {
    #[command(flatten)]
    on: RunOnData,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Also write the predictions at the trained alpha, in data units, as a dataset.
    #[arg(long, value_name = "OUT.parquet")]
    predictions: Option<PathBuf>,
    #[command(flatten)]
    force: Force,
}

pub fn run(args: EvalArgs) -> anyhow::Result<()> {
    let path = args.on.dataset()?;
    let predictions = args
        .predictions
        .as_deref()
        .map(|out| outputs::parquet(out, &[&args.on.run, &path], args.force))
        .transpose()?;
    let (run, dataset) = args.on.open_at(&path)?;
    let eval = run.evaluate(&dataset, &path)?;
    if let Some(out) = &predictions {
        eval.predictions(&run, &dataset, &path).write(out)?;
    }
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(out, "{:#}", eval.to_json(&run))?;
        return Ok(());
    }
    let (model, kind, trained, open) = (&run.model, run.kind(), &eval.trained, &eval.open);
    writeln!(
        out,
        "{} on {} ({} channels); RMSE per element, model units [data units]",
        kind,
        path.display(),
        model.channels.len()
    )?;
    let width = trained
        .iter()
        .map(|e| e.sequence.len())
        .max()
        .unwrap_or(8)
        .max(8)
        .max(format!("mean of {}", trained.len()).len());
    writeln!(
        out,
        "  {:<width$}  {:>22}  {:>22}",
        "sequence",
        format!("alpha {}", model.alpha),
        "open loop (alpha 0)"
    )?;
    for (t, o) in trained.iter().zip(open) {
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
    if trained.len() > 1 {
        let m = eval.means();
        let label = format!("mean of {}", trained.len());
        writeln!(
            out,
            "  {label:<width$}  {:>9.5} [{:>10.5}]  {:>9.5} [{:>10.5}]",
            m.rmse, m.rmse_data, m.rmse_open_loop, m.rmse_data_open_loop,
        )?;
    }
    Ok(())
}
