//! Turning the network's language outputs back into words: the nearest word
//! of each slot (verb, noun, ...), with how near it is.

use serde::{Deserialize, Serialize};

use crate::Vocab;
use crate::error::{Error, Result};

/// How far a value is from an entry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Metric {
    /// `|value - entry value|`, for the lookup table.
    Absolute,
    /// `1 - cosine similarity`, for word vectors.
    Cosine,
}

/// One candidate entry and its distance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scored {
    /// The entry's phrase.
    pub phrase: String,
    /// Distance under the decoding's [`Metric`]; 0 is an exact match.
    pub distance: f64,
}

/// The candidates of one slot, nearest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SlotCandidates {
    /// The slot's name.
    pub slot: String,
    /// Its words, nearest first (at most three).
    pub candidates: Vec<Scored>,
}

/// The decoded command: per slot, candidates nearest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decoding {
    /// How distances were measured.
    pub metric: Metric,
    /// One entry per slot of the vocab, in slot order.
    pub slots: Vec<SlotCandidates>,
}

/// Candidates kept per slot: the nearest, and two more to show how clear the choice was.
const KEPT: usize = 3;

impl Decoding {
    /// The nearest word of slot `i`.
    pub fn nearest(&self, i: usize) -> &Scored {
        &self.slots[i].candidates[0]
    }

    /// The nearest word of every slot, in slot order.
    pub fn phrases(&self) -> Vec<&str> {
        (0..self.slots.len())
            .map(|i| self.nearest(i).phrase.as_str())
            .collect()
    }

    /// The nearest verb (slot 0).
    pub fn verb(&self) -> &Scored {
        self.nearest(0)
    }

    /// The nearest noun (slot 1).
    pub fn noun(&self) -> &Scored {
        self.nearest(1)
    }

    /// The nearest words as a command: `grasp the ball` for a verb and a
    /// noun, the slots' words in order otherwise (`lift red slowly`). It is
    /// the canonical form of every transcript that encodes to them, so it
    /// names a command (a LeRobot task) once however it was worded.
    pub fn command(&self) -> String {
        let names: Vec<&str> = self.slots.iter().map(|s| s.slot.as_str()).collect();
        if names == ["verb", "noun"] {
            return format!("{} the {}", self.verb().phrase, self.noun().phrase);
        }
        self.words()
    }

    /// The nearest words as a phrase, e.g. `grasp ball`.
    pub fn words(&self) -> String {
        self.phrases().join(" ")
    }

    /// Ranks `candidates` (phrase, distance), keeping the nearest few; ties keep file order.
    pub(crate) fn rank<'a>(candidates: impl Iterator<Item = (&'a str, f64)>) -> Vec<Scored> {
        let mut scored: Vec<Scored> = candidates
            .map(|(phrase, distance)| Scored {
                phrase: phrase.to_owned(),
                distance,
            })
            .collect();
        scored.sort_by(|a, b| a.distance.total_cmp(&b.distance));
        scored.truncate(KEPT);
        scored
    }
}

impl Vocab {
    /// The verb and noun whose values are nearest `verb_value` and `noun_value`
    /// (a two-slot vocab; [`Vocab::decode_values`] takes any number).
    ///
    /// ```
    /// let vocab = mtdata_vocab::Vocab::table3();
    /// let decoded = vocab.decode(0.71, 0.19).unwrap();
    /// assert_eq!(decoded.words(), "grasp ball");
    /// assert!((decoded.verb().distance - 0.01).abs() < 1e-12);
    /// ```
    pub fn decode(&self, verb_value: f64, noun_value: f64) -> Result<Decoding> {
        self.decode_values(&[verb_value, noun_value])
    }

    /// Per slot, the words whose values are nearest `values` (one per slot).
    pub fn decode_values(&self, values: &[f64]) -> Result<Decoding> {
        if values.len() != self.slots.len() {
            return Err(Error::DecodeWidth {
                expected: self.slots.len(),
                found: values.len(),
            });
        }
        for (slot, &value) in self.slots.iter().zip(values) {
            if !value.is_finite() {
                return Err(Error::NotFiniteOutput {
                    slot: slot.name.clone(),
                    value,
                });
            }
        }
        let slots = self
            .slots
            .iter()
            .zip(values)
            .map(|(slot, &value)| SlotCandidates {
                slot: slot.name.clone(),
                candidates: Decoding::rank(
                    slot.entries
                        .iter()
                        .map(|e| (e.phrase.as_str(), (e.value - value).abs())),
                ),
            })
            .collect();
        Ok(Decoding {
            metric: Metric::Absolute,
            slots,
        })
    }
}
