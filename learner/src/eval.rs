//! Evaluation: per-sequence loss and RMSE at a given alpha, and the
//! predictions, in model and data units.

use nalgebra::DMatrix;
use serde::Serialize;

use crate::data::TrainData;
use crate::error::{Error, Result};
use crate::model::Model;

/// One sequence's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SequenceEval {
    /// Sequence id.
    pub sequence: String,
    /// Its `slow_init` row when it was a training sequence; otherwise the
    /// slow initial state is 0.
    pub slow_init_row: Option<usize>,
    /// MSE in model units (the training loss).
    pub loss: f64,
    /// `sqrt(loss)`, model units.
    pub rmse: f64,
    /// RMSE of the predictions in data units (after inverting the
    /// normalisation).
    pub rmse_data: f64,
    /// Predictions of steps 1..T-1, `(T-1) x D`, model units (row `t - 1` is
    /// step `t`; step 0 is input only).
    #[serde(skip)]
    pub predictions: DMatrix<f64>,
    /// The same in data units.
    #[serde(skip)]
    pub predictions_data: DMatrix<f64>,
}

/// Runs `model` over every sequence of `data` at mixing ratio `alpha`
/// (0: open loop / teacher forcing; `model.alpha`: as trained). The channels
/// must be the model's, in the same order.
pub fn evaluate(model: &Model, data: &TrainData, alpha: f64) -> Result<Vec<SequenceEval>> {
    check_data(model, data)?;
    if !(0.0..=1.0).contains(&alpha) {
        return Err(Error::InvalidParam {
            field: "alpha",
            value: alpha.to_string(),
            allowed: "in [0, 1]",
        });
    }
    let net = &model.network;
    let norm = &model.normalization;
    let mut ws = net.workspace(data.max_len());
    data.sequences
        .iter()
        .map(|s| {
            let row = model.sequences.iter().position(|id| *id == s.id);
            let (t_len, d) = s.values.shape();
            let x = model_input(model, &s.values);
            let loss = f64::from(net.forward(&mut ws, &x, row, alpha as f32)?);
            let predictions =
                DMatrix::from_fn(t_len - 1, d, |t, c| f64::from(ws.prediction(t + 1, c)));
            let predictions_data = norm.matrix_to_data(&predictions);
            let se: f64 = (0..t_len - 1)
                .flat_map(|t| (0..d).map(move |c| (t, c)))
                .map(|(t, c)| (predictions_data[(t, c)] - s.values[(t + 1, c)]).powi(2))
                .sum();
            Ok(SequenceEval {
                sequence: s.id.clone(),
                slow_init_row: row,
                loss,
                rmse: loss.sqrt(),
                rmse_data: (se / ((t_len - 1) * d) as f64).sqrt(),
                predictions,
                predictions_data,
            })
        })
        .collect()
}

/// `data` is valid and has the model's channels, in the same order.
pub(crate) fn check_data(model: &Model, data: &TrainData) -> Result<()> {
    data.validate()?;
    if data.channels != model.channels {
        return Err(Error::Mismatch {
            what: "channels",
            model: format!("{:?}", model.channels),
            data: format!("{:?}", data.channels),
        });
    }
    Ok(())
}

/// A `T x D` data-unit recording as the network's `D x T` model-unit input.
pub(crate) fn model_input(model: &Model, values: &DMatrix<f64>) -> DMatrix<f32> {
    let norm = &model.normalization;
    let (t_len, d) = values.shape();
    DMatrix::from_fn(d, t_len, |c, t| norm.to_model(c, values[(t, c)]) as f32)
}
