//! Word embeddings: reads word2vec (text or binary) and GloVe files, so a
//! command can be encoded as word vectors instead of Table III numbers.
//!
//! Files such as GoogleNews (3.6 GB) are streamed: only the words the caller
//! asks for are kept, but the whole file is checked, so a truncated download
//! or a wrong header is an error, never a silently smaller table. Every
//! error names the file and the line, column or byte offset.
//!
//! Words are looked up lowercased. When a file has several casings of a word
//! ("ball", "Ball"), the lowercase one is used, else the first in the file.
//!
//! ```
//! use mtdata_vocab::embed::{EmbeddingFormat, Embeddings};
//!
//! let file = "3 2\nball 0.5 -1\nBall 2 2\nthe 0 1\n";
//! let keep = |word: &str| word != "the";
//! let vectors = Embeddings::from_reader(file.as_bytes(), EmbeddingFormat::Word2VecText, "v.txt", &keep)?;
//! assert_eq!((vectors.dim(), vectors.words_in_file(), vectors.len()), (2, 3, 1));
//! assert_eq!(vectors.get("BALL"), Some(&[0.5, -1.0][..]));
//! assert_eq!(vectors.get("the"), None);
//! # Ok::<(), mtdata_vocab::embed::EmbeddingError>(())
//! ```

mod binary;
mod error;
mod header;
mod input;
mod table;
mod text_format;

use std::fmt;
use std::io::{BufRead, BufReader};
use std::path::Path;

pub use error::{Cut, EmbeddingError, EmbeddingPosition};

use input::Input;
use table::Table;

/// Longest word accepted, in bytes; longer means the reader is looking at garbage.
pub const MAX_WORD_BYTES: usize = 1000;

/// Largest vector dimension accepted.
pub const MAX_DIM: usize = 100_000;

/// Longest text line accepted, in bytes (a word and [`MAX_DIM`] values of up to 40 characters).
pub const MAX_LINE_BYTES: usize = MAX_WORD_BYTES + 41 * MAX_DIM;

/// Longest word2vec header line accepted, in bytes.
pub const MAX_HEADER_BYTES: usize = 256;

/// Layout of an embedding file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EmbeddingFormat {
    /// Header `count dim`, then `count` lines `word v1 .. vdim`.
    Word2VecText,
    /// Header line `count dim`, then per vector the word, a space, `dim`
    /// little-endian float32 and optionally a newline.
    Word2VecBinary,
    /// No header; lines `word v1 .. vdim`, `dim` set by the first line.
    GloveText,
}

impl EmbeddingFormat {
    /// How many leading bytes of a file [`detect_word2vec`](Self::detect_word2vec) wants.
    pub const DETECT_HEAD_BYTES: usize = 4096;

    /// Tells word2vec text from binary by the start of a file (ideally its
    /// first [`DETECT_HEAD_BYTES`](Self::DETECT_HEAD_BYTES)): binary if the
    /// bytes after the header line contain NUL, another control byte than
    /// tab, CR or LF, or invalid UTF-8 (a multi-byte character cut by the
    /// end of `head` does not count). Text otherwise, including when `head`
    /// has no complete header line; the reader then reports what is wrong.
    pub fn detect_word2vec(head: &[u8]) -> EmbeddingFormat {
        binary::detect(head)
    }

    /// What a file of this format starts with, for error messages.
    fn first_line(self) -> &'static str {
        match self {
            EmbeddingFormat::Word2VecText | EmbeddingFormat::Word2VecBinary => {
                "a header line `count dim` such as `3000000 300`"
            }
            EmbeddingFormat::GloveText => "lines `word v1 v2 ...`",
        }
    }
}

impl fmt::Display for EmbeddingFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            EmbeddingFormat::Word2VecText => "word2vec text",
            EmbeddingFormat::Word2VecBinary => "word2vec binary",
            EmbeddingFormat::GloveText => "GloVe text",
        })
    }
}

/// The vectors of the words kept from an embedding file.
#[derive(Debug, Clone)]
pub struct Embeddings {
    dim: usize,
    format: EmbeddingFormat,
    source: String,
    /// Keyed by the lowercased word.
    vectors: std::collections::HashMap<String, Box<[f32]>>,
    words_in_file: usize,
}

impl Embeddings {
    /// Reads an embedding file, keeping the words `keep` accepts.
    ///
    /// `keep` is asked with each word lowercased. The file is streamed, and
    /// all of it is checked even if every wanted word has been seen, so a
    /// truncated or corrupt file is always an error. The same word twice is
    /// an error for the words kept (only their vectors would be ambiguous).
    pub fn read(
        path: &Path,
        format: EmbeddingFormat,
        keep: &dyn Fn(&str) -> bool,
    ) -> Result<Embeddings, EmbeddingError> {
        let source = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|error| EmbeddingError::Io {
            file: source.clone(),
            error,
        })?;
        let reader = BufReader::with_capacity(1 << 18, file);
        Embeddings::from_reader(reader, format, &source, keep)
    }

    /// Like [`read`](Self::read), from any reader; `source` names it in errors.
    pub fn from_reader<R: BufRead>(
        reader: R,
        format: EmbeddingFormat,
        source: &str,
        keep: &dyn Fn(&str) -> bool,
    ) -> Result<Embeddings, EmbeddingError> {
        let mut input = Input::new(reader);
        let table = Table::new(source, format, keep);
        let table = match format {
            EmbeddingFormat::Word2VecText => text_format::read_word2vec(&mut input, table),
            EmbeddingFormat::GloveText => text_format::read_glove(&mut input, table),
            EmbeddingFormat::Word2VecBinary => binary::read(&mut input, table),
        }?;
        let (dim, vectors, words_in_file) = table.finish();
        Ok(Embeddings {
            dim,
            format,
            source: source.to_owned(),
            vectors,
            words_in_file,
        })
    }

    /// Number of values per vector.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The format the file was read as.
    pub fn format(&self) -> EmbeddingFormat {
        self.format
    }

    /// The path (or source name) the vectors came from.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Number of vectors in the file, kept or not.
    pub fn words_in_file(&self) -> usize {
        self.words_in_file
    }

    /// Number of distinct lowercased words kept.
    pub fn len(&self) -> usize {
        self.vectors.len()
    }

    /// Whether no word was kept.
    pub fn is_empty(&self) -> bool {
        self.vectors.is_empty()
    }

    /// The vector of `word`, looked up lowercased.
    pub fn get(&self, word: &str) -> Option<&[f32]> {
        self.vectors.get(&word.to_lowercase()).map(|v| &v[..])
    }
}

/// An I/O error while reading `source`.
fn io_error(source: &str) -> impl FnOnce(std::io::Error) -> EmbeddingError + '_ {
    move |error| EmbeddingError::Io {
        file: source.to_owned(),
        error,
    }
}
