//! Errors from loading a vocabulary file or encoding a command.
//!
//! Every message is written for the person who has to fix the input: it names
//! the file and position (for vocabulary files) or quotes the transcript (for
//! commands), says what was found, and offers the closest known words.

use std::fmt;
use std::path::PathBuf;

/// Result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;

/// Everything that can go wrong in this crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The vocabulary file could not be read.
    #[error("cannot read vocabulary file {}: {error}", path.display())]
    Io {
        /// File that was being read.
        path: PathBuf,
        /// Underlying I/O error (in the message, so not also a `source`).
        error: std::io::Error,
    },

    /// The file is not valid TOML, or a field has the wrong type or name.
    #[error("{at}: invalid vocabulary file: {message}; found `{found}`")]
    Syntax {
        /// Where the problem is.
        at: Location,
        /// What the TOML parser expected.
        message: String,
        /// The offending line, trimmed.
        found: String,
    },

    /// `range` is not two finite numbers with min < max.
    #[error("{at}: range [{}] must be two finite numbers, the first smaller, e.g. range = [0.0, 1.0]", list(.found))]
    BadRange {
        /// Where `range` is.
        at: Location,
        /// The numbers as written.
        found: Vec<f64>,
    },

    /// A slot's table (`[verbs]`, `[nouns]`, `[slots.<name>]`) is missing or has no entries.
    #[error("{file}: no {slot}s defined; add a [{table}] table with at least one entry, e.g. `{example}`", example = crate::example_line(.slot))]
    EmptyTable {
        /// Vocabulary file.
        file: String,
        /// Which slot.
        slot: String,
        /// The table that would hold it, e.g. `verbs` or `slots.colour`.
        table: String,
    },

    /// A `[slots.<name>]` table whose name cannot be a slot, or a file that
    /// mixes `[slots.*]` with `[verbs]`/`[nouns]`.
    #[error("{at}: {problem}")]
    BadSlots {
        /// Where the problem is.
        at: Location,
        /// What is wrong and what to write instead.
        problem: String,
    },

    /// A phrase, alias or stopword has no words once punctuation is removed.
    #[error(
        "{at}: {what} {raw:?} has no words once lowercased and stripped of punctuation; use letters or digits"
    )]
    EmptyPhrase {
        /// Where the phrase is.
        at: Location,
        /// The slot ("verb", "noun", ...), "alias", "alias target" or "stopword".
        what: String,
        /// The phrase as written.
        raw: String,
    },

    /// A stopword must be a single word.
    #[error("{at}: stopword {stopword:?} must be a single word; split it into separate stopwords")]
    MultiWordStopword {
        /// Where the stopword is.
        at: Location,
        /// The stopword, normalised.
        stopword: String,
    },

    /// A phrase or alias contains a stopword, so transcripts could never match it.
    #[error(
        "{at}: {what} \"{phrase}\" contains the stopword \"{word}\", which is removed from transcripts before matching; rephrase it or remove \"{word}\" from stopwords"
    )]
    StopwordInPhrase {
        /// Where the phrase is.
        at: Location,
        /// The slot ("verb", "noun", ...) or "alias".
        what: String,
        /// The phrase, normalised.
        phrase: String,
        /// The stopword it contains.
        word: String,
    },

    /// A value is NaN or infinite.
    #[error("{at}: {slot} \"{phrase}\" has value {value}, which is not a finite number")]
    NotFinite {
        /// Where the value is.
        at: Location,
        /// The slot (verb, noun, ...).
        slot: String,
        /// The phrase, normalised.
        phrase: String,
        /// The value.
        value: f64,
    },

    /// A value lies outside `range`.
    #[error(
        "{at}: {slot} \"{phrase}\" has value {value}, outside the allowed range [{min}, {max}]; change the value or `range`"
    )]
    OutOfRange {
        /// Where the value is.
        at: Location,
        /// The slot (verb, noun, ...).
        slot: String,
        /// The phrase, normalised.
        phrase: String,
        /// The value.
        value: f64,
        /// Lower bound (inclusive).
        min: f64,
        /// Upper bound (inclusive).
        max: f64,
    },

    /// The same phrase (after normalisation) appears twice among verbs and nouns.
    #[error(
        "{at}: {slot} \"{phrase}\" is already defined as a {first_slot} at line {first_line}; each phrase may appear only once across all slots"
    )]
    DuplicatePhrase {
        /// Where the second definition is.
        at: Location,
        /// Slot of the second definition.
        slot: String,
        /// The phrase, normalised.
        phrase: String,
        /// Slot of the first definition.
        first_slot: String,
        /// Line of the first definition.
        first_line: usize,
    },

    /// Two verbs (or two nouns) share a value, so the network could not tell them apart.
    #[error(
        "{at}: {slot} \"{phrase}\" has value {value}, the same as {slot} \"{other}\"; values must differ within the {slot}s"
    )]
    DuplicateValue {
        /// Where the second value is.
        at: Location,
        /// The slot (verb, noun, ...).
        slot: String,
        /// The phrase with the repeated value.
        phrase: String,
        /// The value.
        value: f64,
        /// The phrase that had the value first.
        other: String,
    },

    /// An alias is spelled like a verb or noun.
    #[error("{at}: alias \"{alias}\" is already a {slot}; remove the alias")]
    AliasIsPhrase {
        /// Where the alias is.
        at: Location,
        /// The alias, normalised.
        alias: String,
        /// The slot the phrase is a word of.
        slot: String,
    },

    /// Two aliases normalise to the same phrase.
    #[error("{at}: alias \"{alias}\" is already defined at line {first_line}; keep one of them")]
    DuplicateAlias {
        /// Where the second alias is.
        at: Location,
        /// The alias, normalised.
        alias: String,
        /// Line of the first definition.
        first_line: usize,
    },

    /// An alias points at another alias; chains would hide typos.
    #[error(
        "{at}: alias \"{alias}\" points at \"{target}\", which is itself an alias; point it at \"{entry}\" instead"
    )]
    AliasChain {
        /// Where the alias is.
        at: Location,
        /// The alias, normalised.
        alias: String,
        /// The alias it points at.
        target: String,
        /// The entry that alias stands for.
        entry: String,
    },

    /// An alias points at a phrase that is neither a verb nor a noun.
    #[error("{at}: alias \"{alias}\" points at \"{target}\", which is not a verb or noun (closest: {})", list_or_none(.closest))]
    UnknownAliasTarget {
        /// Where the alias is.
        at: Location,
        /// The alias, normalised.
        alias: String,
        /// The target, normalised.
        target: String,
        /// Known verbs and nouns close to the target.
        closest: Vec<String>,
    },

    /// An edit was refused because the result would break the vocabulary; the
    /// file was not changed.
    #[error("{file}: cannot {edit}: {reason}")]
    Refused {
        /// The vocabulary file.
        file: String,
        /// The edit, e.g. `add noun "box" = 0.9`.
        edit: String,
        /// Why, and what to do instead.
        reason: String,
    },

    /// A value given to decode is NaN or infinite.
    #[error("cannot decode the {slot} value {value}: it is not a finite number")]
    NotFiniteOutput {
        /// Which slot of the command.
        slot: String,
        /// The value.
        value: f64,
    },

    /// The number of values given to decode does not match the encoder.
    #[error(
        "cannot decode {found} values: this encoder makes {expected} (one part per slot of the vocab, in its order)"
    )]
    DecodeWidth {
        /// Values the encoder makes per command.
        expected: usize,
        /// Values given.
        found: usize,
    },

    /// An embedding file could not be read.
    #[error(transparent)]
    Embedding(#[from] crate::embed::EmbeddingError),

    /// An encoding names an entry this encoder's vocabulary does not have
    /// (it was parsed with another vocabulary).
    #[error(
        "the {slot} \"{phrase}\" is not in this encoder's vocabulary; encode with the same vocabulary the encoder was built from"
    )]
    UnknownEntry {
        /// The slot (verb, noun, ...).
        slot: String,
        /// The phrase.
        phrase: String,
    },

    /// An `--encoder` argument that names no encoder.
    #[error(
        "unknown encoder {found:?}; use `table3` (the vocabulary's values), `onehot` (one channel per word), `word2vec:PATH` (text or binary) or `glove:PATH`"
    )]
    BadEncoder {
        /// The argument as given.
        found: String,
    },

    /// Words of the vocabulary that the embedding file does not contain.
    #[error("{source_file}: no vector for {}; add the words to the embedding file, or rename or remove those entries with `mtdata vocab rename`/`remove`", missing_list(.missing))]
    MissingWords {
        /// The embedding file.
        source_file: String,
        /// (entry phrase, missing word) pairs.
        missing: Vec<(String, String)>,
    },

    /// An entry's vector cannot be decoded by cosine: all zeros, or pointing
    /// the same way as another entry's.
    #[error("{source_file}: the {slot} \"{phrase}\" {}", match .other { None => "has an all-zero or non-finite vector, so cosine decoding cannot find it".to_owned(), Some(o) => format!("has the same direction as the {slot} \"{o}\", so decoding could not tell them apart") })]
    UnusableVector {
        /// The embedding file.
        source_file: String,
        /// The slot (verb, noun, ...).
        slot: String,
        /// The entry.
        phrase: String,
        /// The entry it cannot be told apart from, if that is the problem.
        other: Option<String>,
    },

    /// A transcript does not name exactly one word of every slot (or, in
    /// strict mode, contains unknown words).
    #[error("{}", command_message(.text, .problems, .found, .unknown))]
    Command {
        /// The transcript as given.
        text: String,
        /// What is wrong, in a fixed order: slot by slot, then unknown words.
        problems: Vec<CommandProblem>,
        /// Per slot (name, distinct words found as canonical phrases in order
        /// of mention), in slot order.
        found: Vec<(String, Vec<String>)>,
        /// Distinct unknown words, in order of mention, with suggestions.
        unknown: Vec<UnknownWord>,
    },
}

