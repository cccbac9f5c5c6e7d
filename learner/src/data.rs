//! Training data in data units, as the CLI hands it over, and its checks.

use nalgebra::DMatrix;

use crate::error::{Error, Result};

/// One recorded sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceData {
    /// Unique id; names the sequence's row of `slow_init`.
    pub id: String,
    /// Values, `T x D` (one row per step, one column per channel), data units.
    pub values: DMatrix<f64>,
}

/// A dataset: channel names and sequences over those channels.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainData {
    /// Channel names, one per column of every sequence.
    pub channels: Vec<String>,
    /// The sequences, in `slow_init` row order.
    pub sequences: Vec<SequenceData>,
}

impl TrainData {
    /// Reports the first problem that would make training meaningless:
    /// no channels or sequences, duplicate ids, mixed widths, fewer than 2
    /// steps, NaN or infinity.
    pub fn validate(&self) -> Result<()> {
        if self.channels.is_empty() {
            return Err(Error::NoChannels);
        }
        if self.sequences.is_empty() {
            return Err(Error::NoSequences);
        }
        let mut seen = std::collections::HashSet::new();
        for s in &self.sequences {
            if !seen.insert(s.id.as_str()) {
                return Err(Error::DuplicateSequence {
                    sequence: s.id.clone(),
                });
            }
            if s.values.ncols() != self.channels.len() {
                return Err(Error::WidthMismatch {
                    sequence: s.id.clone(),
                    expected: self.channels.len(),
                    found: s.values.ncols(),
                });
            }
            if s.values.nrows() < 2 {
                return Err(Error::TooShort {
                    sequence: s.id.clone(),
                    steps: s.values.nrows(),
                });
            }
            for (c, channel) in self.channels.iter().enumerate() {
                for (step, &value) in s.values.column(c).iter().enumerate() {
                    if !value.is_finite() {
                        return Err(Error::NonFinite {
                            sequence: s.id.clone(),
                            step,
                            channel: channel.clone(),
                            value,
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// Longest sequence length.
    pub fn max_len(&self) -> usize {
        self.sequences
            .iter()
            .map(|s| s.values.nrows())
            .max()
            .unwrap_or(0)
    }

    /// Sequence ids in order.
    pub fn ids(&self) -> Vec<String> {
        self.sequences.iter().map(|s| s.id.clone()).collect()
    }
}
