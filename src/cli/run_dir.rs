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

/// RUN and DATASET, and which weights: the arguments `eval`, `recognize`
/// and `activity` share (flattened first, so RUN and DATASET are their
/// first two positionals).
#[derive(Debug, clap::Args)]
pub struct RunOnData {
    /// A run folder written by `mtdata train` or `mtdata demo`.
    #[arg(value_name = "RUN")]
    pub run: PathBuf,
    /// A dataset with the run's channels (any: its training data, held-out demonstrations, ...).
    #[arg(value_name = "DATASET")]
    pub dataset: PathBuf,
    #[command(flatten)]
    pub weights: WeightsArg,
}

impl RunOnData {
    /// Loads the run's weights and reads the dataset.
    pub fn open(&self) -> anyhow::Result<(mtdata_run::ops::Run, mtdata_dataset::dataset::Dataset)> {
        let run = mtdata_run::ops::Run::open(&self.run, self.weights.weights())?;
        let dataset = mtdata_dataset::dataset::Dataset::read(&self.dataset)?;
        Ok((run, dataset))
    }
}
