//! The overwrite policy, and the check that an output clobbers no input.

use std::fs;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result, io};

/// What a folder output may hold to be replaced: given an entry of the
/// existing folder, whether the command writes entries like it.
pub type Owns = fn(&Path) -> bool;

#[derive(Debug, Clone, Copy)]
enum TargetKind {
    File { magic: Option<&'static [u8]> },
    Dir { owns: Owns },
}

/// An output path, before it is checked.
#[derive(Debug, Clone)]
pub struct Target {
    path: PathBuf,
    kind: TargetKind,
}

/// An output that may be written: its resolved path (symlinks followed).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Checked {
    path: PathBuf,
    exists: bool,
}

impl Checked {
    /// The resolved path to write.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether something is there now (and will be replaced).
    pub fn exists(&self) -> bool {
        self.exists
    }
}

/// Files whose presence marks a folder as a recording, which an output may not
/// lie inside: a yarp port folder, a ROS 2 bag folder, a LeRobot dataset.
const RECORDING_MARKERS: [&str; 4] = ["info.log", "data.log", "metadata.yaml", "meta/info.json"];

impl Target {
    /// A file output.
    pub fn file(path: &Path) -> Target {
        Target {
            path: path.to_path_buf(),
            kind: TargetKind::File { magic: None },
        }
    }

    /// A file output whose existing file is replaced only when it starts
    /// with `magic` (`b"PAR1"` for Parquet), that is when it is the kind of
    /// file the command writes.
    pub fn file_of_kind(path: &Path, magic: &'static [u8]) -> Target {
        Target {
            path: path.to_path_buf(),
            kind: TargetKind::File { magic: Some(magic) },
        }
    }

    /// A folder output. An existing, non-empty folder is replaced only when
    /// `owns` accepts every entry in it.
    pub fn dir(path: &Path, owns: Owns) -> Target {
        Target {
            path: path.to_path_buf(),
            kind: TargetKind::Dir { owns },
        }
    }

    /// Resolves the output and checks it against the command's `inputs`
    /// (missing inputs are skipped: reading them fails later) and against
    /// what is there: an existing output is refused unless `replace`. An
    /// empty folder counts as absent.
    pub fn check(&self, inputs: &[&Path], replace: bool) -> Result<Checked> {
        let path = resolve(&self.path)?;
        for input in inputs {
            let Ok(input) = fs::canonicalize(input) else {
                continue;
            };
            clobbers(&path, &input)?;
        }
        let exists = match fs::metadata(&path) {
            Err(_) => false,
            Ok(meta) => self.check_existing(&path, meta.is_dir(), replace)?,
        };
        Ok(Checked { path, exists })
    }

    fn check_existing(&self, path: &Path, is_dir: bool, replace: bool) -> Result<bool> {
        let found = if is_dir { "a folder" } else { "a file" };
        match self.kind {
            TargetKind::File { magic } => {
                if is_dir {
                    return Err(Error::WrongKind {
                        expected: "a file",
                        found,
                        path: path.to_path_buf(),
                    });
                }
                if !replace {
                    return Err(Error::Exists {
                        path: path.to_path_buf(),
                    });
                }
                if let Some(magic) = magic
                    && !starts_with(path, magic)?
                {
                    return Err(Error::NotOurs {
                        what: "a file of another kind".into(),
                        path: path.to_path_buf(),
                    });
                }
                Ok(true)
            }
            TargetKind::Dir { owns } => {
                if !is_dir {
                    return Err(Error::WrongKind {
                        expected: "a folder",
                        found,
                        path: path.to_path_buf(),
                    });
                }
                let entries: Vec<PathBuf> = fs::read_dir(path)
                    .map_err(io("read", path))?
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .collect();
                if entries.is_empty() {
                    return Ok(false);
                }
                if !replace {
                    return Err(Error::Exists {
                        path: path.to_path_buf(),
                    });
                }
                if let Some(other) = entries.iter().find(|e| !owns(e)) {
                    let name = other.file_name().unwrap_or_default().to_string_lossy();
                    return Err(Error::NotOurs {
                        what: format!("`{name}`"),
                        path: path.to_path_buf(),
                    });
                }
                Ok(true)
            }
        }
    }
}

fn starts_with(path: &Path, magic: &[u8]) -> Result<bool> {
    use std::io::Read;
    let mut head = vec![0u8; magic.len()];
    let mut file = fs::File::open(path).map_err(io("read", path))?;
    Ok(file.read_exact(&mut head).is_ok() && head == magic)
}

/// Refuses `output` when it is `input`, lies inside a recording folder of
/// it, or holds it. Both paths are resolved.
fn clobbers(output: &Path, input: &Path) -> Result<()> {
    if output == input {
        return Err(Error::IsInput {
            path: output.to_path_buf(),
        });
    }
    if input.starts_with(output) {
        return Err(Error::HoldsInput {
            path: output.to_path_buf(),
            input: input.to_path_buf(),
        });
    }
    if input.is_dir() && output.starts_with(input) {
        // From the output's folder up to the input itself.
        for folder in output.ancestors().skip(1) {
            if is_recording(folder) {
                return Err(Error::InsideInput {
                    path: output.to_path_buf(),
                    recording: folder.to_path_buf(),
                });
            }
            if folder == input {
                break;
            }
        }
    }
    Ok(())
}

fn is_recording(folder: &Path) -> bool {
    RECORDING_MARKERS.iter().any(|m| folder.join(m).exists())
}

/// The absolute path with symlinks followed; for a path that does not exist
/// yet, its deepest existing folder is resolved and the rest appended.
fn resolve(path: &Path) -> Result<PathBuf> {
    let absolute = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()
            .map_err(io("find the current folder for", path))?
            .join(path)
    };
    let mut rest: Vec<&std::ffi::OsStr> = Vec::new();
    let mut at = absolute.as_path();
    loop {
        match fs::canonicalize(at) {
            Ok(mut resolved) => {
                resolved.extend(rest.iter().rev());
                return Ok(resolved);
            }
            Err(error) if fs::symlink_metadata(at).is_ok() => {
                // A link that points nowhere: writing would follow it blindly.
                return Err(io("follow the link", at)(error));
            }
            Err(error) => match (at.file_name(), at.parent()) {
                (Some(name), Some(parent)) => {
                    rest.push(name);
                    at = parent;
                }
                _ => return Err(io("resolve", path)(error)),
            },
        }
    }
}

#[cfg(test)]
#[path = "target_tests.rs"]
mod tests;
