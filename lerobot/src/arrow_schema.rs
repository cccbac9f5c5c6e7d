//! The `ARROW:schema` Parquet key, encoded here rather than by polars.
//!
//! Why: polars always declares text as `string_view` and lists as
//! `large_list`, and cannot attach schema-level metadata. The `lerobot`
//! package reads `meta/tasks.parquet` with pandas, which finds the task
//! strings only through the `pandas` schema metadata (`index_columns`), and
//! LEROBOT.md names `large_string`, `list<string>` and `fixed_size_list`.
//! Readers (pyarrow, polars) take the column types from this key and the
//! values from the Parquet pages, whose physical layout is the same for
//! these types. polars keeps a caller's `ARROW:schema` key instead of its
//! own, so this module encodes the Arrow IPC `Message { Schema }`
//! flatbuffer itself: only the few types LeRobot uses.

/// The Arrow types the LeRobot files use.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum ArrowType {
    Int64,
    Float32,
    Float64,
    Utf8,
    LargeUtf8,
    /// Variable-length bytes, 32-bit offsets (an image feature's storage).
    Binary,
    /// `list<item>`, 32-bit offsets.
    List(Box<ArrowType>),
    /// `fixed_size_list<item>[n]`.
    FixedSizeList(Box<ArrowType>, i32),
}

/// A flatbuffer object, laid out front to back: every offset points forward.
enum Obj {
    /// (slot id, value).
    Table(Vec<(u16, Val)>),
    Str(String),
    Vector(Vec<Obj>),
}

enum Val {
    U8(u8),
    I16(i16),
    I32(i32),
    I64(i64),
    Obj(Obj),
}

fn field(name: &str, dtype: &ArrowType) -> Obj {
    // Union type ids and tables from Arrow's Schema.fbs.
    let (type_id, type_table, children) = match dtype {
        ArrowType::Int64 => (
            2u8,
            Obj::Table(vec![(0, Val::I32(64)), (1, Val::U8(1))]),
            vec![],
        ),
        ArrowType::Float32 => (3, Obj::Table(vec![(0, Val::I16(1))]), vec![]),
        ArrowType::Float64 => (3, Obj::Table(vec![(0, Val::I16(2))]), vec![]),
        ArrowType::Binary => (4, Obj::Table(vec![]), vec![]),
        ArrowType::Utf8 => (5, Obj::Table(vec![]), vec![]),
        ArrowType::LargeUtf8 => (20, Obj::Table(vec![]), vec![]),
        ArrowType::List(item) => (12, Obj::Table(vec![]), vec![field("item", item)]),
        ArrowType::FixedSizeList(item, n) => (
            16,
            Obj::Table(vec![(0, Val::I32(*n))]),
            vec![field("item", item)],
        ),
    };
    Obj::Table(vec![
        (0, Val::Obj(Obj::Str(name.to_owned()))),
        (1, Val::U8(1)), // nullable, as pyarrow writes every column
        (2, Val::U8(type_id)),
        (3, Val::Obj(type_table)),
        // Arrow C++ rejects a Field whose children vector is absent.
        (5, Val::Obj(Obj::Vector(children))),
    ])
}

