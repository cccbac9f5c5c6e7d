//! word2vec text and GloVe text: one `word v1 v2 ...` line per vector,
//! fields separated by ASCII whitespace; word2vec adds a `count dim` header.
//!
//! The last line must end in a newline: gensim and the C tool both write
//! one, and without it a file cut inside its last value would look complete.

use std::io::BufRead;

use super::error::{Cut, EmbeddingError, EmbeddingPosition};
use super::header::{looks_like_header, read_header, shorten};
use super::input::{Input, Until};
use super::table::{Table, check_word};
use super::{MAX_DIM, MAX_LINE_BYTES, io_error};

const TEXT_HINT: &str =
    "; a text embedding file must be UTF-8 without control characters (is it word2vec binary?)";

/// Reads word2vec text after its header.
pub(crate) fn read_word2vec<'a, R: BufRead>(
    input: &mut Input<R>,
    mut table: Table<'a>,
) -> Result<Table<'a>, EmbeddingError> {
    let (count, dim) = read_header(input, table.source, table.format)?;
    table.set_shape(dim, Some(count));
    let mut lines = EmbeddingLines::new(table.source, 1);
    let mut values = Vec::with_capacity(dim);
    while table.vectors() < count {
        let Some(newline) = lines.next(input)? else {
            return Err(EmbeddingError::Truncated {
                at: lines.at(lines.eof_line, &[], 0),
                vectors: table.vectors(),
                expected: Some(count),
                cut: Cut::BetweenVectors,
            });
        };
        let word = lines.parse(&mut values, newline, Width::Header(dim), &table)?;
        table.add(&word, &values, || lines.word_at())?;
        if !newline {
            return Err(lines.no_final_newline(&table));
        }
    }
    let extra_at = lines.at(lines.line + 1, &[], 0);
    let (extra_bytes, data) = input.drain().map_err(io_error(table.source))?;
    if data {
        return Err(EmbeddingError::TooManyVectors {
            at: extra_at,
            expected: count,
            extra_bytes,
        });
    }
    Ok(table)
}

/// Reads a GloVe file: no header, the width of line 1 for all lines.
pub(crate) fn read_glove<'a, R: BufRead>(
    input: &mut Input<R>,
    mut table: Table<'a>,
) -> Result<Table<'a>, EmbeddingError> {
    let mut lines = EmbeddingLines::new(table.source, 0);
    let mut values = Vec::new();
    let mut dim = None;
    while let Some(newline) = lines.next(input)? {
        let dim = match dim {
            Some(dim) => dim,
            None => {
                let first = lines.first_glove_width()?;
                table.set_shape(first, None);
                *dim.insert(first)
            }
        };
        let word = lines.parse(&mut values, newline, Width::Glove(dim), &table)?;
        table.add(&word, &values, || lines.word_at())?;
        if !newline {
            return Err(lines.no_final_newline(&table));
        }
    }
    if dim.is_none() {
        return Err(EmbeddingError::Empty {
            file: table.source.to_owned(),
            format: table.format,
        });
    }
    Ok(table)
}

/// What decides the number of values of a line.
#[derive(Clone, Copy)]
enum Width {
    /// The word2vec header's dim.
    Header(usize),
    /// The width of line 1 of a GloVe file.
    Glove(usize),
}

/// Non-blank lines of a text file, with their fields.
struct EmbeddingLines<'s> {
    source: &'s str,
    /// The current line, without its newline.
    buf: Vec<u8>,
    /// Byte ranges of its fields.
    spans: Vec<(usize, usize)>,
    /// 1-based number of the current line.
    line: usize,
    /// Line at which the file ends (the first of trailing blank lines).
    eof_line: usize,
}

impl<'s> EmbeddingLines<'s> {
    /// Lines after line `after` (0 for a file without header).
    fn new(source: &'s str, after: usize) -> Self {
        EmbeddingLines {
            source,
            buf: Vec::new(),
            spans: Vec::new(),
            line: after,
            eof_line: after + 1,
        }
    }

    /// Reads the next non-blank line: `Some(ends in newline)`, or `None` at
    /// end of file. Blank lines are allowed only at the end.
    fn next<R: BufRead>(&mut self, input: &mut Input<R>) -> Result<Option<bool>, EmbeddingError> {
        let mut first_blank = None;
        loop {
            self.line += 1;
            let until = input
                .read_until(b'\n', &mut self.buf, MAX_LINE_BYTES)
                .map_err(io_error(self.source))?;
            if until == Until::Limit {
                return Err(EmbeddingError::LineTooLong {
                    at: self.at(self.line, &[], 0),
                    max: MAX_LINE_BYTES,
                });
            }
            if until == Until::Eof && self.buf.is_empty() {
                self.eof_line = first_blank.unwrap_or(self.line);
                return Ok(None);
            }
            if self.buf.iter().all(u8::is_ascii_whitespace) {
                first_blank.get_or_insert(self.line);
                continue;
            }
            if let Some(blank) = first_blank {
                return Err(EmbeddingError::BlankLine {
                    at: self.at(blank, &[], 0),
                });
            }
            split_fields(&self.buf, &mut self.spans);
            return Ok(Some(until == Until::Found));
        }
    }

