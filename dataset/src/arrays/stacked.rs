//! The stacked form: each split's sequences in one array per group,
//! `N x T x D` (`N x T x H x W x C` uint8 for an image group), as
//! `INPUT/<split>/<array>.npy` or a member `<array>` of a `.npz` there, and
//! the split's descriptions one per sequence. A folder without split
//! folders is one split of its own (no `split` column).

use std::path::{Path, PathBuf};

use mtdata_ingest::array::{Array, Values, read_npy, read_npz};

use super::language::Description;
use super::{Block, ImageBlock, Record};
use crate::error::{Error, Result};
use crate::layout::{ArraysSpec, ChannelLayout};

/// The split folders of `input` (those holding `.npy` / `.npz` files), or
/// `input` itself, unnamed, when it holds the arrays.
pub fn splits(input: &Path) -> Result<Vec<(Option<String>, PathBuf)>> {
    if has_arrays(input) {
        return Ok(vec![(None, input.to_path_buf())]);
    }
    let io = |error| Error::Io {
        path: input.to_path_buf(),
        error,
    };
    let mut out = Vec::new();
    for entry in std::fs::read_dir(input).map_err(io)? {
        let path = entry.map_err(io)?.path();
        if path.is_dir() && has_arrays(&path) {
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
            out.push((name, path));
        }
    }
    out.sort();
    Ok(out)
}

/// Whether `dir` holds a `.npy` or `.npz` file.
pub fn has_arrays(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|entries| {
        entries.filter_map(|e| e.ok()).any(|e| {
            let p = e.path();
            p.is_file() && p.extension().is_some_and(|x| x == "npy" || x == "npz")
        })
    })
}

/// An archive's path and its members (name, array) not yet taken.
type Archive = (PathBuf, Vec<(String, Array)>);

/// The arrays of one split folder: `<name>.npy` files, read when asked
/// for, and the members of its `.npz` archives, each archive read once.
struct SplitArrays {
    dir: PathBuf,
    /// Each archive and the members not yet taken; `None` until first needed.
    archives: Option<Vec<Archive>>,
}

impl SplitArrays {
    fn new(dir: &Path) -> SplitArrays {
        SplitArrays {
            dir: dir.to_path_buf(),
            archives: None,
        }
    }

    /// Array `name`: `<name>.npy`, or member `name` of a `.npz`.
    fn take(&mut self, name: &str) -> Result<(PathBuf, Array)> {
        let npy = self.dir.join(format!("{name}.npy"));
        if npy.is_file() {
            return Ok((npy.clone(), read_npy(&npy)?));
        }
        if self.archives.is_none() {
            let mut paths: Vec<PathBuf> = std::fs::read_dir(&self.dir)
                .map_err(|error| Error::Io {
                    path: self.dir.clone(),
                    error,
                })?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "npz"))
                .collect();
            paths.sort();
            let mut archives = Vec::with_capacity(paths.len());
            for path in paths {
                let members = read_npz(&path)?;
                archives.push((path, members));
            }
            self.archives = Some(archives);
        }
        for (path, members) in self.archives.iter_mut().flatten() {
            if let Some(at) = members.iter().position(|(n, _)| n == name) {
                let (_, array) = members.swap_remove(at);
                return Ok((path.clone(), array));
            }
        }
        Err(Error::Arrays {
            path: self.dir.clone(),
            at: None,
            problem: format!(
                "no `{name}.npy` here, and no .npz with a member `{name}`; the layout's group asks for array `{name}` (edit its `array`, or remove the group)"
            ),
        })
    }
}

