//! Training loops: the paper's Algorithm 1 and the full-batch schedule,
//! resumable at any GD step, keeping the best weights seen.
//!
//! "Best" is by training loss, measured where the schedule measures it
//! anyway or where it is comparable across the run:
//! - batch: the forward-pass loss of a step is the loss of the weights
//!   before that step's update, so those weights are kept when it is the
//!   lowest so far; when the schedule ends, one more forward pass over every
//!   sequence scores the final weights too;
//! - Algorithm 1: a step's loss is one sequence's, which says nothing about
//!   the others, so the weights are scored at the start of training and at
//!   every epoch end by the mean training loss (at the trained alpha, from
//!   each sequence's learned slow state) over all sequences.
//!
//! Ties keep the earlier weights; a non-finite loss is never best.
//!
//! With `until_plateau = N` the batch schedule also stops early, when the
//! best loss has stalled: see [`PlateauMark`]. What the rule remembers is
//! part of [`TrainState`], so a resumed run stops at the same step.

use std::ops::ControlFlow;
use std::time::Instant;

use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::checkpoint::Checkpoint;
use crate::data::TrainData;
use crate::error::{Error, Result};
use crate::layout::Sizes;
use crate::masks::SlowStart;
use crate::model::Model;
use crate::network::{NetSpec, Network};
use crate::normalize::Normalization;
use crate::optim::OptimizerState;
use crate::params::{Schedule, TrainParams, ValidTrainParams};
use crate::pass::{Block, Workspace};
pub use crate::state::{Best, BestMark, PlateauMark, Position, TrainState};
use crate::team::Team;

/// Reported to the callback after every parameter update, and (Algorithm
/// 1) at every epoch end, after the epoch's best-weights check.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress<'a> {
    /// Epoch (Algorithm 1, from 0) or batch step (batch schedule, from 0).
    pub epoch: usize,
    /// True for the report at the end of an Algorithm 1 epoch (`epoch` is
    /// the epoch that ended, `loss` the mean over all sequences, no update
    /// was made); false after an update.
    pub epoch_end: bool,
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

/// Why [`Trainer::run`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StopReason {
    /// The batch schedule did its `steps`.
    Steps,
    /// Algorithm 1 did its `epochs`.
    Epochs,
    /// The batch schedule's best loss stalled (`until_plateau`).
    Plateau,
    /// The callback stopped it; the run can be resumed.
    Interrupted,
}

impl StopReason {
    /// Name used in `metrics.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Steps => "steps",
            Self::Epochs => "epochs",
            Self::Plateau => "plateau",
            Self::Interrupted => "interrupted",
        }
    }
}

/// What [`Trainer::run`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainReport {
    /// Curve rows of this call.
    pub curve: Vec<CurveRow>,
    /// True when the schedule ran to its end; false when the callback stopped it.
    pub finished: bool,
    /// Why it returned: `Interrupted` exactly when `finished` is false.
    pub stopped: StopReason,
}

/// Fast layers at least this wide split one sequence's rows over the
/// threads when there are not several sequences to spread instead: at
/// F = 450 the split halves each core's share of the weights; at F = 100
/// the two meetings per step cost more than they save.
pub const ROWS_FROM_FAST: usize = 256;

/// Sequences per block of the batch schedule, about: a block's passes
/// are GEMMs over this many columns, in which each weight load feeds this
/// many multiply-adds (`docs/benchmarks.md` has the measurements).
pub const BLOCK_COLS: usize = 48;

/// The batch schedule's blocks of `n` sequences: contiguous, in order, of
/// nearly equal width, about [`BLOCK_COLS`] wide and an even number of
/// them (so two threads share them evenly). They depend on `n` alone, never
/// on the thread count, so neither do the results.
pub fn block_ranges(n: usize) -> Vec<Range<usize>> {
    let mut blocks = n.div_ceil(BLOCK_COLS).max(1);
    if n >= 2 && blocks % 2 == 1 {
        blocks += 1;
    }
    (0..blocks)
        .map(|k| n * k / blocks..n * (k + 1) / blocks)
        .collect()
}

