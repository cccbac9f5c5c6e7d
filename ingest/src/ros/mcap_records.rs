//! The MCAP Schema and Channel records, parsed here rather than by the
//! `mcap` crate: its string fields reserve their declared length before
//! reading (`Vec::reserve_exact` in binrw), so one flipped length byte in a
//! 300-byte Channel record asked for 4 GB and aborted the process where
//! memory is limited. Every length here is checked against the bytes left
//! in the record before anything is read or allocated, and nothing is
//! copied: the fields borrow the record.
//!
//! Layouts (MCAP spec, little-endian, `string` = u32 length + UTF-8 bytes):
//! Schema `id: u16, name: string, encoding: string, data: u32 length + bytes`;
//! Channel `id: u16, schema_id: u16, topic: string, message_encoding: string,
//! metadata: u32 byte length + (string, string) pairs`.

/// A Schema record's fields.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SchemaRecord<'a> {
    /// Schema id (channels refer to it).
    pub id: u16,
    /// Type name, e.g. `sensor_msgs/msg/JointState`.
    pub name: &'a str,
    /// `ros2msg`, `ros1msg`, ...
    pub encoding: &'a str,
    /// The schema text's bytes.
    pub data: &'a [u8],
}

/// A Channel record's fields (its metadata is checked, not kept).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelRecord<'a> {
    /// Channel id (messages refer to it).
    pub id: u16,
    /// Schema id, 0 for none.
    pub schema_id: u16,
    /// Topic name.
    pub topic: &'a str,
    /// `cdr`, `ros1`, ...
    pub message_encoding: &'a str,
}

/// A read position in one record body; errors name the record and field.
struct Fields<'a> {
    body: &'a [u8],
    pos: usize,
    record: &'static str,
}

impl<'a> Fields<'a> {
    fn take(&mut self, n: usize, field: &str) -> Result<&'a [u8], String> {
        let left = self.body.len() - self.pos;
        if n > left {
            return Err(format!(
                "{} record of {} bytes: field `{field}` at byte {} of the record needs {n} bytes, but {left} are left (a corrupt length)",
                self.record,
                self.body.len(),
                self.pos
            ));
        }
        let bytes = &self.body[self.pos..self.pos + n];
        self.pos += n;
        Ok(bytes)
    }

    fn u16(&mut self, field: &str) -> Result<u16, String> {
        let b = self.take(2, field)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }

    fn u32(&mut self, field: &str) -> Result<u32, String> {
        let b = self.take(4, field)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// A u32 length, checked against the bytes left, then that many bytes.
    fn prefixed(&mut self, field: &str) -> Result<&'a [u8], String> {
        let len = self.u32(&format!("{field} length"))?;
        let len = usize::try_from(len).unwrap_or(usize::MAX);
        self.take(len, field)
    }

    fn string(&mut self, field: &str) -> Result<&'a str, String> {
        let at = self.pos;
        let bytes = self.prefixed(field)?;
        std::str::from_utf8(bytes).map_err(|_| {
            format!(
                "{} record: field `{field}` at byte {at} of the record is not UTF-8",
                self.record
            )
        })
    }
}

/// Parses a Schema record body (after opcode and length).
pub fn parse_schema(body: &[u8]) -> Result<SchemaRecord<'_>, String> {
    let mut f = Fields {
        body,
        pos: 0,
        record: "Schema",
    };
    Ok(SchemaRecord {
        id: f.u16("id")?,
        name: f.string("name")?,
        encoding: f.string("encoding")?,
        data: f.prefixed("data")?,
    })
}

/// Parses a Channel record body (after opcode and length).
pub fn parse_channel(body: &[u8]) -> Result<ChannelRecord<'_>, String> {
    let mut f = Fields {
        body,
        pos: 0,
        record: "Channel",
    };
    let channel = ChannelRecord {
        id: f.u16("id")?,
        schema_id: f.u16("schema_id")?,
        topic: f.string("topic")?,
        message_encoding: f.string("message_encoding")?,
    };
    let map = f.prefixed("metadata")?;
    let mut pairs = Fields {
        body: map,
        pos: 0,
        record: "Channel metadata",
    };
    while pairs.pos < map.len() {
        pairs.string("key")?;
        pairs.string("value")?;
    }
    Ok(channel)
}

