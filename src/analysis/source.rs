//! `RUN/source.json`: which dataset a run was trained on, so that
//! `generate` and `plot` find the first frames, recordings and command
//! vocabulary without being told again.
//!
//! The file holds the dataset's absolute path and, copied from its
//! metadata, `mtdata.command_columns`, `mtdata.vocab` and
//! `mtdata.encoder_record`, so commands still encode and decode when the
//! dataset has moved. `mtdata demo` writes it; for runs of `mtdata train`
//! (which does not write it), pass `--dataset` or write it with [`RunSource::save`].

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::dataset::Dataset;
use crate::error::{Error, Result};

/// File name inside a run folder.
pub const FILE: &str = "source.json";

/// The training dataset of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSource {
    /// Absolute path of the dataset at training time.
    pub dataset: PathBuf,
    /// `mtdata.command_columns` (JSON list), when the dataset has commands.
    pub command_columns: Option<String>,
    /// `mtdata.vocab` (TOML).
    pub vocab: Option<String>,
    /// `mtdata.encoder_record` (JSON).
    pub encoder_record: Option<String>,
}

impl RunSource {
    /// Describes `dataset`, read from `path`.
    pub fn of(dataset: &Dataset, path: &Path) -> RunSource {
        let meta = |k: &str| dataset.meta(k).map(str::to_owned);
        RunSource {
            dataset: std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()),
            command_columns: meta("mtdata.command_columns"),
            vocab: meta("mtdata.vocab"),
            encoder_record: meta("mtdata.encoder_record"),
        }
    }

    /// Writes `RUN/source.json`.
    pub fn save(&self, run: &Path) -> Result<()> {
        let path = run.join(FILE);
        let text = serde_json::to_string_pretty(self).unwrap_or_default();
        Ok(mtdata_output::write_atomic(&path, text.as_bytes())?)
    }

    /// Reads `RUN/source.json`; `Ok(None)` when the run has none.
    pub fn load(run: &Path) -> Result<Option<RunSource>> {
        let path = run.join(FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(error) => return Err(Error::Io { path, error }),
        };
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| Error::Channels {
                path,
                problem: format!("malformed {FILE}: {e}"),
            })
    }
}
