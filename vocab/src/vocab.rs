//! The [`Vocab`] type: a validated vocabulary and its phrase index.

use std::collections::HashMap;
use std::ops::RangeInclusive;
use std::path::Path;

use crate::error::{Error, Result};
use crate::words::normalize;
use crate::{Entry, Kind};

/// Source name of the vocabulary returned by [`Vocab::table3`].
pub const TABLE3_SOURCE: &str = "<embedded table3>";

/// The shipped `data/vocab/table3.toml` with its comments, compiled in so the
/// default needs no file (and `mtdata vocab init` can write an editable copy).
pub const TABLE3_TOML: &str = include_str!("../../data/vocab/table3.toml");

/// A validated command vocabulary: verbs and nouns with their values, aliases
/// and stopwords.
///
/// Built only through [`Vocab::from_toml_str`], [`Vocab::load`] or
/// [`Vocab::table3`], so every instance has passed validation.
#[derive(Debug, Clone, PartialEq)]
pub struct Vocab {
    pub(crate) name: String,
    pub(crate) source: String,
    pub(crate) range: (f64, f64),
    pub(crate) stopwords: Vec<String>,
    pub(crate) verbs: Vec<Entry>,
    pub(crate) nouns: Vec<Entry>,
    /// Aliases in file order, kept separately from the entries so the file can
    /// be written back in the order the person chose.
    pub(crate) aliases: Vec<(String, AliasTarget)>,
    /// Every matchable phrase (entries and aliases) to what it stands for.
    index: HashMap<String, AliasTarget>,
    /// Longest phrase in words; bounds the longest-match search.
    max_words: usize,
}

/// Where an entry lives: which table, and its position there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct AliasTarget {
    pub(crate) kind: Kind,
    pub(crate) index: usize,
}

impl Vocab {
    /// Assembles a vocabulary from parts that have already been validated.
    pub(crate) fn from_parts(
        name: String,
        source: String,
        range: (f64, f64),
        stopwords: Vec<String>,
        mut verbs: Vec<Entry>,
        mut nouns: Vec<Entry>,
        aliases: Vec<(String, AliasTarget)>,
    ) -> Vocab {
        let mut index = HashMap::new();
        for (kind, entries) in [(Kind::Verb, &verbs), (Kind::Noun, &nouns)] {
            for (i, entry) in entries.iter().enumerate() {
                index.insert(entry.phrase.clone(), AliasTarget { kind, index: i });
            }
        }
        for (alias, target) in &aliases {
            index.insert(alias.clone(), *target);
            let entries = match target.kind {
                Kind::Verb => &mut verbs,
                Kind::Noun => &mut nouns,
            };
            entries[target.index].aliases.push(alias.clone());
        }
        let max_words = index
            .keys()
            .map(|phrase| phrase.split(' ').count())
            .max()
            .unwrap_or(1);
        Vocab {
            name,
            source,
            range,
            stopwords,
            verbs,
            nouns,
            aliases,
            index,
            max_words,
        }
    }

    /// The paper's Table III, from the `data/vocab/table3.toml` embedded at build time.
    pub fn table3() -> Vocab {
        // The embedded file is covered by tests, so failing here means the
        // shipped data file was broken and the build should not pass.
        Vocab::from_toml_str(TABLE3_TOML, TABLE3_SOURCE)
            .expect("embedded data/vocab/table3.toml must be a valid vocabulary")
    }

    /// Reads and validates a vocabulary file.
    pub fn load(path: &Path) -> Result<Vocab> {
        let text = std::fs::read_to_string(path).map_err(|error| Error::Io {
            path: path.to_path_buf(),
            error,
        })?;
        Vocab::from_toml_str(&text, &path.display().to_string())
    }

    /// The file at `path`, or the embedded Table III when there is none: what
    /// every `--vocab FILE` option means.
    pub fn load_or_table3(path: Option<&Path>) -> Result<Vocab> {
        path.map_or_else(|| Ok(Vocab::table3()), Vocab::load)
    }

    /// The vocabulary's `name` field.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Where the vocabulary came from: a file path, or [`TABLE3_SOURCE`].
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Allowed values (inclusive).
    pub fn range(&self) -> RangeInclusive<f64> {
        self.range.0..=self.range.1
    }

    /// Stopwords, normalised, in file order.
    pub fn stopwords(&self) -> &[String] {
        &self.stopwords
    }

    /// Verbs in file order.
    pub fn verbs(&self) -> &[Entry] {
        &self.verbs
    }

    /// Nouns in file order.
    pub fn nouns(&self) -> &[Entry] {
        &self.nouns
    }

    /// Verbs or nouns in file order.
    pub fn entries(&self, kind: Kind) -> &[Entry] {
        match kind {
            Kind::Verb => &self.verbs,
            Kind::Noun => &self.nouns,
        }
    }

    /// Aliases in file order, each with the kind and entry it stands for.
    pub fn aliases(&self) -> impl Iterator<Item = (&str, Kind, &Entry)> + '_ {
        self.aliases
            .iter()
            .map(|(alias, target)| (alias.as_str(), target.kind, self.entry(*target)))
    }

    /// Looks up a phrase or alias (normalised first) and returns its entry.
    ///
    /// ```
    /// use mtdata_vocab::{Kind, Vocab};
    /// let vocab = Vocab::table3();
    /// let (kind, entry) = vocab.lookup("Raise").unwrap();
    /// assert_eq!((kind, entry.phrase.as_str(), entry.value), (Kind::Verb, "lift", 0.8));
    /// assert!(vocab.lookup("fly").is_none());
    /// ```
    pub fn lookup(&self, phrase: &str) -> Option<(Kind, &Entry)> {
        let target = *self.index.get(&normalize(phrase))?;
        Some((target.kind, self.entry(target)))
    }

    pub(crate) fn entry(&self, target: AliasTarget) -> &Entry {
        &self.entries(target.kind)[target.index]
    }

    pub(crate) fn is_stopword(&self, word: &str) -> bool {
        self.stopwords.iter().any(|s| s == word)
    }

    /// The longest phrase starting at `words[0]`, as (words used, target).
    pub(crate) fn longest_match(&self, words: &[String]) -> Option<(usize, AliasTarget)> {
        (1..=self.max_words.min(words.len()))
            .rev()
            .find_map(|len| self.index.get(&words[..len].join(" ")).map(|t| (len, *t)))
    }
}