/// Streams the records inside one Chunk record `body` (after opcode and
/// length) through `f`; chunk-level problems become errors by `problem`.
///
/// The file's reader hands chunks over whole (`emit_chunks`), and a reader
/// of its own reads each: the `mcap` crate's reader subtracted an inner
/// record's declared length from an uncompressed chunk's remaining size
/// unchecked (an overflow panic in debug builds; in release it wrapped and
/// read the records after the chunk as if inside it). Here the inner
/// records of an uncompressed chunk are checked against the chunk first;
/// compressed chunks are bounded by the crate's decompression, which
/// checks the declared uncompressed size, and CRCs are checked before any
/// record of the chunk is used.
pub fn for_each_in_chunk<E>(
    body: &[u8],
    record_length_limit: usize,
    mut f: impl FnMut(u8, &[u8]) -> Result<(), E>,
    problem: impl Fn(String) -> E,
) -> Result<(), E> {
    let mut h = Fields {
        body,
        pos: 0,
        record: "Chunk",
    };
    let header = (|| {
        h.take(8 + 8 + 8 + 4, "times, uncompressed size and crc")?;
        let compression = h.string("compression")?;
        let size = h.take(8, "compressed_size")?;
        let size = u64::from_le_bytes(size.try_into().unwrap_or([0xff; 8]));
        let size = usize::try_from(size).unwrap_or(usize::MAX);
        Ok::<_, String>((compression.is_empty(), h.take(size, "records")?))
    })();
    let (uncompressed, records) = header.map_err(&problem)?;
    if uncompressed {
        check_framing(records).map_err(&problem)?;
    }
    let options = mcap::sans_io::LinearReaderOptions::default()
        .with_skip_start_magic(true)
        .with_skip_end_magic(true)
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(record_length_limit);
    let mut reader = mcap::sans_io::LinearReader::new_with_options(options);
    let mut framing = [0x06u8; 9];
    framing[1..].copy_from_slice(&(body.len() as u64).to_le_bytes());
    let mut input = std::io::Read::chain(&framing[..], body);
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| problem(format!("bad MCAP chunk: {e}")))? {
            mcap::sans_io::LinearReadEvent::ReadRequest(n) => {
                let buf = reader.insert(n.max(1));
                // Reading from memory cannot fail; 0 bytes is the end.
                let read = std::io::Read::read(&mut input, buf).unwrap_or(0);
                reader.notify_read(read);
            }
            mcap::sans_io::LinearReadEvent::Record { data, opcode } => f(opcode, data)?,
        }
    }
    Ok(())
}

