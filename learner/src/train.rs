//! Training loops: the paper's Algorithm 1 and the full-batch schedule,
//! resumable at any GD step.

use std::ops::ControlFlow;
use std::time::Instant;

use nalgebra::DMatrix;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::checkpoint::Model;
use crate::data::TrainData;
use crate::error::{Error, Result};
use crate::layout::Sizes;
use crate::network::{NetSpec, Network, Workspace};
use crate::normalize::Normalization;
use crate::optim::OptimizerState;
use crate::params::{Schedule, ValidTrainParams};

/// Reported to the callback after every parameter update.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress<'a> {
    /// Epoch (Algorithm 1, from 0) or batch step (batch schedule, from 0).
    pub epoch: usize,
    /// Sequence index (Algorithm 1), `None` for the batch schedule.
    pub sequence: Option<usize>,
    /// Its id.
    pub sequence_id: Option<&'a str>,
    /// GD steps on this sequence this epoch (Algorithm 1) or batch steps done.
    pub iteration: usize,
    /// Loss of the forward pass of this step (before the update); the mean
    /// over sequences for the batch schedule.
    pub loss: f64,
    /// Updates since the start of training (over resumes).
    pub updates: u64,
}

/// One row of `curve.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurveRow {
    /// Algorithm 1: epoch (from 0). Batch: the step count after this step.
    pub epoch: usize,
    /// Sequence id (Algorithm 1) or `*` (batch: mean over all sequences).
    pub sequence: String,
    /// GD steps taken on the sequence this epoch (Algorithm 1) or batch steps
    /// so far.
    pub iterations: usize,
    /// Algorithm 1: the sequence's loss after its iterations. Batch: the mean
    /// loss of this step's forward pass.
    pub loss: f64,
    /// `sqrt(loss)`.
    pub rmse: f64,
    /// Wall-clock ms since training started (summed over resumes).
    pub wall_ms: f64,
}

/// Where training is, so that a resumed run continues exactly.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Position {
    /// Current epoch (Algorithm 1).
    pub epoch: usize,
    /// Current sequence index (Algorithm 1).
    pub sequence: usize,
    /// GD steps already taken on the current sequence this epoch.
    pub iteration: usize,
    /// Batch steps done (batch schedule).
    pub batch_step: usize,
}

/// Optimiser state and position: with the model, all `--resume` needs. No
/// random numbers are drawn after initialisation, so there is no RNG state.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainState {
    /// Optimiser moments and counter.
    pub optimizer: OptimizerState,
    /// Schedule position.
    pub position: Position,
    /// Wall-clock ms spent so far.
    pub wall_ms: f64,
}

/// What [`Trainer::run`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainReport {
    /// Curve rows of this call.
    pub curve: Vec<CurveRow>,
    /// True when the schedule ran to its end; false when the callback stopped it.
    pub finished: bool,
}

/// One batch worker's buffers.
struct Worker {
    ws: Workspace<f32>,
    grad: Vec<f32>,
    loss: f32,
}

/// Trains one network on one dataset.
pub struct Trainer {
    params: ValidTrainParams,
    net: Network<f32>,
    state: TrainState,
    channels: Vec<String>,
    ids: Vec<String>,
    normalization: Normalization,
    seqs: Vec<DMatrix<f32>>,
    workers: Vec<Worker>,
    grad: Vec<f32>,
    pool: Option<rayon::ThreadPool>,
}

impl Trainer {
    /// A fresh run: validates the data, fits the normalisation (`ranges` per
    /// channel, e.g. from a layout, else min-max) and initialises the
    /// network from `params.seed`.
    pub fn new(
        params: ValidTrainParams,
        data: &TrainData,
        ranges: Option<&[(f64, f64)]>,
    ) -> Result<Self> {
        let normalization =
            Normalization::fit(data, params.normalize, params.normalize_target, ranges)?;
        let spec = NetSpec {
            kind: params.model,
            sizes: Sizes {
                input: data.channels.len(),
                fast: params.fast,
                slow: params.slow,
                sequences: data.sequences.len(),
            },
            tau_fast: params.tau_fast,
            tau_slow: params.tau_slow,
        };
        let net = Network::init(spec, params.seed);
        let state = TrainState {
            optimizer: OptimizerState::new(params.optimizer, net.params().len()),
            position: Position::default(),
            wall_ms: 0.0,
        };
        let model = Model {
            network: net,
            alpha: params.alpha,
            channels: data.channels.clone(),
            sequences: data.ids(),
            normalization,
        };
        Self::resume(params, data, model, state)
    }

