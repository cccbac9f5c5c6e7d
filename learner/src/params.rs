//! Training settings: the full [`TrainParams`], the all-optional
//! [`TrainOverlay`] that a TOML config and then CLI flags apply on top of a
//! [`Preset`](crate::Preset), and the checked [`ValidTrainParams`] that training accepts.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Which recurrent unit the context layers use (MODEL.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// Leaky-integrator units (Eq. 4).
    Mtrnn,
    /// GRU units mixed with the time constant (Eqs. 5-8).
    Mtgru,
}

impl ModelKind {
    /// Name used in files and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Mtrnn => "mtrnn",
            Self::Mtgru => "mtgru",
        }
    }
}

/// Parameter update rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OptimizerKind {
    /// Plain gradient descent, the paper's reference.
    Sgd,
    /// Adam with bias correction (Kingma & Ba), an option.
    Adam,
}

/// Order in which sequences are trained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Schedule {
    /// The paper's Algorithm 1: per sequence in turn, GD steps until its loss
    /// is below `threshold` or `max_iter` steps were taken; `epochs` passes.
    Algorithm1,
    /// Full batch: each step averages the gradient over all sequences;
    /// `steps` steps.
    Batch,
}

/// When channels are rescaled into `[-normalize_target, normalize_target]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NormalizeMode {
    /// Rescale only channels whose range leaves [-1, 1] (the default).
    Auto,
    /// Rescale every channel.
    Always,
    /// Never rescale; the data must already suit the tanh output.
    Never,
}

/// Every training setting, resolved. Serialised as the run's `config.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainParams {
    /// Unit type of the context layers.
    pub model: ModelKind,
    /// Fast context layer size (n_Cf).
    pub fast: usize,
    /// Slow context layer size (n_Cs).
    pub slow: usize,
    /// Fast time constant (>= 1; 1 means no leak).
    pub tau_fast: f64,
    /// Slow time constant (>= 1).
    pub tau_slow: f64,
    /// Input mixing ratio: 0 teacher forcing, 1 closed loop.
    pub alpha: f64,
    /// Update rule.
    pub optimizer: OptimizerKind,
    /// Learning rate.
    pub lr: f64,
    /// Adam's first-moment decay.
    pub adam_beta1: f64,
    /// Adam's second-moment decay.
    pub adam_beta2: f64,
    /// Adam's denominator epsilon.
    pub adam_eps: f64,
    /// Training schedule.
    pub schedule: Schedule,
    /// Passes over the sequences (Algorithm 1).
    pub epochs: usize,
    /// GD steps (batch schedule).
    pub steps: usize,
    /// Most GD steps per sequence per epoch (Algorithm 1).
    pub max_iter: usize,
    /// Per-sequence loss below which Algorithm 1 moves on.
    pub threshold: f64,
    /// Global-norm gradient clipping: rescale the gradient of a step to this
    /// norm when it is larger. `None` disables clipping.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip: Option<f64>,
    /// Seed of the weight initialisation (the only randomness).
    pub seed: u64,
    /// Threads: over sequences in the batch schedule (results do not depend
    /// on how many); those left over (Algorithm 1, or fewer sequences than
    /// threads) split one sequence's passes by fast rows when F >= 256.
    /// Either way the result is one thread's bits.
    pub threads: usize,
    /// Learn one slow initial state per sequence (MODEL.md); `false` keeps
    /// them all at 0.
    pub learn_slow_init: bool,
    /// Decoupled weight decay on the learned slow initial states (AdamW's
    /// rule, applied to `slow_init` only): after each update every state
    /// shrinks by the factor `1 - lr * slow_init_decay`. A state then keeps
    /// only what its sequence needs and the inputs cannot give (the
    /// location), and what many sequences share (the command) has to come
    /// through the command inputs. 0 (the default, and the paper's
    /// design) leaves the states free.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub slow_init_decay: f64,
    /// Which channels are rescaled.
    pub normalize: NormalizeMode,
    /// Rescaled channels span `[-normalize_target, normalize_target]`.
    pub normalize_target: f64,
    /// Batch schedule: one curve row every this many steps.
    pub log_every: usize,
    /// Batch schedule: stop once the best training loss has not fallen by
    /// more than [`PLATEAU_FALL`] (relative) for this many consecutive
    /// steps; `steps` stays the cap. `None` runs all `steps`. Algorithm 1
    /// rejects it: it already ends each sequence at `threshold` or
    /// `max_iter`, and it scores all sequences only once an epoch. See
    /// `PlateauMark` (in `state.rs`) for the rule.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub until_plateau: Option<usize>,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// The relative fall of the best loss that counts as progress for