    /// Position of byte `start` of `line_bytes` (column in characters).
    fn at(&self, line: usize, line_bytes: &[u8], start: usize) -> EmbeddingPosition {
        let before = line_bytes.get(..start).unwrap_or(line_bytes);
        EmbeddingPosition::Line {
            file: self.source.to_owned(),
            line,
            column: String::from_utf8_lossy(before).chars().count() + 1,
        }
    }

    /// Position of the current line's word.
    fn word_at(&self) -> EmbeddingPosition {
        let start = self.spans.first().map_or(0, |s| s.0);
        self.at(self.line, &self.buf, start)
    }

    fn field(&self, i: usize) -> &[u8] {
        self.spans
            .get(i)
            .and_then(|&(start, end)| self.buf.get(start..end))
            .unwrap_or_default()
    }

    /// The dim a GloVe file's first line sets.
    fn first_glove_width(&self) -> Result<usize, EmbeddingError> {
        let at = self.at(self.line, &[], 0);
        if self.spans.len() == 2 && looks_like_header(self.field(0), self.field(1)) {
            return Err(EmbeddingError::HeaderInGlove {
                at,
                found: shorten(&String::from_utf8_lossy(&self.buf)),
            });
        }
        match self.spans.len().saturating_sub(1) {
            0 => Err(EmbeddingError::ZeroDim { at }),
            dim if dim > MAX_DIM => Err(EmbeddingError::DimTooLarge {
                at,
                dim,
                max: MAX_DIM,
            }),
            dim => Ok(dim),
        }
    }

    /// Checks the current line and parses its values into `values`; returns its word.
    fn parse(
        &self,
        values: &mut Vec<f32>,
        newline: bool,
        width: Width,
        table: &Table<'_>,
    ) -> Result<String, EmbeddingError> {
        let word = check_word(self.field(0), || self.word_at(), TEXT_HINT)?.to_owned();
        let values_from = self.spans.get(1).map_or(self.buf.len(), |s| s.0);
        let rest = self.buf.get(values_from..).unwrap_or_default();
        let is_text = std::str::from_utf8(rest).is_ok_and(|r| {
            !r.chars()
                .any(|c| c.is_control() && !c.is_ascii_whitespace())
        });
        if !is_text {
            return Err(EmbeddingError::BinaryInText {
                at: self.at(self.line, &self.buf, values_from),
                word,
            });
        }
        let found = self.spans.len().saturating_sub(1);
        let (Width::Header(dim) | Width::Glove(dim)) = width;
        if found != dim {
            let at = self.word_at();
            return Err(if !newline && found < dim {
                EmbeddingError::Truncated {
                    at: self.at(self.line, &self.buf, self.buf.len()),
                    vectors: table.vectors(),
                    expected: table.announced(),
                    cut: Cut::Line { found, dim },
                }
            } else if let Width::Header(_) = width {
                EmbeddingError::WrongWidth {
                    at,
                    word,
                    expected: dim,
                    found,
                }
            } else {
                EmbeddingError::Ragged {
                    at,
                    word,
                    expected: dim,
                    found,
                }
            });
        }
        values.clear();
        for (index, &(start, end)) in self.spans.iter().enumerate().skip(1) {
            let raw = self.buf.get(start..end).unwrap_or_default();
            let at = || self.at(self.line, &self.buf, start);
            let text = std::str::from_utf8(raw).ok();
            let Some(value) = text.and_then(|t| t.parse::<f32>().ok()) else {
                return Err(EmbeddingError::BadValue {
                    at: at(),
                    word,
                    index,
                    found: text.map_or_else(|| super::error::escaped(raw), shorten),
                });
            };
            if !value.is_finite() {
                return Err(EmbeddingError::NonFinite {
                    at: at(),
                    word,
                    index,
                    found: shorten(text.unwrap_or_default()),
                });
            }
            values.push(value);
        }
        Ok(word)
    }

    /// The error for a complete last line without a newline.
    fn no_final_newline(&self, table: &Table<'_>) -> EmbeddingError {
        EmbeddingError::Truncated {
            at: self.at(self.line, &self.buf, self.buf.len()),
            vectors: table.vectors().saturating_sub(1),
            expected: table.announced(),
            cut: Cut::NoFinalNewline,
        }
    }
}

/// Byte ranges of the whitespace-separated fields of `line`.
fn split_fields(line: &[u8], spans: &mut Vec<(usize, usize)>) {
    spans.clear();
    let mut start = None;
    for (i, b) in line.iter().enumerate() {
        match (b.is_ascii_whitespace(), start) {
            (true, Some(s)) => {
                spans.push((s, i));
                start = None;
            }
            (false, None) => start = Some(i),
            _ => {}
        }
    }
    if let Some(s) = start {
        spans.push((s, line.len()));
    }
}