    /// Continues a run from a saved model and state; `data` must be the
    /// dataset it was trained on (same channels and sequence ids).
    pub fn resume(
        params: ValidTrainParams,
        data: &TrainData,
        model: Model,
        state: TrainState,
    ) -> Result<Self> {
        data.validate()?;
        let spec = *model.network.spec();
        let same = |what: &'static str, m: String, d: String| {
            if m == d {
                Ok(())
            } else {
                Err(Error::Mismatch {
                    what,
                    model: m,
                    data: d,
                })
            }
        };
        same(
            "channels",
            format!("{:?}", model.channels),
            format!("{:?}", data.channels),
        )?;
        same(
            "sequences",
            format!("{:?}", model.sequences),
            format!("{:?}", data.ids()),
        )?;
        same(
            "model",
            spec.kind.as_str().into(),
            params.model.as_str().into(),
        )?;
        same(
            "fast, slow sizes",
            format!("{}, {}", spec.sizes.fast, spec.sizes.slow),
            format!("{}, {}", params.fast, params.slow),
        )?;
        same(
            "tau_fast, tau_slow",
            format!("{}, {}", spec.tau_fast, spec.tau_slow),
            format!("{}, {}", params.tau_fast, params.tau_slow),
        )?;
        let len = model.network.params().len();
        let moments = if state.optimizer.kind == crate::params::OptimizerKind::Adam {
            len
        } else {
            0
        };
        same(
            "optimizer",
            format!("{:?}", params.optimizer),
            format!("{:?}", state.optimizer.kind),
        )?;
        same(
            "optimizer moments",
            moments.to_string(),
            state.optimizer.m.len().to_string(),
        )?;
        same(
            "optimizer moments",
            moments.to_string(),
            state.optimizer.v.len().to_string(),
        )?;
        let seqs: Vec<DMatrix<f32>> = data
            .sequences
            .iter()
            .map(|s| {
                let m = model.normalization.matrix_to_model(&s.values);
                // Network input is D x T: one contiguous column per step.
                DMatrix::from_fn(m.ncols(), m.nrows(), |d, t| m[(t, d)] as f32)
            })
            .collect();
        let max_len = data.max_len();
        let n_workers = match params.schedule {
            Schedule::Algorithm1 => 1,
            Schedule::Batch => params.threads.min(seqs.len()).max(1),
        };
        // Threads left over by the schedule go inside each sequence's passes
        // (see `Workspace::with_threads`), where the fast layer
        // is wide enough to pay for two meetings per step: at F = 100 they
        // cost more than they save, at F = 450 they halve each core's
        // share of the weights.
        let intra = if model.network.spec().sizes.fast >= 256 {
            (params.threads / n_workers).max(1)
        } else {
            1
        };
        let workers = (0..n_workers)
            .map(|_| Worker {
                ws: model.network.workspace_threads(max_len, intra),
                grad: vec![0.0; len],
                loss: 0.0,
            })
            .collect();
        let pool = if n_workers > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n_workers)
                    .build()
                    .map_err(|e| Error::ThreadPool {
                        threads: n_workers,
                        message: e.to_string(),
                    })?,
            )
        } else {
            None
        };
        Ok(Self {
            params,
            net: model.network,
            state,
            channels: model.channels,
            ids: model.sequences,
            normalization: model.normalization,
            seqs,
            workers,
            grad: vec![0.0; len],
            pool,
        })
    }

    /// The network being trained.
    pub fn network(&self) -> &Network<f32> {
        &self.net
    }

    /// The model as it stands (for saving).
    pub fn model(&self) -> Model {
        Model {
            network: self.net.clone(),
            alpha: self.params.alpha,
            channels: self.channels.clone(),
            sequences: self.ids.clone(),
            normalization: self.normalization.clone(),
        }
    }

    /// Optimiser state and position (for saving with the model).
    pub fn state(&self) -> &TrainState {
        &self.state
    }

    /// Runs the schedule from the current position to its end, or until
    /// `on_step` returns `Break` (after a complete update, so the model and
    /// state are consistent and can be saved and resumed).
    pub fn run(
        &mut self,
        mut on_step: impl FnMut(&Progress) -> ControlFlow<()>,
    ) -> Result<TrainReport> {
        let start = Instant::now();
        let base_ms = self.state.wall_ms;
        let mut curve = Vec::new();
        let finished = match self.params.schedule {
            Schedule::Algorithm1 => {
                self.run_algorithm1(&mut on_step, &mut curve, start, base_ms)?
            }
            Schedule::Batch => self.run_batch(&mut on_step, &mut curve, start, base_ms)?,
        };
        self.state.wall_ms = base_ms + start.elapsed().as_secs_f64() * 1e3;
        Ok(TrainReport { curve, finished })
    }

    fn run_algorithm1(
        &mut self,
        on_step: &mut impl FnMut(&Progress) -> ControlFlow<()>,
        curve: &mut Vec<CurveRow>,
        start: Instant,
        base_ms: f64,
    ) -> Result<bool> {
        let p = self.params.clone();
        let alpha = p.alpha as f32;
        let Some(worker) = self.workers.first_mut() else {
            return Ok(true);
        };
        while self.state.position.epoch < p.epochs {
            while self.state.position.sequence < self.seqs.len() {
                let pos = &mut self.state.position;
                let i = pos.sequence;
                let x = &self.seqs[i];
                let mut loss = f32::INFINITY;
                let mut stale = true;
                while pos.iteration < p.max_iter {
                    loss = self.net.forward(&mut worker.ws, x, Some(i), alpha)?;
                    stale = false;
                    if f64::from(loss) < p.threshold {
                        break;
                    }
                    self.grad.fill(0.0);
                    self.net.backward(
                        &mut worker.ws,
                        x,
                        Some(i),
                        alpha,
                        p.learn_slow_init,
                        &mut self.grad,
                    )?;
                    self.state
                        .optimizer
                        .update(&p, self.net.params_mut(), &mut self.grad);
                    stale = true;
                    pos.iteration += 1;
                    let progress = Progress {
                        epoch: pos.epoch,
                        sequence: Some(i),
                        sequence_id: Some(&self.ids[i]),
                        iteration: pos.iteration,
                        loss: f64::from(loss),
                        updates: self.state.optimizer.step,
                    };
                    if on_step(&progress).is_break() {
                        return Ok(false);
                    }
                }
                if stale {
                    // Report the loss after the last update, not before it.
                    loss = self.net.forward(&mut worker.ws, x, Some(i), alpha)?;
                }
                let loss = f64::from(loss);
                curve.push(CurveRow {
                    epoch: pos.epoch,
                    sequence: self.ids[i].clone(),
                    iterations: pos.iteration,
                    loss,
                    rmse: loss.sqrt(),
                    wall_ms: base_ms + start.elapsed().as_secs_f64() * 1e3,
                });
                pos.sequence += 1;
                pos.iteration = 0;
            }
            self.state.position.epoch += 1;
            self.state.position.sequence = 0;
        }
        Ok(true)
    }

    fn run_batch(
        &mut self,
        on_step: &mut impl FnMut(&Progress) -> ControlFlow<()>,
        curve: &mut Vec<CurveRow>,
        start: Instant,
        base_ms: f64,
    ) -> Result<bool> {
        let p = self.params.clone();
        let alpha = p.alpha as f32;
        let n_seq = self.seqs.len();
        let inv_n = 1.0 / n_seq as f32;
        while self.state.position.batch_step < p.steps {
            let mut total = 0.0f64;
            let mut first = true;
            // Each sequence's gradient goes to its own zeroed buffer and is
            // added in sequence order, so the sum does not depend on which
            // thread computed what, nor on the thread count.
            for (c, chunk) in self.seqs.chunks(self.workers.len()).enumerate() {
                let base = c * self.workers.len();
                let net = &self.net;
                let learn = p.learn_slow_init;
                let job = |(k, (w, x)): (usize, (&mut Worker, &DMatrix<f32>))| -> Result<()> {
                    w.grad.fill(0.0);
                    w.loss = net.forward(&mut w.ws, x, Some(base + k), alpha)?;
                    net.backward(&mut w.ws, x, Some(base + k), alpha, learn, &mut w.grad)
                };
                let workers = &mut self.workers[..chunk.len()];
                match &self.pool {
                    Some(pool) => pool.install(|| {
                        workers
                            .par_iter_mut()
                            .zip(chunk.par_iter())
                            .enumerate()
                            .try_for_each(job)
                    })?,
                    None => workers
                        .iter_mut()
                        .zip(chunk.iter())
                        .enumerate()
                        .try_for_each(job)?,
                }
                for w in &mut self.workers[..chunk.len()] {
                    if first {
                        // 0 + g is g: take the first gradient's buffer
                        // instead of adding it to zeros (a 2.8 MB pass at
                        // Case 2 sizes).
                        std::mem::swap(&mut self.grad, &mut w.grad);
                        first = false;
                    } else {
                        for (g, &v) in self.grad.iter_mut().zip(&w.grad) {
                            *g += v;
                        }
                    }
                    total += f64::from(w.loss);
                }
            }
            if n_seq > 1 {
                self.grad.iter_mut().for_each(|g| *g *= inv_n);
            }
            self.state
                .optimizer
                .update(&p, self.net.params_mut(), &mut self.grad);
            let pos = &mut self.state.position;
            pos.batch_step += 1;
            let loss = total / n_seq as f64;
            if pos.batch_step.is_multiple_of(p.log_every) || pos.batch_step == p.steps {
                curve.push(CurveRow {
                    epoch: pos.batch_step,
                    sequence: "*".into(),
                    iterations: pos.batch_step,
                    loss,
                    rmse: loss.sqrt(),
                    wall_ms: base_ms + start.elapsed().as_secs_f64() * 1e3,
                });
            }
            let progress = Progress {
                epoch: pos.batch_step - 1,
                sequence: None,
                sequence_id: None,
                iteration: pos.batch_step,
                loss,
                updates: self.state.optimizer.step,
            };
            if on_step(&progress).is_break() {
                return Ok(false);
            }
        }
        Ok(true)
    }
}
