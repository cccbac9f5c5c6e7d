//! The command channels of a dataset and the encoder that reads them: from
//! a dataset's `mtdata.*` metadata (as `mtdata vocab decode --dataset`
//! does) or from a run's `source.json`.

use std::path::Path;

use mtdata_vocab::encoder::{Encoder, EncoderRecord, from_record};
use mtdata_vocab::{Decoding, Vocab};

use crate::error::{Error, Result};
use mtdata_dataset::Error as DataError;
use mtdata_dataset::dataset::Dataset;

use super::source::RunSource;

/// Command columns and their encoder.
#[derive(Debug)]
pub struct CommandCodec {
    /// Channel names of the command values (one part per slot, in order).
    pub columns: Vec<String>,
    /// Encodes transcripts and decodes values.
    pub encoder: Box<dyn Encoder>,
}

impl CommandCodec {
    /// From the three metadata fields; `Ok(None)` when any is absent or the
    /// column list is empty (a dataset without commands, e.g. Case 1).
    pub fn from_meta(
        columns: Option<&[String]>,
        vocab: Option<&str>,
        record: Option<&EncoderRecord>,
        origin: &Path,
    ) -> Result<Option<CommandCodec>> {
        let (Some(columns), Some(vocab), Some(record)) = (columns, vocab, record) else {
            return Ok(None);
        };
        if columns.is_empty() {
            return Ok(None);
        }
        let bad = |what: &str, e: String| DataError::Channels {
            path: origin.to_path_buf(),
            problem: format!("malformed {what}: {e}"),
        };
        let vocab = Vocab::from_toml_str(vocab, &format!("{} metadata", origin.display()))
            .map_err(|e| bad("vocab", e.to_string()))?;
        let encoder =
            from_record(vocab, record).map_err(|e| bad("encoder record", e.to_string()))?;
        Ok(Some(CommandCodec {
            columns: columns.to_vec(),
            encoder,
        }))
    }

    /// From a dataset's metadata.
    pub fn of_dataset(dataset: &Dataset, path: &Path) -> Result<Option<CommandCodec>> {
        let meta = &dataset.meta;
        CommandCodec::from_meta(
            meta.command_columns.as_deref(),
            meta.vocab.as_deref(),
            meta.encoder_record.as_ref(),
            path,
        )
    }

    /// From a run's `source.json`.
    pub fn of_source(source: &RunSource, run: &Path) -> Result<Option<CommandCodec>> {
        let origin = run.join(super::source::FILE);
        let bad = |what: &str, e: serde_json::Error| DataError::Channels {
            path: origin.clone(),
            problem: format!("malformed {what}: {e}"),
        };
        let columns: Option<Vec<String>> = source
            .command_columns
            .as_deref()
            .map(serde_json::from_str)
            .transpose()
            .map_err(|e| bad("command_columns", e))?;
        let record: Option<EncoderRecord> = source
            .encoder_record
            .as_deref()
            .map(serde_json::from_str)
            .transpose()
            .map_err(|e| bad("encoder_record", e))?;
        CommandCodec::from_meta(
            columns.as_deref(),
            source.vocab.as_deref(),
            record.as_ref(),
            &origin,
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
        let (_, values) = self.encoder.encode(text, false).map_err(Error::from)?;
        Ok(values)
    }

    /// Nearest word of each slot of `values`.
    pub fn decode(&self, values: &[f64]) -> Result<Decoding> {
        self.encoder.decode(values).map_err(Error::from)
    }

    /// A transcript's canonical words, one per slot, when it parses.
    pub fn canonical(&self, text: &str) -> Option<Vec<String>> {
        self.encoder
            .vocab()
            .encode(text)
            .ok()
            .map(|e| e.words.into_iter().map(|w| w.phrase).collect())
    }

    /// The vocab's slot names (`verb`, `noun`, ...).
    pub fn slot_names(&self) -> Vec<&str> {
        self.encoder.vocab().slot_names()
    }

    /// The slot names of `commands`' vocab; Table III's two without commands.
    pub fn slots_of(commands: Option<&CommandCodec>) -> Vec<&str> {
        commands.map_or_else(|| vec!["verb", "noun"], CommandCodec::slot_names)
    }
}
