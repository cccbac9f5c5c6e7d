//! The paired-folder form: one text file per sequence and modality,
//! `INPUT/target/<modality>_<split>/<session>/<name>.txt`, the modalities
//! paired by relative file name, the split taken from the folder name.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use mtdata_ingest::array::TextOptions;

use super::language::{self, TokenNames};
use super::{Block, Record};
use crate::error::{Error, Result};
use crate::layout::{ArraysSpec, ChannelLayout};

/// The folder that holds the `<modality>_<split>` folders: `INPUT/target`,
/// or INPUT itself.
pub fn target_dir(input: &Path) -> PathBuf {
    let target = input.join("target");
    if target.is_dir() {
        target
    } else {
        input.to_path_buf()
    }
}

/// The `<modality>_<split>` folders of `target`: modality -> split -> folder.
pub fn modality_folders(target: &Path) -> Result<BTreeMap<String, BTreeMap<String, PathBuf>>> {
    let io = |error| Error::Io {
        path: target.to_path_buf(),
        error,
    };
    let mut folders: BTreeMap<String, BTreeMap<String, PathBuf>> = BTreeMap::new();
    for entry in std::fs::read_dir(target).map_err(io)? {
        let path = entry.map_err(io)?.path();
        if !path.is_dir() {
            continue;
        }
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let Some((modality, split)) = name
            .rsplit_once('_')
            .filter(|(m, s)| !m.is_empty() && !s.is_empty())
        else {
            return Err(Error::Arrays {
                path,
                at: None,
                problem: "a paired dataset's folders are named <modality>_<split> (behavior_train, language_test); rename this folder or move it out".into(),
            });
        };
        folders
            .entry(modality.to_owned())
            .or_default()
            .insert(split.to_owned(), path);
    }
    if folders.is_empty() {
        return Err(Error::Arrays {
            path: target.to_path_buf(),
            at: None,
            problem: "no <modality>_<split> folders (behavior_train, language_train, ...) here; a paired dataset keeps them in INPUT/target/".into(),
        });
    }
    Ok(folders)
}

/// The files of a modality folder, by path relative to it, in name order.
fn files_under(dir: &Path) -> Result<BTreeSet<PathBuf>> {
    let mut out = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let io = |error| Error::Io {
            path: d.clone(),
            error,
        };
        for entry in std::fs::read_dir(&d).map_err(io)? {
            let path = entry.map_err(io)?.path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "txt" || e == "csv")
                && let Ok(rel) = path.strip_prefix(dir)
            {
                out.insert(rel.to_path_buf());
            }
        }
    }
    Ok(out)
}

/// Reads a paired dataset: one record per relative file name and split.
/// `modalities` are the joint groups' folders (`array`), in layout order.
pub fn read(
    input: &Path,
    layout: &ChannelLayout,
    spec: &ArraysSpec,
    modalities: &[String],
) -> Result<Vec<Record>> {
    let target = target_dir(input);
    let folders = modality_folders(&target)?;
    let language = spec.language();
    // Descriptions are read when the layout encodes them, and kept as text
    // whenever the dataset has them.
    let wants_language = layout.command_group().is_some() || folders.contains_key(language);
    let mut needed: Vec<&str> = modalities.iter().map(String::as_str).collect();
    if wants_language {
        needed.push(language);
    }
    let splits: BTreeSet<&String> = folders.values().flat_map(|s| s.keys()).collect();
    for modality in &needed {
        let Some(by_split) = folders.get(*modality) else {
            return Err(Error::Arrays {
                path: target.clone(),
                at: None,
                problem: format!(
                    "no `{modality}_<split>` folder; found modalities {}",
                    folders.keys().cloned().collect::<Vec<_>>().join(", ")
                ),
            });
        };
        for split in &splits {
            if !by_split.contains_key(*split) {
                return Err(Error::Arrays {
                    path: target.join(format!("{modality}_{split}")),
                    at: None,
                    problem: format!(
                        "missing: the other modalities have a `{split}` split, so `{modality}` needs one too"
                    ),
                });
            }
        }
    }
    let names = TokenNames::load(
        spec.vocabulary.as_deref().map(|v| input.join(v)).as_deref(),
        &input.join("vocabulary.txt"),
    )?;
    let mut records = Vec::new();
    let mut language_files: Vec<(PathBuf, Vec<usize>)> = Vec::new();
    for split in &splits {
        let first = needed.first().copied().unwrap_or(language);
        let first_dir = &folders[first][*split];
        let files = files_under(first_dir)?;
        // Every other modality pairs file for file.
        for modality in needed.iter().skip(1) {
            let dir = &folders[*modality][*split];
            let other = files_under(dir)?;
            if let Some(missing) = files.difference(&other).next() {
                return Err(unpaired(&first_dir.join(missing), dir));
            }
            if let Some(extra) = other.difference(&files).next() {
                return Err(unpaired(&dir.join(extra), first_dir));
            }
        }
        for rel in &files {
            let mut record = Record {
                id: format!("{split}/{}", rel.with_extension("").display()),
                split: Some((*split).clone()),
                steps: 0,
                arrays: Vec::new(),
                images: Vec::new(),
                description: None,
                files: Vec::new(),
            };
            for (m, modality) in modalities.iter().enumerate() {
                let path = folders[modality.as_str()][*split].join(rel);
                let array = read_text(&path)?;
                if m == 0 {
                    record.steps = array.rows;
                } else if array.rows != record.steps {
                    return Err(Error::Arrays {
                        path,
                        at: None,
                        problem: format!(
                            "{} rows, but its partner in `{}` has {}; paired files have one row per step each",
                            array.rows, modalities[0], record.steps
                        ),
                    });
                }
                record.files.push(path.clone());
                record.arrays.push(Block {
                    array: modality.clone(),
                    path,
                    cols: array.cols,
                    values: array.values,
                });
            }
            if wants_language {
                let path = folders[language][*split].join(rel);
                let array = read_text(&path)?;
                language_files.push((path.clone(), language::tokens(&path, &array)?));
                record.files.push(path);
            }
            records.push(record);
        }
    }
    if wants_language {
        let token = language::begin_end(&language_files, spec.bos_eos)?;
        for (record, (path, tokens)) in records.iter_mut().zip(&language_files) {
            record.description = Some(language::sentences(path, tokens, token, &names)?);
        }
    }
    Ok(records)
}

fn read_text(path: &Path) -> Result<mtdata_ingest::array::TextArray> {
    Ok(mtdata_ingest::array::read_text(
        path,
        &TextOptions::default(),
    )?)
}

fn unpaired(file: &Path, other_dir: &Path) -> Error {
    Error::Arrays {
        path: file.to_path_buf(),
        at: None,
        problem: format!(
            "has no partner of the same name in {}; the modalities of a paired dataset pair file for file",
            other_dir.display()
        ),
    }
}
