//! The files of a run folder: where each lives, how a fresh run claims the
//! folder, how a checkpoint is saved so that a kill at any instant leaves a
//! run that resumes, and what `--resume` reads back. Shared by training
//! (CLI, `demo`, Python) and the commands that use a trained run.

use std::path::{Path, PathBuf};

use mtdata_learner::{
    Checkpoint, CurveRow, Model, SequenceEval, StopReason, TrainData, TrainParams, TrainState,
    Trainer, evaluate,
};
use mtdata_output::write_atomic;

use crate::analysis::source::{BEST_FILE, LAST_FILE, OLD_STATE_FILE};
use crate::error::{Error, Result};

/// Paths inside a run folder.
pub struct RunFiles {
    /// The folder.
    pub dir: PathBuf,
    /// The best weights.
    pub model: PathBuf,
    /// The last weights and the training state (the checkpoint).
    pub last: PathBuf,
    /// What older run folders kept for `--resume` instead of `last`.
    pub optimizer: PathBuf,
    /// The settings, `config.toml`.
    pub config: PathBuf,
    /// The loss curve, `curve.csv`.
    pub curve: PathBuf,
    /// The figures of the best and last weights, `metrics.json`.
    pub metrics: PathBuf,
}

impl RunFiles {
    /// The files of the run folder `dir`.
    pub fn new(dir: &Path) -> RunFiles {
        RunFiles {
            dir: dir.to_path_buf(),
            model: dir.join(BEST_FILE),
            last: dir.join(LAST_FILE),
            optimizer: dir.join(OLD_STATE_FILE),
            config: dir.join("config.toml"),
            curve: dir.join("curve.csv"),
            metrics: dir.join("metrics.json"),
        }
    }

    /// The files a run writes as it trains, which a fresh run must not mix
    /// with an older run's.
    fn trained(&self) -> [&PathBuf; 5] {
        [
            &self.model,
            &self.last,
            &self.optimizer,
            &self.curve,
            &self.metrics,
        ]
    }

    /// Refuses a folder that holds a run, unless `force`: checked before
    /// any data is read, and again by [`Self::prepare`].
    pub fn refuse_a_run(&self, force: bool) -> Result<()> {
        let held = self
            .trained()
            .into_iter()
            .chain([&self.config])
            .any(|p| p.exists());
        if held && !force && !self.last.exists() && !self.optimizer.exists() {
            return Err(Error::folder(format!(
                "{} holds a run that stopped before its first checkpoint, so there is nothing to resume; start it again with setting `force`, or pick another setting `output`",
                self.dir.display()
            )));
        }
        if held && !force {
            return Err(Error::folder(format!(
                "{} already holds a run; continue it with setting `resume={}`, replace it with setting `force`, or pick another setting `output`",
                self.dir.display(),
                self.dir.display()
            )));
        }
        Ok(())
    }

    /// Creates the folder for a fresh run. An existing run (even one killed
    /// before its first checkpoint) is kept unless `force`, which removes
    /// that run's files: only those, and all of them, so a stale checkpoint
    /// or curve can never be resumed with the new run's settings.
    pub fn prepare(&self, force: bool) -> Result<()> {
        self.refuse_a_run(force)?;
        std::fs::create_dir_all(&self.dir).map_err(|error| Error::Io {
            action: "create",
            path: self.dir.clone(),
            error,
        })?;
        if force {
            for path in self.trained().into_iter().filter(|p| p.exists()) {
                remove(path)?;
            }
        }
        Ok(())
    }

