//! Recognition by error regression: weights frozen, only the slow initial
//! state p of a new sequence is fitted, by gradient descent (Adam on p) on
//! the loss over the first part of the sequence. The rest is then predicted
//! in closed loop from the fitted state, which measures how much of the
//! sequence the state captured.
//!
//! Three ways to read the command of a demonstration from its motion:
//!
//! - [`recognize_candidates`] (analysis by synthesis): for each candidate
//!   command, pin the command channels to it (`Feed::Given`), fit p to the
//!   observed motion, and score by the remaining error; the best-scoring
//!   candidate is the answer and its margin to the runner-up a confidence;
//! - [`recognize_nearest`]: fit p with the command hidden, from 0 and from
//!   the best-fitting learned training states, and name the nearest learned
//!   state; its training sequence's command is the answer;
//! - [`recognize`] (`output`): fit p from 0 with the command channels hidden
//!   (`Feed::Hidden`: not in the loss, fed back from the network's own
//!   predictions from the first step on), and read the mean predicted
//!   command. With the command hidden the network's command outputs drift
//!   to their training mean, so this is kept as the reference, not used.
//!
//! [`RawNearest`] is the baseline that uses no model: the nearest training
//! sequence by the raw observed motion.

use nalgebra::DMatrix;
use serde::Serialize;

use crate::data::SequenceData;
use crate::error::{Error, Result};
use crate::eval::model_input;
use crate::masks::{Feed, Masks, SlowStart};
use crate::model::Model;
use crate::pass::Workspace;

mod batch;
mod candidates;
mod fit;
mod nearest;
mod raw;

pub use candidates::{Candidate, CandidateScores, recognize_candidates, recognize_candidates_all};
pub use nearest::{NearestState, recognize_nearest};
pub use raw::{POINTS as RAW_POINTS, RawNearest, resample};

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
    /// Candidates only: weight of the prior `prior * |p - start|^2` added to
    /// the loss, which keeps a candidate's fit near the learned state it
    /// starts from (0: a free fit).
    pub prior: f64,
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
            prior: 1.0,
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

/// A sequence checked against the model and `params`, in model units, with
/// the part that is observed.
pub(crate) struct Observed {
    /// Frames observed (fitted on).
    pub n_obs: usize,
    /// The whole sequence, `D x T`, model units.
    pub x: DMatrix<f32>,
    /// Its first `n_obs` frames.
    pub x_obs: DMatrix<f32>,
}

/// Checks `seq` and `params` and converts `seq` to model units.
pub(crate) fn observe(
    model: &Model,
    seq: &SequenceData,
    params: &RecognizeParams,
) -> Result<Observed> {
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
    let checks = [
        (
            "observed",
            params.observed,
            params.observed > 0.0 && params.observed <= 1.0,
            "a fraction in (0, 1], e.g. 0.5 for the first half (a fraction, not a percentage)",
        ),
        (
            "lr",
            params.lr,
            params.lr > 0.0 && params.lr.is_finite(),
            "a number > 0, e.g. 0.05",
        ),
        (
            "prior",
            params.prior,
            params.prior >= 0.0 && params.prior.is_finite(),
            "a number >= 0 (0: a free fit)",
        ),
    ];
    if let Some(&(field, value, _, allowed)) = checks.iter().find(|c| !c.2) {
        return Err(Error::InvalidParam {
            field,
            value: value.to_string(),
            allowed,
        });
    }
    if let Some(&c) = params.hidden.iter().find(|&&c| c >= d) {
        return Err(Error::InvalidParam {
            field: "hidden channels",
            value: c.to_string(),
            allowed: "indices of the model's channels",
        });
    }
    let n_obs = observed_frames(params.observed, t_len);
    let x = model_input(model, &seq.values);
    let x_obs = x.columns(0, n_obs).into_owned();
    Ok(Observed { n_obs, x, x_obs })
}

/// Frames observed of a `t_len`-frame sequence: the fraction, rounded, and
/// at least two.
pub fn observed_frames(observed: f64, t_len: usize) -> usize {
    ((observed * t_len as f64).round() as usize).clamp(2, t_len)
}

/// The learned slow initial state p of training sequence `row`.
pub fn learned_state(model: &Model, row: usize) -> Vec<f64> {
    let net = &model.network;
    (0..net.spec().sizes.slow)
        .map(|k| f64::from(net.slow_init_at(row, k)))
        .collect()
}

/// Fits p to the first `params.observed` of `seq` (data units, the model's
/// channels) with the hidden channels fed back, from p = 0: the state the
/// `output` method reads the command from.
pub fn recognize(
    model: &Model,
    seq: &SequenceData,
    params: &RecognizeParams,
) -> Result<Recognition> {
    let net = &model.network;
    let obs = observe(model, seq, params)?;
    let d = model.channels.len();
    let fit_masks = Masks::uniform(d, model.alpha).with(&params.hidden, Feed::Hidden);
    let s = net.spec().sizes.slow;
    let mut ws = net.workspace(seq.values.nrows());
    let zero = vec![0.0f64; s];
    let mut fit = fit::Fit::new(zero, f64::INFINITY);
    fit.run(net, &obs.x_obs, &fit_masks, params.iterations, params.lr)?;
    let state = fit.best_state().to_vec();
    describe(model, seq, params, &mut ws, &obs, state)
}

/// The full-sequence figures of a fitted `state`: tracking the observed
/// part as during the fit, closed loop after, and the same from p = 0.
pub(crate) fn describe(
    model: &Model,
    seq: &SequenceData,
    params: &RecognizeParams,
    ws: &mut Workspace<f32>,
    obs: &Observed,
    state: Vec<f64>,
) -> Result<Recognition> {
    let d = model.channels.len();
    let s = model.network.spec().sizes.slow;
    let n_obs = obs.n_obs;
    let fit_masks = Masks::uniform(d, model.alpha).with(&params.hidden, Feed::Hidden);
    let full_masks = fit_masks.closed_from(n_obs);
    let fitted = full_pass(model, ws, &obs.x, &seq.values, &state, &full_masks, n_obs)?;
    let zero = full_pass(
        model,
        ws,
        &obs.x,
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

struct FitPass {
    rmse: (f64, Option<f64>),
    rmse_data: (f64, Option<f64>),
    predictions_data: DMatrix<f64>,
}

/// One pass over the whole sequence from `state`, with RMSEs split at `n_obs`.
fn full_pass(
    model: &Model,
    ws: &mut Workspace<f32>,
    x: &DMatrix<f32>,
    values: &DMatrix<f64>,
    state: &[f64],
    masks: &Masks,
    n_obs: usize,
) -> Result<FitPass> {
    let p32: Vec<f32> = state.iter().map(|&q| q as f32).collect();
    model
        .network
        .forward_masked(ws, x, SlowStart::State(&p32), masks)?;
    let (t_len, d) = values.shape();
    let norm = &model.normalization;
    let predictions = DMatrix::from_fn(t_len - 1, d, |t, c| f64::from(ws.prediction(t + 1, c)));
    let predictions_data = norm.matrix_to_data(&predictions);
    let visible: Vec<usize> = (0..d)
        .filter(|&c| masks.feed.get(c).is_none_or(|f| f.in_loss()))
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
    Ok(FitPass {
        rmse: (
            rmse(obs.clone(), false).unwrap_or(0.0),
            rmse(rest.clone(), false),
        ),
        rmse_data: (rmse(obs, true).unwrap_or(0.0), rmse(rest, true)),
        predictions_data,
    })
}
