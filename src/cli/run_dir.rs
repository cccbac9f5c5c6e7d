//! The files of a run folder, shared by `train` and `eval`.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use mtdata::analysis::source::RunSource;
use mtdata::dataset::Dataset;
use mtdata_learner::checkpoint::write_atomic;
use mtdata_learner::{
    CurveRow, SequenceEval, TrainData, TrainParams, TrainReport, TrainState, Trainer, evaluate,
};

/// Paths inside a run folder.
pub struct RunFiles {
    pub dir: PathBuf,
    pub model: PathBuf,
    pub optimizer: PathBuf,
    pub config: PathBuf,
    pub curve: PathBuf,
    pub metrics: PathBuf,
}

impl RunFiles {
    pub fn new(dir: &Path) -> RunFiles {
        RunFiles {
            dir: dir.to_path_buf(),
            model: dir.join("model.safetensors"),
            optimizer: dir.join("optimizer.safetensors"),
            config: dir.join("config.toml"),
            curve: dir.join("curve.csv"),
            metrics: dir.join("metrics.json"),
        }
    }

    /// Creates the folder for a fresh run; an existing run is kept unless `force`.
    pub fn prepare(&self, force: bool) -> anyhow::Result<()> {
        if self.model.exists() && !force {
            bail!(
                "{} already holds a run; continue it with --resume {}, replace it with --force, or pick another -o",
                self.dir.display(),
                self.dir.display()
            );
        }
        std::fs::create_dir_all(&self.dir)
            .with_context(|| format!("cannot create {}", self.dir.display()))?;
        if force && self.curve.exists() {
            std::fs::remove_file(&self.curve)
                .with_context(|| format!("cannot replace {}", self.curve.display()))?;
        }
        Ok(())
    }
}

/// Writes `rows` to curve.csv, after the existing rows when `append`.
pub fn write_curve(path: &Path, rows: &[CurveRow], append: bool) -> anyhow::Result<()> {
    let mut all: Vec<CurveRow> = Vec::new();
    if append && path.exists() {
        let mut reader = csv::Reader::from_path(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        for row in reader.deserialize() {
            all.push(row.with_context(|| format!("malformed row in {}", path.display()))?);
        }
    }
    all.extend_from_slice(rows);
    let mut writer = csv::Writer::from_writer(Vec::new());
    for row in &all {
        writer.serialize(row)?;
    }
    if all.is_empty() {
        writer.write_record(["epoch", "sequence", "iterations", "loss", "rmse", "wall_ms"])?;
    }
    let bytes = writer.into_inner().context("writing curve.csv")?;
    write_atomic(path, &bytes)?;
    Ok(())
}

/// metrics.json: the final per-sequence RMSE (model and data units) at the
/// trained alpha and in open loop, and the cost of a GD step.
pub fn write_metrics(
    files: &RunFiles,
    params: &TrainParams,
    trained: &[SequenceEval],
    open: &[SequenceEval],
    state: &TrainState,
    finished: bool,
) -> anyhow::Result<()> {
    let steps = state.optimizer.step;
    let sequences: Vec<serde_json::Value> = trained
        .iter()
        .zip(open)
        .map(|(t, o)| {
            serde_json::json!({
                "sequence": t.sequence,
                "rmse": t.rmse,
                "rmse_open_loop": o.rmse,
                "rmse_data": t.rmse_data,
                "rmse_data_open_loop": o.rmse_data,
            })
        })
        .collect();
    let json = serde_json::json!({
        "model": params.model.as_str(),
        "alpha": params.alpha,
        "finished": finished,
        "gd_steps": steps,
        "wall_ms": state.wall_ms,
        "ms_per_gd_step": if steps > 0 { state.wall_ms / steps as f64 } else { 0.0 },
        "sequences": sequences,
    });
    write_atomic(
        &files.metrics,
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    Ok(())
}

/// Saves a run after `Trainer::run` returned: the model, the optimizer state,
/// the curve (after earlier rows when `append`), source.json (so generate,
/// recognize and plot find the dataset and its vocab) and metrics.json from
/// an evaluation at the trained alpha and in open loop, which it returns.
#[allow(clippy::too_many_arguments)]
pub fn save_run(
    files: &RunFiles,
    trainer: &Trainer,
    params: &TrainParams,
    report: &TrainReport,
    append: bool,
    data: &TrainData,
    dataset: &Dataset,
    dataset_path: &Path,
) -> anyhow::Result<(Vec<SequenceEval>, Vec<SequenceEval>)> {
    let model = trainer.model();
    model.save(&files.model)?;
    trainer.state().save(&files.optimizer)?;
    write_curve(&files.curve, &report.curve, append)?;
    RunSource::of(dataset, dataset_path).save(&files.dir)?;
    let trained = evaluate(&model, data, model.alpha)?;
    let open = evaluate(&model, data, 0.0)?;
    write_metrics(
        files,
        params,
        &trained,
        &open,
        trainer.state(),
        report.finished,
    )?;
    Ok((trained, open))
}
