//! Command vocabulary for mtdata: turns a spoken command such as
//! "lift the ball" into the two numbers the network is trained on, the value
//! of its verb and the value of its noun (Table III of the paper).
//!
//! A vocabulary is a human-editable TOML file (see `data/vocab/table3.toml`)
//! listing verbs and nouns with their values, aliases ("raise" means "lift")
//! and stopwords ("the", "please", ...). It is validated when loaded, and
//! every error names the file, line and column.
//!
//! Main types:
//! - [`Vocab`]: a validated vocabulary; [`Vocab::table3`] is the paper's,
//!   [`Vocab::load`] reads another file, [`Vocab::to_toml_string`] writes the
//!   canonical form for dataset metadata.
//! - [`Vocab::encode`] turns a transcript into an [`Encoding`]; it ignores
//!   case, punctuation and stopwords, matches multi-word phrases longest
//!   first, and needs exactly one verb and one noun.
//!   [`Vocab::encode_strict`] also rejects unknown words.
//! - [`Vocab::decode`] maps values back to the nearest verb and noun, with
//!   distances ([`Decoding`]).
//! - [`edit`]: add, set, remove, rename and alias entries in a vocabulary
//!   file, keeping its comments and order (`toml_edit`), written atomically
//!   and refused with a reason when the result would break the table.
//! - [`encoder`]: the [`encoder::Encoder`] trait with the lookup table
//!   ([`encoder::TableEncoder`], 2 values) and word vectors
//!   ([`encoder::EmbeddingEncoder`], verb vector then noun vector, decoded by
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
//! assert_eq!((enc.verb.as_str(), enc.noun.as_str()), ("lift", "ball"));
//! assert_eq!((enc.verb_value, enc.noun_value), (0.8, 0.2));
//!
//! // Recorders often separate words with commas; unknown words are ignored.
//! let enc = vocab.encode("front,blue,cube,grab")?;
//! assert_eq!((enc.verb.as_str(), enc.noun.as_str()), ("grasp", "cubes"));
//! assert_eq!(enc.ignored, ["front", "blue"]);
//!
//! let err = vocab.encode("grap the ball").unwrap_err();
//! assert_eq!(
//!     err.to_string(),
//!     r#"no verb in "grap the ball": found noun "ball"; unknown word "grap" (closest: grasp)"#
//! );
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

pub use decode::{Decoding, Metric, Scored};
pub use error::{CommandProblem, Error, Location, Result, Suggestion, UnknownWord};
pub use parse::Encoding;
pub use vocab::{TABLE3_SOURCE, TABLE3_TOML, Vocab};
pub use words::normalize;

/// Which table an entry belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// An action, from `[verbs]`.
    Verb,
    /// An object, from `[nouns]`.
    Noun,
}

impl Kind {
    /// A line that could go in this kind's table, for error messages.
    fn example(self) -> &'static str {
        match self {
            Kind::Verb => "lift = 0.8",
            Kind::Noun => "ball = 0.2",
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

/// One verb or noun of a vocabulary.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// Canonical phrase: lowercase words separated by single spaces.
    pub phrase: String,
    /// The value the network sees.
    pub value: f64,
    /// Aliases that stand for this entry, normalised, in file order.
    pub aliases: Vec<String>,
}
