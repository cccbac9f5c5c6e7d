//! Schema-driven decoding of ROS messages: ROS2 CDR (XCDR1, as rosbag2 and
//! MCAP `cdr` channels hold it: 4-byte encapsulation header, primitives
//! aligned to their size from the end of that header) and ROS1
//! serialisation (little-endian, packed). Only the fields ingest needs are
//! read; the others are skipped by length, so a 16-joint JointState costs a
//! few dozen bounds checks.

use super::schema::{Arity, Defs, Prim, Ty};

/// How the bytes are laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wire {
    /// ROS2 CDR.
    Cdr,
    /// ROS1 serialisation.
    Ros1,
}

/// A read position in one message.
pub struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
    origin: usize,
    ros1: bool,
    big_endian: bool,
}

impl<'a> Cursor<'a> {
    /// A cursor on a whole message; reads the CDR encapsulation header.
    pub fn message(data: &'a [u8], wire: Wire) -> Result<Cursor<'a>, String> {
        match wire {
            Wire::Ros1 => Ok(Cursor {
                data,
                pos: 0,
                origin: 0,
                ros1: true,
                big_endian: false,
            }),
            Wire::Cdr => {
                let big_endian = match data.get(..2) {
                    Some([0, 1]) => false,
                    Some([0, 0]) => true,
                    Some(h) => {
                        return Err(format!(
                            "CDR encapsulation {h:02x?} is not plain CDR (parameter lists are not supported)"
                        ));
                    }
                    None => return Err("message shorter than the 4-byte CDR header".into()),
                };
                if data.len() < 4 {
                    return Err("message shorter than the 4-byte CDR header".into());
                }
                Ok(Cursor {
                    data,
                    pos: 4,
                    origin: 4,
                    ros1: false,
                    big_endian,
                })
            }
        }
    }

    fn align(&mut self, n: usize) {
        if !self.ros1 && n > 1 {
            let rel = self.pos - self.origin;
            self.pos += (n - rel % n) % n;
        }
    }

    /// The current byte offset in the message.
    pub fn pos(&self) -> usize {
        self.pos
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.data.len());
        let Some(end) = end else {
            return Err(format!(
                "message ends at byte {} but a field needs {n} bytes from byte {}",
                self.data.len(),
                self.pos
            ));
        };
        let bytes = &self.data[self.pos..end];
        self.pos = end;
        Ok(bytes)
    }

    /// An aligned u32.
    pub fn u32(&mut self) -> Result<u32, String> {
        self.align(4);
        let b = self.take(4)?;
        let a = [b[0], b[1], b[2], b[3]];
        Ok(if self.big_endian {
            u32::from_be_bytes(a)
        } else {
            u32::from_le_bytes(a)
        })
    }

    /// A string, without ROS2's trailing NUL.
    pub fn string(&mut self) -> Result<&'a [u8], String> {
        let len = self.u32()? as usize;
        let bytes = self.take(len)?;
        Ok(match bytes.split_last() {
            Some((0, head)) if !self.ros1 => head,
            _ => bytes,
        })
    }

    /// `count` bytes (a `uint8[]` body, its length already read).
    pub fn bytes(&mut self, count: usize) -> Result<&'a [u8], String> {
        self.take(count)
    }

    /// `count` aligned f64 values, appended to `out`.
    pub fn f64s(&mut self, count: usize, out: &mut Vec<f64>) -> Result<(), String> {
        self.align(8);
        let bytes = self.take(count.checked_mul(8).ok_or("sequence length overflows")?)?;
        let big = self.big_endian;
        out.extend(bytes.chunks_exact(8).map(|c| {
            let a = [c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]];
            if big {
                f64::from_be_bytes(a)
            } else {
                f64::from_le_bytes(a)
            }
        }));
        Ok(())
    }

    /// Skips one field of type `ty` and arity `arity`.
    pub fn skip(&mut self, defs: &Defs, ty: Ty, arity: Arity) -> Result<(), String> {
        let count = match arity {
            Arity::One => 1,
            Arity::Fixed(n) => n,
            Arity::Seq => self.u32()? as usize,
        };
        match ty {
            Ty::Prim(Prim::Str) => {
                // Each string takes at least its 4-byte length.
                self.check_count(count, 4, "strings")?;
                for _ in 0..count {
                    self.string()?;
                }
            }
            Ty::Prim(Prim::Ros1Time) => {
                self.align(4);
                self.take(count.checked_mul(8).ok_or("sequence length overflows")?)?;
            }
            Ty::Prim(p) => {
                let size = p.size().unwrap_or(1);
                self.align(size);
                self.take(count.checked_mul(size).ok_or("sequence length overflows")?)?;
            }
            Ty::Msg(m) => {
                let Some(msg) = defs.msgs.get(m) else {
                    return Err("internal: message type index out of range".into());
                };
                if msg.zero_size {
                    return Ok(());
                }
                // Each element takes at least a byte, so a count past the
                // bytes left is an error now, not after `count` steps.
                self.check_count(count, 1, &msg.name)?;
                for _ in 0..count {
                    for f in &msg.fields {
                        self.skip(defs, f.ty, f.arity)?;
                    }
                }
            }
        }
        Ok(())
    }

    /// Fails when `count` elements of at least `min_bytes` each cannot fit
    /// in the rest of the message.
    fn check_count(&self, count: usize, min_bytes: usize, what: &str) -> Result<(), String> {
        let remain = self.data.len().saturating_sub(self.pos);
        if count.saturating_mul(min_bytes) > remain {
            return Err(format!(
                "a sequence of {count} {what} needs at least {} bytes from byte {}, but {remain} bytes remain (a corrupt length, or the wrong schema)",
                count.saturating_mul(min_bytes),
                self.pos
            ));
        }
        Ok(())
    }

    /// A `Time`: ROS1 `time` or builtin_interfaces/Time (sec, nanosec), as unix ns.
    pub fn time_ns(&mut self) -> Result<i64, String> {
        let sec = self.u32()?;
        let nsec = self.u32()?;
        // ROS2 sec is int32, ROS1 secs is uint32: both fit an i64 either way;
        // ROS2 negative times are before 1970 and not recordings.
        let sec = if self.ros1 {
            i64::from(sec)
        } else {
            i64::from(sec as i32)
        };
        Ok(sec * 1_000_000_000 + i64::from(nsec))
    }
}

