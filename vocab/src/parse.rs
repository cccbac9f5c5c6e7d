//! Turning a transcript into its (verb, noun) encoding.

use serde::{Deserialize, Serialize};

use crate::error::{CommandProblem, Error, Result, UnknownWord};
use crate::words::{closest, words};
use crate::{Kind, Vocab};

/// The encoding of one command: its verb and noun and their values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Encoding {
    /// Canonical verb phrase (aliases resolved).
    pub verb: String,
    /// Canonical noun phrase (aliases resolved).
    pub noun: String,
    /// Value of the verb.
    pub verb_value: f64,
    /// Value of the noun.
    pub noun_value: f64,
    /// Words that are neither stopwords nor part of a known phrase, in order,
    /// repeats included; the caller decides whether to report them.
    pub ignored: Vec<String>,
}

impl Vocab {
    /// Encodes a transcript that must name exactly one verb and one noun.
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
    /// assert_eq!((enc.verb_value, enc.noun_value), (0.0, 0.5));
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
        let mut verbs: Vec<usize> = Vec::new();
        let mut nouns: Vec<usize> = Vec::new();
        let mut ignored: Vec<String> = Vec::new();
        let mut rest = words.as_slice();
        while let Some((first, tail)) = rest.split_first() {
            match self.longest_match(rest) {
                Some((len, target)) => {
                    let found = match target.kind {
                        Kind::Verb => &mut verbs,
                        Kind::Noun => &mut nouns,
                    };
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
        if let ([verb], [noun]) = (verbs.as_slice(), nouns.as_slice())
            && !unknown_is_error
        {
            let (verb, noun) = (&self.verbs[*verb], &self.nouns[*noun]);
            return Ok(Encoding {
                verb: verb.phrase.clone(),
                noun: noun.phrase.clone(),
                verb_value: verb.value,
                noun_value: noun.value,
                ignored,
            });
        }

        let mut problems = Vec::new();
        match verbs.len() {
            0 => problems.push(CommandProblem::NoVerb),
            1 => {}
            _ => problems.push(CommandProblem::SeveralVerbs),
        }
        match nouns.len() {
            0 => problems.push(CommandProblem::NoNoun),
            1 => {}
            _ => problems.push(CommandProblem::SeveralNouns),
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
        let phrases = |entries: &[crate::Entry], found: &[usize]| -> Vec<String> {
            found.iter().map(|&i| entries[i].phrase.clone()).collect()
        };
        Err(Error::Command {
            text: text.to_owned(),
            problems,
            found_verbs: phrases(&self.verbs, &verbs),
            found_nouns: phrases(&self.nouns, &nouns),
            unknown,
        })
    }

    fn suggest(&self, word: &str) -> Vec<crate::Suggestion> {
        let entries = self
            .verbs
            .iter()
            .chain(&self.nouns)
            .map(|e| (e.phrase.as_str(), e.phrase.as_str()));
        let aliases = self
            .aliases
            .iter()
            .map(|(alias, target)| (alias.as_str(), self.entry(*target).phrase.as_str()));
        closest(word, entries.chain(aliases))
    }
}
