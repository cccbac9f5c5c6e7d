//! A check of a ROS1 `.bag`'s record lengths before rosbags reads it.
//!
//! rosbags reads a record's declared header and data lengths with one
//! `read(n)` each, so a flipped length byte makes it ask Python for up to
//! 4 GB: under a memory limit that is a bare `MemoryError`, otherwise a
//! vague "Header could not be read" or an `AssertionError`. Walking the
//! record lengths first (8 bytes read per record, the rest skipped by
//! seeking) turns that into an error that says which record is wrong.
//!
//! Format 2.0: `#ROSBAG V2.0\n`, then records of `u32 header_len, header,
//! u32 data_len, data` (little-endian) to the end of the file.

use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use crate::error::{Error, Result};

const MAGIC: &[u8] = b"#ROSBAG V2.0\n";

/// Checks that every record's header and data lengths fit in the file.
/// Files that do not start like a version 2.0 bag are left to rosbags,
/// which names what they are not.
pub fn check_record_lengths(path: &Path) -> Result<()> {
    let io = |error| Error::Io {
        path: path.to_path_buf(),
        error,
    };
    let mut file = std::fs::File::open(path).map_err(io)?;
    let file_len = file.metadata().map_err(io)?.len();
    let mut magic = [0u8; MAGIC.len()];
    if file.read_exact(&mut magic).is_err() || magic != MAGIC {
        return Ok(());
    }
    let mut offset = MAGIC.len() as u64;
    walk(&mut file, file_len, &mut offset).map_err(|problem| Error::Bag {
        path: path.to_path_buf(),
        problem,
    })
}

/// Walks the records from `offset` to `file_len`.
fn walk(
    file: &mut (impl Read + Seek),
    file_len: u64,
    offset: &mut u64,
) -> std::result::Result<(), String> {
    let mut record = 0usize;
    while *offset < file_len {
        record += 1;
        let start = *offset;
        for part in ["header", "data"] {
            let left = file_len - *offset;
            let mut len = [0u8; 4];
            if left < 4 || file.read_exact(&mut len).is_err() {
                return Err(format!(
                    "ROS1 bag record {record} (at byte {start}) is cut short: its {part} length at byte {offset} needs 4 bytes, the file has {left} (the file is truncated; rosbag reindex cannot recover a cut record)"
                ));
            }
            let len = u64::from(u32::from_le_bytes(len));
            let left = left - 4;
            if len > left {
                return Err(format!(
                    "ROS1 bag record {record} (at byte {start}) declares a {len}-byte {part} at byte {}, but the file has only {left} bytes left (a corrupt length, or the file is cut short)",
                    *offset + 4
                ));
            }
            *offset += 4 + len;
            let skip = i64::try_from(len).map_err(|_| "record length overflows".to_string())?;
            file.seek(SeekFrom::Current(skip))
                .map_err(|e| format!("seeking in the bag failed: {e}"))?;
        }
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn record(header: &[u8], data: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        out.extend((header.len() as u32).to_le_bytes());
        out.extend(header);
        out.extend((data.len() as u32).to_le_bytes());
        out.extend(data);
        out
    }

    fn check(bytes: &[u8]) -> std::result::Result<(), String> {
        let mut cursor = std::io::Cursor::new(bytes);
        cursor.set_position(MAGIC.len() as u64);
        let mut offset = MAGIC.len() as u64;
        walk(&mut cursor, bytes.len() as u64, &mut offset)
    }

    #[test]
    fn whole_records_pass() {
        let mut bag = MAGIC.to_vec();
        bag.extend(record(b"\x04\x00\x00\x00op=\x03", &[b' '; 20]));
        bag.extend(record(b"\x04\x00\x00\x00op=\x05", b"chunk"));
        assert_eq!(check(&bag), Ok(()));
    }

    #[test]
    fn a_data_length_past_the_end_names_the_record() {
        let mut bag = MAGIC.to_vec();
        bag.extend(record(b"\x04\x00\x00\x00op=\x03", &[b' '; 20]));
        let second = bag.len();
        bag.extend(record(b"\x04\x00\x00\x00op=\x05", b"chunk"));
        let data_len_at = second + 4 + 8;
        bag[data_len_at + 3] = 0xff;
        let err = check(&bag).unwrap_err();
        assert!(
            err.contains("record 2 (at byte 49)") && err.contains("4278190085-byte data"),
            "{err}"
        );
    }

    #[test]
    fn a_cut_record_is_named() {
        let mut bag = MAGIC.to_vec();
        bag.extend(record(b"\x04\x00\x00\x00op=\x03", &[b' '; 20]));
        bag.extend([8, 0]);
        let err = check(&bag).unwrap_err();
        assert!(
            err.contains("record 2") && err.contains("cut short"),
            "{err}"
        );
    }
}