/// Parses `count` strings laid out as a CDR/ROS1 string sequence body (the
/// count already read), e.g. JointState names.
pub fn strings(raw: &[u8], count: usize, wire: Wire) -> Result<Vec<String>, String> {
    // The body starts 4-aligned, so alignment inside it does not depend on where it was.
    let mut c = Cursor {
        data: raw,
        pos: 0,
        origin: 0,
        ros1: wire == Wire::Ros1,
        big_endian: false,
    };
    (0..count)
        .map(|_| {
            let s = c.string()?;
            String::from_utf8(s.to_vec()).map_err(|_| "a joint name is not UTF-8".to_string())
        })
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn cdr_aligns_from_after_the_header() {
        // header 00 01 00 00 | u32 count=1 | f64 at offset 8 rel. (4 pad) ...
        let mut m = vec![0, 1, 0, 0];
        m.extend(1u32.to_le_bytes());
        m.extend([0; 4]); // pad to 8 relative to the origin
        m.extend(2.5f64.to_le_bytes());
        let mut c = Cursor::message(&m, Wire::Cdr).unwrap();
        let n = c.u32().unwrap() as usize;
        let mut out = Vec::new();
        c.f64s(n, &mut out).unwrap();
        assert_eq!(out, [2.5]);
    }

    #[test]
    fn truncated_message_names_the_byte() {
        let m = [0u8, 1, 0, 0, 9, 0, 0, 0, b'a'];
        let mut c = Cursor::message(&m, Wire::Cdr).unwrap();
        let err = c.string().unwrap_err();
        assert!(err.contains("needs 9 bytes from byte 8"), "{err}");
    }

    /// Runs `f` on a thread; fails if it takes more than 5 s (a hang).
    fn within_5_s(f: impl FnOnce() -> Result<(), String> + Send + 'static) -> Result<(), String> {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || tx.send(f()));
        rx.recv_timeout(std::time::Duration::from_secs(5))
            .expect("decoding hung")
    }

    #[test]
    fn arrays_of_empty_messages_take_no_time() {
        // ROS1 empty messages take no bytes: 2^32 x 2^32 of them used to be
        // walked one by one (a hang on a 13-byte message).
        let text = "a/B[4294967295] b\n===\nMSG: a/B\na/E[] e\n===\nMSG: a/E\n";
        let defs = super::super::schema::parse("a/Root", text, true).unwrap();
        let mut message = Vec::new();
        message.extend(u32::MAX.to_le_bytes());
        let result = within_5_s(move || {
            let mut c = Cursor::message(&message, Wire::Ros1)?;
            c.skip(&defs, Ty::Msg(0), Arity::One)
        });
        // Each B holds a count: 4 bytes, so the bytes run out, quickly.
        let err = result.unwrap_err();
        assert!(err.contains("4294967295"), "{err}");
    }

    #[test]
    fn a_count_past_the_message_end_is_an_error_before_any_work() {
        // A sequence of 2^32-1 strings in a 12-byte message.
        let text = "string[] s\n";
        let defs = super::super::schema::parse("a/Root", text, false).unwrap();
        let mut m = vec![0, 1, 0, 0];
        m.extend(u32::MAX.to_le_bytes());
        m.extend(3u32.to_le_bytes());
        let mut c = Cursor::message(&m, Wire::Cdr).unwrap();
        let err = c.skip(&defs, Ty::Msg(0), Arity::One).unwrap_err();
        assert!(
            err.contains("4294967295 strings") && err.contains("4 bytes remain"),
            "{err}"
        );
    }

    #[test]
    fn ros1_strings_have_no_nul() {
        let mut raw = Vec::new();
        for s in ["j1", "joint2"] {
            raw.extend((s.len() as u32).to_le_bytes());
            raw.extend(s.as_bytes());
        }
        assert_eq!(strings(&raw, 2, Wire::Ros1).unwrap(), ["j1", "joint2"]);
    }
}
