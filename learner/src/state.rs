//! What a training run carries from one GD step to the next beyond the
//! weights ([`TrainState`]): where it is, the optimiser's moments, the best
//! weights so far and the plateau rule's memory. A checkpoint saves it; a
//! resumed run reads it back.

use serde::{Deserialize, Serialize};

use crate::optim::OptimizerState;
use crate::params::PLATEAU_FALL;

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

/// The best weights so far (see the module docs for "best").
#[derive(Debug, Clone, PartialEq)]
pub struct Best {
    /// Their training loss (mean squared error, model units).
    pub loss: f64,
    /// Updates that had been applied to reach them.
    pub step: u64,
    /// Algorithm 1: epochs completed when they were scored (0: the initial
    /// weights). `None` for the batch schedule, or for weights scored
    /// mid-epoch (when a run from before best-keeping was resumed).
    pub epoch: Option<usize>,
    /// The weights, flat in layout order (as [`crate::Network::params`]).
    pub params: Vec<f32>,
}

/// [`Best`] without its weights: what a checkpoint's metadata records.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BestMark {
    /// See [`Best::loss`].
    pub loss: f64,
    /// See [`Best::step`].
    pub step: u64,
    /// See [`Best::epoch`].
    pub epoch: Option<usize>,
}

impl Best {
    /// Its loss and where it was reached.
    pub fn mark(&self) -> BestMark {
        BestMark {
            loss: self.loss,
            step: self.step,
            epoch: self.epoch,
        }
    }
}

/// What `until_plateau` remembers: the last step whose loss counted as
/// progress.
///
/// The rule (PyTorch's `ReduceLROnPlateau` with `threshold_mode = "rel"`,
/// counted in batch steps): a step's loss counts when it is finite and
/// below `(1 - PLATEAU_FALL)` times the loss of the last step that counted
/// (any finite loss counts when none has). Training stops once `N` steps in
/// a row did not count. The loss that counted is always the lowest so far,
/// so at the stop the best loss is within [`PLATEAU_FALL`] of what it was
/// `N` steps before.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlateauMark {
    /// The loss of the last step that counted; `None` before a finite one.
    pub loss: Option<f64>,
    /// Batch steps done when it counted (or when the rule started: at the
    /// start of training, or where a run resumed that gained the setting).
    pub step: usize,
}

impl PlateauMark {
    /// Notes the loss of the step that brought the count to `step`.
    pub(crate) fn note(&mut self, loss: f64, step: usize) {
        let counts = loss.is_finite() && self.loss.is_none_or(|l| loss < l * (1.0 - PLATEAU_FALL));
        if counts {
            self.loss = Some(loss);
            self.step = step;
        }
    }

    /// True once `patience` steps after the mark have been done.
    pub(crate) fn reached(&self, step: usize, patience: usize) -> bool {
        step.saturating_sub(self.step) >= patience
    }
}

/// Optimiser state, position and best weights: with the model, all
/// `--resume` needs. No random numbers are drawn after initialisation, so
/// there is no RNG state.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainState {
    /// Optimiser moments and counter.
    pub optimizer: OptimizerState,
    /// Schedule position.
    pub position: Position,
    /// Wall-clock ms spent so far.
    pub wall_ms: f64,
    /// The best weights so far; `None` before any finite loss was seen.
    pub best: Option<Best>,
    /// Curve rows produced so far, over resumes: a resumed run drops rows
    /// of `curve.csv` past this many, written after its checkpoint.
    pub curve_rows: u64,
    /// The `until_plateau` rule's memory; `None` when the setting is off
    /// (or before the batch schedule first ran with it).
    pub plateau: Option<PlateauMark>,
}
