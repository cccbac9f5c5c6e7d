//! MTRNN and MTGRU learners for mtdata: the networks of `shared/MODEL.md`
//! trained by hand-written backpropagation through time on nalgebra.
//!
//! Main types:
//! - [`TrainParams`] (all settings; [`Preset`] gives the paper's Case 1/2,
//!   [`TrainOverlay`] applies a TOML config and then CLI flags) and
//!   [`ValidTrainParams`] from [`TrainParams::check`], which training takes;
//! - [`TrainData`] (sequences in data units, `T x D`), checked by
//!   [`TrainData::validate`]; [`case1()`] makes the paper's Case 1;
//! - [`Trainer`]: Algorithm 1 or batch schedule, SGD or Adam, a progress
//!   callback that can stop it, an optional early stop when the best loss
//!   stalls ([`PlateauMark`]), keeping the best weights seen ([`Best`]),
//!   resumable exactly from a [`Checkpoint`] ([`Model`] + [`TrainState`]);
//! - [`Model`]: network, channels, sequence ids and [`Normalization`], saved
//!   as `model.safetensors`; [`evaluate`] gives per-sequence RMSE and
//!   predictions in model and data units;
//! - [`Network`]: the generic (f32/f64) forward and backward passes
//!   ([`pass`]: each model's equations once, over a range of fast rows, so
//!   one thread and a [`Team`] of threads give the same bits), with
//!   per-channel feedback and loss [`Masks`] and a [`SlowStart`];
//! - analysis: [`activity()`] (Cf/Cs states per step), [`Pca`], [`generate()`]
//!   (closed-loop rollout, optionally with the command pinned) and
//!   [`recognize()`] (error regression: fit only the slow start, weights frozen).
//!
//! ```
//! use std::ops::ControlFlow;
//! use mtdata_learner::{case1, evaluate, ModelKind, Preset, TrainOverlay, Trainer};
//!
//! let mut params = Preset::Case1.params(ModelKind::Mtgru);
//! params.apply(&TrainOverlay::from_toml("fast = 8\nepochs = 1\nmax_iter = 3\n")?);
//! let data = case1();
//! let mut trainer = Trainer::new(params.check()?, &data, None)?;
//! let report = trainer.run(|p| {
//!     assert!(p.loss.is_finite());
//!     ControlFlow::Continue(())
//! })?;
//! assert!(report.finished && report.curve.len() == 2);
//! let model = trainer.model();
//! let evals = evaluate(&model, &data, 0.0)?; // open loop
//! assert_eq!(evals[1].sequence, "seq2");
//! # Ok::<(), mtdata_learner::Error>(())
//! ```

pub mod activity;
pub mod bench;
pub mod case1;
pub mod data;
pub mod error;
pub mod float;
mod grads;
mod kernels;
pub mod layout;
pub mod masks;
pub mod network;
pub mod normalize;
pub mod params;
pub mod pass;
pub mod peak;
pub mod preset;
mod simd;
pub mod team;

pub use case1::case1;
pub use data::{SequenceData, TrainData};
pub use error::{Error, Result};
pub use float::Float;
pub use layout::{Sizes, TensorLayout, TensorSpec};
pub use masks::{Feed, Masks, SlowStart};
pub use network::{NetSpec, Network};
pub use normalize::{ChannelNorm, Normalization};
pub use params::{
    ModelKind, NormalizeMode, OptimizerKind, PLATEAU_FALL, Schedule, TrainOverlay, TrainParams,
    ValidTrainParams,
};
pub use pass::{Block, Workspace};
pub use preset::Preset;
pub use team::Team;
pub mod checkpoint;
pub mod eval;
pub mod generate;
pub mod model;
pub mod optim;
pub mod pca;
pub mod recognize;
pub mod state;
pub mod train;

pub use activity::{SequenceActivity, activity};
pub use checkpoint::Checkpoint;
pub use eval::{SequenceEval, evaluate};
pub use generate::{GenerateRequest, generate};
pub use model::Model;
pub use optim::OptimizerState;
pub use pca::Pca;
pub use recognize::{
    Candidate, CandidateScores, NearestState, RawNearest, Recognition, RecognizeParams, recognize,
    recognize_candidates, recognize_candidates_all, recognize_nearest,
};
pub use train::{
    Best, BestMark, CurveRow, PlateauMark, Position, Progress, ROWS_FROM_FAST, Split, StopReason,
    TrainReport, TrainState, Trainer,
};
