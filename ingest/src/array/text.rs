//! Numeric text, as `numpy.savetxt` writes it (whitespace between values,
//! `%.18e` numbers, `#` comments) or as a CSV with a header: one row per
//! step. Works on bytes; [`read_text`](super::read_text) adds the path.

use crate::error::Problem;
use crate::yarp::number::parse_plain_decimal;

/// What separates the values of a row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Delimiter {
    /// A comma where the first row has one, else runs of spaces and tabs.
    #[default]
    Auto,
    /// Runs of spaces and tabs (`numpy.savetxt`'s default).
    Whitespace,
    /// One comma, with optional spaces around it.
    Comma,
}

/// How a text array is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TextOptions {
    /// What separates values.
    pub delimiter: Delimiter,
    /// The first non-comment row names the columns (a CSV header).
    pub header: bool,
    /// Where a comment starts; the rest of its line is ignored.
    pub comment: u8,
}

impl Default for TextOptions {
    fn default() -> Self {
        TextOptions {
            delimiter: Delimiter::Auto,
            header: false,
            comment: b'#',
        }
    }
}

/// A text array: `rows` rows of `cols` finite values, row after row.
#[derive(Debug, Clone, PartialEq)]
pub struct TextArray {
    /// The header's column names, when the options say there is one.
    pub header: Option<Vec<String>>,
    /// Rows read (blank and comment lines are not rows).
    pub rows: usize,
    /// Values per row.
    pub cols: usize,
    /// The values, row-major.
    pub values: Vec<f64>,
}

/// Where a text array is malformed: 1-based line and byte column.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{problem} at line {line}, column {column}")]
pub struct TextError {
    /// 1-based line.
    pub line: usize,
    /// 1-based byte column.
    pub column: usize,
    /// What is wrong.
    pub problem: Problem,
}

/// Parses numeric text. Blank lines and comments are skipped; every row
/// must have as many values as the first, each a finite number.
pub fn parse_text(bytes: &[u8], options: &TextOptions) -> Result<TextArray, TextError> {
    let mut values = Vec::with_capacity(bytes.len() / 8);
    let mut cols = 0usize;
    let mut rows = 0usize;
    let mut header = None;
    let mut delimiter = options.delimiter;
    let mut start = 0usize;
    let mut line = 0usize;
    while start < bytes.len() {
        line += 1;
        let end = memchr::memchr(b'\n', &bytes[start..]).map_or(bytes.len(), |i| start + i);
        let mut text = &bytes[start..end];
        let line_start = start;
        start = end + 1;
        if let Some(c) = memchr::memchr(options.comment, text) {
            text = &text[..c];
        }
        if text.last() == Some(&b'\r') {
            text = &text[..text.len() - 1];
        }
        if text.iter().all(|b| matches!(b, b' ' | b'\t')) {
            continue;
        }
        if delimiter == Delimiter::Auto {
            delimiter = if memchr::memchr(b',', text).is_some() {
                Delimiter::Comma
            } else {
                Delimiter::Whitespace
            };
        }
        if options.header && header.is_none() {
            header = Some(names(text, delimiter));
            continue;
        }
        let before = values.len();
        parse_row(text, delimiter, &mut values).map_err(|(offset, problem)| TextError {
            line,
            column: text_offset(bytes, line_start, text) + offset + 1,
            problem,
        })?;
        let found = values.len() - before;
        if rows == 0 {
            cols = found;
        } else if found != cols {
            return Err(TextError {
                line,
                column: 1,
                problem: Problem::Width {
                    expected: cols,
                    found,
                },
            });
        }
        rows += 1;
    }
    Ok(TextArray {
        header,
        rows,
        cols,
        values,
    })
}

/// Where `text` starts within its line (it is a sub-slice of `bytes`).
fn text_offset(bytes: &[u8], line_start: usize, text: &[u8]) -> usize {
    (text.as_ptr() as usize).saturating_sub(bytes[line_start..].as_ptr() as usize)
}

/// The header's names, trimmed of spaces and quotes.
fn names(text: &[u8], delimiter: Delimiter) -> Vec<String> {
    let text = String::from_utf8_lossy(text);
    let cells: Vec<&str> = match delimiter {
        Delimiter::Comma => text.split(',').collect(),
        _ => text.split_ascii_whitespace().collect(),
    };
    cells
        .into_iter()
        .map(|c| c.trim().trim_matches('"').to_string())
        .collect()
}

