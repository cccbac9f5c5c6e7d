//! Per-sequence error of a run on a dataset, its predictions as a dataset,
//! and predictions for one array of frames.

use std::path::Path;

use mtdata_dataset::dataset::Dataset;
use mtdata_dataset::meta::Meta;
use mtdata_learner::{SequenceData, SequenceEval, TrainData, evaluate};
use nalgebra::DMatrix;

use super::Run;
use crate::error::{Error, Result};
use crate::learn::{predictions_dataset, train_data_for};

/// A run evaluated on a dataset, at the trained alpha and in open loop.
pub struct Evaluation {
    /// The dataset's sequences over the model's channels.
    pub data: TrainData,
    /// At the trained alpha (with predictions).
    pub trained: Vec<SequenceEval>,
    /// In open loop, alpha 0.
    pub open: Vec<SequenceEval>,
}

impl Run {
    /// Evaluates the run on `dataset` (read from `path`, which names errors).
    /// Training sequences start from their learned slow state, others from 0.
    pub fn evaluate(&self, dataset: &Dataset, path: &Path) -> Result<Evaluation> {
        let data = train_data_for(dataset, path, &self.model.channels)?;
        Ok(Evaluation {
            trained: evaluate(&self.model, &data, self.model.alpha)?,
            open: evaluate(&self.model, &data, 0.0)?,
            data,
        })
    }

    /// Predictions for `values` (T x D frames over the model's channels,
    /// data units), in data units and aligned as `mtdata eval
    /// --predictions` writes them: row 0 is the input's first frame, row t
    /// the prediction of frame t. `sequence` names a training sequence whose
    /// learned slow state starts it (else 0); `alpha` defaults to the
    /// trained one.
    pub fn predict(
        &self,
        values: DMatrix<f64>,
        sequence: Option<&str>,
        alpha: Option<f64>,
    ) -> Result<DMatrix<f64>> {
        let id = match sequence {
            Some(id) if !self.model.sequences.iter().any(|s| s == id) => {
                return Err(Error::analysis(format!(
                    "`{id}` is not a training sequence of {} (they are {})",
                    self.dir.display(),
                    mtdata_output::message::list(
                        &self.model.sequences,
                        mtdata_output::message::LIST_MAX
                    )
                )));
            }
            Some(id) => id.to_owned(),
            // No training sequence has an empty id, so this starts from 0.
            None => String::new(),
        };
        let data = TrainData {
            channels: self.model.channels.clone(),
            sequences: vec![SequenceData { id, values }],
        };
        let alpha = alpha.unwrap_or(self.model.alpha);
        let evals = evaluate(&self.model, &data, alpha)?;
        let (s, e) = (&data.sequences[0], &evals[0]);
        let mut out = s.values.clone();
        for t in 1..out.nrows() {
            out.row_mut(t).copy_from(&e.predictions_data.row(t - 1));
        }
        Ok(out)
    }
}

impl Evaluation {
    /// The predictions at the trained alpha as a dataset in `source`'s
    /// schema, recording which run, dataset and weights made them.
    pub fn predictions(&self, run: &Run, source: &Dataset, source_path: &Path) -> Dataset {
        // The source's description of its rows still holds for the predictions.
        let meta = Meta {
            predictions: Some(serde_json::json!({
                "run": run.dir,
                "dataset": source_path,
                "alpha": run.model.alpha,
                "model": run.kind(),
            })),
            ..source.meta.carried_over(false)
        };
        predictions_dataset(source, &self.data, &self.trained, meta)
    }

    /// What `mtdata eval --json` prints.
    pub fn to_json(&self, run: &Run) -> serde_json::Value {
        let sequences: Vec<serde_json::Value> = self
            .trained
            .iter()
            .zip(&self.open)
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
        let m = self.means();
        serde_json::json!({
            "model": run.kind(),
            "alpha": run.model.alpha,
            "channels": run.model.channels,
            "sequences": sequences,
            "mean_rmse": m.rmse,
            "mean_rmse_open_loop": m.rmse_open_loop,
            "mean_rmse_data": m.rmse_data,
            "mean_rmse_data_open_loop": m.rmse_data_open_loop,
        })
    }

    /// The RMSEs averaged over the sequences (0 without any): what the
    /// JSON's `mean_*` keys and the table's mean row show.
    pub fn means(&self) -> MeanRmse {
        let mean = |e: &[SequenceEval], f: fn(&SequenceEval) -> f64| {
            e.iter().map(f).sum::<f64>() / e.len().max(1) as f64
        };
        MeanRmse {
            rmse: mean(&self.trained, |s| s.rmse),
            rmse_data: mean(&self.trained, |s| s.rmse_data),
            rmse_open_loop: mean(&self.open, |s| s.rmse),
            rmse_data_open_loop: mean(&self.open, |s| s.rmse_data),
        }
    }
}

/// The root mean square of `values` (0 without any): one figure for many
/// sequences' RMSEs, which is the RMSE over all their elements when the
/// sequences are equally long.
pub fn root_mean_square(values: impl IntoIterator<Item = f64>) -> f64 {
    let (sum, n) = values
        .into_iter()
        .fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (sum / n.max(1) as f64).sqrt()
}

/// [`Evaluation::means`]: mean RMSE per sequence, model and data units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanRmse {
    /// At the trained alpha, model units.
    pub rmse: f64,
    /// At the trained alpha, data units.
    pub rmse_data: f64,
    /// Open loop, model units.
    pub rmse_open_loop: f64,
    /// Open loop, data units.
    pub rmse_data_open_loop: f64,
}