    /// The last model and the state to resume from: `last.safetensors`, or
    /// `model.safetensors` + `optimizer.safetensors` of an older run folder.
    /// Also the curve rows the checkpoint covers (later ones, written by a
    /// run killed before its next checkpoint, are dropped).
    pub fn load_resume(&self) -> Result<(Model, TrainState, Vec<CurveRow>)> {
        let rows = read_curve(&self.curve)?;
        if self.last.exists() {
            let Checkpoint { model, state } = Checkpoint::load(&self.last)?;
            let mut rows = rows;
            let covered = usize::try_from(state.curve_rows).unwrap_or(usize::MAX);
            if rows.len() < covered {
                return Err(Error::folder(format!(
                    "{} has {} rows but the checkpoint {} was saved after {covered}; restore curve.csv, or start a new run with setting `force`",
                    self.curve.display(),
                    rows.len(),
                    self.last.display()
                )));
            }
            rows.truncate(covered);
            return Ok((model, state, rows));
        }
        if self.optimizer.exists() {
            let model = Model::load(&self.model)?;
            let mut state = TrainState::load(&self.optimizer)?;
            state.curve_rows = rows.len() as u64;
            // An older folder's model.safetensors holds the last weights, so
            // the best weights are tracked from here on.
            return Ok((model, state, rows));
        }
        if self.config.exists() {
            return Err(Error::folder(format!(
                "{} has no checkpoint ({LAST_FILE}) to resume: it stopped before its first one; start it again with setting `output={}` and setting `force`",
                self.dir.display(),
                self.dir.display()
            )));
        }
        Err(Error::folder(format!(
            "{} is not a run folder (no {LAST_FILE}); give the folder `mtdata train -o` wrote",
            self.dir.display()
        )))
    }
}

/// Reads curve.csv; no file is no rows.
pub fn read_curve(path: &Path) -> Result<Vec<CurveRow>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let bytes = std::fs::read(path).map_err(|error| Error::Io {
        action: "read",
        path: path.to_path_buf(),
        error,
    })?;
    csv::Reader::from_reader(bytes.as_slice())
        .deserialize()
        .map(|row| {
            row.map_err(|e| Error::Curve {
                path: path.to_path_buf(),
                problem: e.to_string(),
            })
        })
        .collect()
}

/// Writes every row of the run to curve.csv.
pub fn write_curve(path: &Path, rows: &[CurveRow]) -> Result<()> {
    let curve_error = |e: csv::Error| Error::Curve {
        path: path.to_path_buf(),
        problem: e.to_string(),
    };
    let mut writer = csv::Writer::from_writer(Vec::new());
    for row in rows {
        writer.serialize(row).map_err(curve_error)?;
    }
    if rows.is_empty() {
        writer
            .write_record(["epoch", "sequence", "iterations", "loss", "rmse", "wall_ms"])
            .map_err(curve_error)?;
    }
    let bytes = writer
        .into_inner()
        .map_err(|e| curve_error(e.into_error().into()))?;
    write_atomic(path, &bytes)?;
    Ok(())
}

/// Per-sequence figures of one set of weights, at the trained alpha and in
/// open loop.
pub struct Evals {
    /// At the trained alpha.
    pub trained: Vec<SequenceEval>,
    /// In open loop (alpha 0).
    pub open: Vec<SequenceEval>,
}

impl Evals {
    /// Evaluates `model` on `data` both ways.
    pub fn of(model: &Model, data: &TrainData) -> Result<Evals> {
        Ok(Evals {
            trained: evaluate(model, data, model.alpha)?,
            open: evaluate(model, data, 0.0)?,
        })
    }

    /// Mean training loss (at the trained alpha) over the sequences.
    pub fn loss(&self) -> f64 {
        self.trained.iter().map(|s| s.loss).sum::<f64>() / self.trained.len().max(1) as f64
    }

    /// Per-sequence figures, as metrics.json lists them.
    #[must_use]
    pub fn json(&self) -> Vec<serde_json::Value> {
        self.trained
            .iter()
            .zip(&self.open)
            .map(|(t, o)| {
                serde_json::json!({
                    "sequence": t.sequence,
                    "rmse": t.rmse,
                    "rmse_open_loop": o.rmse,
                    "rmse_data": t.rmse_data,
                    "rmse_data_open_loop": o.rmse_data,
                })
            })
            .collect()
    }
}

