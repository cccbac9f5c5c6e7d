//! Recognition by analysis by synthesis: which command, given to the
//! network, best explains the observed motion?
//!
//! For every candidate the command channels are pinned to its values
//! (`Feed::Given`: the data only, not in the loss) and p is fitted to the
//! observed motion, starting from the best of p = 0 and the learned states
//! of the training sequences with that command, and held near its start by
//! a Gaussian prior (`RecognizeParams::prior`). Without the prior, p alone
//! can explain any motion: measured on a trained Case 2 MTRNN, held-out
//! verb accuracy fell from 100% with the prior at 1 to 61% without it,
//! because the network reads the command mostly through its slow state
//! rather than through the command inputs. The fits run in two rounds, so that 81 candidates cost
//! about ten fits rather than 81: every candidate gets a quarter of the
//! iterations from its best start, then the [`FINALISTS`] lowest continue
//! for the rest. A candidate that was not a finalist keeps its first-round
//! score, which is no lower than it would have reached.

use serde::Serialize;

use super::fit::best_start;
use super::{Observed, RecognizeParams, observe};
use crate::data::SequenceData;
use crate::error::{Error, Result};
use crate::masks::{Feed, Masks};
use crate::model::Model;

/// Candidates that get the whole iteration budget.
pub const FINALISTS: usize = 3;

/// One command to try.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Its values on the command channels (`RecognizeParams::hidden`, in
    /// that order), data units.
    pub values: Vec<f64>,
    /// Slow states to start the fit from besides p = 0, e.g. the learned
    /// states of the training sequences with this command.
    pub starts: Vec<Vec<f64>>,
}

/// The scores of every candidate for one sequence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CandidateScores {
    /// Observed-motion RMSE (model units, the channels in the loss) of the
    /// best fit for each candidate, in the order given.
    pub rmse: Vec<f64>,
    /// Index of the best candidate.
    pub best: usize,
    /// `1 - rmse[best] / rmse[runner-up]`, in [0, 1]: 0 when the runner-up
    /// explains the motion as well, near 1 when only the best one does.
    pub margin: f64,
    /// The fitted p of the best candidate.
    pub state: Vec<f64>,
    /// Frames observed.
    pub observed_frames: usize,
}

/// Scores every candidate for the first `params.observed` of `seq`.
/// `params.hidden` are the command channels.
pub fn recognize_candidates(
    model: &Model,
    seq: &SequenceData,
    params: &RecognizeParams,
    candidates: &[Candidate],
) -> Result<CandidateScores> {
    let obs = observe(model, seq, params)?;
    if params.hidden.is_empty() || candidates.is_empty() {
        return Err(Error::Analysis {
            problem: "candidate recognition needs command channels and at least one candidate"
                .to_owned(),
        });
    }
    if let Some(c) = candidates
        .iter()
        .find(|c| c.values.len() != params.hidden.len())
    {
        return Err(Error::Mismatch {
            what: "values of a candidate command",
            model: params.hidden.len().to_string(),
            data: c.values.len().to_string(),
        });
    }
    let net = &model.network;
    let d = model.channels.len();
    let masks = Masks::uniform(d, model.alpha).with(&params.hidden, Feed::Given);
    let mut ws = net.workspace(obs.x_obs.ncols());
    let first = params.iterations.div_ceil(4);
    let zero = vec![0.0; net.spec().sizes.slow];
    let mut fits = Vec::with_capacity(candidates.len());
    for c in candidates {
        let x = given(model, &obs, &params.hidden, &c.values);
        let mut starts = vec![zero.clone()];
        starts.extend(c.starts.iter().cloned());
        let fit = best_start(net, &mut ws, &x, &masks, &starts)?;
        let center = fit.best_state().to_vec();
        let mut fit = fit.with_prior(center, params.prior);
        fit.run(net, &mut ws, &x, &masks, first, params.lr)?;
        fits.push((fit, x));
    }
    let mut order: Vec<usize> = (0..fits.len()).collect();
    order.sort_by(|&a, &b| fits[a].0.best_loss().total_cmp(&fits[b].0.best_loss()));
    for &i in order.iter().take(FINALISTS) {
        let (fit, x) = &mut fits[i];
        fit.run(
            net,
            &mut ws,
            x,
            &masks,
            params.iterations - first,
            params.lr,
        )?;
    }
    let rmse: Vec<f64> = fits.iter().map(|(f, _)| f.best_loss().sqrt()).collect();
    let mut ranked: Vec<usize> = (0..rmse.len()).collect();
    ranked.sort_by(|&a, &b| rmse[a].total_cmp(&rmse[b]));
    let best = ranked[0];
    let margin = match ranked.get(1) {
        Some(&r) if rmse[r] > 0.0 && rmse[r].is_finite() => 1.0 - rmse[best] / rmse[r],
        Some(_) => 0.0,
        None => 1.0,
    };
    let state = fits[best].0.best_state().to_vec();
    Ok(CandidateScores {
        rmse,
        best,
        margin,
        state,
        observed_frames: obs.n_obs,
    })
}

/// The observed frames with the command channels set to `values` (data
/// units), in model units.
fn given(
    model: &Model,
    obs: &Observed,
    channels: &[usize],
    values: &[f64],
) -> nalgebra::DMatrix<f32> {
    let mut x = obs.x_obs.clone();
    for (&c, &v) in channels.iter().zip(values) {
        let m = model.normalization.to_model(c, v) as f32;
        x.row_mut(c).fill(m);
    }
    x
}