/// `until_plateau`: a step's loss must be below `(1 - PLATEAU_FALL)` times
/// the loss of the last step that counted. 1%: on the Case 2 runs
/// the loss still falls by more than that every few hundred steps while the
/// fit improves, and by far less once it has stalled.
pub const PLATEAU_FALL: f64 = 0.01;

/// The same settings, each optional: a TOML config file or CLI flags, applied
/// over a preset with [`TrainParams::apply`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)] // Each field overrides the TrainParams field of the same name.
pub struct TrainOverlay {
    pub model: Option<ModelKind>,
    pub fast: Option<usize>,
    pub slow: Option<usize>,
    pub tau_fast: Option<f64>,
    pub tau_slow: Option<f64>,
    pub alpha: Option<f64>,
    pub optimizer: Option<OptimizerKind>,
    pub lr: Option<f64>,
    pub adam_beta1: Option<f64>,
    pub adam_beta2: Option<f64>,
    pub adam_eps: Option<f64>,
    pub schedule: Option<Schedule>,
    pub epochs: Option<usize>,
    pub steps: Option<usize>,
    pub max_iter: Option<usize>,
    pub threshold: Option<f64>,
    pub clip: Option<f64>,
    pub seed: Option<u64>,
    pub threads: Option<usize>,
    pub learn_slow_init: Option<bool>,
    pub slow_init_decay: Option<f64>,
    pub normalize: Option<NormalizeMode>,
    pub normalize_target: Option<f64>,
    pub log_every: Option<usize>,
    pub until_plateau: Option<usize>,
}

impl TrainOverlay {
    /// Parses a TOML config (unknown keys are errors).
    pub fn from_toml(text: &str) -> Result<Self> {
        toml::from_str(text).map_err(|e| config_error(text, &e))
    }

    /// Refuses a setting this overlay gives that `schedule` does not use, so
    /// that `steps = 100` under algorithm1 is an error and not ignored.
    pub fn check_applies(&self, schedule: Schedule) -> Result<()> {
        // (until_plateau is refused by `TrainParams::check`, with its own reason.)
        let given: [(&'static str, Option<String>, Schedule); 4] = [
            ("steps", self.steps.map(|v| v.to_string()), Schedule::Batch),
            (
                "epochs",
                self.epochs.map(|v| v.to_string()),
                Schedule::Algorithm1,
            ),
            (
                "max_iter",
                self.max_iter.map(|v| v.to_string()),
                Schedule::Algorithm1,
            ),
            (
                "threshold",
                self.threshold.map(|v| v.to_string()),
                Schedule::Algorithm1,
            ),
        ];
        for (field, value, applies) in given {
            let Some(value) = value else { continue };
            if applies != schedule {
                return Err(Error::InvalidParam {
                    field,
                    value,
                    allowed: match applies {
                        Schedule::Batch => {
                            "given with setting `schedule=batch` only: algorithm1, the schedule in use, runs setting `epochs` passes, each sequence until setting `threshold` or setting `max_iter` GD steps"
                        }
                        Schedule::Algorithm1 => {
                            "given with setting `schedule=algorithm1` only: the batch schedule, the one in use, runs setting `steps` GD steps over all sequences"
                        }
                    },
                });
            }
        }
        Ok(())
    }
}

impl TrainParams {
    /// Parses a resolved `config.toml` (every field required).
    pub fn from_toml(text: &str) -> Result<Self> {
        toml::from_str(text).map_err(|e| config_error(text, &e))
    }

