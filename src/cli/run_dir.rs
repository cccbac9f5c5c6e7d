//! `--last`, the flag that picks a run's weights (flattened into eval,
//! generate, recognize, activity and plot). The run folder itself is
//! `mtdata_run::folder`.

use std::path::{Path, PathBuf};

use mtdata_run::analysis::source::{RunSource, Weights, model_file};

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

/// RUN, then an optional DATASET, and which weights: the arguments `eval`,
/// `recognize`, `activity`, `generate` and `plot` share (flattened first, so
/// RUN and DATASET are their first two positionals). Without DATASET the
/// run's training dataset (RUN/source.json, written by `train`) is used.
#[derive(Debug, clap::Args)]
pub struct RunOnData {
    /// A run folder written by `mtdata train` or `mtdata demo`.
    #[arg(value_name = "RUN")]
    pub run: PathBuf,
    /// A dataset with the run's channels (its training data, held-out demonstrations, ...)
    /// [default: the run's training dataset, named in RUN/source.json].
    #[arg(value_name = "DATASET")]
    dataset: Option<PathBuf>,
    /// The same as DATASET (the flag earlier versions of generate and plot took).
    #[arg(
        long = "dataset",
        value_name = "DATASET",
        hide = true,
        conflicts_with = "dataset"
    )]
    dataset_flag: Option<PathBuf>,
    #[command(flatten)]
    pub weights: WeightsArg,
}

impl RunOnData {
    /// DATASET as given, else the one the run recorded (`None` if neither).
    pub fn dataset_or_recorded(&self) -> anyhow::Result<Option<PathBuf>> {
        if let Some(given) = self.dataset.as_ref().or(self.dataset_flag.as_ref()) {
            return Ok(Some(given.clone()));
        }
        Ok(RunSource::load(&self.run)?.map(|s| s.dataset))
    }

    /// DATASET as given, else the one the run recorded, else an error that says what to give.
    pub fn dataset(&self) -> anyhow::Result<PathBuf> {
        self.dataset_or_recorded()?.ok_or_else(|| {
            anyhow::anyhow!(
                "{} has no source.json naming its training dataset; give DATASET after RUN",
                self.run.display()
            )
        })
    }

    /// Loads the run's weights and reads the dataset; returns its path too.
    pub fn open(
        &self,
    ) -> anyhow::Result<(
        mtdata_run::ops::Run,
        mtdata_dataset::dataset::Dataset,
        PathBuf,
    )> {
        let path = self.dataset()?;
        let (run, dataset) = self.open_at(&path)?;
        Ok((run, dataset, path))
    }

    /// Loads the run's weights and reads the dataset at `path`, the one
    /// [`RunOnData::dataset`] gave (for commands that check their outputs
    /// against it first).
    pub fn open_at(
        &self,
        path: &Path,
    ) -> anyhow::Result<(mtdata_run::ops::Run, mtdata_dataset::dataset::Dataset)> {
        let run = mtdata_run::ops::Run::open(&self.run, self.weights.weights())?;
        let dataset = mtdata_dataset::dataset::Dataset::read(path)?;
        Ok((run, dataset))
    }
}
