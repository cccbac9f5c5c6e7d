//! Timing of GD steps at the paper's sizes, through the real training loop
//! ([`Trainer`], batch schedule): for `mtdata bench train` and the criterion
//! benches. One GD step is one forward pass, one full BPTT backward pass and
//! one update per sequence of T = 100 steps (the paper's "Time per GD" with
//! one sequence); with more sequences and threads it is one data-parallel
//! batch step.

use std::ops::ControlFlow;
use std::time::Instant;

use nalgebra::DMatrix;

use crate::data::{SequenceData, TrainData};
use crate::error::Result;
use crate::layout::Sizes;
use crate::network::{NetSpec, Network};
use crate::optim::OptimizerState;
use crate::params::{ModelKind, Schedule, ValidTrainParams};
use crate::pass::Workspace;
use crate::preset::Preset;
use crate::train::Trainer;

/// What to time.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchSpec {
    /// Case 1 (D = 2, F = 100, S = 5) or Case 2 (D = 43, F = 450, S = 8).
    pub preset: Preset,
    /// MTRNN or MTGRU.
    pub model: ModelKind,
    /// Timed GD steps.
    pub steps: usize,
    /// Untimed GD steps before them.
    pub warmup: usize,
    /// Sequences per GD step (the batch).
    pub sequences: usize,
    /// Threads of the trainer (see [`crate::train::Split`] for their use).
    pub threads: usize,
    /// Steps per sequence.
    pub seq_len: usize,
}

impl BenchSpec {
    /// The paper's setting: one sequence of 100 steps, on all cores.
    pub fn paper(preset: Preset, model: ModelKind, steps: usize) -> Self {
        Self {
            preset,
            model,
            steps,
            warmup: (steps / 10).clamp(3, 20),
            sequences: 1,
            threads: crate::team::Team::all_cores(),
            seq_len: 100,
        }
    }

    /// Input width of the preset: 2 (Case 1's Lissajous data) or 43 (the
    /// iCub's 41 joints plus the two command values).
    pub fn input(&self) -> usize {
        match self.preset {
            Preset::Case1 => 2,
            Preset::Case2 => 43,
        }
    }
}

/// Milliseconds of every timed GD step.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchResult {
    /// The spec that was timed.
    pub spec: BenchSpec,
    /// (D, F, S).
    pub sizes: (usize, usize, usize),
    /// Parameters of the network.
    pub params: usize,
    /// Wall time of each timed step, ms, in order.
    pub ms: Vec<f64>,
    /// How the trainer spread the work over the threads.
    pub split: crate::train::Split,
}

impl BenchResult {
    /// Multiply-adds of one GD step, counted from the layout's shapes: every
    /// weight matrix once forward, once in BPTT and once in its gradient,
    /// per predicted step and sequence (biases, activations and the update
    /// left out).
    pub fn multiply_adds(&self) -> f64 {
        let (d, f, s) = self.sizes;
        let sizes = Sizes {
            input: d,
            fast: f,
            slow: s,
            sequences: 1,
        };
        let layout = crate::layout::TensorLayout::new(self.spec.model, sizes);
        let weights: usize = layout
            .tensors
            .iter()
            .filter(|t| !t.vector && t.name != "slow_init")
            .map(|t| t.len())
            .sum();
        let steps = self.spec.seq_len.saturating_sub(1) * self.spec.sequences.max(1);
        3.0 * weights as f64 * steps as f64
    }

    /// G multiply-adds per second at the median step.
    pub fn gmacs(&self) -> f64 {
        self.multiply_adds() / (self.median() * 1e-3) / 1e9
    }

    fn sorted(&self) -> Vec<f64> {
        let mut v = self.ms.clone();
        v.sort_by(f64::total_cmp);
        v
    }
    /// Median ms per GD step.
    pub fn median(&self) -> f64 {
        let v = self.sorted();
        match v.len() {
            0 => f64::NAN,
            n if n % 2 == 1 => v[n / 2],
            n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
        }
    }
    /// Fastest step, ms.
    pub fn min(&self) -> f64 {
        self.sorted().first().copied().unwrap_or(f64::NAN)
    }
    /// Slowest step, ms.
    pub fn max(&self) -> f64 {
        self.sorted().last().copied().unwrap_or(f64::NAN)
    }
}

