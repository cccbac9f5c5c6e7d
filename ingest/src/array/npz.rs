//! NumPy `.npz` archives (`numpy.savez`, `numpy.savez_compressed`): a zip
//! of `.npy` files, read with the `zip` crate, each member parsed by
//! [`parse_npy`](super::parse_npy).

use std::io::{Cursor, Read};

use super::{Array, parse_npy};

/// Parses a whole `.npz` archive: its arrays by name (without `.npy`), in
/// archive order. A member that is not a valid `.npy` is named in the error.
pub fn parse_npz(bytes: &[u8]) -> Result<Vec<(String, Array)>, String> {
    let mut archive = zip::ZipArchive::new(Cursor::new(bytes)).map_err(|e| {
        format!("not a readable .npz (zip) archive: {e}; write it with numpy.savez")
    })?;
    let mut arrays = Vec::with_capacity(archive.len());
    for i in 0..archive.len() {
        let mut member = archive
            .by_index(i)
            .map_err(|e| format!("member {i} of the archive is unreadable: {e}"))?;
        if member.is_dir() {
            continue;
        }
        let name = member
            .name()
            .map_err(|e| format!("member {i} of the archive has an unreadable name: {e}"))?
            .into_owned();
        // The size field is the archive's claim: reserve at most 16 MB by
        // it, and let real bytes grow the buffer.
        let mut data = Vec::with_capacity((member.size() as usize).min(1 << 24));
        member
            .read_to_end(&mut data)
            .map_err(|e| format!("member `{name}` is broken: {e}"))?;
        let array = parse_npy(&data).map_err(|e| format!("member `{name}`: {e}"))?;
        let key = name.strip_suffix(".npy").unwrap_or(&name).to_string();
        arrays.push((key, array));
    }
    Ok(arrays)
}
