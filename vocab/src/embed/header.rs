//! The word2vec header line `count dim`, shared by the text and binary formats.

use std::io::BufRead;

use super::error::{Cut, EmbeddingError, EmbeddingPosition, escaped};
use super::input::{Input, Until};
use super::{EmbeddingFormat, MAX_DIM, MAX_HEADER_BYTES, io_error};

/// Reads line 1 and returns (count, dim), both positive, dim at most [`MAX_DIM`].
pub(crate) fn read_header<R: BufRead>(
    input: &mut Input<R>,
    source: &str,
    format: EmbeddingFormat,
) -> Result<(usize, usize), EmbeddingError> {
    let mut buf = Vec::new();
    let until = input
        .read_until(b'\n', &mut buf, MAX_HEADER_BYTES)
        .map_err(io_error(source))?;
    let blank = buf.iter().all(u8::is_ascii_whitespace);
    let at = |column| EmbeddingPosition::Line {
        file: source.to_owned(),
        line: 1,
        column,
    };
    let bad = |found, hint| EmbeddingError::BadHeader {
        at: at(1),
        found,
        hint,
    };
    match until {
        Until::Limit => Err(bad(
            escaped(&buf),
            "; there is no newline near the start, so this is not a word2vec file",
        )),
        Until::Eof if blank => Err(EmbeddingError::Empty {
            file: source.to_owned(),
            format,
        }),
        Until::Eof => Err(EmbeddingError::Truncated {
            at: at(String::from_utf8_lossy(&buf).chars().count() + 1),
            vectors: 0,
            expected: parse(&buf, &at, &bad).ok().map(|(count, _)| count),
            cut: Cut::Header,
        }),
        Until::Found if blank => {
            let (_, data) = input.drain().map_err(io_error(source))?;
            if !data {
                return Err(EmbeddingError::Empty {
                    file: source.to_owned(),
                    format,
                });
            }
            Err(bad(
                String::new(),
                "; the file must start with the header line, not an empty line",
            ))
        }
        Until::Found => parse(&buf, &at, &bad),
    }
}

/// Parses a header line (without its newline).
fn parse(
    line: &[u8],
    at: &dyn Fn(usize) -> EmbeddingPosition,
    bad: &dyn Fn(String, &'static str) -> EmbeddingError,
) -> Result<(usize, usize), EmbeddingError> {
    let Ok(text) = std::str::from_utf8(line) else {
        return Err(bad(escaped(line), ""));
    };
    let fields: Vec<&str> = text.split_ascii_whitespace().collect();
    let found = shorten(text.trim());
    let [count, dim] = fields[..] else {
        let hint = if fields.len() > 2 {
            "; it looks like a vector line: a file without a header line is GloVe, read it as glove"
        } else {
            ""
        };
        return Err(bad(found, hint));
    };
    let (Ok(count), Ok(dim)) = (count.parse::<usize>(), dim.parse::<usize>()) else {
        return Err(bad(found, ""));
    };
    if count == 0 {
        return Err(bad(found, "; a file with no vectors is of no use"));
    }
    match dim {
        0 => Err(EmbeddingError::ZeroDim { at: at(1) }),
        dim if dim > MAX_DIM => Err(EmbeddingError::DimTooLarge {
            at: at(1),
            dim,
            max: MAX_DIM,
        }),
        dim => Ok((count, dim)),
    }
}

/// Whether two fields read like a `count dim` header.
pub(crate) fn looks_like_header(a: &[u8], b: &[u8]) -> bool {
    let integer = |f: &[u8]| !f.is_empty() && f.iter().all(u8::is_ascii_digit);
    integer(a) && integer(b)
}

/// `text`, cut to 60 characters for messages.
pub(crate) fn shorten(text: &str) -> String {
    const SHOWN: usize = 60;
    match text.char_indices().nth(SHOWN) {
        Some((cut, _)) => format!("{}...", &text[..cut]),
        None => text.to_owned(),
    }
}