/// Synthetic sequences in [-0.9, 0.9]: sines of different frequency per
/// channel and phase per sequence.
pub fn bench_data(input: usize, sequences: usize, seq_len: usize) -> TrainData {
    let d = input as f64;
    TrainData {
        channels: (0..input).map(|c| format!("bench.c{c}")).collect(),
        sequences: (0..sequences)
            .map(|k| SequenceData {
                id: format!("seq{k}"),
                values: DMatrix::from_fn(seq_len, input, |t, c| {
                    0.9 * (0.1 * t as f64 * (1.0 + c as f64 / d) + c as f64 + k as f64).sin()
                }),
            })
            .collect(),
    }
}

/// Runs `spec.warmup + spec.steps` GD steps of the preset's SGD (lr 1e-4)
/// and times each; `on_step` hears the number of steps done so far.
pub fn run(spec: &BenchSpec, mut on_step: impl FnMut(usize)) -> Result<BenchResult> {
    let data = bench_data(spec.input(), spec.sequences.max(1), spec.seq_len);
    let mut p = spec.preset.params(spec.model);
    p.schedule = Schedule::Batch;
    p.steps = spec.warmup + spec.steps;
    p.threads = spec.threads.max(1);
    p.log_every = p.steps.max(1);
    let mut trainer = Trainer::new(p.check()?, &data, None)?;
    let params = trainer.network().params().len();
    let mut ms = Vec::with_capacity(spec.steps);
    let mut last = Instant::now();
    trainer.run(|progress| {
        let now = Instant::now();
        if progress.iteration > spec.warmup {
            ms.push((now - last).as_secs_f64() * 1e3);
        }
        on_step(progress.iteration);
        last = Instant::now();
        ControlFlow::Continue(())
    })?;
    let s = trainer.network().spec().sizes;
    Ok(BenchResult {
        spec: spec.clone(),
        sizes: (s.input, s.fast, s.slow),
        params,
        ms,
        split: trainer.split(),
    })
}

/// One GD step's parts at a spec's sizes (one sequence, `spec.threads`
/// threads in the passes), outside the training loop: for the criterion
/// benches and for timing the forward pass, the backward pass and the
/// update apart. The same network, data and SGD as [`run`].
pub struct GdStep {
    net: Network<f32>,
    x: DMatrix<f32>,
    params: ValidTrainParams,
    opt: OptimizerState,
    ws: Workspace<f32>,
    grad: Vec<f32>,
}

impl GdStep {
    /// The preset's network from seed 0 on [`bench_data`]'s first sequence.
    pub fn new(spec: &BenchSpec) -> Result<Self> {
        let params = spec.preset.params(spec.model).check()?;
        let net = Network::init(
            NetSpec {
                kind: spec.model,
                sizes: Sizes {
                    input: spec.input(),
                    fast: params.fast,
                    slow: params.slow,
                    sequences: 1,
                },
                tau_fast: params.tau_fast,
                tau_slow: params.tau_slow,
            },
            params.seed,
        );
        let values = &bench_data(spec.input(), 1, spec.seq_len).sequences[0].values;
        let x = DMatrix::from_fn(values.ncols(), values.nrows(), |c, t| values[(t, c)] as f32);
        let opt = OptimizerState::new(params.optimizer, net.params().len());
        let ws = net.workspace_threads(spec.seq_len, spec.threads);
        let grad = vec![0.0; net.params().len()];
        Ok(Self {
            net,
            x,
            params,
            opt,
            ws,
            grad,
        })
    }

    /// The forward pass; returns the loss.
    pub fn forward(&mut self) -> Result<f32> {
        let alpha = self.params.alpha as f32;
        self.net.forward(&mut self.ws, &self.x, Some(0), alpha)
    }

    /// The backward pass after [`Self::forward`], into a zeroed gradient.
    pub fn backward(&mut self) -> Result<()> {
        let alpha = self.params.alpha as f32;
        self.grad.fill(0.0);
        self.net
            .backward(&mut self.ws, &self.x, Some(0), alpha, true, &mut self.grad)
    }

    /// The SGD update with the gradient of [`Self::backward`].
    pub fn update(&mut self) {
        self.opt
            .update(&self.params, self.net.params_mut(), &mut self.grad);
    }

    /// All three.
    pub fn step(&mut self) -> Result<()> {
        self.forward()?;
        self.backward()?;
        self.update();
        Ok(())
    }
}
