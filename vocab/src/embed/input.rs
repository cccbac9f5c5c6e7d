//! A `BufRead` that counts the bytes it hands out, with bounded reads.
//!
//! The readers need the byte offset of every problem and must never let a
//! file decide how much memory a read takes, so every read here has a limit.

use std::io::{self, BufRead, ErrorKind};

/// How a bounded read ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Until {
    /// Found the delimiter (consumed, not stored).
    Found,
    /// End of file first; the buffer holds what was there.
    Eof,
    /// More than the limit without the delimiter; the buffer holds `limit + 1` bytes.
    Limit,
}

/// A reader that knows its byte offset.
pub(crate) struct Input<R> {
    inner: R,
    offset: u64,
}

impl<R: BufRead> Input<R> {
    pub(crate) fn new(inner: R) -> Self {
        Input { inner, offset: 0 }
    }

    /// Bytes consumed so far.
    pub(crate) fn offset(&self) -> u64 {
        self.offset
    }

    fn fill(&mut self) -> io::Result<&[u8]> {
        loop {
            match self.inner.fill_buf() {
                Ok(_) => break,
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            }
        }
        self.inner.fill_buf()
    }

    fn consume(&mut self, n: usize) {
        self.inner.consume(n);
        self.offset += n as u64;
    }

    /// Reads into `buf` (cleared first) up to `delim`, keeping at most `limit + 1` bytes.
    pub(crate) fn read_until(
        &mut self,
        delim: u8,
        buf: &mut Vec<u8>,
        limit: usize,
    ) -> io::Result<Until> {
        buf.clear();
        loop {
            let chunk = self.fill()?;
            if chunk.is_empty() {
                return Ok(Until::Eof);
            }
            let room = limit + 1 - buf.len();
            let window = chunk.get(..room).unwrap_or(chunk);
            if let Some(i) = window.iter().position(|&b| b == delim) {
                buf.extend_from_slice(&window[..i]);
                self.consume(i + 1);
                return Ok(Until::Found);
            }
            let n = window.len();
            buf.extend_from_slice(window);
            self.consume(n);
            if buf.len() > limit {
                return Ok(Until::Limit);
            }
        }
    }

    /// Fills `buf` as far as the file goes; returns the bytes read (less than
    /// `buf.len()` only at end of file).
    pub(crate) fn read_full(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let mut done = 0;
        while done < buf.len() {
            let chunk = self.fill()?;
            if chunk.is_empty() {
                break;
            }
            let n = chunk.len().min(buf.len() - done);
            buf[done..done + n].copy_from_slice(&chunk[..n]);
            self.consume(n);
            done += n;
        }
        Ok(done)
    }

    /// The next byte, not consumed; `None` at end of file.
    pub(crate) fn peek(&mut self) -> io::Result<Option<u8>> {
        Ok(self.fill()?.first().copied())
    }

    /// Consumes one byte (after `peek` returned one).
    pub(crate) fn skip_byte(&mut self) {
        self.consume(1);
    }

    /// Consumes the rest of the file; returns (bytes, whether any was not ASCII whitespace).
    pub(crate) fn drain(&mut self) -> io::Result<(u64, bool)> {
        let mut bytes = 0u64;
        let mut data = false;
        loop {
            let chunk = self.fill()?;
            if chunk.is_empty() {
                return Ok((bytes, data));
            }
            data |= chunk.iter().any(|b| !b.is_ascii_whitespace());
            let n = chunk.len();
            self.consume(n);
            bytes += n as u64;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounded_reads_track_the_offset() {
        // Tiny buffer so reads cross chunk boundaries.
        let data: &[u8] = b"ab cdefg hi";
        let mut input = Input::new(io::BufReader::with_capacity(2, data));
        let mut buf = Vec::new();
        assert_eq!(input.read_until(b' ', &mut buf, 5).ok(), Some(Until::Found));
        assert_eq!((buf.as_slice(), input.offset()), (&b"ab"[..], 3));
        assert_eq!(input.read_until(b' ', &mut buf, 3).ok(), Some(Until::Limit));
        assert_eq!((buf.as_slice(), input.offset()), (&b"cdef"[..], 7));
        let mut four = [0u8; 4];
        assert_eq!(input.read_full(&mut four).ok(), Some(4));
        assert_eq!(&four, b"g hi");
        assert_eq!(input.read_full(&mut four).ok(), Some(0));
        assert_eq!(input.read_until(b' ', &mut buf, 3).ok(), Some(Until::Eof));
        assert_eq!(input.offset(), 11);
    }
}