/// How a trainer uses its threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Split {
    /// One thread does everything.
    One,
    /// The batch schedule's sequences as blocks of columns (each block one
    /// pass of matrix products on one thread): this many blocks over this
    /// many threads. Each block's gradient is summed in block order, so
    /// results do not depend on the thread count.
    Blocks {
        /// Blocks of sequences ([`block_ranges`]).
        blocks: usize,
        /// Threads they are spread over.
        threads: usize,
    },
    /// The fast-layer rows of one sequence over this many threads, which
    /// meet once or twice per step; results are one thread's bits.
    Rows(usize),
}

impl std::fmt::Display for Split {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Split::One => write!(f, "one thread"),
            Split::Blocks { blocks, threads } => {
                write!(f, "{blocks} blocks of sequences over {threads} threads")
            }
            Split::Rows(n) => write!(f, "rows of one sequence over {n} threads"),
        }
    }
}

/// One block of the batch schedule: its sequences packed as columns, which
/// rows of `slow_init` they are, and its last pass's gradient and losses.
struct BlockJob {
    block: Block<f32>,
    rows: Range<usize>,
    grad: Vec<f32>,
    losses: Vec<f32>,
}

/// The batch schedule's blocks and one block workspace per thread.
struct Blocks {
    jobs: Vec<Mutex<BlockJob>>,
    spaces: Vec<Mutex<Workspace<f32>>>,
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
    /// The one-sequence workspace: Algorithm 1, and a batch of one
    /// sequence, whose backward pass writes the step's gradient in place.
    ws: Workspace<f32>,
    blocks: Option<Blocks>,
    grad: Vec<f32>,
    team: Team,
    split: Split,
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
            best: None,
            curve_rows: 0,
            plateau: None,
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
        if let Some(best) = &state.best {
            same(
                "best weights",
                len.to_string(),
                best.params.len().to_string(),
            )?;
        }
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
        let spec = *model.network.spec();
        let threads = params.threads.max(1);
        let batched = params.schedule == Schedule::Batch && seqs.len() > 1;
        let ranges = if batched {
            block_ranges(seqs.len())
        } else {
            Vec::new()
        };
        let split = if batched && threads.min(ranges.len()) > 1 {
            Split::Blocks {
                blocks: ranges.len(),
                threads: threads.min(ranges.len()),
            }
        } else if !batched && spec.sizes.fast >= ROWS_FROM_FAST && threads > 1 {
            Split::Rows(threads)
        } else {
            Split::One
        };
        // One team for the whole run, made here once, of the threads the
        // split uses (none of its own for one thread).
        let team = match split {
            Split::One => Team::solo(),
            Split::Blocks { threads: n, .. } | Split::Rows(n) => Team::new(n)?,
        };
        let ws = match split {
            Split::Rows(_) => model.network.workspace_team(max_len, &team),
            _ => model.network.workspace(max_len),
        };
        let blocks = if batched {
            let jobs = ranges
                .iter()
                .map(|r| {
                    let refs: Vec<&DMatrix<f32>> = seqs[r.clone()].iter().collect();
                    Ok(Mutex::new(BlockJob {
                        block: Block::pack(&refs)?,
                        rows: r.clone(),
                        grad: vec![0.0; len],
                        losses: Vec::new(),
                    }))
                })
                .collect::<Result<Vec<_>>>()?;
            let widest = ranges.iter().map(|r| r.len()).max().unwrap_or(1);
            let spaces = (0..team.threads())
                .map(|_| Mutex::new(model.network.workspace_block(max_len, widest)))
                .collect();
            Some(Blocks { jobs, spaces })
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
            ws,
            blocks,
            grad: vec![0.0; len],
            team,
            split,
        })
    }

    /// How the run spreads over its threads.
    pub fn split(&self) -> Split {
        self.split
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

    /// Optimiser state, position and best weights (for saving with the model).
    pub fn state(&self) -> &TrainState {
        &self.state
    }

    /// The last model and the state: what `last.safetensors` holds.
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            model: self.model(),
            state: self.state.clone(),
        }
    }

    /// The model with the best weights so far, or the current ones before
    /// any finite loss was seen.
    pub fn best_model(&self) -> Model {
        let mut model = self.model();
        if let Some(best) = &self.state.best {
            model.network.params_mut().copy_from_slice(&best.params);
        }
        model
    }

    /// Keeps the current weights as the best when `loss` is finite and lower
    /// than the best so far.
    fn offer_best(&mut self, loss: f64, epoch: Option<usize>) {
        if !loss.is_finite() || self.state.best.as_ref().is_some_and(|b| loss >= b.loss) {
            return;
        }
        let step = self.state.optimizer.step;
        let params = self.net.params();
        match &mut self.state.best {
            Some(best) => {
                // Reuse the buffer: this runs on most batch steps.
                best.params.copy_from_slice(params);
                best.loss = loss;
                best.step = step;
                best.epoch = epoch;
            }
            None => {
                self.state.best = Some(Best {
                    loss,
                    step,
                    epoch,
                    params: params.to_vec(),
                });
            }
        }
    }

    /// Algorithm 1's score of the current weights: the mean training loss
    /// over all sequences (one forward pass each, no update).
    fn mean_loss(&mut self) -> Result<f64> {
        let alpha = self.params.alpha as f32;
        let mut total = 0.0f64;
        for (i, x) in self.seqs.iter().enumerate() {
            total += f64::from(self.net.forward(&mut self.ws, x, Some(i), alpha)?);
        }
        Ok(total / self.seqs.len().max(1) as f64)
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
        let stopped = match self.params.schedule {
            Schedule::Algorithm1 => {
                if self.run_algorithm1(&mut on_step, &mut curve, start, base_ms)? {
                    StopReason::Epochs
                } else {
                    StopReason::Interrupted
                }
            }
            Schedule::Batch => self.run_batch(&mut on_step, &mut curve, start, base_ms)?,
        };
        self.state.wall_ms = base_ms + start.elapsed().as_secs_f64() * 1e3;
        Ok(TrainReport {
            curve,
            finished: stopped != StopReason::Interrupted,
            stopped,
        })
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
        if self.state.best.is_none() {
            // A fresh run scores its initial weights; a run resumed from
            // before best-keeping scores the weights it resumes with.
            let loss = self.mean_loss()?;
            let pos = self.state.position;
            let at_epoch_start = pos.sequence == 0 && pos.iteration == 0;
            self.offer_best(loss, at_epoch_start.then_some(pos.epoch));
        }
        while self.state.position.epoch < p.epochs {
            while self.state.position.sequence < self.seqs.len() {
                let pos = &mut self.state.position;
                let i = pos.sequence;
                let x = &self.seqs[i];
                let mut loss = f32::INFINITY;
                let mut stale = true;
                while pos.iteration < p.max_iter {
                    loss = self.net.forward(&mut self.ws, x, Some(i), alpha)?;
                    stale = false;
                    if f64::from(loss) < p.threshold {
                        break;
                    }
                    self.grad.fill(0.0);
                    self.net.backward(
                        &mut self.ws,
                        x,
                        Some(i),
                        alpha,
                        p.learn_slow_init,
                        &mut self.grad,
                    )?;
                    self.state
                        .optimizer
                        .update(&p, self.net.params_mut(), &mut self.grad);
                    decay_slow_init(&mut self.net, &p);
                    stale = true;
                    pos.iteration += 1;
                    let progress = Progress {
                        epoch: pos.epoch,
                        epoch_end: false,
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
                    loss = self.net.forward(&mut self.ws, x, Some(i), alpha)?;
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
                self.state.curve_rows += 1;
                pos.sequence += 1;
                pos.iteration = 0;
            }
            self.state.position.epoch += 1;
            self.state.position.sequence = 0;
            let ended = self.state.position.epoch;
            let loss = self.mean_loss()?;
            self.offer_best(loss, Some(ended));
            let progress = Progress {
                epoch: ended - 1,
                epoch_end: true,
                sequence: None,
                sequence_id: None,
                iteration: 0,
                loss,
                updates: self.state.optimizer.step,
            };
            if on_step(&progress).is_break() {
                return Ok(ended >= p.epochs);
            }
        }
        Ok(true)
    }

    /// One forward pass (and, when `learn`, one backward pass into
    /// `self.grad`, averaged) over every sequence; returns the mean loss.
    fn batch_pass(&mut self, learn: bool) -> Result<f64> {
        let alpha = self.params.alpha as f32;
        let learn_slow = self.params.learn_slow_init;
        let n_seq = self.seqs.len();
        let Some(blocks) = &self.blocks else {
            // One sequence: its gradient is the step's, written in place.
            let Some(x) = self.seqs.first() else {
                return Ok(f64::NAN);
            };
            let loss = self.net.forward(&mut self.ws, x, Some(0), alpha)?;
            if learn {
                self.grad.fill(0.0);
                self.net
                    .backward(&mut self.ws, x, Some(0), alpha, learn_slow, &mut self.grad)?;
            }
            return Ok(f64::from(loss));
        };
        // Each block's gradient goes to its own zeroed buffer and the
        // blocks are added in order, so the sum depends neither on which
        // thread ran which block nor on the thread count.
        let net = &self.net;
        let next = AtomicUsize::new(0);
        let failed: Mutex<Option<Error>> = Mutex::new(None);
        self.team.broadcast(|k| {
            let Some(space) = blocks.spaces.get(k) else {
                return;
            };
            let mut ws = space.lock().unwrap_or_else(PoisonError::into_inner);
            loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(job) = blocks.jobs.get(i) else {
                    return;
                };
                let mut job = job.lock().unwrap_or_else(PoisonError::into_inner);
                if let Err(e) = run_block(net, &mut ws, &mut job, alpha, learn, learn_slow) {
                    let mut f = failed.lock().unwrap_or_else(PoisonError::into_inner);
                    f.get_or_insert(e);
                    return;
                }
            }
        });
        if let Some(e) = failed.into_inner().unwrap_or_else(PoisonError::into_inner) {
            return Err(e);
        }
        let mut total = 0.0f64;
        for (i, job) in blocks.jobs.iter().enumerate() {
            let mut job = job.lock().unwrap_or_else(PoisonError::into_inner);
            total += job.losses.iter().map(|&l| f64::from(l)).sum::<f64>();
            if !learn {
                continue;
            }
            if i == 0 {
                // 0 + g is g: take the first block's buffer instead of
                // adding it to zeros.
                std::mem::swap(&mut self.grad, &mut job.grad);
            } else {
                for (g, &v) in self.grad.iter_mut().zip(&job.grad) {
                    *g += v;
                }
            }
        }
        if learn {
            let inv_n = 1.0 / n_seq as f32;
            self.grad.iter_mut().for_each(|g| *g *= inv_n);
        }
        Ok(total / n_seq as f64)
    }

    fn run_batch(
        &mut self,
        on_step: &mut impl FnMut(&Progress) -> ControlFlow<()>,
        curve: &mut Vec<CurveRow>,
        start: Instant,
        base_ms: f64,
    ) -> Result<StopReason> {
        let p = self.params.clone();
        if p.until_plateau.is_some() && self.state.plateau.is_none() {
            self.state.plateau = Some(PlateauMark {
                loss: None,
                step: self.state.position.batch_step,
            });
        }
        // Tested before each step, not after the callback, so that a run
        // checkpointed at the step that reached the plateau and resumed
        // stops there too, without another step.
        let plateaued = |s: &TrainState| match (p.until_plateau, &s.plateau) {
            (Some(n), Some(mark)) => mark.reached(s.position.batch_step, n),
            _ => false,
        };
        while self.state.position.batch_step < p.steps && !plateaued(&self.state) {
            let loss = self.batch_pass(true)?;
            // The loss is the weights' before this update: keep them now.
            self.offer_best(loss, None);
            self.state
                .optimizer
                .update(&p, self.net.params_mut(), &mut self.grad);
            decay_slow_init(&mut self.net, &p);
            self.state.position.batch_step += 1;
            let step = self.state.position.batch_step;
            if let Some(mark) = &mut self.state.plateau {
                mark.note(loss, step);
            }
            // The last step gets a row, whichever rule ends the schedule.
            if step.is_multiple_of(p.log_every) || step == p.steps || plateaued(&self.state) {
                curve.push(CurveRow {
                    epoch: step,
                    sequence: "*".into(),
                    iterations: step,
                    loss,
                    rmse: loss.sqrt(),
                    wall_ms: base_ms + start.elapsed().as_secs_f64() * 1e3,
                });
                self.state.curve_rows += 1;
            }
            let progress = Progress {
                epoch: step - 1,
                epoch_end: false,
                sequence: None,
                sequence_id: None,
                iteration: step,
                loss,
                updates: self.state.optimizer.step,
            };
            if on_step(&progress).is_break() {
                return Ok(StopReason::Interrupted);
            }
        }
        // No step scores the final weights: one more pass does.
        let loss = self.batch_pass(false)?;
        self.offer_best(loss, None);
        Ok(if plateaued(&self.state) {
            StopReason::Plateau
        } else {
            StopReason::Steps
        })
    }
}

