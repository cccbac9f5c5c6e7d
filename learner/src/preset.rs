//! The paper's hyperparameters (MODEL.md's table: Tables I and IV).

use serde::{Deserialize, Serialize};

use crate::params::{ModelKind, NormalizeMode, OptimizerKind, Schedule, TrainParams};

/// A starting point for [`TrainParams`]; `Case1` is the default.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// Case 1 (Table I): F = 100, S = 5, max_iter 2000.
    #[default]
    Case1,
    /// Case 2 (Table IV): F = 450, S = 8, max_iter 5000.
    Case2,
}

impl Preset {
    /// What the paper reports for this case and model (Tables II and V):
    /// its prediction error ("RMS", a measure it does not define) and its
    /// "Time per GD" in ms (Theano on a GRID K520 GPU).
    pub fn paper_result(self, model: ModelKind) -> (f64, f64) {
        match (self, model) {
            (Self::Case1, ModelKind::Mtrnn) => (1.6353, 135.66),
            (Self::Case1, ModelKind::Mtgru) => (1.5212, 226.26),
            (Self::Case2, ModelKind::Mtrnn) => (2.2255, 31.79),
            (Self::Case2, ModelKind::Mtgru) => (1.3677, 62.54),
        }
    }

    /// The preset's settings for the given model.
    ///
    /// Values the paper does not give are ours and the same in both presets:
    /// SGD (the paper's optimiser), 30 epochs (its tables report "after 30
    /// epochs"), 5000 batch steps, Adam's usual 0.9 / 0.999 / 1e-8, no
    /// clipping, seed 0, one thread, learned slow initial states.
    pub fn params(self, model: ModelKind) -> TrainParams {
        let (fast, slow, max_iter) = match self {
            Self::Case1 => (100, 5, 2000),
            Self::Case2 => (450, 8, 5000),
        };
        TrainParams {
            model,
            fast,
            slow,
            tau_fast: 1.0,
            tau_slow: 20.0,
            alpha: 0.9,
            optimizer: OptimizerKind::Sgd,
            lr: 1e-4,
            adam_beta1: 0.9,
            adam_beta2: 0.999,
            adam_eps: 1e-8,
            schedule: Schedule::Algorithm1,
            epochs: 30,
            steps: 5000,
            max_iter,
            threshold: 1e-3,
            clip: None,
            seed: 0,
            threads: 1,
            learn_slow_init: true,
            slow_init_decay: 0.0,
            normalize: NormalizeMode::Auto,
            normalize_target: 0.9,
            log_every: 10,
            until_plateau: None,
        }
    }
}