/// Reads every split of a stacked dataset. `joints` and `images` are the
/// layout's joint and image groups' arrays, in layout order.
pub fn read(
    input: &Path,
    layout: &ChannelLayout,
    spec: &ArraysSpec,
    joints: &[String],
    images: &[String],
) -> Result<Vec<Record>> {
    let splits = splits(input)?;
    if splits.is_empty() {
        return Err(Error::Arrays {
            path: input.to_path_buf(),
            at: None,
            problem: "no .npy or .npz files here or in its split folders (train/, test/)".into(),
        });
    }
    let mut records = Vec::new();
    for (split, dir) in &splits {
        let mut n_of: Option<(PathBuf, usize, usize)> = None;
        let mut check_nt = |path: &Path, n: usize, t: usize| -> Result<()> {
            match &n_of {
                None => {
                    n_of = Some((path.to_path_buf(), n, t));
                    Ok(())
                }
                Some((first, n0, t0)) if (n, t) != (*n0, *t0) => Err(Error::Arrays {
                    path: path.to_path_buf(),
                    at: None,
                    problem: format!(
                        "{n} sequences of {t} steps, but {} has {n0} of {t0}; a split's arrays stack the same sequences",
                        first.display()
                    ),
                }),
                Some(_) => Ok(()),
            }
        };
        let mut arrays = SplitArrays::new(dir);
        let mut joint_arrays = Vec::new();
        for name in joints {
            let (path, array) = arrays.take(name)?;
            let [n, t, d] = array.shape[..] else {
                return Err(shape_error(
                    &path,
                    &array.shape,
                    "N x T x D (sequences, steps, channels)",
                ));
            };
            check_nt(&path, n, t)?;
            joint_arrays.push((name.clone(), path, d, array.values.into_f64()));
        }
        let mut image_arrays = Vec::new();
        for name in images {
            let (path, array) = arrays.take(name)?;
            let [n, t, h, w, c] = array.shape[..] else {
                return Err(shape_error(
                    &path,
                    &array.shape,
                    "N x T x H x W x C (uint8 frames)",
                ));
            };
            if !matches!(c, 1 | 3 | 4) {
                return Err(shape_error(
                    &path,
                    &array.shape,
                    "C of 1, 3 or 4 channels (gray, RGB, RGBA)",
                ));
            }
            let Values::U8(bytes) = array.values else {
                return Err(Error::Arrays {
                    path,
                    at: None,
                    problem:
                        "an image stack must be uint8 (numpy.asarray(images, dtype=numpy.uint8))"
                            .into(),
                });
            };
            check_nt(&path, n, t)?;
            image_arrays.push((name.clone(), path, [h, w, c], bytes));
        }
        let Some((_, n, t)) = n_of else {
            continue;
        };
        let listed = dir.join(spec.descriptions.as_deref().unwrap_or("descriptions.txt"));
        let descriptions = if layout.command_group().is_some() || listed.is_file() {
            Some(descriptions(dir, spec, n)?)
        } else {
            None
        };
        for k in 0..n {
            let id = match split {
                Some(s) => format!("{s}/{k:04}"),
                None => format!("{k:04}"),
            };
            let arrays = joint_arrays
                .iter()
                .map(|(name, path, d, values)| Block {
                    array: name.clone(),
                    path: path.clone(),
                    cols: *d,
                    values: values[k * t * d..(k + 1) * t * d].to_vec(),
                })
                .collect();
            let frames = image_arrays
                .iter()
                .map(|(name, path, [h, w, c], bytes)| {
                    let size = h * w * c;
                    ImageBlock {
                        array: name.clone(),
                        path: path.clone(),
                        sequence: k,
                        shape: [*h, *w, *c],
                        bytes: bytes[k * t * size..(k + 1) * t * size].to_vec(),
                    }
                })
                .collect();
            let mut files: Vec<PathBuf> =
                joint_arrays.iter().map(|(_, p, _, _)| p.clone()).collect();
            files.extend(image_arrays.iter().map(|(_, p, _, _)| p.clone()));
            records.push(Record {
                id,
                split: split.clone(),
                steps: t,
                arrays,
                images: frames,
                description: descriptions.as_ref().map(|d| d[k].clone()),
                files,
            });
        }
    }
    Ok(records)
}

fn shape_error(path: &Path, shape: &[usize], want: &str) -> Error {
    Error::Arrays {
        path: path.to_path_buf(),
        at: None,
        problem: format!("shape {shape:?}, but this group needs {want}"),
    }
}

/// A split's descriptions, one per sequence: a text file with one line
/// each, or a CSV with a header and columns `index,description`.
fn descriptions(dir: &Path, spec: &ArraysSpec, n: usize) -> Result<Vec<Description>> {
    let name = spec.descriptions.as_deref().unwrap_or("descriptions.txt");
    let path = dir.join(name);
    let text = std::fs::read_to_string(&path).map_err(|error| Error::Io {
        path: path.clone(),
        error,
    })?;
    let origin = |line: usize| format!("{} line {line}", path.display());
    let words = |s: &str| -> Vec<String> { s.split_whitespace().map(str::to_lowercase).collect() };
    let mut out: Vec<Option<Description>> = vec![None; n];
    if path.extension().is_some_and(|e| e == "csv") {
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        for (r, row) in reader.records().enumerate() {
            let line = r + 2;
            let row = row.map_err(|e| Error::Arrays {
                path: path.clone(),
                at: Some(format!("line {line}")),
                problem: e.to_string(),
            })?;
            let bad = |problem: String| Error::Arrays {
                path: path.clone(),
                at: Some(format!("line {line}")),
                problem,
            };
            let index: usize = row
                .get(0)
                .and_then(|i| i.trim().parse().ok())
                .ok_or_else(|| {
                    bad("the first column must be the sequence index (0, 1, ...)".into())
                })?;
            let slot = out.get_mut(index).ok_or_else(|| {
                bad(format!(
                    "sequence index {index}, but the arrays stack {n} sequences"
                ))
            })?;
            let sentence = words(row.get(1).unwrap_or(""));
            if sentence.is_empty() {
                return Err(bad("an empty description".into()));
            }
            slot.get_or_insert_with(|| Description {
                sentences: Vec::new(),
                origin: origin(line),
            })
            .sentences
            .push(sentence);
        }
    } else {
        let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
        if lines.len() != n {
            return Err(Error::Arrays {
                path: path.clone(),
                at: None,
                problem: format!(
                    "{} descriptions, but the arrays stack {n} sequences; give one line per sequence, in order",
                    lines.len()
                ),
            });
        }
        for (k, line) in lines.iter().enumerate() {
            out[k] = Some(Description {
                sentences: vec![words(line)],
                origin: origin(k + 1),
            });
        }
    }
    out.into_iter()
        .enumerate()
        .map(|(k, d)| {
            d.ok_or_else(|| Error::Arrays {
                path: path.clone(),
                at: None,
                problem: format!("no description for sequence {k}"),
            })
        })
        .collect()
}
