//! Turning the network's language outputs back into words: the nearest verb
//! and noun, with how near they are.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::{Kind, Vocab};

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

/// The decoded command: verb and noun candidates, nearest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decoding {
    /// How distances were measured.
    pub metric: Metric,
    /// Verbs, nearest first (at most three).
    pub verbs: Vec<Scored>,
    /// Nouns, nearest first (at most three).
    pub nouns: Vec<Scored>,
}

/// Candidates kept per kind: the nearest, and two more to show how clear the choice was.
const KEPT: usize = 3;

impl Decoding {
    /// The nearest verb.
    pub fn verb(&self) -> &Scored {
        &self.verbs[0]
    }

    /// The nearest noun.
    pub fn noun(&self) -> &Scored {
        &self.nouns[0]
    }

    /// The nearest verb and noun as a command, e.g. `grasp the ball`: the
    /// canonical form of every transcript that encodes to them, so it names a
    /// command (a LeRobot task) once however it was worded.
    pub fn command(&self) -> String {
        format!("{} the {}", self.verb().phrase, self.noun().phrase)
    }

    /// The nearest verb and noun as a phrase, e.g. `grasp ball`.
    pub fn words(&self) -> String {
        format!("{} {}", self.verb().phrase, self.noun().phrase)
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
    /// The verb and noun whose values are nearest `verb_value` and `noun_value`.
    ///
    /// ```
    /// let vocab = mtdata_vocab::Vocab::table3();
    /// let decoded = vocab.decode(0.71, 0.19).unwrap();
    /// assert_eq!(decoded.words(), "grasp ball");
    /// assert!((decoded.verb().distance - 0.01).abs() < 1e-12);
    /// ```
    pub fn decode(&self, verb_value: f64, noun_value: f64) -> Result<Decoding> {
        for (kind, value) in [(Kind::Verb, verb_value), (Kind::Noun, noun_value)] {
            if !value.is_finite() {
                return Err(Error::NotFiniteOutput { kind, value });
            }
        }
        let rank = |kind: Kind, value: f64| {
            Decoding::rank(
                self.entries(kind)
                    .iter()
                    .map(|e| (e.phrase.as_str(), (e.value - value).abs())),
            )
        };
        Ok(Decoding {
            metric: Metric::Absolute,
            verbs: rank(Kind::Verb, verb_value),
            nouns: rank(Kind::Noun, noun_value),
        })
    }
}
