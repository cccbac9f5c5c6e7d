//! What a path is, judged from what is in it: a dataset file or folder, a
//! yarp session or a folder of them, a ROS bag, a run folder, a LeRobot
//! dataset. Every command that takes a path asks [`PathKind::of`] before it
//! reads, so that a path of the wrong kind gets "X is a run folder; DATASET
//! wants a dataset file (for example ...)" instead of a parser's complaint
//! about what it found inside.
//!
//! The look is cheap: a file's first bytes, a folder's marker files, and
//! at most [`MAX_ENTRIES`] folder entries of a walk at most [`MAX_DEPTH`]
//! deep for yarpdatadumper port folders.

use std::io::Read;
use std::path::{Path, PathBuf};

/// Folder entries looked at in the walk for port folders.
pub const MAX_ENTRIES: usize = 20_000;
/// Depth of that walk below the path.
pub const MAX_DEPTH: usize = 4;

/// The kinds of paths mtdata meets.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PathKind {
    /// Nothing there.
    Missing,
    /// A Parquet file (a dataset, as `mtdata ingest` writes).
    DatasetFile,
    /// A folder of Parquet files read as one dataset (Ray Data's
    /// `write_parquet`, Spark).
    DatasetFolder {
        /// How many `.parquet` files it holds.
        files: usize,
    },
    /// One yarpdatadumper session: port folders (`info.log` + `data.log`).
    YarpSession,
    /// A folder whose subfolders are yarp sessions.
    SessionFolder {
        /// The sessions, in name order.
        sessions: Vec<PathBuf>,
    },
    /// A ROS recording: a ROS1 `.bag`, a ROS2 `.db3` or `.mcap`, or a
    /// bag folder.
    Bag,
    /// A run folder that `mtdata train` wrote.
    RunFolder {
        /// Its training data, as `source.json` records it.
        trained_on: Option<PathBuf>,
    },
    /// A LeRobot v3.0 dataset (`meta/info.json`).
    LeRobot,
    /// Another lab's dataset of plain arrays: paired per-sequence text
    /// folders, or stacked `.npy` / `.npz` splits ([`crate::arrays`]).
    ArrayDataset {
        /// Paired or stacked.
        form: crate::layout::ArrayForm,
    },
    /// A file of another kind.
    OtherFile {
        /// What it looks like, e.g. "a CSV file", "a file".
        looks_like: &'static str,
    },
    /// A folder of none of the kinds above.
    OtherFolder,
}

/// What a command wants where it takes a path, for the messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wants {
    /// DATASET: a dataset file (or a folder of them).
    Dataset,
    /// INPUT of `ingest`: a recording (yarp session or ROS bag).
    Recording,
    /// INPUT of `inspect`: a recording or a dataset.
    Inspectable,
    /// RUN: a run folder.
    Run,
    /// A LeRobot dataset (`import lerobot`).
    LeRobot,
}

impl PathKind {
    /// Looks at `path`.
    pub fn of(path: &Path) -> PathKind {
        let Ok(meta) = std::fs::metadata(path) else {
            return PathKind::Missing;
        };
        if meta.is_file() {
            return file_kind(path);
        }
        if mtdata_ingest::ros::bag_kind(path).is_some() {
            return PathKind::Bag;
        }
        if path.join("meta").join("info.json").is_file() {
            return PathKind::LeRobot;
        }
        if path.join("config.toml").is_file()
            && (path.join("source.json").is_file() || path.join("model.safetensors").is_file())
        {
            return PathKind::RunFolder {
                trained_on: trained_on(path),
            };
        }
        let ports = port_folders(path);
        if !ports.is_empty() {
            return match sessions_of(path, &ports) {
                Some(sessions) => PathKind::SessionFolder { sessions },
                None => PathKind::YarpSession,
            };
        }
        if let Some(form) = crate::arrays::form_of(path) {
            return PathKind::ArrayDataset { form };
        }
        let files = std::fs::read_dir(path)
            .map(|entries| {
                entries
                    .filter_map(std::result::Result::ok)
                    .filter(|e| e.path().extension().is_some_and(|x| x == "parquet"))
                    .filter(|e| e.path().is_file())
                    .count()
            })
            .unwrap_or(0);
        if files > 0 {
            return PathKind::DatasetFolder { files };
        }
        PathKind::OtherFolder
    }

