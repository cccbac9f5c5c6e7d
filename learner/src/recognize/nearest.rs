//! Recognition by the nearest learned slow state: fit p to the observed
//! motion with the command hidden, then name the training sequence whose
//! learned p is nearest. The fit is multi-start: every learned state and
//! p = 0 are scored by one forward pass, and the [`STARTS`] best are
//! descended from; the lowest fit wins.

use serde::Serialize;

use super::batch::{FitJob, run_all};
use super::fit::ranked_starts;
use super::{RecognizeParams, learned_state, observe};
use crate::checkpoint::Model;
use crate::data::SequenceData;
use crate::error::{Error, Result};
use crate::masks::{Feed, Masks};

/// Starts descended from.
pub const STARTS: usize = 3;

/// The fitted state of one sequence and the learned state nearest to it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NearestState {
    /// The fitted p.
    pub state: Vec<f64>,
    /// Observed-motion RMSE of the fit (model units).
    pub rmse_observed: f64,
    /// The `slow_init` row (training sequence) whose p is nearest.
    pub row: usize,
    /// Euclidean distance from the fitted p to it.
    pub distance: f64,
    /// `1 - distance / (distance to the nearest state of another sequence
    /// with a different command)`, when `commands` were given.
    pub margin: Option<f64>,
    /// Frames observed.
    pub observed_frames: usize,
}

/// Fits p to the first `params.observed` of `seq` with `params.hidden`
/// hidden, and finds the nearest learned state. `commands`, one label per
/// training row when known, gives the margin to the nearest state of
/// another command.
pub fn recognize_nearest(
    model: &Model,
    seq: &SequenceData,
    params: &RecognizeParams,
    commands: Option<&[usize]>,
) -> Result<NearestState> {
    let obs = observe(model, seq, params)?;
    let net = &model.network;
    let rows = model.sequences.len();
    if rows == 0 {
        return Err(Error::Analysis {
            problem: "the model has no learned slow states (trained with setting `learn_slow_init=false`?)"
                .to_owned(),
        });
    }
    let d = model.channels.len();
    let masks = Masks::uniform(d, model.alpha).with(&params.hidden, Feed::Hidden);
    let learned: Vec<Vec<f64>> = (0..rows).map(|r| learned_state(model, r)).collect();
    let mut starts = vec![vec![0.0; net.spec().sizes.slow]];
    starts.extend(learned.iter().cloned());
    let mut fits = ranked_starts(net, &obs.x_obs, &masks, &starts)?;
    fits.truncate(STARTS);
    let mut jobs: Vec<FitJob<'_, '_>> = fits
        .iter_mut()
        .map(|fit| FitJob { x: &obs.x_obs, fit })
        .collect();
    run_all(net, &mut jobs, &masks, params.iterations, params.lr)?;
    fits.sort_by(|a, b| a.best_loss().total_cmp(&b.best_loss()));
    let fit = &fits[0];
    let state = fit.best_state().to_vec();
    let dist = |p: &[f64]| -> f64 {
        p.iter()
            .zip(&state)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let distances: Vec<f64> = learned.iter().map(|p| dist(p)).collect();
    let row = (0..rows)
        .min_by(|&a, &b| distances[a].total_cmp(&distances[b]))
        .unwrap_or(0);
    let margin = commands.and_then(|labels| {
        let other = (0..rows)
            .filter(|&r| labels.get(r) != labels.get(row))
            .map(|r| distances[r])
            .min_by(f64::total_cmp)?;
        Some(if other > 0.0 {
            1.0 - distances[row] / other
        } else {
            0.0
        })
    });
    Ok(NearestState {
        state,
        rmse_observed: fit.best_loss().sqrt(),
        row,
        distance: distances[row],
        margin,
        observed_frames: obs.n_obs,
    })
}