/// Appends one row's values; on error, the byte offset in `text` and why.
#[inline]
fn parse_row(
    text: &[u8],
    delimiter: Delimiter,
    values: &mut Vec<f64>,
) -> Result<(), (usize, Problem)> {
    let mut i = 0;
    let n = text.len();
    let comma = delimiter == Delimiter::Comma;
    loop {
        while i < n && matches!(text[i], b' ' | b'\t') {
            i += 1;
        }
        if i == n {
            if comma {
                // `1,2,` : a cell after the last comma is missing.
                return Err((i, missing()));
            }
            return Ok(());
        }
        let (value, used) = match parse_plain_decimal(&text[i..]) {
            Some(parsed) => parsed,
            None => match fast_float2::parse_partial::<f64, _>(&text[i..]) {
                Ok(parsed) => parsed,
                Err(_) => return Err((i, not_a_number(cell(&text[i..], comma)))),
            },
        };
        let token_end = i + used;
        let next = text.get(token_end).copied();
        let ends = match next {
            None => true,
            Some(b' ' | b'\t') => true,
            Some(b',') => comma,
            Some(_) => false,
        };
        if !ends {
            return Err((i, not_a_number(cell(&text[i..], comma))));
        }
        if !value.is_finite() {
            let found = String::from_utf8_lossy(&text[i..token_end]).into_owned();
            return Err((i, Problem::NonFinite { found }));
        }
        values.push(value);
        i = token_end;
        if comma {
            while i < n && matches!(text[i], b' ' | b'\t') {
                i += 1;
            }
            match text.get(i) {
                None => return Ok(()),
                Some(b',') => i += 1,
                Some(_) => return Err((i, not_a_number(cell(&text[i..], comma)))),
            }
        }
    }
}

/// The cell starting at `text`, up to its delimiter.
fn cell(text: &[u8], comma: bool) -> &[u8] {
    let end = text
        .iter()
        .position(|&b| {
            if comma {
                b == b','
            } else {
                b == b' ' || b == b'\t'
            }
        })
        .unwrap_or(text.len());
    &text[..end]
}

fn not_a_number(cell: &[u8]) -> Problem {
    Problem::Expected {
        what: "a number",
        found: crate::error::shorten(cell),
    }
}

fn missing() -> Problem {
    Problem::Missing {
        what: "a value after the last comma",
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<TextArray, TextError> {
        parse_text(text.as_bytes(), &TextOptions::default())
    }

    #[test]
    fn reads_what_savetxt_writes() {
        let text =
            "# a comment\n1.000000000000000000e+00 -2.500000000000000000e-01\n\n3 4 # tail\r\n";
        let a = parse(text).unwrap();
        assert_eq!((a.rows, a.cols), (2, 2));
        assert_eq!(a.values, [1.0, -0.25, 3.0, 4.0]);
    }

    #[test]
    fn reads_comma_separated_text_with_a_header() {
        let options = TextOptions {
            header: true,
            ..TextOptions::default()
        };
        let a = parse_text(b"x, \"y\"\n1, 2\n3,4\n", &options).unwrap();
        assert_eq!(a.header.unwrap(), ["x", "y"]);
        assert_eq!(a.values, [1.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn ragged_rows_name_their_line() {
        let e = parse("1 2 3\n4 5\n").unwrap_err();
        assert_eq!((e.line, e.column), (2, 1));
        assert_eq!(
            e.problem,
            Problem::Width {
                expected: 3,
                found: 2
            }
        );
    }

    #[test]
    fn a_non_numeric_cell_names_its_line_and_column() {
        let e = parse("1 2\n3 abc\n").unwrap_err();
        assert_eq!((e.line, e.column), (2, 3));
        assert_eq!(
            e.to_string(),
            "expected a number, found `abc` at line 2, column 3"
        );
        let e = parse("1,2\n3,4x\n").unwrap_err();
        assert_eq!((e.line, e.column), (2, 3));
        assert!(parse("1,2,\n").is_err());
    }

    #[test]
    fn nan_and_inf_are_refused() {
        for bad in ["nan", "inf", "-inf", "NaN"] {
            let e = parse(&format!("1 2\n3 {bad}\n")).unwrap_err();
            assert_eq!(e.line, 2, "{bad}");
            assert!(matches!(e.problem, Problem::NonFinite { .. }), "{bad}: {e}");
        }
    }

    #[test]
    fn an_empty_text_has_no_rows() {
        let a = parse("# only a comment\n\n").unwrap();
        assert_eq!(a.rows, 0);
    }

    proptest::proptest! {
        /// Any finite matrix, written as numpy.savetxt or as CSV (with
        /// blank lines and comments between rows), reads back exactly.
        #[test]
        fn what_is_written_reads_back(
            rows in 1usize..12,
            cols in 1usize..8,
            seed in proptest::collection::vec(-1e6f64..1e6, 96),
            comma in proptest::bool::ANY,
            noise in proptest::collection::vec(0u8..4, 12),
        ) {
            let values: Vec<f64> = (0..rows * cols).map(|i| seed[i % seed.len()] * (1.0 + i as f64)).collect();
            let mut text = String::new();
            for r in 0..rows {
                match noise[r] {
                    1 => text.push('\n'),
                    2 => text.push_str("# a comment, 1 2 3\n"),
                    _ => {}
                }
                let cells: Vec<String> = (0..cols).map(|c| format!("{:e}", values[r * cols + c])).collect();
                text.push_str(&cells.join(if comma { ", " } else { " " }));
                text.push_str(if noise[r] == 3 { "\r\n" } else { "\n" });
            }
            let a = parse_text(text.as_bytes(), &TextOptions::default()).unwrap();
            proptest::prop_assert_eq!((a.rows, a.cols), (rows, cols));
            proptest::prop_assert_eq!(a.values, values);
        }
    }
}