    /// "a run folder", "a yarp session", ...
    pub fn describe(&self) -> String {
        match self {
            PathKind::Missing => "not there".into(),
            PathKind::DatasetFile => "a dataset file".into(),
            PathKind::DatasetFolder { files } => {
                format!("a folder of {files} Parquet files")
            }
            PathKind::YarpSession => "a yarp session".into(),
            PathKind::SessionFolder { sessions } => {
                format!("a folder of {} yarp sessions", sessions.len())
            }
            PathKind::Bag => "a ROS bag".into(),
            PathKind::RunFolder { .. } => "a run folder".into(),
            PathKind::LeRobot => "a LeRobot dataset".into(),
            PathKind::ArrayDataset { form } => match form {
                crate::layout::ArrayForm::Paired => {
                    "an array dataset of paired per-sequence text folders".into()
                }
                crate::layout::ArrayForm::Stacked => {
                    "an array dataset of stacked .npy/.npz splits".into()
                }
            },
            PathKind::OtherFile { looks_like } => (*looks_like).into(),
            PathKind::OtherFolder => "a folder with no recording, dataset or run in it".into(),
        }
    }

    /// Whether this is a kind that no reader of a command that `wants`
    /// something else would make sense of, so the command should refuse it
    /// by kind. A missing path and files or folders of no known kind are
    /// left to the readers, whose messages say what they lack.
    pub fn refused_by(&self, wants: Wants) -> bool {
        !self.fits(wants)
            && !matches!(
                self,
                PathKind::Missing | PathKind::OtherFile { .. } | PathKind::OtherFolder
            )
    }

    /// Whether a command that `wants` this can read it.
    pub fn fits(&self, wants: Wants) -> bool {
        match wants {
            Wants::Dataset => {
                matches!(self, PathKind::DatasetFile | PathKind::DatasetFolder { .. })
            }
            Wants::Recording => matches!(
                self,
                PathKind::YarpSession | PathKind::Bag | PathKind::ArrayDataset { .. }
            ),
            Wants::Inspectable => {
                self.fits(Wants::Recording) || matches!(self, PathKind::DatasetFile)
            }
            Wants::Run => matches!(self, PathKind::RunFolder { .. }),
            Wants::LeRobot => matches!(self, PathKind::LeRobot),
        }
    }

    /// The message for `path`, of this kind, given where a command `wants`
    /// something else: what it is, what was wanted, and what to give.
    pub fn wrong(&self, path: &Path, wants: Wants) -> String {
        let p = path.display();
        let what = match wants {
            Wants::Dataset => "DATASET wants a dataset file (made by mtdata ingest)",
            Wants::Recording => {
                "INPUT wants a recording: a yarp session, a ROS bag, or an array dataset (paired text folders, stacked .npy/.npz)"
            }
            Wants::Inspectable => {
                "INPUT wants a recording (a yarp session, a ROS bag or an array dataset) or a dataset file"
            }
            Wants::Run => "RUN wants a run folder (made by mtdata train -o RUN)",
            Wants::LeRobot => "this wants a LeRobot dataset (a folder with meta/info.json)",
        };
        let hint = match (self, wants) {
            (PathKind::Missing, _) => return format!("{p} does not exist; {what}"),
            (PathKind::RunFolder { trained_on }, Wants::Dataset) => match trained_on {
                Some(data) => format!(
                    "for example the run's training data: {}",
                    data.display()
                ),
                None => "give the dataset the run was trained on".into(),
            },
            (PathKind::RunFolder { .. }, _) => {
                format!("to look at a run: mtdata eval {p}, or mtdata plot {p} -o DIR")
            }
            (PathKind::YarpSession | PathKind::Bag | PathKind::ArrayDataset { .. }, Wants::Dataset) => {
                format!("make one with: mtdata ingest {p} -o data.parquet")
            }
            (PathKind::SessionFolder { sessions }, _) => {
                let pass = format!("{}/*/", path.display().to_string().trim_end_matches('/'));
                let example = sessions
                    .first()
                    .map(|s| format!(" (the first is {})", s.display()))
                    .unwrap_or_default();
                match wants {
                    Wants::Dataset => format!(
                        "make one of its sessions{example} with: mtdata ingest {pass} -o data.parquet"
                    ),
                    _ => format!("pass each session{example}: {pass}"),
                }
            }
            (PathKind::DatasetFile | PathKind::DatasetFolder { .. }, Wants::Recording) => {
                format!("it is already ingested: mtdata inspect {p} shows it, mtdata train {p} trains on it")
            }
            (PathKind::DatasetFile | PathKind::DatasetFolder { .. }, Wants::Run) => {
                format!("train one with: mtdata train {p} -o run")
            }
            (PathKind::LeRobot, Wants::Dataset) => {
                format!("make one with: mtdata import lerobot {p} -o data.parquet")
            }
            (PathKind::OtherFile { looks_like }, Wants::Recording) if looks_like.contains("NumPy") => {
                let folder = path.parent().map_or_else(|| ".".to_owned(), |d| d.display().to_string());
                format!("give the folder of the dataset's arrays (stacked: its split folders hold joints.npy, images.npy), for example mtdata ingest {folder} --layout stacked -o data.parquet")
            }
            (PathKind::OtherFile { .. }, Wants::Dataset) => {
                "a dataset file is Parquet; convert CSV with mtdata ingest, or give the .parquet file".into()
            }
            _ => String::new(),
        };
        let hint = if hint.is_empty() {
            String::new()
        } else {
            format!("; {hint}")
        };
        format!("{p} is {}; {what}{hint}", self.describe())
    }
}

