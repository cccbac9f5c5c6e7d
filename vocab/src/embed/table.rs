//! The words kept while a file is read, with the casing rule and the checks
//! every format shares (word bytes, duplicates).

use std::collections::HashMap;
use std::collections::hash_map::Entry;

use super::error::{EmbeddingError, EmbeddingPosition, escaped};
use super::{EmbeddingFormat, MAX_WORD_BYTES};

/// One kept lowercased word.
struct Slot {
    /// The vector in use: of the lowercase casing if seen, else of the first.
    vector: Box<[f32]>,
    /// Whether `vector` belongs to the lowercase casing.
    lowercase: bool,
    /// Every casing seen, with where it was, to report exact duplicates.
    casings: Vec<(String, EmbeddingPosition)>,
}

/// Vectors being collected from one file.
pub(crate) struct Table<'a> {
    pub(crate) source: &'a str,
    pub(crate) format: EmbeddingFormat,
    dim: usize,
    announced: Option<usize>,
    keep: &'a dyn Fn(&str) -> bool,
    slots: HashMap<String, Slot>,
    words_in_file: usize,
}

impl<'a> Table<'a> {
    pub(crate) fn new(
        source: &'a str,
        format: EmbeddingFormat,
        keep: &'a dyn Fn(&str) -> bool,
    ) -> Self {
        Table {
            source,
            format,
            dim: 0,
            announced: None,
            keep,
            slots: HashMap::new(),
            words_in_file: 0,
        }
    }

    /// Sets the vector dimension and the count the header announces (none for GloVe).
    pub(crate) fn set_shape(&mut self, dim: usize, announced: Option<usize>) {
        self.dim = dim;
        self.announced = announced;
    }

    /// Vectors the header announces.
    pub(crate) fn announced(&self) -> Option<usize> {
        self.announced
    }

    /// Vectors added so far.
    pub(crate) fn vectors(&self) -> usize {
        self.words_in_file
    }

    /// Adds a vector read at `at` (callers have checked its length is `dim`).
    pub(crate) fn add(
        &mut self,
        word: &str,
        vector: &[f32],
        at: impl FnOnce() -> EmbeddingPosition,
    ) -> Result<(), EmbeddingError> {
        self.words_in_file += 1;
        let lower = word.to_lowercase();
        if !(self.keep)(&lower) {
            return Ok(());
        }
        let is_lowercase = lower == word;
        match self.slots.entry(lower) {
            Entry::Vacant(slot) => {
                slot.insert(Slot {
                    vector: vector.into(),
                    lowercase: is_lowercase,
                    casings: vec![(word.to_owned(), at())],
                });
            }
            Entry::Occupied(mut slot) => {
                let slot = slot.get_mut();
                if let Some((_, first)) = slot.casings.iter().find(|(w, _)| w == word) {
                    return Err(EmbeddingError::DuplicateWord {
                        at: at(),
                        word: word.to_owned(),
                        first: Box::new(first.clone()),
                    });
                }
                if is_lowercase && !slot.lowercase {
                    slot.vector = vector.into();
                    slot.lowercase = true;
                }
                slot.casings.push((word.to_owned(), at()));
            }
        }
        Ok(())
    }

    /// (dim, vectors by lowercased word, vectors in the file).
    pub(crate) fn finish(self) -> (usize, HashMap<String, Box<[f32]>>, usize) {
        let vectors = self
            .slots
            .into_iter()
            .map(|(word, slot)| (word, slot.vector))
            .collect();
        (self.dim, vectors, self.words_in_file)
    }
}

/// Checks a word's bytes: 1 to [`MAX_WORD_BYTES`] bytes of UTF-8 without
/// control characters. `hint` is appended to the message (e.g. the likely cause).
pub(crate) fn check_word<'w>(
    bytes: &'w [u8],
    at: impl FnOnce() -> EmbeddingPosition,
    hint: &'static str,
) -> Result<&'w str, EmbeddingError> {
    if bytes.len() > MAX_WORD_BYTES {
        return Err(EmbeddingError::WordTooLong {
            at: at(),
            start: escaped(bytes),
            max: MAX_WORD_BYTES,
            hint,
        });
    }
    let bad_word = |problem, at: EmbeddingPosition, hint: &'static str| EmbeddingError::BadWord {
        at,
        found: escaped(bytes),
        problem,
        hint,
    };
    if bytes.is_empty() {
        return Err(bad_word("is empty", at(), hint));
    }
    let Ok(word) = std::str::from_utf8(bytes) else {
        return Err(EmbeddingError::InvalidUtf8Word {
            at: at(),
            found: escaped(bytes),
            hint,
        });
    };
    if word.chars().any(char::is_control) {
        return Err(bad_word("contains a control character", at(), hint));
    }
    Ok(word)
}
