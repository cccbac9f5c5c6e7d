//! Recognition by error regression: weights frozen, only the slow initial
//! state p of a new sequence is fitted, by gradient descent (Adam on p) on
//! the loss over the first part of the sequence. The rest is then predicted
//! in closed loop from the fitted state, which measures how much of the
//! sequence the state captured.
//!
//! Hidden channels (the command) are not in the loss and are fed back from
//! the network's own predictions from the first step on (`Feed::Hidden`), so
//! whatever the network predicts for them comes from the other channels.

use nalgebra::DMatrix;
use serde::Serialize;

use crate::checkpoint::Model;
use crate::data::SequenceData;
use crate::error::{Error, Result};
use crate::eval::model_input;
use crate::masks::{Feed, Masks, SlowStart};

/// Settings of one recognition.
#[derive(Debug, Clone, PartialEq)]
pub struct RecognizeParams {
    /// Fraction of the frames observed (fitted on), in (0, 1]; at least two
    /// frames are always observed.
    pub observed: f64,
    /// Adam steps on p.
    pub iterations: usize,
    /// Adam's learning rate.
    pub lr: f64,
    /// Channels hidden from the network (not in the loss, fed back).
    pub hidden: Vec<usize>,
}

impl Default for RecognizeParams {
    /// Half observed, 300 Adam steps at 0.05, nothing hidden: p moves by at
    /// most ~lr per step, so 300 steps reach |p| ~ 15, beyond what training
    /// learns with tau_s = 20.
    fn default() -> Self {
        Self {
            observed: 0.5,
            iterations: 300,
            lr: 0.05,
            hidden: Vec::new(),
        }
    }
}

/// The result for one sequence. RMSEs are over the channels that are not
/// hidden: `observed` over predicted frames 1..n_obs-1, `rest` over frames
/// n_obs..T-1 (closed loop; `None` when everything was observed).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Recognition {
    /// Sequence id.
    pub sequence: String,
    /// The fitted slow initial state p.
    pub state: Vec<f64>,
    /// Frames observed.
    pub observed_frames: usize,
    /// Adam steps taken.
    pub iterations: usize,
    /// RMSE on the observed part, model units.
    pub rmse_observed: f64,
    /// RMSE on the rest, model units.
    pub rmse_rest: Option<f64>,
    /// The same, data units.
    pub rmse_observed_data: f64,
    /// The same, data units.
    pub rmse_rest_data: Option<f64>,
    /// Observed-part RMSE from p = 0 (the baseline), model units.
    pub zero_rmse_observed: f64,
    /// Rest RMSE from p = 0, model units.
    pub zero_rmse_rest: Option<f64>,
    /// Mean prediction of each hidden channel over frames 1..T-1, data units
    /// (the command the network read from the motion).
    pub hidden_mean_data: Vec<f64>,
    /// Predictions of frames 1..T-1 from the fitted state, `(T-1) x D`, data units.
    #[serde(skip)]
    pub predictions_data: DMatrix<f64>,
}

