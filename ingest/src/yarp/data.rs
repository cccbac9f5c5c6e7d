//! `data.log`: one received item per line, `<seq> <stamp> [<stamp2>] <payload>`.
//!
//! The parser works on bytes and allocates nothing per numeric line: values
//! go straight into one row-major buffer. How many stamp columns a file has
//! is read off its lines, not off info.log's `Stamp:` line, which older and
//! default-flag dumpers get wrong (see [`detect_stamp_columns`]).

use super::number::{
    format_stamp, looks_like_stamp, parse_plain_decimal, parse_seq, parse_stamp_ns,
};
use crate::error::{Problem, shorten};

/// How strict the parser is, and its limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParseOptions {
    /// Skip (and count) malformed lines, and reorder out-of-order stamps,
    /// instead of failing.
    pub lenient: bool,
    /// Longest line accepted, bytes.
    pub max_line_bytes: usize,
}

impl Default for ParseOptions {
    fn default() -> Self {
        ParseOptions {
            lenient: false,
            max_line_bytes: 1 << 20,
        }
    }
}

/// A malformed line: 1-based line and byte column.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{problem} at line {line}, column {column}")]
pub struct LineError {
    /// 1-based line number.
    pub line: usize,
    /// 1-based byte column.
    pub column: usize,
    /// What is wrong.
    pub problem: Problem,
}

/// What the samples of a port are.
#[derive(Debug, Clone, PartialEq)]
pub enum Samples {
    /// Bottle payloads: the bare numbers, or the first `( ... )` group.
    Numbers {
        /// Values per sample.
        width: usize,
        /// Row-major, `len() * width` values.
        values: Vec<f64>,
    },
    /// Image payloads: frame file names (relative to the port folder) and
    /// optional pixel-code vocabs such as `rgb`. Never parsed as numbers.
    Frames {
        /// One file name per sample.
        files: Vec<String>,
        /// One pixel code per sample, where the dumper wrote one.
        pixel_codes: Vec<Option<String>>,
    },
}

/// What the parser met besides samples; nothing is dropped without a count here.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ParseReport {
    /// Complete lines read.
    pub lines: usize,
    /// 1 or 2, as detected from the lines.
    pub stamp_columns: u8,
    /// Line number of a last line cut off mid-write (no final newline), skipped.
    pub truncated_tail: Option<usize>,
    /// Lines skipped in lenient mode, with why.
    pub skipped: Vec<(usize, Problem)>,
    /// Samples moved to restore stamp order (lenient mode).
    pub reordered: usize,
    /// Samples dropped because a later sample has the same stamp: of a run of
    /// equal stamps (a device that published twice within the stamp's
    /// resolution) the last sample is kept.
    pub duplicates_dropped: usize,
    /// Places where `seq` does not follow its predecessor (dropped packets, restarts).
    pub seq_jumps: usize,
}

/// A parsed data.log.
#[derive(Debug, Clone, PartialEq)]
pub struct DataLog {
    /// Envelope counters, `-1` where the sender attached none.
    pub seq: Vec<i64>,
    /// First stamp column, unix ns: the sender's stamp when it had an
    /// envelope, else the receiver's; with two columns, tx.
    pub stamp_ns: Vec<i64>,
    /// Second stamp column (rx), when the file has one.
    pub rx_stamp_ns: Option<Vec<i64>>,
    /// The payloads.
    pub samples: Samples,
    /// Counts of everything that was not a plain sample.
    pub report: ParseReport,
}

impl DataLog {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.stamp_ns.len()
    }

    /// True when no sample was read.
    pub fn is_empty(&self) -> bool {
        self.stamp_ns.is_empty()
    }
}

/// Lines looked at to decide the stamp column count.
const DETECT_LINES: usize = 100;
/// Largest tx/rx difference taken for two stamps of one item, ns.
const TX_RX_SKEW_NS: i64 = 10_000_000_000;