/// The run's best and last weights, evaluated.
pub struct RunEvals {
    /// The best weights' (`model.safetensors`).
    pub best: Evals,
    /// The last weights' (`last.safetensors`).
    pub last: Evals,
}

/// Saves a checkpoint of a run, in progress (`stopped` is `None`) or
/// stopped, and returns it.
///
/// The order makes a kill at any instant harmless; each file is replaced
/// atomically, so none is ever half-written:
/// 1. curve.csv, every row so far. Killed after it, the folder has rows the
///    checkpoint (3) does not cover: `--resume` drops rows past the
///    checkpoint's `curve_rows`.
/// 2. model.safetensors, the best weights so far. Killed after it, it is
///    one checkpoint ahead of last.safetensors: weights the run did reach,
///    which the resumed run reaches again and writes again bit for bit.
/// 3. last.safetensors, the commit point. `--resume` reads only it (and
///    config.toml, written before training, and curve.csv, cut to it).
/// 4. metrics.json (see [`write_metrics`]), from 2 and 3. Killed before
///    it, the previous one stays until the next checkpoint.
/// 5. An older run folder's optimizer.safetensors, which 3 replaces, is
///    removed. Killed before that, `--resume` prefers 3.
pub fn save_checkpoint(
    files: &RunFiles,
    trainer: &Trainer,
    params: &TrainParams,
    curve: &[CurveRow],
    stopped: Option<StopReason>,
    data: &TrainData,
) -> Result<RunEvals> {
    let ck = trainer.checkpoint();
    write_curve(&files.curve, curve)?;
    ck.save_best(&files.model)?;
    ck.save(&files.last)?;
    let evals = write_metrics(files, params, &ck, trainer, stopped, data)?;
    if files.optimizer.exists() {
        remove(&files.optimizer)?;
    }
    Ok(evals)
}

/// metrics.json: for the best and the last weights, the training loss,
/// the GD step they were reached at and the per-sequence RMSE (model and
/// data units) at the trained alpha and in open loop; the cost of a GD
/// step; and why training stopped (`stopped`: reason and GD steps, null
/// while it runs).
pub fn write_metrics(
    files: &RunFiles,
    params: &TrainParams,
    ck: &Checkpoint,
    trainer: &Trainer,
    stopped: Option<StopReason>,
    data: &TrainData,
) -> Result<RunEvals> {
    let state = &ck.state;
    let finished = stopped.is_some_and(|s| s != StopReason::Interrupted);
    let steps = state.optimizer.step;
    let evals = RunEvals {
        best: Evals::of(&trainer.best_model(), data)?,
        last: Evals::of(&ck.model, data)?,
    };
    let mark = state.best.as_ref().map(|b| b.mark());
    let json = serde_json::json!({
        "model": params.model.as_str(),
        "alpha": params.alpha,
        "finished": finished,
        "stopped": stopped.map(|s| serde_json::json!({"reason": s.as_str(), "step": steps})),
        "gd_steps": steps,
        "wall_ms": state.wall_ms,
        "ms_per_gd_step": if steps > 0 { state.wall_ms / steps as f64 } else { 0.0 },
        "best": {
            "file": BEST_FILE,
            // What chose them (see `mtdata_learner::train`); null before
            // any finite loss, when the file holds the last weights.
            "loss": mark.map(|m| m.loss),
            "gd_step": mark.map(|m| m.step),
            "epoch": mark.and_then(|m| m.epoch),
            "sequences": evals.best.json(),
        },
        "last": {
            "file": LAST_FILE,
            "loss": evals.last.loss(),
            "gd_step": steps,
            "sequences": evals.last.json(),
        },
    });
    write_atomic(&files.metrics, format!("{json:#}").as_bytes())?;
    Ok(evals)
}

fn remove(path: &Path) -> Result<()> {
    std::fs::remove_file(path).map_err(|error| Error::Io {
        action: "remove",
        path: path.to_path_buf(),
        error,
    })
}
