//! The [`Vocab`] type: a validated vocabulary, its slots and its phrase index.

use std::collections::HashMap;
use std::ops::RangeInclusive;
use std::path::Path;

use crate::error::{Error, Result};
use crate::words::normalize;
use crate::{Entry, Kind, Slot};

/// Source name of the vocabulary returned by [`Vocab::table3`].
pub const TABLE3_SOURCE: &str = "<embedded table3>";

/// The shipped `data/vocab/table3.toml` with its comments, compiled in so the
/// default needs no file (and `mtdata vocab init` can write an editable copy).
pub const TABLE3_TOML: &str = include_str!("../../data/vocab/table3.toml");

/// A validated command vocabulary: the slots of a description (verb and
/// noun for Table III) with their words and values, aliases and stopwords.
///
/// Built only through [`Vocab::from_toml_str`], [`Vocab::load`] or
/// [`Vocab::table3`], so every instance has passed validation.
#[derive(Debug, Clone, PartialEq)]
pub struct Vocab {
    pub(crate) name: String,
    pub(crate) source: String,
    pub(crate) range: (f64, f64),
    pub(crate) stopwords: Vec<String>,
    /// The slots in description order; at least one.
    pub(crate) slots: Vec<Slot>,
    /// How the file spells its slots, kept so it is written back the same way.
    pub(crate) form: Form,
    /// Aliases in file order, kept separately from the entries so the file can
    /// be written back in the order the person chose.
    pub(crate) aliases: Vec<(String, AliasTarget)>,
    /// Every matchable phrase (entries and aliases) to what it stands for.
    index: HashMap<String, AliasTarget>,
    /// Longest phrase in words; bounds the longest-match search.
    max_words: usize,
}

/// How a vocabulary file spells its slots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Form {
    /// `[verbs]` and `[nouns]`: Table III's two slots, `verb` and `noun`.
    VerbsNouns,
    /// `[slots.<name>]` tables, one per slot, in file order.
    Named,
}

/// Where an entry lives: which slot, and its position there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct AliasTarget {
    pub(crate) slot: usize,
    pub(crate) index: usize,
}

impl Vocab {
    /// Assembles a vocabulary from parts that have already been validated.
    pub(crate) fn from_parts(
        name: String,
        source: String,
        range: (f64, f64),
        stopwords: Vec<String>,
        (mut slots, form): (Vec<Slot>, Form),
        aliases: Vec<(String, AliasTarget)>,
    ) -> Vocab {
        let mut index = HashMap::new();
        for (slot, table) in slots.iter().enumerate() {
            for (i, entry) in table.entries.iter().enumerate() {
                index.insert(entry.phrase.clone(), AliasTarget { slot, index: i });
            }
        }
        for (alias, target) in &aliases {
            index.insert(alias.clone(), *target);
            slots[target.slot].entries[target.index]
                .aliases
                .push(alias.clone());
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
            slots,
            form,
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

    /// The slots of a description, in order: `verb`, `noun` for Table III.
    pub fn slots(&self) -> &[Slot] {
        &self.slots
    }

    /// The slots' names, in order; the command channels are `command.<name>`.
    pub fn slot_names(&self) -> Vec<&str> {
        self.slots.iter().map(|s| s.name.as_str()).collect()
    }

    /// The position of the slot called `name`.
    pub fn slot_index(&self, name: &str) -> Option<usize> {
        self.slots.iter().position(|s| s.name == name)
    }

    /// Whether the vocab is the paper's shape: two slots, `verb` then `noun`.
    pub fn is_verb_noun(&self) -> bool {
        self.slot_names() == ["verb", "noun"]
    }

    /// Verbs in file order: slot 0 (empty if the vocab has no such slot).
    pub fn verbs(&self) -> &[Entry] {
        self.entries(Kind::Verb)
    }

    /// Nouns in file order: slot 1 (empty if the vocab has one slot).
    pub fn nouns(&self) -> &[Entry] {
        self.entries(Kind::Noun)
    }

    /// The entries of the paper's slot `kind` (slot 0 or 1), in file order.
    pub fn entries(&self, kind: Kind) -> &[Entry] {
        self.slots
            .get(kind.index())
            .map_or(&[], |s| s.entries.as_slice())
    }

    /// Aliases in file order, each with the slot and entry it stands for.
    pub fn aliases(&self) -> impl Iterator<Item = (&str, &str, &Entry)> + '_ {
        self.aliases.iter().map(|(alias, target)| {
            (
                alias.as_str(),
                self.slots[target.slot].name.as_str(),
                self.entry(*target),
            )
        })
    }

    /// Looks up a phrase or alias (normalised first) and returns the name of
    /// its slot and its entry.
    ///
    /// ```
    /// use mtdata_vocab::Vocab;
    /// let vocab = Vocab::table3();
    /// let (slot, entry) = vocab.lookup("Raise").unwrap();
    /// assert_eq!((slot, entry.phrase.as_str(), entry.value), ("verb", "lift", 0.8));
    /// assert!(vocab.lookup("fly").is_none());
    /// ```
    pub fn lookup(&self, phrase: &str) -> Option<(&str, &Entry)> {
        let target = *self.index.get(&normalize(phrase))?;
        Some((self.slots[target.slot].name.as_str(), self.entry(target)))
    }

    /// Like [`Vocab::lookup`], with the slot's position.
    pub(crate) fn find(&self, phrase: &str) -> Option<AliasTarget> {
        self.index.get(&normalize(phrase)).copied()
    }

    /// Every entry of every slot, in slot order then file order.
    pub(crate) fn all_entries(&self) -> impl Iterator<Item = &Entry> + '_ {
        self.slots.iter().flat_map(|s| &s.entries)
    }

    pub(crate) fn entry(&self, target: AliasTarget) -> &Entry {
        &self.slots[target.slot].entries[target.index]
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