/// Decides whether lines carry one or two stamps: two when, on every
/// sampled line, the third column has the dumper's stamp shape (`%.6f`)
/// and is within 10 s of the second. Joint values never pass that on unix
/// times.
pub fn detect_stamp_columns(body: &[u8]) -> u8 {
    let mut votes = 0;
    for line in body.split(|&b| b == b'\n').take(DETECT_LINES) {
        let mut tokens = line
            .split(|&b| b == b' ' || b == b'\t')
            .filter(|t| !t.is_empty());
        let (Some(_), Some(first), Some(second)) = (tokens.next(), tokens.next(), tokens.next())
        else {
            continue;
        };
        let (Some(a), Some(b)) = (parse_stamp_ns(first), parse_stamp_ns(trim_cr(second))) else {
            return 1;
        };
        if !looks_like_stamp(trim_cr(second)) || (a - b).abs() > TX_RX_SKEW_NS {
            return 1;
        }
        votes += 1;
    }
    if votes > 0 { 2 } else { 1 }
}

/// Parses a whole data.log held in memory. `frames` selects image payloads
/// (from info.log's type).
pub fn parse_data_log(
    bytes: &[u8],
    frames: bool,
    options: &ParseOptions,
) -> Result<DataLog, LineError> {
    let mut report = ParseReport::default();
    // A last line without its newline was cut off mid-write: report, skip.
    let end = match bytes.last() {
        None | Some(b'\n') => bytes.len(),
        Some(_) => memchr::memrchr(b'\n', bytes).map_or(0, |i| i + 1),
    };
    let body = &bytes[..end];
    let mut lines = Lines::new(body, frames, options, &mut report);
    // One memchr pass (GB/s) to size the buffers saves the reallocation
    // copies and page faults of growing them: measured 420 -> ~500 MB/s.
    lines
        .out
        .reserve(memchr::memchr_iter(b'\n', body).count(), body.len());
    lines.feed(body, &mut report)?;
    if end < bytes.len() {
        report.truncated_tail = Some(lines.line_no + 1);
    }
    Ok(lines.finish(report))
}

/// Bytes read from a file per chunk by [`read_data_log`].
const CHUNK_BYTES: usize = 1 << 20;

/// An error of [`read_data_log`]: the reader failed, or a line is malformed.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The reader failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// A malformed line.
    #[error(transparent)]
    Line(#[from] LineError),
}

/// Parses a data.log from a reader in 1 MiB chunks, never holding the
/// whole file: same result as [`parse_data_log`] on the same bytes.
/// `size_hint` (the file size) sizes the output buffers. Streaming avoids
/// allocating, faulting in and copying a buffer as large as the file,
/// which was a fifth of the read-and-parse time.
pub fn read_data_log<R: std::io::Read>(
    mut reader: R,
    size_hint: usize,
    frames: bool,
    options: &ParseOptions,
) -> Result<DataLog, ReadError> {
    let mut report = ParseReport::default();
    let mut buf = vec![
        0u8;
        CHUNK_BYTES
            .min(options.max_line_bytes.saturating_add(2))
            .max(64)
    ];
    let mut filled = 0;
    let mut lines: Option<Lines> = None;
    loop {
        if filled == buf.len() {
            // No newline in a full buffer: one line is longer than the buffer.
            if buf.len() > options.max_line_bytes && memchr::memchr(b'\n', &buf[..filled]).is_none()
            {
                let line = lines.as_ref().map_or(0, |l| l.line_no) + 1;
                return Err(LineError {
                    line,
                    column: 1,
                    problem: Problem::TooLong {
                        limit: options.max_line_bytes,
                    },
                }
                .into());
            }
            buf.resize(buf.len() * 2, 0);
        }
        let n = match reader.read(&mut buf[filled..]) {
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e.into()),
        };
        filled += n;
        // Stamp columns are detected on the first lines, as the in-memory
        // parser does: gather that many before the first parse.
        if lines.is_none()
            && n > 0
            && memchr::memchr_iter(b'\n', &buf[..filled]).count() < DETECT_LINES
        {
            continue;
        }
        let complete = memchr::memrchr(b'\n', &buf[..filled]).map_or(0, |i| i + 1);
        if complete > 0 || n == 0 {
            let body = &buf[..complete];
            let parser = lines.get_or_insert_with(|| {
                let mut l = Lines::new(body, frames, options, &mut report);
                let per_chunk = memchr::memchr_iter(b'\n', body).count().max(1);
                let estimate = size_hint / complete.max(1) * per_chunk + per_chunk;
                l.out.reserve(estimate, size_hint.max(complete));
                l
            });
            parser.feed(body, &mut report)?;
            buf.copy_within(complete..filled, 0);
            filled -= complete;
        }
        if n == 0 {
            break;
        }
    }
    let Some(lines) = lines else {
        return Err(std::io::Error::other("reader returned no data").into());
    };
    if filled > 0 {
        report.truncated_tail = Some(lines.line_no + 1);
    }
    Ok(lines.finish(report))
}

