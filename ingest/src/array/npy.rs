//! NumPy `.npy` arrays, on bytes. The header (magic, version, the Python
//! dict of `descr`, `fortran_order`, `shape`) and the typed reading,
//! either byte order, come from the `npyz` crate; this module decides what
//! a dataset may hold: booleans, integers and floats become `f64`, `uint8`
//! stays bytes (image stacks), Fortran order is laid out in C order, and
//! object (pickled) and structured dtypes are refused, never unpickled.

use npyz::{DType, NpyFile, NpyHeader, Order, TypeChar};

use super::{Array, Values};

/// The deepest bracket nesting a header may have: numpy's dict (1), a
/// structured dtype's list of fields (2), a field's tuple (3), its
/// sub-array shape (4), with room to spare.
const MAX_HEADER_DEPTH: usize = 8;

/// Parses a whole `.npy` file. On error, says what is wrong in words a
/// user can act on (the caller adds the path).
pub fn parse_npy(bytes: &[u8]) -> Result<Array, String> {
    if !bytes.starts_with(b"\x93NUMPY") {
        return Err(
            "not a .npy file (it does not start with \\x93NUMPY); write it with numpy.save".into(),
        );
    }
    // The header's length is the file's own claim: one longer than the file
    // is refused before npyz reserves a buffer of that size (a flipped
    // version-2 length asks for gigabytes).
    let (major, at) = (bytes.get(6).copied(), bytes.get(8..12));
    let header_end = match (major, at) {
        (Some(1), Some(b)) => 10 + usize::from(u16::from_le_bytes([b[0], b[1]])),
        (Some(2 | 3), Some(b)) => 12 + u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
        (Some(v), Some(_)) => {
            return Err(format!(
                "unknown .npy format version {v}; numpy writes versions 1 to 3"
            ));
        }
        _ => return Err("truncated: the file ends inside its .npy header".into()),
    };
    if header_end > bytes.len() {
        return Err(format!(
            "truncated: the .npy header claims {header_end} bytes, the file has {}",
            bytes.len()
        ));
    }
    // npyz parses the header as a Python literal with a backtracking parser
    // that takes minutes on deep nesting (fuzz: `{{{{...`); numpy's header is
    // a flat dict, so anything nested deeper than a structured dtype could
    // be is refused first.
    let start = if major == Some(1) { 10 } else { 12 };
    let mut depth = 0usize;
    for &b in &bytes[start.min(header_end)..header_end] {
        match b {
            b'{' | b'(' | b'[' => depth += 1,
            b'}' | b')' | b']' => depth = depth.saturating_sub(1),
            _ => {}
        }
        if depth > MAX_HEADER_DEPTH {
            return Err(format!(
                "unreadable .npy header: nested deeper than {MAX_HEADER_DEPTH} brackets, which numpy never writes"
            ));
        }
    }
    // Reading the header moves `data` to the first data byte.
    let mut data: &[u8] = bytes;
    let header =
        NpyHeader::from_reader(&mut data).map_err(|e| format!("unreadable .npy header: {e}"))?;
    let npy = NpyFile::with_header(header, data);
    let shape: Vec<usize> = npy
        .shape()
        .iter()
        .map(|&d| usize::try_from(d).map_err(|_| format!("dimension {d} is too large")))
        .collect::<Result<_, _>>()?;
    let dtype = npy.dtype();
    let DType::Plain(type_str) = &dtype else {
        return Err(format!(
            "dtype `{}` is a structured or sub-array dtype; save a plain numeric array (numpy.asarray(x, dtype=numpy.float64))",
            dtype.descr()
        ));
    };
    if npy.uses_pickled_array() {
        return Err("dtype `object` holds pickled Python objects, which mtdata never unpickles; save a numeric array (numpy.asarray(x, dtype=numpy.float64))".into());
    }
    let item = type_str.num_bytes().unwrap_or(0);
    let len = shape
        .iter()
        .try_fold(1usize, |n, &d| n.checked_mul(d))
        .ok_or_else(|| format!("shape {shape:?} has too many elements"))?;
    let fortran = npy.order() == Order::Fortran;
    let want = len.checked_mul(item).ok_or("the array is too large")?;
    if data.len() < want {
        return Err(format!(
            "truncated: shape {shape:?} of `{type_str}` needs {want} data bytes, the file has {}",
            data.len()
        ));
    }
    let refuse = || {
        format!(
            "dtype `{type_str}` is not numeric; mtdata reads bool, int, uint and float arrays (numpy.asarray(x, dtype=numpy.float64))"
        )
    };
    let read_err = |e: std::io::Error| format!("unreadable data: {e}");
    let values = match (type_str.type_char(), item) {
        (TypeChar::Uint, 1) => Values::U8(npy.into_vec::<u8>().map_err(read_err)?),
        (TypeChar::Bool, 1) => floats(npy.into_vec::<bool>().map_err(read_err)?, |b| {
            f64::from(u8::from(b))
        }),
        (TypeChar::Float, 8) => Values::F64(npy.into_vec::<f64>().map_err(read_err)?),
        (TypeChar::Float, 4) => floats(npy.into_vec::<f32>().map_err(read_err)?, f64::from),
        (TypeChar::Int, 1) => floats(npy.into_vec::<i8>().map_err(read_err)?, f64::from),
        (TypeChar::Int, 2) => floats(npy.into_vec::<i16>().map_err(read_err)?, f64::from),
        (TypeChar::Int, 4) => floats(npy.into_vec::<i32>().map_err(read_err)?, f64::from),
        (TypeChar::Int, 8) => floats(npy.into_vec::<i64>().map_err(read_err)?, |v| v as f64),
        (TypeChar::Uint, 2) => floats(npy.into_vec::<u16>().map_err(read_err)?, f64::from),
        (TypeChar::Uint, 4) => floats(npy.into_vec::<u32>().map_err(read_err)?, f64::from),
        (TypeChar::Uint, 8) => floats(npy.into_vec::<u64>().map_err(read_err)?, |v| v as f64),
        _ => return Err(refuse()),
    };
    let values = if fortran && shape.len() > 1 {
        values.to_c_order(&shape)
    } else {
        values
    };
    Ok(Array { shape, values })
}