/// Fits p to the first `params.observed` of `seq` (data units, the model's channels).
pub fn recognize(
    model: &Model,
    seq: &SequenceData,
    params: &RecognizeParams,
) -> Result<Recognition> {
    let net = &model.network;
    let (t_len, d) = seq.values.shape();
    if d != model.channels.len() || t_len < 3 {
        return Err(Error::Analysis {
            problem: format!(
                "sequence `{}` is {t_len} frames x {d} channels; recognition needs at least 3 frames of the model's {} channels",
                seq.id,
                model.channels.len()
            ),
        });
    }
    if !(params.observed > 0.0 && params.observed <= 1.0) || params.lr <= 0.0 {
        return Err(Error::InvalidParam {
            field: "observed / lr",
            value: format!("{} / {}", params.observed, params.lr),
            allowed: "observed in (0, 1] and lr > 0",
        });
    }
    let n_obs = ((params.observed * t_len as f64).round() as usize).clamp(2, t_len);
    let x = model_input(model, &seq.values);
    let x_obs = x.columns(0, n_obs).into_owned();
    let fit_masks = Masks::uniform(d, model.alpha).with(&params.hidden, Feed::Hidden);
    let s = net.spec().sizes.slow;
    let mut ws = net.workspace(t_len);
    // Adam on p, in f64 (p is tiny); the passes run in the model's f32.
    let (b1, b2, eps) = (0.9f64, 0.999f64, 1e-8f64);
    let (mut m, mut v) = (vec![0.0; s], vec![0.0; s]);
    let mut p = vec![0.0f64; s];
    let mut best = (f64::INFINITY, p.clone());
    for step in 1..=params.iterations {
        let p32: Vec<f32> = p.iter().map(|&q| q as f32).collect();
        let loss =
            f64::from(net.forward_masked(&mut ws, &x_obs, SlowStart::State(&p32), &fit_masks)?);
        if loss < best.0 {
            best = (loss, p.clone());
        }
        net.backward_masked(&mut ws, &x_obs, None)?;
        let (bc1, bc2) = (1.0 - b1.powi(step as i32), 1.0 - b2.powi(step as i32));
        for (k, &g) in ws.slow_start_grad().iter().enumerate() {
            let g = f64::from(g);
            m[k] = b1 * m[k] + (1.0 - b1) * g;
            v[k] = b2 * v[k] + (1.0 - b2) * g * g;
            p[k] -= params.lr * (m[k] / bc1) / ((v[k] / bc2).sqrt() + eps);
        }
    }
    let p32: Vec<f32> = p.iter().map(|&q| q as f32).collect();
    let last =
        f64::from(net.forward_masked(&mut ws, &x_obs, SlowStart::State(&p32), &fit_masks)?);
    if last < best.0 {
        best = (last, p);
    }
    let state = best.1;
    // Full pass: tracking the observed part as during the fit, closed loop after.
    let full_masks = fit_masks.closed_from(n_obs);
    let fitted = full_pass(model, &mut ws, &x, &seq.values, &state, &full_masks, n_obs)?;
    let zero = full_pass(
        model,
        &mut ws,
        &x,
        &seq.values,
        &vec![0.0; s],
        &full_masks,
        n_obs,
    )?;
    let hidden_mean_data = params
        .hidden
        .iter()
        .map(|&c| fitted.predictions_data.column(c).mean())
        .collect();
    Ok(Recognition {
        sequence: seq.id.clone(),
        state,
        observed_frames: n_obs,
        iterations: params.iterations,
        rmse_observed: fitted.rmse.0,
        rmse_rest: fitted.rmse.1,
        rmse_observed_data: fitted.rmse_data.0,
        rmse_rest_data: fitted.rmse_data.1,
        zero_rmse_observed: zero.rmse.0,
        zero_rmse_rest: zero.rmse.1,
        hidden_mean_data,
        predictions_data: fitted.predictions_data,
    })
}

struct Pass {
    rmse: (f64, Option<f64>),
    rmse_data: (f64, Option<f64>),
    predictions_data: DMatrix<f64>,
}

/// One pass over the whole sequence from `state`, with RMSEs split at `n_obs`.
fn full_pass(
    model: &Model,
    ws: &mut crate::network::Workspace<f32>,
    x: &DMatrix<f32>,
    values: &DMatrix<f64>,
    state: &[f64],
    masks: &Masks,
    n_obs: usize,
) -> Result<Pass> {
    let p32: Vec<f32> = state.iter().map(|&q| q as f32).collect();
    model
        .network
        .forward_masked(ws, x, SlowStart::State(&p32), masks)?;
    let (t_len, d) = values.shape();
    let norm = &model.normalization;
    let predictions = DMatrix::from_fn(t_len - 1, d, |t, c| f64::from(ws.prediction(t + 1, c)));
    let predictions_data = norm.matrix_to_data(&predictions);
    let visible: Vec<usize> = (0..d)
        .filter(|&c| masks.feed.get(c) != Some(&Feed::Hidden))
        .collect();
    let rmse = |frames: std::ops::Range<usize>, data_units: bool| -> Option<f64> {
        let mut se = 0.0;
        let mut count = 0usize;
        for t in frames {
            for &c in &visible {
                let (y, target) = if data_units {
                    (predictions_data[(t - 1, c)], values[(t, c)])
                } else {
                    (predictions[(t - 1, c)], f64::from(x[(c, t)]))
                };
                se += (y - target).powi(2);
                count += 1;
            }
        }
        (count > 0).then(|| (se / count as f64).sqrt())
    };
    let obs = 1..n_obs;
    let rest = n_obs..t_len;
    Ok(Pass {
        rmse: (
            rmse(obs.clone(), false).unwrap_or(0.0),
            rmse(rest.clone(), false),
        ),
        rmse_data: (rmse(obs, true).unwrap_or(0.0), rmse(rest, true)),
        predictions_data,
    })
}