/// The line loop shared by the in-memory and the streaming parser.
struct Lines {
    out: Builder,
    line_no: usize,
    lenient: bool,
    max_line_bytes: usize,
}

impl Lines {
    /// Detects the stamp columns from the first complete lines.
    fn new(first: &[u8], frames: bool, options: &ParseOptions, report: &mut ParseReport) -> Lines {
        let two_stamps = detect_stamp_columns(first) == 2;
        report.stamp_columns = if two_stamps { 2 } else { 1 };
        Lines {
            out: Builder::new(frames, two_stamps),
            line_no: 0,
            lenient: options.lenient,
            max_line_bytes: options.max_line_bytes,
        }
    }

    /// Parses complete lines (`body` ends after a newline, or is empty).
    fn feed(&mut self, body: &[u8], report: &mut ParseReport) -> Result<(), LineError> {
        let mut start = 0;
        while start < body.len() {
            let end = memchr::memchr(b'\n', &body[start..]).map_or(body.len(), |i| start + i);
            self.line_no += 1;
            let line = trim_cr(&body[start..end]);
            start = end + 1;
            let result = if line.len() > self.max_line_bytes {
                Err((
                    1,
                    Problem::TooLong {
                        limit: self.max_line_bytes,
                    },
                ))
            } else {
                self.out.push_line(line, !self.lenient)
            };
            if let Err((column, problem)) = result {
                if !self.lenient {
                    return Err(LineError {
                        line: self.line_no,
                        column,
                        problem,
                    });
                }
                report.skipped.push((self.line_no, problem));
            }
        }
        Ok(())
    }

    fn finish(self, mut report: ParseReport) -> DataLog {
        report.lines = self.line_no;
        self.out.finish(report)
    }
}

fn trim_cr(line: &[u8]) -> &[u8] {
    line.strip_suffix(b"\r").unwrap_or(line)
}

/// Accumulates samples column-wise while lines are parsed.
struct Builder {
    frames: bool,
    two_stamps: bool,
    seq: Vec<i64>,
    stamp_ns: Vec<i64>,
    rx_stamp_ns: Vec<i64>,
    width: Option<usize>,
    values: Vec<f64>,
    files: Vec<String>,
    pixel_codes: Vec<Option<String>>,
    expected_lines: usize,
    max_values: usize,
}

type LineResult = Result<(), (usize, Problem)>;

impl Builder {
    fn new(frames: bool, two_stamps: bool) -> Self {
        Builder {
            frames,
            two_stamps,
            seq: Vec::new(),
            stamp_ns: Vec::new(),
            rx_stamp_ns: Vec::new(),
            width: None,
            values: Vec::new(),
            files: Vec::new(),
            pixel_codes: Vec::new(),
            expected_lines: 0,
            max_values: 0,
        }
    }

    /// Sizes the buffers for `lines` lines of a `bytes`-long body.
    fn reserve(&mut self, lines: usize, bytes: usize) {
        self.expected_lines = lines;
        // Each value takes at least two bytes ("0 "): a wide first line can
        // never make the reservation exceed what the file could hold.
        self.max_values = bytes / 2;
        self.seq.reserve(lines);
        self.stamp_ns.reserve(lines);
        if self.two_stamps {
            self.rx_stamp_ns.reserve(lines);
        }
    }

