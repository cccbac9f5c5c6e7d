//! Adam on the slow start p of one sequence, weights frozen: the descent
//! every recognition method runs. A [`Fit`] can be continued, so a method
//! can screen many starts or candidates briefly and refine the best ones.

use nalgebra::DMatrix;

use crate::error::Result;
use crate::masks::Masks;
use crate::network::Network;

/// Adam's moment decays and epsilon (the usual defaults), in f64: p is tiny.
const B1: f64 = 0.9;
const B2: f64 = 0.999;
const EPS: f64 = 1e-8;

/// One descent on p: its position, Adam's moments and the best point seen.
#[derive(Debug, Clone)]
pub(crate) struct Fit {
    p: Vec<f64>,
    m: Vec<f64>,
    v: Vec<f64>,
    steps: usize,
    best_loss: f64,
    best: Vec<f64>,
    /// A Gaussian prior on p: the loss adds `weight * |p - center|^2`.
    prior: Option<(Vec<f64>, f64)>,
}

impl Fit {
    /// A descent starting at `start`, whose loss `start_loss` is known.
    pub(crate) fn new(start: Vec<f64>, start_loss: f64) -> Self {
        let s = start.len();
        Self {
            best: start.clone(),
            best_loss: if start_loss.is_finite() {
                start_loss
            } else {
                f64::INFINITY
            },
            p: start,
            m: vec![0.0; s],
            v: vec![0.0; s],
            steps: 0,
            prior: None,
        }
    }

    /// Adds `weight * |p - center|^2` to the loss from now on (the start's
    /// loss had none: the prior is 0 there when `center` is the start).
    pub(crate) fn with_prior(mut self, center: Vec<f64>, weight: f64) -> Self {
        if weight > 0.0 {
            self.prior = Some((center, weight));
        }
        self
    }

    fn prior_term(&self) -> f64 {
        self.prior.as_ref().map_or(0.0, |(c, w)| {
            w * self
                .p
                .iter()
                .zip(c)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
        })
    }

    /// `iterations` more Adam steps at rate `lr`, then one forward pass at
    /// the final point; keeps the lowest loss seen (a non-finite one never).
    /// (One fit is a block of one column of [`super::batch::run_all`]: the
    /// one-sequence pass's bits.)
    pub(crate) fn run(
        &mut self,
        net: &Network<f32>,
        x: &DMatrix<f32>,
        masks: &Masks,
        iterations: usize,
        lr: f64,
    ) -> Result<()> {
        let mut jobs = [super::batch::FitJob { x, fit: self }];
        super::batch::run_all(net, &mut jobs, masks, iterations, lr)
    }

    /// The point the next pass is at.
    pub(crate) fn point(&self) -> &[f64] {
        &self.p
    }

    /// Takes the masked loss of a pass at [`Self::point`]: the prior is
    /// added, and the lowest total kept.
    pub(crate) fn observe(&mut self, loss: f64) {
        let loss = loss + self.prior_term();
        self.keep(loss);
    }

    /// One Adam step at rate `lr` from the pass's gradient on p (the
    /// prior's added here).
    pub(crate) fn step(&mut self, grad: &[f32], lr: f64) {
        self.steps += 1;
        let k = self.steps as i32;
        let (bc1, bc2) = (1.0 - B1.powi(k), 1.0 - B2.powi(k));
        for (i, &g) in grad.iter().enumerate() {
            let prior = self
                .prior
                .as_ref()
                .map_or(0.0, |(c, w)| 2.0 * w * (self.p[i] - c[i]));
            let g = f64::from(g) + prior;
            self.m[i] = B1 * self.m[i] + (1.0 - B1) * g;
            self.v[i] = B2 * self.v[i] + (1.0 - B2) * g * g;
            self.p[i] -= lr * (self.m[i] / bc1) / ((self.v[i] / bc2).sqrt() + EPS);
        }
    }

    fn keep(&mut self, loss: f64) {
        if loss < self.best_loss {
            self.best_loss = loss;
            self.best.clone_from(&self.p);
        }
    }

    /// The lowest loss seen.
    pub(crate) fn best_loss(&self) -> f64 {
        self.best_loss
    }

    /// Where it was seen.
    pub(crate) fn best_state(&self) -> &[f64] {
        &self.best
    }
}

/// A fresh [`Fit`] at every start, lowest loss first (ties keep the order).
/// `starts` must not be empty.
pub(crate) fn ranked_starts(
    net: &Network<f32>,
    x: &DMatrix<f32>,
    masks: &Masks,
    starts: &[Vec<f64>],
) -> Result<Vec<Fit>> {
    let points: Vec<(&DMatrix<f32>, &[f64])> = starts.iter().map(|p| (x, &p[..])).collect();
    let losses = super::batch::losses_all(net, &points, masks)?;
    let mut fits: Vec<Fit> = starts
        .iter()
        .zip(losses)
        .map(|(p, l)| Fit::new(p.clone(), l))
        .collect();
    fits.sort_by(|a, b| a.best_loss().total_cmp(&b.best_loss()));
    Ok(fits)
}
