//! The `--preset` and `--model` values shared by `train` and `bench train`.

use mtdata_learner::{ModelKind, Preset};

/// A case of the paper: its network sizes and settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PresetArg {
    /// Case 1 (Table I): F = 100, S = 5 (the paper's 2-D Lissajous data).
    Case1,
    /// Case 2 (Table IV): F = 450, S = 8 (the paper's 43-D iCub data).
    Case2,
}

impl PresetArg {
    pub fn preset(self) -> Preset {
        match self {
            Self::Case1 => Preset::Case1,
            Self::Case2 => Preset::Case2,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Self::Case1 => "case1",
            Self::Case2 => "case2",
        }
    }
}

/// Recurrent unit of the context layers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelArg {
    /// Leaky-integrator MTRNN.
    Mtrnn,
    /// Multiple-time-scale GRU.
    Mtgru,
}

impl ModelArg {
    pub fn kind(self) -> ModelKind {
        match self {
            Self::Mtrnn => ModelKind::Mtrnn,
            Self::Mtgru => ModelKind::Mtgru,
        }
    }
}