    fn push_line(&mut self, line: &[u8], check_order: bool) -> LineResult {
        let mut cursor = LineCursor { line, pos: 0 };
        let seq_tok = cursor.token().ok_or((
            1,
            Problem::Missing {
                what: "a sequence number",
            },
        ))?;
        let seq = parse_seq(seq_tok.1).ok_or_else(|| expected(seq_tok, "a sequence number"))?;
        let stamp_tok = cursor
            .token()
            .ok_or((cursor.column(), Problem::Missing { what: "a stamp" }))?;
        let stamp = parse_stamp_ns(stamp_tok.1)
            .ok_or_else(|| expected(stamp_tok, "a stamp (unix seconds)"))?;
        let rx = if self.two_stamps {
            let tok = cursor.token().ok_or((
                cursor.column(),
                Problem::Missing {
                    what: "a second stamp",
                },
            ))?;
            Some(
                parse_stamp_ns(tok.1)
                    .ok_or_else(|| expected(tok, "a second stamp (unix seconds)"))?,
            )
        } else {
            None
        };
        // Equal stamps are normal in real dumps and are resolved in
        // `finish`; only a stamp that goes backwards is an error.
        if check_order
            && let Some(&prev) = self.stamp_ns.last()
            && stamp < prev
        {
            return Err((
                stamp_tok.0,
                Problem::OutOfOrder {
                    stamp_s: format_stamp(stamp),
                    prev_s: format_stamp(prev),
                },
            ));
        }
        if self.frames {
            self.push_frame(&mut cursor)?;
        } else {
            self.push_numbers(&mut cursor)?;
        }
        self.seq.push(seq);
        self.stamp_ns.push(stamp);
        if let Some(rx) = rx {
            self.rx_stamp_ns.push(rx);
        }
        Ok(())
    }

    fn push_frame(&mut self, cursor: &mut LineCursor<'_>) -> LineResult {
        let file = cursor.token().ok_or((
            cursor.column(),
            Problem::Missing {
                what: "a frame file name",
            },
        ))?;
        let code = match cursor.token() {
            None => None,
            Some((column, tok)) => {
                let inner = tok.strip_prefix(b"[").and_then(|t| t.strip_suffix(b"]"));
                let Some(inner) = inner else {
                    return Err(expected((column, tok), "a pixel-code vocab such as [rgb]"));
                };
                Some(String::from_utf8_lossy(inner).into_owned())
            }
        };
        if let Some(extra) = cursor.token() {
            return Err(expected(extra, "the end of the line after the frame file"));
        }
        self.files
            .push(String::from_utf8_lossy(file.1).into_owned());
        self.pixel_codes.push(code);
        Ok(())
    }

    fn push_numbers(&mut self, cursor: &mut LineCursor<'_>) -> LineResult {
        let mark = self.values.len();
        let result = self.push_numbers_inner(cursor);
        let found = self.values.len() - mark;
        let result = result.and_then(|()| match self.width {
            None if found == 0 => Err((cursor.column(), Problem::Missing { what: "a value" })),
            None => {
                self.width = Some(found);
                let wanted = self
                    .expected_lines
                    .saturating_mul(found)
                    .min(self.max_values);
                self.values.reserve(wanted.saturating_sub(found));
                Ok(())
            }
            Some(expected) if expected != found => Err((1, Problem::Width { expected, found })),
            Some(_) => Ok(()),
        });
        if result.is_err() {
            self.values.truncate(mark);
        }
        result
    }

    /// Bare numbers to the end of the line, or, when the payload starts with
    /// `(`, the numbers of that first group (the rest is statuses and other
    /// groups of a `stateExt:o` port).
    fn push_numbers_inner(&mut self, cursor: &mut LineCursor<'_>) -> LineResult {
        cursor.skip_blanks();
        let grouped = cursor.peek() == Some(b'(');
        if grouped {
            cursor.pos += 1;
        }
        loop {
            cursor.skip_blanks();
            match cursor.peek() {
                None if grouped => return Err((cursor.column(), Problem::Parens)),
                None => return Ok(()),
                Some(b')') if grouped => return Ok(()),
                Some(b'(' | b')') => return Err((cursor.column(), Problem::Parens)),
                Some(_) => {}
            }
            let rest = &cursor.line[cursor.pos..];
            // Hot path: a plain decimal followed by a delimiter is always finite.
            if let Some((value, n)) = parse_plain_decimal(rest)
                && matches!(rest.get(n), None | Some(b' ' | b'\t' | b')'))
            {
                self.values.push(value);
                cursor.pos += n;
                continue;
            }
            let column = cursor.column();
            let parsed = fast_float2::parse_partial::<f64, _>(rest);
            let delimited = |n: usize| matches!(rest.get(n), None | Some(b' ' | b'\t' | b')'));
            match parsed {
                Ok((value, n)) if delimited(n) => {
                    if !value.is_finite() {
                        return Err((
                            column,
                            Problem::NonFinite {
                                found: shorten(&rest[..n]),
                            },
                        ));
                    }
                    self.values.push(value);
                    cursor.pos += n;
                }
                _ => {
                    let tok = cursor.token().map_or(&b""[..], |t| t.1);
                    return Err(expected((column, tok), "a number"));
                }
            }
        }
    }

