//! `RUN/source.json`: which dataset a run was trained on, so that
//! `generate` and `plot` find the first frames, recordings and command
//! vocabulary without being told again.
//!
//! The file holds the dataset's absolute path and, copied from its
//! metadata, `mtdata.command_columns`, `mtdata.vocab` and
//! `mtdata.encoder_record`, so commands still encode and decode when the
//! dataset has moved. `mtdata train` and `mtdata demo` write it; for runs
//! without one, pass `--dataset` or write it with [`RunSource::save`].
//!
//! [`model_file`] says which file of a run holds the weights a command uses.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::Result;
use mtdata_dataset::Error as DataError;
use mtdata_dataset::dataset::Dataset;

/// File name inside a run folder.
pub const FILE: &str = "source.json";

/// The best weights of a run (lowest training loss), in `RUN/model.safetensors`.
pub const BEST_FILE: &str = "model.safetensors";
/// The last weights of a run and its training state, in `RUN/last.safetensors`.
pub const LAST_FILE: &str = "last.safetensors";
/// What a run folder written before `last.safetensors` existed kept for
/// `--resume`; its `model.safetensors` holds the last weights.
pub const OLD_STATE_FILE: &str = "optimizer.safetensors";

/// Which weights of a run a command uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Weights {
    /// Those of the lowest training loss (the default).
    Best,
    /// Those training ended with.
    Last,
}

/// The model file of `run` that holds `weights`. A run folder from before
/// `last.safetensors` existed (one with `optimizer.safetensors`) kept only
/// the last weights, in `model.safetensors`: both choices give that file.
pub fn model_file(run: &Path, weights: Weights) -> PathBuf {
    let last = run.join(LAST_FILE);
    match weights {
        Weights::Best => run.join(BEST_FILE),
        Weights::Last if !last.exists() && run.join(OLD_STATE_FILE).exists() => run.join(BEST_FILE),
        Weights::Last => last,
    }
}

/// The training dataset of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSource {
    /// Absolute path of the dataset at training time.
    pub dataset: PathBuf,
    /// The dataset's command columns (JSON list), when it has commands.
    pub command_columns: Option<String>,
    /// The dataset's vocab (TOML).
    pub vocab: Option<String>,
    /// The dataset's encoder record (JSON).
    pub encoder_record: Option<String>,
}

impl RunSource {
    /// Describes `dataset`, read from `path`.
    pub fn of(dataset: &Dataset, path: &Path) -> RunSource {
        let meta = &dataset.meta;
        let json = |v: Option<String>| v.filter(|s| !s.is_empty());
        RunSource {
            dataset: std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()),
            command_columns: json(
                meta.command_columns
                    .as_ref()
                    .and_then(|c| serde_json::to_string(c).ok()),
            ),
            vocab: meta.vocab.clone(),
            encoder_record: json(
                meta.encoder_record
                    .as_ref()
                    .and_then(|r| serde_json::to_string(r).ok()),
            ),
        }
    }

    /// Writes `RUN/source.json`, atomically.
    pub fn save(&self, run: &Path) -> Result<()> {
        let path = run.join(FILE);
        let text = serde_json::to_string_pretty(self).unwrap_or_default();
        Ok(mtdata_output::write_atomic(&path, text.as_bytes())?)
    }

    /// Reads `RUN/source.json`; `Ok(None)` when the run has none.
    pub fn load(run: &Path) -> Result<Option<RunSource>> {
        crate::Error::unless_run(run)?;
        let path = run.join(FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(error) => return Err(DataError::Io { path, error }.into()),
        };
        serde_json::from_str(&text).map(Some).map_err(|e| {
            DataError::Channels {
                path,
                problem: format!("malformed {FILE}: {e}"),
            }
            .into()
        })
    }
}
