//! Turning a transcript into its encoding: one word per slot (verb, noun).

use serde::{Deserialize, Serialize};

use crate::Vocab;
use crate::error::{CommandProblem, Error, Result, UnknownWord};
use crate::words::{closest, words};

/// The encoding of one command: one word per slot, with its value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Encoding {
    /// One word per slot of the vocab, in slot order.
    pub words: Vec<SlotWord>,
    /// Words that are neither stopwords nor part of a known phrase, in order,
    /// repeats included; the caller decides whether to report them.
    pub ignored: Vec<String>,
}

/// The word a command names for one slot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SlotWord {
    /// The slot's name (`verb`, `noun`, `colour`, ...).
    pub slot: String,
    /// Canonical phrase (aliases resolved).
    pub phrase: String,
    /// Its value.
    pub value: f64,
}

impl Encoding {
    /// The canonical phrase of each slot, in slot order.
    pub fn phrases(&self) -> Vec<&str> {
        self.words.iter().map(|w| w.phrase.as_str()).collect()
    }

    /// The value of each slot, in slot order: the lookup table's encoding.
    pub fn values(&self) -> Vec<f64> {
        self.words.iter().map(|w| w.value).collect()
    }

    /// The phrase of slot 0: the verb of a Table III command.
    pub fn verb(&self) -> &str {
        self.words.first().map_or("", |w| w.phrase.as_str())
    }

    /// The phrase of slot 1: the noun of a Table III command.
    pub fn noun(&self) -> &str {
        self.words.get(1).map_or("", |w| w.phrase.as_str())
    }
}

impl Vocab {
    /// Encodes a transcript that must name exactly one word of every slot
    /// (one verb and one noun for Table III), in any order.
    ///
    /// Matching ignores case and punctuation, drops stopwords, prefers the
    /// longest phrase at each position ("slide left" over "slide"), resolves
    /// aliases, and counts repeated mentions of the same entry once. Unknown
    /// words do not fail the command; they are returned in
    /// [`Encoding::ignored`].
    ///
    /// ```
    /// let vocab = mtdata_vocab::Vocab::table3();
    /// let enc = vocab.encode("Slide left the red car!").unwrap();
    /// assert_eq!(enc.values(), [0.0, 0.5]);
    /// assert_eq!(enc.ignored, ["red"]);
    /// ```
    pub fn encode(&self, text: &str) -> Result<Encoding> {
        self.encode_with(text, false)
    }

    /// Like [`Vocab::encode`], but any unknown word is an error too.
    pub fn encode_strict(&self, text: &str) -> Result<Encoding> {
        self.encode_with(text, true)
    }

    fn encode_with(&self, text: &str, strict: bool) -> Result<Encoding> {
        let words: Vec<String> = words(text)
            .into_iter()
            .filter(|w| !self.is_stopword(w))
            .collect();
        let mut found: Vec<Vec<usize>> = vec![Vec::new(); self.slots.len()];
        let mut ignored: Vec<String> = Vec::new();
        let mut rest = words.as_slice();
        while let Some((first, tail)) = rest.split_first() {
            match self.longest_match(rest) {
                Some((len, target)) => {
                    let found = &mut found[target.slot];
                    if !found.contains(&target.index) {
                        found.push(target.index);
                    }
                    rest = &rest[len..];
                }
                None => {
                    ignored.push(first.clone());
                    rest = tail;
                }
            }
        }

        let unknown_is_error = strict && !ignored.is_empty();
        if found.iter().all(|f| f.len() == 1) && !unknown_is_error {
            let words = self
                .slots
                .iter()
                .zip(&found)
                .map(|(slot, f)| {
                    let entry = &slot.entries[f[0]];
                    SlotWord {
                        slot: slot.name.clone(),
                        phrase: entry.phrase.clone(),
                        value: entry.value,
                    }
                })
                .collect();
            return Ok(Encoding { words, ignored });
        }

        let mut problems = Vec::new();
        for (slot, f) in self.slots.iter().zip(&found) {
            match f.len() {
                0 => problems.push(CommandProblem::Missing(slot.name.clone())),
                1 => {}
                _ => problems.push(CommandProblem::Several(slot.name.clone())),
            }
        }
        if unknown_is_error {
            problems.push(CommandProblem::UnknownWords);
        }
        let mut unknown: Vec<UnknownWord> = Vec::new();
        for word in ignored {
            if !unknown.iter().any(|u| u.word == word) {
                let closest = self.suggest(&word);
                unknown.push(UnknownWord { word, closest });
            }
        }
        let found = self
            .slots
            .iter()
            .zip(&found)
            .map(|(slot, f)| {
                let phrases = f.iter().map(|&i| slot.entries[i].phrase.clone()).collect();
                (slot.name.clone(), phrases)
            })
            .collect();
        Err(Error::Command {
            text: text.to_owned(),
            problems,
            found,
            unknown,
        })
    }

    fn suggest(&self, word: &str) -> Vec<crate::Suggestion> {
        let entries = self
            .all_entries()
            .map(|e| (e.phrase.as_str(), e.phrase.as_str()));
        let aliases = self
            .aliases
            .iter()
            .map(|(alias, target)| (alias.as_str(), self.entry(*target).phrase.as_str()));
        closest(word, entries.chain(aliases))
    }
}