/// Position in a vocabulary file; shown as `file:line:column` (1-based, columns in characters).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// File path, or `<embedded table3>` / whatever source name the caller gave.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column, counted in characters.
    pub column: usize,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.column)
    }
}

/// One reason a transcript could not be encoded.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum CommandProblem {
    /// No word of this slot (named) was found.
    Missing(String),
    /// Two or more different words of this slot were found.
    Several(String),
    /// Strict mode only: some words are not in the vocabulary.
    UnknownWords,
}

/// An unknown word of a transcript and the known phrases it most resembles.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownWord {
    /// The word, lowercased.
    pub word: String,
    /// Up to three known phrases within edit distance 2, closest first.
    pub closest: Vec<Suggestion>,
}

/// A known phrase suggested in place of an unknown word.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Suggestion {
    /// The phrase as it would be written in a transcript (an entry or alias).
    pub phrase: String,
    /// The entry it stands for; equal to `phrase` unless `phrase` is an alias.
    pub entry: String,
}

impl fmt::Display for Suggestion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.phrase == self.entry {
            f.write_str(&self.phrase)
        } else {
            write!(f, "{} (= {})", self.phrase, self.entry)
        }
    }
}

fn list<T: fmt::Display>(items: &[T]) -> String {
    let parts: Vec<String> = items.iter().map(ToString::to_string).collect();
    mtdata_output::message::list(&parts, mtdata_output::message::LIST_MAX)
}