    fn finish(mut self, mut report: ParseReport) -> DataLog {
        report.seq_jumps = self
            .seq
            .windows(2)
            .filter(|w| w[0] != -1 && w[1] != -1 && w[1] != w[0] + 1)
            .count();
        if !self.stamp_ns.is_sorted_by(|a, b| a < b) {
            self.restore_order(&mut report);
        }
        let rx_stamp_ns = self.two_stamps.then_some(self.rx_stamp_ns);
        let samples = if self.frames {
            Samples::Frames {
                files: self.files,
                pixel_codes: self.pixel_codes,
            }
        } else {
            Samples::Numbers {
                width: self.width.unwrap_or(0),
                values: self.values,
            }
        };
        DataLog {
            seq: self.seq,
            stamp_ns: self.stamp_ns,
            rx_stamp_ns,
            samples,
            report,
        }
    }

    /// Stable sort by stamp (a no-op unless lenient mode let a stamp go
    /// backwards), then keep the last sample of each run of equal stamps,
    /// counting both.
    fn restore_order(&mut self, report: &mut ParseReport) {
        let mut order: Vec<usize> = (0..self.stamp_ns.len()).collect();
        order.sort_by_key(|&i| self.stamp_ns[i]);
        report.reordered = order.iter().enumerate().filter(|(k, i)| k != *i).count();
        let mut keep: Vec<usize> = Vec::with_capacity(order.len());
        for i in order {
            match keep.last_mut() {
                Some(last) if self.stamp_ns[*last] == self.stamp_ns[i] => {
                    *last = i;
                    report.duplicates_dropped += 1;
                }
                _ => keep.push(i),
            }
        }
        let pick = |v: &[i64]| keep.iter().map(|&i| v[i]).collect::<Vec<_>>();
        self.seq = pick(&self.seq);
        self.stamp_ns = pick(&self.stamp_ns);
        if self.two_stamps {
            self.rx_stamp_ns = pick(&self.rx_stamp_ns);
        }
        if self.frames {
            self.files = keep.iter().map(|&i| self.files[i].clone()).collect();
            self.pixel_codes = keep.iter().map(|&i| self.pixel_codes[i].clone()).collect();
        } else if let Some(width) = self.width {
            let mut values = Vec::with_capacity(keep.len() * width);
            for &i in &keep {
                values.extend_from_slice(&self.values[i * width..(i + 1) * width]);
            }
            self.values = values;
        }
    }
}

fn expected((column, tok): (usize, &[u8]), what: &'static str) -> (usize, Problem) {
    (
        column,
        Problem::Expected {
            what,
            found: shorten(tok),
        },
    )
}

struct LineCursor<'a> {
    line: &'a [u8],
    pos: usize,
}

impl<'a> LineCursor<'a> {
    fn peek(&self) -> Option<u8> {
        self.line.get(self.pos).copied()
    }

    fn column(&self) -> usize {
        self.pos + 1
    }

    fn skip_blanks(&mut self) {
        while matches!(self.peek(), Some(b' ' | b'\t')) {
            self.pos += 1;
        }
    }

    /// The next blank-delimited token and its 1-based column.
    fn token(&mut self) -> Option<(usize, &'a [u8])> {
        self.skip_blanks();
        let start = self.pos;
        while matches!(self.peek(), Some(b) if b != b' ' && b != b'\t') {
            self.pos += 1;
        }
        (self.pos > start).then(|| (start + 1, &self.line[start..self.pos]))
    }
}

#[cfg(test)]
#[path = "data_tests.rs"]
mod tests;
