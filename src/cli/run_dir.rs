//! `--last`, the flag that picks a run's weights (flattened into eval,
//! generate, recognize, activity and plot). The run folder itself is
//! `mtdata_run::folder`.

use std::path::{Path, PathBuf};

use mtdata_run::analysis::source::{Weights, model_file};

/// Which weights of a run a command uses.
#[derive(Debug, clap::Args)]
pub struct WeightsArg {
    /// Use the weights training ended with (RUN/last.safetensors) instead of the best ones
    /// by training loss (RUN/model.safetensors).
    #[arg(long)]
    last: bool,
}

impl WeightsArg {
    pub fn weights(&self) -> Weights {
        if self.last {
            Weights::Last
        } else {
            Weights::Best
        }
    }

    /// The model file of `run` these weights are in.
    pub fn model_file(&self, run: &Path) -> PathBuf {
        model_file(run, self.weights())
    }
}