fn missing_list(missing: &[(String, String)]) -> String {
    let parts: Vec<String> = missing
        .iter()
        .map(|(phrase, word)| {
            if phrase == word {
                format!("\"{word}\"")
            } else {
                format!("\"{word}\" (in \"{phrase}\")")
            }
        })
        .collect();
    parts.join(", ")
}

pub(crate) fn list_or_none<T: fmt::Display>(items: &[T]) -> String {
    if items.is_empty() {
        return "none".to_owned();
    }
    list(items)
}

/// The message of [`Error::Command`], e.g.
/// `no verb in "grap the ball": found noun "ball"; unknown word "grap" (closest: grasp)`.
fn command_message(
    text: &str,
    problems: &[CommandProblem],
    found: &[(String, Vec<String>)],
    unknown: &[UnknownWord],
) -> String {
    let plural = |n: usize, one: &str| {
        if n == 1 {
            one.to_owned()
        } else {
            format!("{one}s")
        }
    };
    let what: Vec<String> = problems
        .iter()
        .map(|p| match p {
            CommandProblem::Missing(slot) => format!("no {slot}"),
            CommandProblem::Several(slot) => format!("more than one {slot}"),
            CommandProblem::UnknownWords => plural(unknown.len(), "unknown word"),
        })
        .collect();
    let quoted = |items: &[String]| -> String {
        let parts: Vec<String> = items.iter().map(|s| format!("{s:?}")).collect();
        parts.join(", ")
    };
    let parts: Vec<String> = found
        .iter()
        .filter(|(_, words)| !words.is_empty())
        .map(|(slot, words)| format!("{} {}", plural(words.len(), slot), quoted(words)))
        .collect();
    let found = if parts.is_empty() {
        let names: Vec<&str> = found.iter().map(|(slot, _)| slot.as_str()).collect();
        format!("no {}", or_list(&names))
    } else {
        parts.join(", ")
    };
    let mut message = format!("{} in {text:?}: found {found}", what.join(" and "));
    if !unknown.is_empty() {
        let label = plural(unknown.len(), "unknown word");
        let parts: Vec<String> = unknown
            .iter()
            .map(|u| format!("{:?} (closest: {})", u.word, list_or_none(&u.closest)))
            .collect();
        message.push_str(&format!("; {label} {}", parts.join(", ")));
    }
    message
}

/// `verb or noun`, `verb, colour or manner`.
fn or_list(names: &[&str]) -> String {
    match names {
        [] => "word".to_owned(),
        [one] => (*one).to_owned(),
        [rest @ .., last] => format!("{} or {last}", rest.join(", ")),
    }
}