fn floats<T: Copy>(v: Vec<T>, f: impl Fn(T) -> f64) -> Values {
    Values::F64(v.into_iter().map(f).collect())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// A version-1 `.npy` file as numpy writes it.
    pub(crate) fn npy(descr: &str, fortran: bool, shape: &str, data: &[u8]) -> Vec<u8> {
        let dict = format!(
            "{{'descr': '{descr}', 'fortran_order': {}, 'shape': {shape}, }}",
            if fortran { "True" } else { "False" }
        );
        let mut header = dict.into_bytes();
        while (10 + header.len() + 1) % 64 != 0 {
            header.push(b' ');
        }
        header.push(b'\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(&header);
        out.extend_from_slice(data);
        out
    }

    fn f64s(values: &[f64], big: bool) -> Vec<u8> {
        values
            .iter()
            .flat_map(|v| {
                if big {
                    v.to_be_bytes()
                } else {
                    v.to_le_bytes()
                }
            })
            .collect()
    }

    #[test]
    fn reads_little_and_big_endian_floats() {
        let v = [1.0, 2.5, -3.0, 4.0, 5.0, 6.0];
        for (descr, big) in [("<f8", false), (">f8", true)] {
            let a = parse_npy(&npy(descr, false, "(2, 3)", &f64s(&v, big))).unwrap();
            assert_eq!(a.shape, [2, 3]);
            assert_eq!(a.values, Values::F64(v.to_vec()), "{descr}");
        }
    }

    #[test]
    fn lays_fortran_order_out_in_c_order() {
        // C order [[1, 2, 3], [4, 5, 6]] is stored column by column in Fortran order.
        let a = parse_npy(&npy(
            "<f8",
            true,
            "(2, 3)",
            &f64s(&[1.0, 4.0, 2.0, 5.0, 3.0, 6.0], false),
        ))
        .unwrap();
        assert_eq!(a.values, Values::F64(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]));
    }

    #[test]
    fn refuses_pickled_objects_and_strings() {
        let e = parse_npy(&npy("|O", false, "(2,)", &[0; 16])).unwrap_err();
        assert!(e.contains("never unpickles"), "{e}");
        let e = parse_npy(&npy("<U3", false, "(2,)", &[0; 24])).unwrap_err();
        assert!(e.contains("not numeric"), "{e}");
    }

    #[test]
    fn a_truncated_file_says_how_much_is_missing() {
        let e = parse_npy(&npy("<f8", false, "(2, 3)", &[0; 40])).unwrap_err();
        assert!(
            e.contains("truncated") && e.contains("48") && e.contains("40"),
            "{e}"
        );
        let e = parse_npy(b"\x93NUMPY\x01\x00\x40").unwrap_err();
        assert!(e.contains("header"), "{e}");
        // Deep nesting, which npyz's parser would take minutes over.
        let deep = format!("{{{}}}", "{".repeat(40));
        let e = parse_npy(&npy("<f8", false, &deep, &[])).unwrap_err();
        assert!(e.contains("nested deeper than 8"), "{e}");
        // A version-2 header that claims 2 GB: refused, nothing reserved.
        let e = parse_npy(b"\x93NUMPY\x02\x00\x00\x00\x00\x80{'descr': '<f8'}").unwrap_err();
        assert!(e.contains("header claims 2147483660 bytes"), "{e}");
        assert!(parse_npy(b"PK\x03\x04").unwrap_err().contains("not a .npy"));
    }

    #[test]
    fn keeps_uint8_as_bytes() {
        let a = parse_npy(&npy("|u1", false, "(1, 2, 2)", &[1, 2, 3, 4])).unwrap();
        assert_eq!(a.values, Values::U8(vec![1, 2, 3, 4]));
    }
}
