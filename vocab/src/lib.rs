//! Command vocabulary for mtdata: turns a spoken command such as
//! "lift the ball" into the numbers the network is trained on, one per slot
//! of the description: the value of its verb and the value of its noun
//! (Table III of the paper), or, for a vocab of named slots, one value per
//! slot (`verb`, `colour`, `manner`, ...).
//!
//! A vocabulary is a human-editable TOML file (see `data/vocab/table3.toml`)
//! listing verbs and nouns with their values, aliases ("raise" means "lift")
//! and stopwords ("the", "please", ...). A file with `[slots.<name>]` tables
//! in place of `[verbs]` and `[nouns]` declares its own slots, in the order
//! the tables appear. It is validated when loaded, and every error names the
//! file, line and column.
//!
//! Main types:
//! - [`Vocab`]: a validated vocabulary; [`Vocab::table3`] is the paper's,
//!   [`Vocab::load`] reads another file, [`Vocab::to_toml_string`] writes the
//!   canonical form for dataset metadata.
//! - [`Vocab::encode`] turns a transcript into an [`Encoding`]; it ignores
//!   case, punctuation and stopwords, matches multi-word phrases longest
//!   first, and needs exactly one word of every slot.
//!   [`Vocab::encode_strict`] also rejects unknown words.
//! - [`Vocab::decode`] maps values back to the nearest verb and noun, with
//!   distances ([`Decoding`]); [`Vocab::decode_values`] does it for any
//!   number of slots.
//! - [`edit`]: add, set, remove, rename and alias entries in a vocabulary
//!   file, keeping its comments and order (`toml_edit`), written atomically
//!   and refused with a reason when the result would break the table.
//! - [`encoder`]: the [`encoder::Encoder`] trait with the lookup table
//!   ([`encoder::TableEncoder`], 2 values) and word vectors
//!   ([`encoder::EmbeddingEncoder`], one vector per slot, decoded by
//!   cosine), chosen by [`encoder::EncoderChoice`] (`table3`,
//!   `word2vec:PATH`, `glove:PATH`).
//! - [`embed`]: streaming readers for word2vec text/binary and GloVe files.
//! - [`Error`]: every failure, with a message that says how to fix the input.
//!
//! ```
//! use mtdata_vocab::Vocab;
//!
//! let vocab = Vocab::table3();
//! let enc = vocab.encode("Lift the ball.")?;
//! assert_eq!((enc.verb(), enc.noun()), ("lift", "ball"));
//! assert_eq!(enc.values(), [0.8, 0.2]);
//!
//! // Recorders often separate words with commas; unknown words are ignored.
//! let enc = vocab.encode("front,blue,cube,grab")?;
//! assert_eq!((enc.verb(), enc.noun()), ("grasp", "cubes"));
//! assert_eq!(enc.ignored, ["front", "blue"]);
//!
//! let err = vocab.encode("grap the ball").unwrap_err();
//! assert_eq!(
//!     err.to_string(),
//!     r#"no verb in "grap the ball": found noun "ball"; unknown word "grap" (closest: grasp)"#
//! );
//!
//! // A vocab of named slots: one value per slot, in the file's order.
//! let slots = Vocab::from_toml_str(
//!     "name = \"prae\"\n[slots.verb]\nlift = 0.0\npush = 1.0\n\
//!      [slots.colour]\nred = 0.0\nblue = 1.0\n\
//!      [slots.manner]\nslowly = 0.0\nfast = 1.0\n\
//!      [aliases]\nscarlet = \"red\"\n",
//!     "prae.toml",
//! )?;
//! let enc = slots.encode("push scarlet slowly")?;
//! assert_eq!(enc.phrases(), ["push", "red", "slowly"]);
//! assert_eq!(enc.values(), [1.0, 0.0, 0.0]);
//! # Ok::<(), mtdata_vocab::Error>(())
//! ```

mod decode;
pub mod edit;
pub mod embed;
pub mod encoder;
mod error;
mod parse;
mod toml_file;
mod validate;
mod vocab;
mod words;

use std::fmt;

use serde::{Deserialize, Serialize};

pub use decode::{Decoding, Metric, Scored, SlotCandidates};
pub use error::{CommandProblem, Error, Location, Result, Suggestion, UnknownWord};
pub use parse::{Encoding, SlotWord};
pub use vocab::{TABLE3_SOURCE, TABLE3_TOML, Vocab};
pub use words::normalize;

/// The paper's two slots, by position: the verb is slot 0 and the noun
/// slot 1 of Table III (and of any two-slot vocab). Code that is about the
/// paper's commands (the iCub generator, the Case 2 study) names them this
/// way; code that works for any vocab goes through [`Vocab::slots`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// An action: `[verbs]`, slot 0.
    Verb,
    /// An object: `[nouns]`, slot 1.
    Noun,
}

impl Kind {
    /// The slot's position in a description.
    pub fn index(self) -> usize {
        match self {
            Kind::Verb => 0,
            Kind::Noun => 1,
        }
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Kind::Verb => "verb",
            Kind::Noun => "noun",
        })
    }
}

/// One slot of a description (`verb`, `colour`, `manner`, ...): its words in
/// file order. Each slot is one channel of the command, `command.<name>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Slot {
    /// The slot's name: `verb` and `noun` for Table III, else as the file's
    /// `[slots.<name>]` table names it.
    pub name: String,
    /// Its words (phrases) and their values, in file order.
    pub entries: Vec<Entry>,
}

/// A line that could go in a slot's table, for error messages.
pub(crate) fn example_line(slot: &str) -> &'static str {
    match slot {
        "verb" => "lift = 0.8",
        "noun" => "ball = 0.2",
        _ => "word = 0.5",
    }
}

/// One word (or phrase) of a slot: a verb, a noun, a colour, ...
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// Canonical phrase: lowercase words separated by single spaces.
    pub phrase: String,
    /// The value the network sees.
    pub value: f64,
    /// Aliases that stand for this entry, normalised, in file order.
    pub aliases: Vec<String>,
}
