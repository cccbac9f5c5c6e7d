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

use nalgebra::DMatrix;

use super::batch::{FitJob, losses_all, run_all_ticking};
use super::fit::Fit;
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
/// `params.hidden` are the command channels. ([`recognize_candidates_all`]
/// of one sequence.)
pub fn recognize_candidates(
    model: &Model,
    seq: &SequenceData,
    params: &RecognizeParams,
    candidates: &[Candidate],
) -> Result<CandidateScores> {
    let one = std::slice::from_ref(seq);
    let mut all = recognize_candidates_all(model, one, params, candidates, &|_, _| {})?;
    all.pop().ok_or_else(|| Error::Analysis {
        problem: "internal: no scores for the sequence".to_owned(),
    })
}

/// [`recognize_candidates`] of every sequence of `seqs`, all at once: every
/// (sequence, candidate, start) is a column of the same block passes
/// (`batch.rs`), so the fits of a round are matrix products over all of
/// them rather than one matrix-vector pass per fit. `progress(done,
/// total)` hears the fit iterations done so far, from any thread.
pub fn recognize_candidates_all(
    model: &Model,
    seqs: &[SequenceData],
    params: &RecognizeParams,
    candidates: &[Candidate],
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<CandidateScores>> {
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
    let obs: Vec<Observed> = seqs
        .iter()
        .map(|seq| observe(model, seq, params))
        .collect::<Result<_>>()?;
    // Each sequence's frames under each candidate, sequence-major.
    let xs: Vec<DMatrix<f32>> = obs
        .iter()
        .flat_map(|o| {
            candidates
                .iter()
                .map(|c| given(model, o, &params.hidden, &c.values))
        })
        .collect();
    let zero = vec![0.0; net.spec().sizes.slow];
    let starts: Vec<Vec<&[f64]>> = candidates
        .iter()
        .map(|c| {
            std::iter::once(&zero[..])
                .chain(c.starts.iter().map(|s| &s[..]))
                .collect()
        })
        .collect();
    // Every start of every (sequence, candidate): one forward pass each.
    let points: Vec<(&DMatrix<f32>, &[f64])> = xs
        .iter()
        .enumerate()
        .flat_map(|(k, x)| starts[k % candidates.len()].iter().map(move |p| (x, *p)))
        .collect();
    let losses = losses_all(net, &points, &masks)?;
    // The best start of each (sequence, candidate), the earlier on a tie.
    let mut at = 0;
    let mut fits: Vec<Fit> = Vec::with_capacity(xs.len());
    for k in 0..xs.len() {
        let ss = &starts[k % candidates.len()];
        let ls = &losses[at..at + ss.len()];
        at += ss.len();
        let best = (0..ss.len()).fold(0, |b, i| if ls[i] < ls[b] { i } else { b });
        let fit = Fit::new(ss[best].to_vec(), ls[best]);
        let center = fit.best_state().to_vec();
        fits.push(fit.with_prior(center, params.prior));
    }
    // Round one: every fit, a quarter of the iterations.
    let first = params.iterations.div_ceil(4);
    let total = xs.len() * first
        + seqs.len() * FINALISTS.min(candidates.len()) * (params.iterations - first);
    let done = std::sync::atomic::AtomicUsize::new(0);
    let tick = |n: usize| {
        let now = done.fetch_add(n, std::sync::atomic::Ordering::Relaxed) + n;
        progress(now.min(total), total);
    };
    let mut jobs: Vec<FitJob<'_, '_>> = fits
        .iter_mut()
        .zip(&xs)
        .map(|(fit, x)| FitJob { x, fit })
        .collect();
    run_all_ticking(net, &mut jobs, &masks, (first, params.lr), &tick)?;
    // Round two: each sequence's finalists, the rest.
    let nc = candidates.len();
    let mut finalists: Vec<FitJob<'_, '_>> = Vec::new();
    for seq_jobs in jobs.chunks_mut(nc) {
        let mut order: Vec<usize> = (0..nc).collect();
        order.sort_by(|&a, &b| {
            let (la, lb) = (seq_jobs[a].fit.best_loss(), seq_jobs[b].fit.best_loss());
            la.total_cmp(&lb)
        });
        order.truncate(FINALISTS);
        let chosen = seq_jobs
            .iter_mut()
            .enumerate()
            .filter(|(i, _)| order.contains(i));
        for (_, job) in chosen {
            finalists.push(FitJob {
                x: job.x,
                fit: &mut *job.fit,
            });
        }
    }
    let rest = params.iterations - first;
    run_all_ticking(net, &mut finalists, &masks, (rest, params.lr), &tick)?;
    drop(finalists);
    drop(jobs);
    Ok(fits
        .chunks(nc)
        .zip(&obs)
        .map(|(fits, o)| scores(fits, o.n_obs))
        .collect())
}

/// One sequence's scores from its candidates' fits.
fn scores(fits: &[Fit], observed_frames: usize) -> CandidateScores {
    let rmse: Vec<f64> = fits.iter().map(|f| f.best_loss().sqrt()).collect();
    let mut ranked: Vec<usize> = (0..rmse.len()).collect();
    ranked.sort_by(|&a, &b| rmse[a].total_cmp(&rmse[b]));
    let best = ranked[0];
    let margin = match ranked.get(1) {
        Some(&r) if rmse[r] > 0.0 && rmse[r].is_finite() => 1.0 - rmse[best] / rmse[r],
        Some(_) => 0.0,
        None => 1.0,
    };
    CandidateScores {
        rmse,
        best,
        margin,
        state: fits[best].best_state().to_vec(),
        observed_frames,
    }
}

/// The observed frames with the command channels set to `values` (data
/// units), in model units.
fn given(model: &Model, obs: &Observed, channels: &[usize], values: &[f64]) -> DMatrix<f32> {
    let mut x = obs.x_obs.clone();
    for (&c, &v) in channels.iter().zip(values) {
        let m = model.normalization.to_model(c, v) as f32;
        x.row_mut(c).fill(m);
    }
    x
}