/// The base64 value of the `ARROW:schema` key for these columns and schema metadata.
pub(crate) fn encode(columns: &[(&str, ArrowType)], metadata: &[(&str, String)]) -> String {
    let fields = columns.iter().map(|(n, t)| field(n, t)).collect();
    let mut schema = vec![(0, Val::I16(0)), (1, Val::Obj(Obj::Vector(fields)))];
    if !metadata.is_empty() {
        let pairs = metadata
            .iter()
            .map(|(k, v)| {
                Obj::Table(vec![
                    (0, Val::Obj(Obj::Str((*k).to_owned()))),
                    (1, Val::Obj(Obj::Str(v.clone()))),
                ])
            })
            .collect();
        schema.push((2, Val::Obj(Obj::Vector(pairs))));
    }
    let message = Obj::Table(vec![
        (0, Val::I16(4)), // MetadataVersion V5
        (1, Val::U8(1)),  // MessageHeader::Schema
        (2, Val::Obj(Obj::Table(schema))),
        (3, Val::I64(0)),
    ]);
    let mut buf = vec![0u8; 4];
    let root = write(&mut buf, &message);
    patch(&mut buf, 0, root);
    while !buf.len().is_multiple_of(8) {
        buf.push(0);
    }
    // The legacy IPC framing that Parquet's ARROW:schema uses: continuation, length.
    let mut framed = vec![0xFF, 0xFF, 0xFF, 0xFF];
    framed.extend_from_slice(&(buf.len() as u32).to_le_bytes());
    framed.extend_from_slice(&buf);
    base64(&framed)
}

fn align(buf: &mut Vec<u8>, to: usize) {
    while !buf.len().is_multiple_of(to) {
        buf.push(0);
    }
}

/// Writes the uoffset at `at` pointing to `target` (always forward).
fn patch(buf: &mut [u8], at: usize, target: usize) {
    let offset = (target - at) as u32;
    buf[at..at + 4].copy_from_slice(&offset.to_le_bytes());
}

fn write(buf: &mut Vec<u8>, obj: &Obj) -> usize {
    match obj {
        Obj::Str(s) => {
            align(buf, 4);
            let pos = buf.len();
            buf.extend_from_slice(&(s.len() as u32).to_le_bytes());
            buf.extend_from_slice(s.as_bytes());
            buf.push(0);
            pos
        }
        Obj::Vector(items) => {
            align(buf, 4);
            let pos = buf.len();
            buf.extend_from_slice(&(items.len() as u32).to_le_bytes());
            buf.resize(pos + 4 + 4 * items.len(), 0);
            for (i, item) in items.iter().enumerate() {
                let child = write(buf, item);
                patch(buf, pos + 4 + 4 * i, child);
            }
            pos
        }
        Obj::Table(vals) => {
            let slots = vals.iter().map(|(s, _)| *s as usize + 1).max().unwrap_or(0);
            align(buf, 2);
            let vtable = buf.len();
            buf.resize(vtable + 4 + 2 * slots, 0);
            // Every field gets an 8-byte, 8-aligned cell: the table starts at 4
            // mod 8, after its 4-byte vtable offset. Simple, and aligned for all.
            while buf.len() % 8 != 4 {
                buf.push(0);
            }
            let table = buf.len();
            buf.extend_from_slice(&((table - vtable) as i32).to_le_bytes());
            buf.resize(table + 4 + 8 * vals.len(), 0);
            let put = |buf: &mut Vec<u8>, at: usize, bytes: &[u8]| {
                buf[at..at + bytes.len()].copy_from_slice(bytes);
            };
            put(buf, vtable, &((4 + 2 * slots) as u16).to_le_bytes());
            put(
                buf,
                vtable + 2,
                &((4 + 8 * vals.len()) as u16).to_le_bytes(),
            );
            let mut children = Vec::new();
            for (i, (slot, val)) in vals.iter().enumerate() {
                let at = table + 4 + 8 * i;
                let entry = vtable + 4 + 2 * *slot as usize;
                put(buf, entry, &((at - table) as u16).to_le_bytes());
                match val {
                    Val::U8(v) => put(buf, at, &[*v]),
                    Val::I16(v) => put(buf, at, &v.to_le_bytes()),
                    Val::I32(v) => put(buf, at, &v.to_le_bytes()),
                    Val::I64(v) => put(buf, at, &v.to_le_bytes()),
                    Val::Obj(obj) => children.push((at, obj)),
                }
            }
            for (at, obj) in children {
                let child = write(buf, obj);
                patch(buf, at, child);
            }
            table
        }
    }
}

fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * k)) as usize & 63] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        // RFC 4648 section 10.
        for (input, want) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(input.as_bytes()), want);
        }
    }
}
