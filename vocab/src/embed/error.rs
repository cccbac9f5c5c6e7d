//! Errors from reading a word-embedding file.
//!
//! Every message starts with where the problem is (`file:line:column` for text
//! formats and headers, `file: byte offset N (vector i of n)` in binary data),
//! then says what was expected, what was found and how to fix it.

use std::fmt;

use super::EmbeddingFormat;

/// Where in an embedding file a problem is.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum EmbeddingPosition {
    /// A place in a text line (text formats, and the header of binary files).
    Line {
        /// File path, or the source name given to `from_reader`.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column, counted in characters.
        column: usize,
    },
    /// A place in the binary part of a word2vec binary file.
    Byte {
        /// File path, or the source name given to `from_reader`.
        file: String,
        /// Offset from the start of the file, in bytes.
        offset: u64,
        /// 1-based index of the vector being read.
        vector: usize,
    },
}

impl fmt::Display for EmbeddingPosition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EmbeddingPosition::Line { file, line, column } => write!(f, "{file}:{line}:{column}"),
            EmbeddingPosition::Byte {
                file,
                offset,
                vector,
            } => write!(f, "{file}: byte offset {offset} (vector {vector})"),
        }
    }
}

/// Where a truncated file ends.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Cut {
    /// Inside the header line: no newline after it.
    Header,
    /// After a complete vector, before the next one.
    BetweenVectors,
    /// Inside the word of a binary vector.
    Word {
        /// Byte offset where the word starts.
        start: u64,
    },
    /// Inside the float32 values of a binary vector.
    Values {
        /// Bytes of values present.
        found: usize,
        /// Bytes of values a vector has (4 × dim).
        needed: usize,
    },
    /// Inside the last text line, which has too few values and no newline.
    Line {
        /// Values present.
        found: usize,
        /// Values a vector has.
        dim: usize,
    },
    /// After the last text line, which is complete but has no newline: a
    /// cut inside its last value would look the same.
    NoFinalNewline,
}

impl fmt::Display for Cut {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Cut::Header => f.write_str("inside the header line"),
            Cut::BetweenVectors => f.write_str("between two vectors"),
            Cut::Word { start } => write!(f, "inside a word that starts at byte offset {start}"),
            Cut::Values { found, needed } => write!(
                f,
                "inside the values of a vector, after {found} of their {needed} bytes"
            ),
            Cut::Line { found, dim } => write!(
                f,
                "inside the last line, which has {found} of {dim} values and no newline"
            ),
            Cut::NoFinalNewline => f.write_str(
                "without a newline after the last line (if the file is complete, add one)",
            ),
        }
    }
}