/// The decoupled weight decay of the slow initial states after an update
/// (`TrainParams::slow_init_decay`): each shrinks by `1 - lr * decay`.
fn decay_slow_init(net: &mut Network<f32>, p: &TrainParams) {
    if !p.learn_slow_init || p.slow_init_decay == 0.0 {
        return;
    }
    let Some(si) = net
        .layout()
        .tensors
        .iter()
        .find(|t| t.name == "slow_init")
        .map(|t| t.offset..t.offset + t.rows * t.cols)
    else {
        return;
    };
    let keep = (1.0 - p.lr * p.slow_init_decay).max(0.0_f64) as f32;
    for v in &mut net.params_mut()[si] {
        *v *= keep;
    }
}

/// One block's forward pass, and when `learn` its backward pass into its
/// zeroed gradient, each sequence's dL/dp into its `slow_init` row.
fn run_block(
    net: &Network<f32>,
    ws: &mut Workspace<f32>,
    job: &mut BlockJob,
    alpha: f32,
    learn: bool,
    learn_slow: bool,
) -> Result<()> {
    let starts: Vec<SlowStart<'_, f32>> = job.rows.clone().map(SlowStart::Row).collect();
    net.forward_block(ws, &job.block, &starts, None, alpha)?;
    job.losses.clear();
    job.losses.extend(ws.losses());
    if !learn {
        return Ok(());
    }
    job.grad.fill(0.0);
    net.backward_block(ws, &job.block, Some(&mut job.grad))?;
    if learn_slow {
        let si = &net.layout().tensors[net.layout().tensors.len() - 1];
        for (j, r) in job.rows.clone().enumerate() {
            for (k, &g) in ws.slow_start_grad_of(j).iter().enumerate() {
                job.grad[si.offset + k * si.rows + r] += g;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::PlateauMark;

    /// Losses by hand, patience 3, fall 1%: a step counts when its loss is
    /// below 0.99 x the last one that counted.
    /// - step 1: NaN, nothing counted yet, but NaN never counts;
    /// - step 2: 1.0 counts (the first finite loss);
    /// - step 3: 0.995 > 0.99: no; step 4: 0.9899 < 0.99: counts;
    /// - steps 5, 6: 0.985, 0.981 > 0.99 x 0.9899 = 0.980001: no;
    /// - step 7: 0.98 < 0.980001 counts, though only just;
    /// - steps 8-10: 0.979, inf, 0.975 do not count: 3 in a row, reached at 10.
    #[test]
    fn counts_only_falls_of_more_than_one_percent() {
        let mut mark = PlateauMark {
            loss: None,
            step: 0,
        };
        let losses = [
            f64::NAN,
            1.0,
            0.995,
            0.9899,
            0.985,
            0.981,
            0.98,
            0.979,
            f64::INFINITY,
            0.975,
        ];
        let mut marks = Vec::new();
        let mut reached = Vec::new();
        for (k, &loss) in losses.iter().enumerate() {
            let step = k + 1;
            mark.note(loss, step);
            marks.push(mark.step);
            reached.push(mark.reached(step, 3));
        }
        assert_eq!(marks, [0, 2, 2, 4, 4, 4, 7, 7, 7, 7]);
        assert_eq!(mark.loss, Some(0.98));
        // No earlier step is 3 past its mark: step 2 counted before the
        // start's mark (0) was 3 old.
        let first = reached.iter().position(|&r| r).map(|k| k + 1);
        assert_eq!(first, Some(10));
    }
}