/// What to say when `path` is of a kind that a command that `wants`
/// something else refuses ([`PathKind::refused_by`]); `None` when it may go on.
pub fn refusal(path: &Path, wants: Wants) -> Option<String> {
    let kind = PathKind::of(path);
    kind.refused_by(wants).then(|| kind.wrong(path, wants))
}

/// Refuses `path` with [`crate::Error::WrongKind`] when it is of a kind
/// that a command that `wants` something else refuses.
pub fn expect(path: &Path, wants: Wants) -> crate::Result<()> {
    match refusal(path, wants) {
        Some(message) => Err(crate::Error::WrongKind { message, wants }),
        None => Ok(()),
    }
}

/// A file's kind, from its first bytes (and name).
fn file_kind(path: &Path) -> PathKind {
    let mut head = [0u8; 16];
    let n = std::fs::File::open(path)
        .and_then(|mut f| f.read(&mut head))
        .unwrap_or(0);
    let head = &head[..n];
    if head.starts_with(b"PAR1") {
        return PathKind::DatasetFile;
    }
    if mtdata_ingest::ros::bag_kind(path).is_some()
        || head.starts_with(b"#ROSBAG")
        || head.starts_with(b"\x89MCAP")
    {
        return PathKind::Bag;
    }
    let named = |ext: &str| path.extension().is_some_and(|e| e == ext);
    let looks_like = if named("csv") {
        "a CSV file"
    } else if named("json") {
        "a JSON file"
    } else if named("toml") {
        "a TOML file"
    } else if named("npy") || named("npz") {
        "a NumPy array file"
    } else if named("safetensors") {
        "a safetensors file"
    } else if named("log") || named("txt") {
        "a text file"
    } else if named("parquet") {
        "a file named .parquet that is not Parquet (it does not start with PAR1)"
    } else {
        "a file that is not Parquet"
    };
    PathKind::OtherFile { looks_like }
}

/// `source.json`'s `dataset`, as `train` wrote it (canonicalised). Read
/// here as JSON, not as `mtdata_run`'s `RunSource`: that crate is above
/// this one.
fn trained_on(run: &Path) -> Option<PathBuf> {
    let text = std::fs::read_to_string(run.join("source.json")).ok()?;
    let json: serde_json::Value = serde_json::from_str(&text).ok()?;
    json.get("dataset")?.as_str().map(PathBuf::from)
}

/// The port folders (with `info.log` and `data.log`) under `root`, as
/// paths relative to it, from a bounded walk.
fn port_folders(root: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut stack = vec![(root.to_path_buf(), 0usize)];
    let mut seen = 0usize;
    while let Some((dir, depth)) = stack.pop() {
        if dir.join("info.log").is_file() && dir.join("data.log").is_file() {
            if let Ok(rel) = dir.strip_prefix(root) {
                found.push(rel.to_path_buf());
            }
            continue;
        }
        if depth >= MAX_DEPTH {
            continue;
        }
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.filter_map(std::result::Result::ok) {
            seen += 1;
            if seen > MAX_ENTRIES {
                return found;
            }
            if entry.file_type().is_ok_and(|t| t.is_dir()) {
                stack.push((entry.path(), depth + 1));
            }
        }
    }
    found
}

/// The sessions of a folder of sessions: two or more subfolders that each
/// hold port folders, with the same port folder (by its path below the
/// subfolder) in more than one of them. A session's own subfolders (one
/// per port, or per part of the robot) hold different ports.
fn sessions_of(root: &Path, ports: &[PathBuf]) -> Option<Vec<PathBuf>> {
    use std::collections::{BTreeMap, BTreeSet};
    let mut by_child: BTreeMap<PathBuf, BTreeSet<PathBuf>> = BTreeMap::new();
    for port in ports {
        let mut parts = port.components();
        let Some(first) = parts.next() else {
            // A port folder at the root: the root is a session.
            return None;
        };
        let rest: PathBuf = parts.collect();
        by_child
            .entry(PathBuf::from(first.as_os_str()))
            .or_default()
            .insert(rest);
    }
    if by_child.len() < 2 {
        return None;
    }
    let mut count: BTreeMap<&PathBuf, usize> = BTreeMap::new();
    for rests in by_child.values() {
        for rest in rests {
            *count.entry(rest).or_default() += 1;
        }
    }
    let shared = count
        .iter()
        .any(|(rest, n)| *n > 1 && !rest.as_os_str().is_empty());
    shared.then(|| by_child.keys().map(|child| root.join(child)).collect())
}