/// Everything that can go wrong reading an embedding file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EmbeddingError {
    /// The file could not be opened or read.
    #[error("cannot read embedding file {file}: {error}")]
    Io {
        /// File that was being read.
        file: String,
        /// Underlying I/O error (in the message, so not also a `source`).
        error: std::io::Error,
    },

    /// The file has no data at all.
    #[error("{file}: embedding file is empty; a {format} file starts with {}", format.first_line())]
    Empty {
        /// The file.
        file: String,
        /// The format it was read as.
        format: EmbeddingFormat,
    },

    /// The word2vec header is not two positive integers.
    #[error(
        "{at}: the word2vec header must be two positive integers `count dim` (e.g. `3000000 300`), found `{found}`{hint}"
    )]
    BadHeader {
        /// The header line.
        at: EmbeddingPosition,
        /// The header as written (shortened if long).
        found: String,
        /// A guess at the cause, starting with "; ", or empty.
        hint: &'static str,
    },

    /// A GloVe file starts with what looks like a word2vec header.
    #[error(
        "{at}: line `{found}` looks like a word2vec header (`count dim`), not a GloVe vector; read the file as word2vec"
    )]
    HeaderInGlove {
        /// Line 1.
        at: EmbeddingPosition,
        /// The line as written.
        found: String,
    },

    /// The vectors have no values.
    #[error("{at}: vectors have dimension 0; every word needs at least one value")]
    ZeroDim {
        /// The header, or line 1 of a GloVe file.
        at: EmbeddingPosition,
    },

    /// The dimension is beyond [`MAX_DIM`](super::MAX_DIM).
    #[error(
        "{at}: vectors have dimension {dim}, more than the limit of {max}; a value this large usually means the header is garbage"
    )]
    DimTooLarge {
        /// The header, or line 1 of a GloVe file.
        at: EmbeddingPosition,
        /// The dimension found.
        dim: usize,
        /// The limit.
        max: usize,
    },

    /// The file ends before all vectors are read.
    #[error(
        "{at}: file ends {cut}; {}; the file looks truncated (an interrupted download or copy?): get it again",
        complete(*.vectors, *.expected)
    )]
    Truncated {
        /// Where the file ends.
        at: EmbeddingPosition,
        /// Complete vectors read.
        vectors: usize,
        /// Vectors the header announces (none for GloVe).
        expected: Option<usize>,
        /// What the end cuts through.
        cut: Cut,
    },

    /// The file goes on after the vectors the header announces.
    #[error(
        "{at}: the header announces {expected} vectors, but the file goes on for {extra_bytes} more bytes; correct the count in the header or remove the extra data"
    )]
    TooManyVectors {
        /// Where the extra data starts.
        at: EmbeddingPosition,
        /// Vectors the header announces.
        expected: usize,
        /// Bytes after the last announced vector.
        extra_bytes: u64,
    },

    /// A word2vec text line has a different number of values than the header's dim.
    #[error(
        "{at}: \"{word}\" has {found} values, but the header says vectors have {expected}; fix the line or the header"
    )]
    WrongWidth {
        /// The line.
        at: EmbeddingPosition,
        /// The line's word.
        word: String,
        /// The header's dim.
        expected: usize,
        /// Values on the line.
        found: usize,
    },

    /// A GloVe line has a different number of values than line 1.
    #[error(
        "{at}: \"{word}\" has {found} values, but line 1 has {expected}; all GloVe lines must be equally wide (a word containing a space also gives this)"
    )]
    Ragged {
        /// The line.
        at: EmbeddingPosition,
        /// The line's word.
        word: String,
        /// Values on line 1.
        expected: usize,
        /// Values on this line.
        found: usize,
    },

    /// A text value is not a number.
    #[error("{at}: value {index} of \"{word}\" is `{found}`, which is not a number")]
    BadValue {
        /// The value.
        at: EmbeddingPosition,
        /// The vector's word.
        word: String,
        /// 1-based index of the value in the vector.
        index: usize,
        /// The value as written (shortened if long).
        found: String,
    },

    /// A value is NaN or infinite.
    #[error(
        "{at}: value {index} of \"{word}\" is {found}, which is not a finite number; the file is corrupt or was written from a diverged model"
    )]
    NonFinite {
        /// The value.
        at: EmbeddingPosition,
        /// The vector's word.
        word: String,
        /// 1-based index of the value in the vector.
        index: usize,
        /// The value as written (text) or read (binary).
        found: String,
    },

    /// A text line holds binary data.
    #[error(
        "{at}: the values of \"{word}\" contain binary data (control bytes or invalid UTF-8); if this is a word2vec binary file, read it as binary"
    )]
    BinaryInText {
        /// The line.
        at: EmbeddingPosition,
        /// The line's word.
        word: String,
    },

    /// A word is not valid UTF-8.
    #[error("{at}: word {found} is not valid UTF-8{hint}")]
    InvalidUtf8Word {
        /// The word.
        at: EmbeddingPosition,
        /// The word's bytes, escaped.
        found: String,
        /// A guess at the cause, starting with "; ", or empty.
        hint: &'static str,
    },

    /// A word is longer than [`MAX_WORD_BYTES`](super::MAX_WORD_BYTES).
    #[error("{at}: word starting {start} is longer than {max} bytes{hint}")]
    WordTooLong {
        /// Where the word starts.
        at: EmbeddingPosition,
        /// Its first bytes, escaped.
        start: String,
        /// The limit.
        max: usize,
        /// A guess at the cause, starting with "; ", or empty.
        hint: &'static str,
    },

    /// A word is empty or contains control characters.
    #[error("{at}: word {found} {problem}{hint}")]
    BadWord {
        /// The word.
        at: EmbeddingPosition,
        /// The word's bytes, escaped.
        found: String,
        /// What is wrong with it.
        problem: &'static str,
        /// A guess at the cause, starting with "; ", or empty.
        hint: &'static str,
    },

    /// The same word appears twice, so its vector would be ambiguous.
    #[error("{at}: word \"{word}\" already has a vector at {first}; remove one of them")]
    DuplicateWord {
        /// The second occurrence.
        at: EmbeddingPosition,
        /// The word, exactly as written.
        word: String,
        /// The first occurrence (boxed to keep the error small).
        first: Box<EmbeddingPosition>,
    },

    /// A text line is longer than [`MAX_LINE_BYTES`](super::MAX_LINE_BYTES).
    #[error("{at}: line is longer than {max} bytes; this is not a word-vector line")]
    LineTooLong {
        /// The line.
        at: EmbeddingPosition,
        /// The limit.
        max: usize,
    },

    /// An empty line between vectors.
    #[error("{at}: empty line; every line must be `word v1 v2 ...`: remove it")]
    BlankLine {
        /// The line.
        at: EmbeddingPosition,
    },
}

/// "3 of the 10 vectors the header announces are complete", for `Truncated`.
fn complete(vectors: usize, expected: Option<usize>) -> String {
    match expected {
        Some(n) => format!("{vectors} of the {n} vectors the header announces are complete"),
        None => format!("the {vectors} vectors before are complete"),
    }
}

/// Shows bytes as a quoted string with non-printable bytes escaped, at most
/// 40 bytes, so garbage can be shown without flooding the terminal.
pub(crate) fn escaped(bytes: &[u8]) -> String {
    const SHOWN: usize = 40;
    let shown = bytes.get(..SHOWN).unwrap_or(bytes);
    let mut out = format!("\"{}\"", shown.escape_ascii());
    if shown.len() < bytes.len() {
        out.push_str("...");
    }
    out
}