/// Checks that the records of an uncompressed chunk each fit in it.
fn check_framing(records: &[u8]) -> Result<(), String> {
    let mut at = 0usize;
    while at < records.len() {
        let left = records.len() - at;
        let Some(head) = records.get(at..at + 9) else {
            return Err(format!(
                "a record inside a chunk at byte {at} of its records is cut: {left} bytes left, 9 needed for its opcode and length"
            ));
        };
        let len = u64::from_le_bytes(head[1..9].try_into().unwrap_or([0xff; 8]));
        if len > (left - 9) as u64 {
            return Err(format!(
                "a record (opcode 0x{:02x}) inside a chunk at byte {at} of its records declares {len} bytes, but the chunk has only {} left (a corrupt length)",
                head[0],
                left - 9
            ));
        }
        at += 9 + len as usize;
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn string(out: &mut Vec<u8>, s: &str) {
        out.extend((s.len() as u32).to_le_bytes());
        out.extend(s.as_bytes());
    }

    fn channel(topic_len: Option<u32>) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend(7u16.to_le_bytes());
        b.extend(2u16.to_le_bytes());
        match topic_len {
            None => string(&mut b, "/joint_states"),
            Some(n) => {
                b.extend(n.to_le_bytes());
                b.extend(b"/joint_states");
            }
        }
        string(&mut b, "cdr");
        let mut map = Vec::new();
        string(&mut map, "offered_qos_profiles");
        string(&mut map, "- history: 3");
        b.extend((map.len() as u32).to_le_bytes());
        b.extend(map);
        b
    }

    /// A Chunk record body holding `records` uncompressed, CRC 0 (none).
    fn chunk(records: &[u8]) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend([0u8; 16]); // start and end times
        b.extend((records.len() as u64).to_le_bytes());
        b.extend(0u32.to_le_bytes());
        string(&mut b, "");
        b.extend((records.len() as u64).to_le_bytes());
        b.extend(records);
        b
    }

    fn record(out: &mut Vec<u8>, opcode: u8, body: &[u8]) {
        out.push(opcode);
        out.extend((body.len() as u64).to_le_bytes());
        out.extend(body);
    }

    fn inner(body: &[u8]) -> Result<Vec<(u8, Vec<u8>)>, String> {
        let mut seen = Vec::new();
        for_each_in_chunk(
            body,
            1 << 20,
            |op, b| {
                seen.push((op, b.to_vec()));
                Ok(())
            },
            |p| p,
        )?;
        Ok(seen)
    }

    #[test]
    fn records_inside_an_uncompressed_chunk_stream_out() {
        let mut records = Vec::new();
        record(&mut records, 0x04, &channel(None));
        record(&mut records, 0x05, &[1; 30]);
        let seen = inner(&chunk(&records)).unwrap();
        assert_eq!(seen.len(), 2);
        assert_eq!(seen[1], (0x05, vec![1; 30]));
    }

    #[test]
    fn an_inner_record_longer_than_its_chunk_is_an_error_not_an_overflow() {
        // The mcap crate's reader subtracted this length from the chunk's
        // remaining size unchecked: an overflow panic in debug builds.
        let mut records = Vec::new();
        record(&mut records, 0x05, &[1; 30]);
        records[1..9].copy_from_slice(&1000u64.to_le_bytes());
        let err = inner(&chunk(&records)).unwrap_err();
        assert!(
            err.contains("opcode 0x05")
                && err.contains("declares 1000 bytes")
                && err.contains("only 30"),
            "{err}"
        );
        let err = inner(&chunk(&records[..5])).unwrap_err();
        assert!(err.contains("is cut"), "{err}");
    }

    #[test]
    fn a_channel_record_parses() {
        let body = channel(None);
        let c = parse_channel(&body).unwrap();
        assert_eq!((c.id, c.schema_id), (7, 2));
        assert_eq!((c.topic, c.message_encoding), ("/joint_states", "cdr"));
    }

    #[test]
    fn a_topic_length_past_the_record_is_an_error_not_an_allocation() {
        let body = channel(Some(0xff00_000d));
        let err = parse_channel(&body).unwrap_err();
        assert!(
            err.contains("`topic`") && err.contains("4278190093 bytes"),
            "{err}"
        );
    }

    #[test]
    fn metadata_lengths_are_checked_too() {
        let mut body = channel(None);
        let n = body.len();
        // The map ends with the value `- history: 3` (12 bytes) and its length.
        let map_value_len_at = n - 12 - 4;
        body[map_value_len_at + 3] = 0x7f;
        let err = parse_channel(&body).unwrap_err();
        assert!(err.contains("Channel metadata"), "{err}");
    }

    #[test]
    fn a_schema_record_parses_and_checks_its_data_length() {
        let mut b = Vec::new();
        b.extend(1u16.to_le_bytes());
        string(&mut b, "std_msgs/msg/String");
        string(&mut b, "ros2msg");
        string(&mut b, "string data\n");
        let s = parse_schema(&b).unwrap();
        assert_eq!(
            (s.id, s.name, s.encoding),
            (1, "std_msgs/msg/String", "ros2msg")
        );
        assert_eq!(s.data, b"string data\n");
        b.truncate(b.len() - 1);
        let err = parse_schema(&b).unwrap_err();
        assert!(
            err.contains("`data`") && err.contains("needs 12 bytes, but 11"),
            "{err}"
        );
    }
}
