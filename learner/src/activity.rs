//! Cf and Cs activations of a trained model over a dataset, step by step:
//! what the paper's Figs. 4, 5, 10 and 11 plot.

use nalgebra::DMatrix;

use crate::data::TrainData;
use crate::error::Result;
use crate::eval::{check_data, model_input};
use crate::model::Model;

/// One sequence's context activity, `T` rows: row `k` is the state from
/// which frame `k` is predicted, so row 0 is the initial state (Cf 0, Cs
/// `tanh p`) and row `k >= 1` the state after consuming frame `k - 1`.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceActivity {
    /// Sequence id.
    pub sequence: String,
    /// Its `slow_init` row, when a training sequence (else p = 0).
    pub slow_init_row: Option<usize>,
    /// Cf, `T x F`.
    pub fast: DMatrix<f64>,
    /// Cs, `T x S`.
    pub slow: DMatrix<f64>,
}

/// Runs `model` over every sequence of `data` at mixing ratio `alpha` (as
/// [`crate::evaluate`] does) and keeps the context states.
pub fn activity(model: &Model, data: &TrainData, alpha: f64) -> Result<Vec<SequenceActivity>> {
    check_data(model, data)?;
    let net = &model.network;
    let sizes = net.spec().sizes;
    let mut ws = net.workspace(data.max_len());
    data.sequences
        .iter()
        .map(|s| {
            let row = model.sequences.iter().position(|id| *id == s.id);
            let x = model_input(model, &s.values);
            net.forward(&mut ws, &x, row, alpha as f32)?;
            let t_len = s.values.nrows();
            let fast = DMatrix::from_fn(t_len, sizes.fast, |k, i| {
                f64::from(ws.fast_state(k).get(i).copied().unwrap_or(f32::NAN))
            });
            let slow = DMatrix::from_fn(t_len, sizes.slow, |k, i| {
                f64::from(ws.slow_state(k).get(i).copied().unwrap_or(f32::NAN))
            });
            Ok(SequenceActivity {
                sequence: s.id.clone(),
                slow_init_row: row,
                fast,
                slow,
            })
        })
        .collect()
}
