//! word2vec binary: header line `count dim`, then per vector the word, one
//! space, `dim` little-endian float32, and optionally `\n`.
//!
//! The original C tool writes the newline after each vector; gensim 4 does
//! not. Both are read, also mixed, since a word never starts with `\n`.
//! Fixed-size records make every truncation detectable: the file must end
//! right after the last announced vector (and its optional newline).

use std::io::BufRead;

use super::EmbeddingFormat;
use super::error::{Cut, EmbeddingError, EmbeddingPosition};
use super::header::read_header;
use super::input::{Input, Until};
use super::table::{Table, check_word};
use super::{MAX_WORD_BYTES, io_error};

/// Appended to errors about a word.
const BINARY_HINT: &str = "; if the header's dim is wrong, words and values are read out of step (or the file is not word2vec binary)";

/// Bytes per value.
const F32_BYTES: usize = 4;

/// Reads a word2vec binary file.
pub(crate) fn read<'a, R: BufRead>(
    input: &mut Input<R>,
    mut table: Table<'a>,
) -> Result<Table<'a>, EmbeddingError> {
    let source = table.source;
    let (count, dim) = read_header(input, source, table.format)?;
    table.set_shape(dim, Some(count));
    let at = |offset, vector| EmbeddingPosition::Byte {
        file: source.to_owned(),
        offset,
        vector,
    };
    let mut word = Vec::new();
    // dim <= MAX_DIM, so this is at most 400 kB whatever the file says.
    let mut raw = vec![0u8; dim * F32_BYTES];
    let mut values = Vec::with_capacity(dim);
    for vector in 1..=count {
        skip_newline(input, source)?;
        let start = input.offset();
        let until = input
            .read_until(b' ', &mut word, MAX_WORD_BYTES)
            .map_err(io_error(source))?;
        if until == Until::Eof {
            let cut = if word.is_empty() {
                Cut::BetweenVectors
            } else {
                Cut::Word { start }
            };
            return Err(EmbeddingError::Truncated {
                at: at(input.offset(), vector),
                vectors: vector - 1,
                expected: Some(count),
                cut,
            });
        }
        let text = check_word(&word, || at(start, vector), BINARY_HINT)?.to_owned();
        let values_start = input.offset();
        let got = input.read_full(&mut raw).map_err(io_error(source))?;
        if got < raw.len() {
            return Err(EmbeddingError::Truncated {
                at: at(input.offset(), vector),
                vectors: vector - 1,
                expected: Some(count),
                cut: Cut::Values {
                    found: got,
                    needed: raw.len(),
                },
            });
        }
        values.clear();
        for (index, bytes) in raw.chunks_exact(F32_BYTES).enumerate() {
            let value = f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]);
            if !value.is_finite() {
                return Err(EmbeddingError::NonFinite {
                    at: at(values_start + (index * F32_BYTES) as u64, vector),
                    word: text,
                    index: index + 1,
                    found: value.to_string(),
                });
            }
            values.push(value);
        }
        table.add(&text, &values, || at(start, vector))?;
    }
    skip_newline(input, source)?;
    let extra_at = at(input.offset(), count.saturating_add(1));
    let (extra_bytes, _) = input.drain().map_err(io_error(source))?;
    if extra_bytes > 0 {
        return Err(EmbeddingError::TooManyVectors {
            at: extra_at,
            expected: count,
            extra_bytes,
        });
    }
    Ok(table)
}

/// Consumes the newline the C tool writes after a vector, if there is one.
fn skip_newline<R: BufRead>(input: &mut Input<R>, source: &str) -> Result<(), EmbeddingError> {
    if input.peek().map_err(io_error(source))? == Some(b'\n') {
        input.skip_byte();
    }
    Ok(())
}

/// See [`EmbeddingFormat::detect_word2vec`].
pub(crate) fn detect(head: &[u8]) -> EmbeddingFormat {
    let Some(newline) = head.iter().position(|&b| b == b'\n') else {
        return EmbeddingFormat::Word2VecText;
    };
    let rest = head.get(newline + 1..).unwrap_or_default();
    let control = rest
        .iter()
        .any(|&b| b.is_ascii_control() && !matches!(b, b'\t' | b'\n' | b'\r'));
    let invalid_utf8 = match std::str::from_utf8(rest) {
        Ok(_) => false,
        // `error_len() == None`: a character cut by the end of `head`.
        Err(e) => e.error_len().is_some(),
    };
    if control || invalid_utf8 {
        EmbeddingFormat::Word2VecBinary
    } else {
        EmbeddingFormat::Word2VecText
    }
}