    /// Serialises as TOML (the run's `config.toml`).
    pub fn to_toml(&self) -> String {
        // Every field is a plain scalar, so serialisation cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    /// Overrides every field the overlay sets; later calls win, so apply the
    /// config file first and the flags second.
    pub fn apply(&mut self, o: &TrainOverlay) {
        macro_rules! set {
            ($($f:ident),*) => { $( if let Some(v) = o.$f { self.$f = v; } )* };
        }
        set!(
            model,
            fast,
            slow,
            tau_fast,
            tau_slow,
            alpha,
            optimizer,
            lr,
            adam_beta1,
            adam_beta2,
            adam_eps,
            schedule,
            epochs,
            steps,
            max_iter,
            threshold,
            seed,
            threads,
            learn_slow_init,
            slow_init_decay,
            normalize,
            normalize_target,
            log_every
        );
        if o.clip.is_some() {
            self.clip = o.clip;
        }
        if o.until_plateau.is_some() {
            self.until_plateau = o.until_plateau;
        }
    }

    /// Validates every field once; training accepts only the result.
    pub fn check(&self) -> Result<ValidTrainParams> {
        fn bad<T: std::fmt::Display>(field: &'static str, v: T, allowed: &'static str) -> Error {
            Error::InvalidParam {
                field,
                value: v.to_string(),
                allowed,
            }
        }
        let at_least_one = [
            ("fast", self.fast),
            ("slow", self.slow),
            ("epochs", self.epochs),
            ("steps", self.steps),
            ("max_iter", self.max_iter),
            ("threads", self.threads),
            ("log_every", self.log_every),
        ];
        for (field, v) in at_least_one {
            if v < 1 {
                return Err(bad(field, v, "an integer >= 1"));
            }
        }
        for (field, v) in [("tau_fast", self.tau_fast), ("tau_slow", self.tau_slow)] {
            if !(v.is_finite() && v >= 1.0) {
                return Err(bad(field, v, "a finite number >= 1 (1 = no leak)"));
            }
        }
        if !(0.0..=1.0).contains(&self.alpha) {
            return Err(bad(
                "alpha",
                self.alpha,
                "in [0, 1] (0 teacher forcing, 1 closed loop)",
            ));
        }
        if !(self.lr.is_finite() && self.lr > 0.0) {
            return Err(bad("lr", self.lr, "a finite number > 0"));
        }
        for (field, v) in [
            ("adam_beta1", self.adam_beta1),
            ("adam_beta2", self.adam_beta2),
        ] {
            if !(0.0..1.0).contains(&v) {
                return Err(bad(field, v, "in [0, 1)"));
            }
        }
        if !(self.adam_eps.is_finite() && self.adam_eps > 0.0) {
            return Err(bad("adam_eps", self.adam_eps, "a finite number > 0"));
        }
        if !(self.threshold.is_finite() && self.threshold >= 0.0) {
            return Err(bad("threshold", self.threshold, "a finite number >= 0"));
        }
        if let Some(c) = self.clip
            && !(c.is_finite() && c > 0.0)
        {
            return Err(bad(
                "clip",
                c,
                "a finite number > 0 (omit it to disable clipping)",
            ));
        }
        if let Some(n) = self.until_plateau {
            if n < 1 {
                return Err(bad(
                    "until_plateau",
                    n,
                    "an integer >= 1 (batch steps without a 1% fall of the best loss; omit it to run all steps)",
                ));
            }
            if self.schedule != Schedule::Batch {
                return Err(bad(
                    "until_plateau",
                    n,
                    "used with schedule = \"batch\" only: algorithm1 already ends each sequence at threshold or max_iter",
                ));
            }
        }
        if !(self.slow_init_decay.is_finite() && self.slow_init_decay >= 0.0) {
            return Err(bad(
                "slow_init_decay",
                self.slow_init_decay,
                "a finite number >= 0 (0: the states are free), e.g. 1",
            ));
        }
        if !(self.normalize_target > 0.0 && self.normalize_target <= 1.0) {
            return Err(bad("normalize_target", self.normalize_target, "in (0, 1]"));
        }
        Ok(ValidTrainParams(self.clone()))
    }
}

/// Settings that passed [`TrainParams::check`].
#[derive(Debug, Clone, PartialEq)]
pub struct ValidTrainParams(TrainParams);

impl ValidTrainParams {
    /// The checked settings.
    pub fn get(&self) -> &TrainParams {
        &self.0
    }
}

impl std::ops::Deref for ValidTrainParams {
    type Target = TrainParams;
    fn deref(&self) -> &TrainParams {
        &self.0
    }
}

/// A one-line config error: `line L, column C: message`. The parser's own
/// Display spans several lines with a source excerpt, which does not fit the
/// CLI's one error line.
fn config_error(text: &str, e: &toml::de::Error) -> Error {
    let start = e.span().map_or(0, |s| s.start).min(text.len());
    let before = text.get(..start).unwrap_or("");
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    let message = e.message().trim().replace('\n', " ");
    Error::Config {
        message: format!("line {line}, column {column}: {message}"),
    }
}
