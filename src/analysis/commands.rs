//! The command channels of a dataset and the encoder that reads them: from
//! a dataset's `mtdata.*` metadata (as `mtdata vocab decode --dataset`
//! does) or from a run's `source.json`.

use std::path::Path;

use mtdata_vocab::encoder::{Encoder, EncoderRecord, from_record};
use mtdata_vocab::{Decoding, Vocab};

use crate::dataset::Dataset;
use crate::error::{Error, Result};

use super::source::RunSource;

/// Command columns and their encoder.
#[derive(Debug)]
pub struct Commands {
    /// Channel names of the command values (verb part, then noun part).
    pub columns: Vec<String>,
    /// Encodes transcripts and decodes values.
    pub encoder: Box<dyn Encoder>,
}

impl Commands {
    /// From the three metadata texts; `Ok(None)` when any is absent or the
    /// column list is empty (a dataset without commands, e.g. Case 1).
    pub fn from_meta(
        columns: Option<&str>,
        vocab: Option<&str>,
        record: Option<&str>,
        origin: &Path,
    ) -> Result<Option<Commands>> {
        let (Some(columns), Some(vocab), Some(record)) = (columns, vocab, record) else {
            return Ok(None);
        };
        let bad = |what: &str, e: String| Error::Channels {
            path: origin.to_path_buf(),
            problem: format!("malformed {what}: {e}"),
        };
        let columns: Vec<String> = serde_json::from_str(columns)
            .map_err(|e| bad(crate::meta::COMMAND_COLUMNS, e.to_string()))?;
        if columns.is_empty() {
            return Ok(None);
        }
        let vocab = Vocab::from_toml_str(vocab, &format!("{} metadata", origin.display()))
            .map_err(|e| bad(crate::meta::VOCAB, e.to_string()))?;
        let record: EncoderRecord = serde_json::from_str(record)
            .map_err(|e| bad(crate::meta::ENCODER_RECORD, e.to_string()))?;
        let encoder = from_record(vocab, &record)
            .map_err(|e| bad(crate::meta::ENCODER_RECORD, e.to_string()))?;
        Ok(Some(Commands { columns, encoder }))
    }

    /// From a dataset's metadata.
    pub fn of_dataset(dataset: &Dataset, path: &Path) -> Result<Option<Commands>> {
        Commands::from_meta(
            dataset.meta(crate::meta::COMMAND_COLUMNS),
            dataset.meta(crate::meta::VOCAB),
            dataset.meta(crate::meta::ENCODER_RECORD),
            path,
        )
    }

    /// From a run's `source.json`.
    pub fn of_source(source: &RunSource, run: &Path) -> Result<Option<Commands>> {
        Commands::from_meta(
            source.command_columns.as_deref(),
            source.vocab.as_deref(),
            source.encoder_record.as_deref(),
            &run.join(super::source::FILE),
        )
    }

    /// Index of each command column among `channels` (a model's); `None`
    /// when the model was not trained on all of them.
    pub fn indices(&self, channels: &[String]) -> Option<Vec<usize>> {
        self.columns
            .iter()
            .map(|c| channels.iter().position(|m| m == c))
            .collect()
    }

    /// Values of a transcript, in column order.
    pub fn encode(&self, text: &str) -> Result<Vec<f64>> {
        let (_, values) = self
            .encoder
            .encode(text, false)
            .map_err(|e| Error::Vocab(Box::new(e)))?;
        Ok(values)
    }

    /// Nearest verb and noun of `values`.
    pub fn decode(&self, values: &[f64]) -> Result<Decoding> {
        self.encoder
            .decode(values)
            .map_err(|e| Error::Vocab(Box::new(e)))
    }

    /// A transcript's canonical `verb noun`, when it parses.
    pub fn canonical(&self, text: &str) -> Option<(String, String)> {
        self.encoder
            .vocab()
            .encode(text)
            .ok()
            .map(|e| (e.verb, e.noun))
    }
}
