//! ROS recordings: ROS1 `.bag`, ROS2 bag folders (`metadata.yaml` + `.db3`
//! or `.mcap`), single `.db3` files and plain `.mcap` files.
//!
//! Two readers fill the same [`BagData`]: the native MCAP reader
//! ([`mcap`], schema-driven CDR / ROS1 decoding, no Python) and the
//! `rosbags` bridge (the Python library's `AnyReader` in an embedded
//! interpreter, which reads every format). The bridge lives in its own crate,
//! `mtdata-bridge`, so that this crate and the ones above it build without
//! pyo3 or Python; a program that wants it installs it once at start-up
//! ([`install_python_reader`]), as a program installs a logger.
//! `.mcap` files, and bag folders whose storage is uncompressed MCAP, go to
//! the native reader unless the caller asks otherwise: it decodes only the
//! schemas of the topics it reads, so a bag with schemas rosbags cannot
//! parse (service events) still reads, and it needs no Python.
//!
//! For a bag folder, both readers check the messages read per topic against
//! `metadata.yaml` ([`metadata`]): a difference is an error, never a silent
//! loss. Topics pair with the storage's by name and type, not by QoS text.

pub mod bag1;
pub mod batch;
pub mod cdr;
pub mod mcap;
pub mod mcap_records;
pub mod metadata;
pub mod plan;
pub mod schema;

use std::path::Path;

pub use batch::{
    BagData, BagRequest, ChannelSeen, ImageFrame, Images, JointStates, RawImage, Selected,
    StampSource, Strings, TopicInfo, topic_rows,
};

use crate::error::{Error, Result};

/// What kind of ROS recording a path is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BagKind {
    /// A ROS1 `.bag` file.
    Ros1,
    /// A ROS2 bag folder (`metadata.yaml` beside its storage files).
    Ros2Folder,
    /// A single ROS2 sqlite3 `.db3` file.
    Db3,
    /// A plain `.mcap` file.
    Mcap,
}

impl BagKind {
    /// A short description for messages.
    pub fn describe(self) -> &'static str {
        match self {
            BagKind::Ros1 => "a ROS1 .bag",
            BagKind::Ros2Folder => "a ROS2 bag folder",
            BagKind::Db3 => "a ROS2 .db3 file",
            BagKind::Mcap => "an .mcap file",
        }
    }
}

/// The kind of ROS recording at `path`, or None when it is not one (a yarp
/// session). A folder of `.mcap`/`.db3` files without `metadata.yaml`, and a
/// `metadata.yaml` path, count as bag folders (reading then says what to do).
pub fn bag_kind(path: &Path) -> Option<BagKind> {
    if path.is_dir() {
        if path.join("metadata.yaml").is_file() || !storage_files(path).is_empty() {
            return Some(BagKind::Ros2Folder);
        }
        return None;
    }
    if is_metadata_yaml(path) {
        return Some(BagKind::Ros2Folder);
    }
    match path.extension()?.to_str()? {
        "bag" => Some(BagKind::Ros1),
        "db3" => Some(BagKind::Db3),
        "mcap" => Some(BagKind::Mcap),
        _ => None,
    }
}

fn is_metadata_yaml(path: &Path) -> bool {
    path.file_name().is_some_and(|n| n == "metadata.yaml") && path.is_file()
}

/// The recording a path names: a bag folder's `metadata.yaml` names its folder.
pub fn bag_root(path: &Path) -> &Path {
    match path.parent() {
        Some(folder) if is_metadata_yaml(path) => {
            if folder.as_os_str().is_empty() {
                Path::new(".")
            } else {
                folder
            }
        }
        _ => path,
    }
}

/// The `.mcap` and `.db3` files directly in `folder`, sorted.
fn storage_files(folder: &Path) -> Vec<std::path::PathBuf> {
    let Ok(entries) = std::fs::read_dir(folder) else {
        return Vec::new();
    };
    let mut files: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "mcap" || e == "db3"))
        .collect();
    files.sort();
    files
}

/// The bag folder's metadata.yaml, or an error that says what to do without one.
fn folder_metadata(folder: &Path) -> Result<metadata::Metadata> {
    if !folder.join("metadata.yaml").is_file() {
        let files = storage_files(folder);
        let names: Vec<String> = files
            .iter()
            .filter_map(|f| f.file_name().map(|n| n.to_string_lossy().into_owned()))
            .collect();
        let first = files
            .first()
            .map_or_else(|| folder.join("FILE.mcap"), Clone::clone);
        return Err(Error::Bag {
            path: folder.to_path_buf(),
            problem: format!(
                "a ROS2 bag folder with no metadata.yaml (storage files: {}); give its storage files one at a time (e.g. {}), or recreate metadata.yaml with `ros2 bag reindex {}`",
                mtdata_output::message::list(&names, mtdata_output::message::LIST_MAX),
                first.display(),
                folder.display()
            ),
        });
    }
    let meta = metadata::read(folder)?;
    let suffix = match meta.storage.as_str() {
        "mcap" => Some("mcap"),
        "sqlite3" => Some("db3"),
        _ => None,
    };
    for file in meta.storage_files(folder) {
        let name = file
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        // rosbags says only "bad magic" here, the native reader "not a readable MCAP file".
        if let Some(suffix) = suffix
            && file.extension().is_some_and(|e| e != suffix)
        {
            return Err(Error::Bag {
                path: folder.to_path_buf(),
                problem: format!(
                    "metadata.yaml says storage_identifier {}, but its storage file is {name}",
                    meta.storage
                ),
            });
        }
        if !file.is_file() {
            return Err(Error::Bag {
                path: folder.to_path_buf(),
                problem: format!(
                    "metadata.yaml lists the storage file {name}, which the folder does not hold"
                ),
            });
        }
    }
    Ok(meta)
}

/// Which reader to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReaderChoice {
    /// Native for `.mcap` files and uncompressed MCAP bag folders, rosbags for the rest.
    #[default]
    Auto,
    /// The native MCAP reader (`.mcap` files, or a ROS2 folder of them).
    Native,
    /// The rosbags bridge.
    Python,
}

/// How a recording is read.
enum ReadPlan {
    /// Natively, these `.mcap` files, checked against metadata.yaml when there is one.
    Native(Vec<std::path::PathBuf>, Option<metadata::Metadata>),
    /// With rosbags, checked against metadata.yaml when there is one.
    Python(BagKind, Option<metadata::Metadata>),
}

fn plan(path: &Path, choice: ReaderChoice) -> Result<ReadPlan> {
    let kind = kind_of(path)?;
    let native_only = |what: String| Error::Bag {
        path: path.to_path_buf(),
        problem: format!(
            "the native reader reads uncompressed MCAP only, not {what}; use setting `reader=python`"
        ),
    };
    match kind {
        BagKind::Mcap => match choice {
            ReaderChoice::Python => Ok(ReadPlan::Python(kind, None)),
            _ => Ok(ReadPlan::Native(vec![path.to_path_buf()], None)),
        },
        BagKind::Ros1 | BagKind::Db3 => match choice {
            ReaderChoice::Native => Err(native_only(kind.describe().to_string())),
            _ => Ok(ReadPlan::Python(kind, None)),
        },
        BagKind::Ros2Folder => {
            let meta = folder_metadata(path)?;
            let mcap = meta.storage == "mcap" && !meta.compressed();
            match choice {
                ReaderChoice::Python => Ok(ReadPlan::Python(kind, Some(meta))),
                ReaderChoice::Auto if !mcap => Ok(ReadPlan::Python(kind, Some(meta))),
                _ if !mcap => Err(native_only(format!(
                    "a bag folder with {} storage{}",
                    meta.storage,
                    if meta.compressed() {
                        format!(", compression_mode {}", meta.compression_mode)
                    } else {
                        String::new()
                    }
                ))),
                _ => Ok(ReadPlan::Native(meta.storage_files(path), Some(meta))),
            }
        }
    }
}

/// Reads the requested topics of the recording at `path`.
pub fn read(path: &Path, request: &BagRequest, choice: ReaderChoice) -> Result<BagData> {
    let path = bag_root(path);
    let (data, meta) = match plan(path, choice)? {
        ReadPlan::Native(files, meta) => (mcap::read_files(&files, path, request)?, meta),
        ReadPlan::Python(kind, meta) => {
            if kind == BagKind::Ros1 {
                bag1::check_record_lengths(path)?;
            }
            (read_python(path, kind, request)?, meta)
        }
    };
    if let Some(meta) = meta {
        let read: Vec<(String, &str, u64)> = data
            .joints
            .iter()
            .map(|j| (j.topic.clone(), mcap::JOINT_STATE, j.len() as u64))
            .chain(
                data.strings
                    .iter()
                    .map(|s| (s.topic.clone(), mcap::STRING, s.texts.len() as u64)),
            )
            .chain(data.images.iter().map(|i| {
                // The topic's type as listed, when it is an image type.
                let listed = meta.topics.iter().find(|t| {
                    t.topic == i.topic && schema::normalise(&t.msgtype) == mcap::COMPRESSED_IMAGE
                });
                let msgtype = if listed.is_some() {
                    mcap::COMPRESSED_IMAGE
                } else {
                    mcap::IMAGE
                };
                (i.topic.clone(), msgtype, i.frames.len() as u64)
            }))
            .collect();
        for (topic, msgtype, count) in read {
            check_count(path, &meta, &topic, msgtype, count)?;
        }
    }
    Ok(data)
}

/// Every topic of the recording at `path`, one row per topic.
pub fn inspect(path: &Path, choice: ReaderChoice) -> Result<Vec<TopicInfo>> {
    let path = bag_root(path);
    let (rows, meta) = match plan(path, choice)? {
        ReadPlan::Native(files, meta) => (mcap::inspect_files(&files)?, meta),
        ReadPlan::Python(kind, meta) => {
            if kind == BagKind::Ros1 {
                bag1::check_record_lengths(path)?;
            }
            (inspect_python(path, kind)?, meta)
        }
    };
    if let Some(meta) = meta {
        for row in &rows {
            check_count(path, &meta, &row.topic, &row.msgtype, row.count)?;
        }
        for t in &meta.topics {
            if t.count > 0 && !rows.iter().any(|r| r.topic == t.topic) {
                check_count(path, &meta, &t.topic, &t.msgtype, 0)?;
            }
        }
    }
    Ok(rows)
}

/// `count` messages of `topic` (of type `msgtype`) were read: metadata.yaml
/// must count as many for that name and type.
fn check_count(
    path: &Path,
    meta: &metadata::Metadata,
    topic: &str,
    msgtype: &str,
    count: u64,
) -> Result<()> {
    let same = |a: &str| schema::normalise(a) == schema::normalise(msgtype);
    let listed: Vec<&metadata::TopicCount> =
        meta.topics.iter().filter(|t| t.topic == topic).collect();
    let expected: u64 = listed
        .iter()
        .filter(|t| same(&t.msgtype))
        .map(|t| t.count)
        .sum();
    if expected == count {
        return Ok(());
    }
    let problem = if listed.is_empty() {
        format!("the storage holds {count} messages, but metadata.yaml does not list the topic")
    } else if !listed.iter().any(|t| same(&t.msgtype)) {
        format!(
            "the storage holds {count} messages of type {msgtype}, but metadata.yaml lists the topic as {}",
            listed
                .iter()
                .map(|t| t.msgtype.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )
    } else {
        format!(
            "{count} messages read from the storage, but metadata.yaml counts {expected}; the folder's metadata.yaml does not describe its storage (recreate it with `ros2 bag reindex`, or give the storage file itself)"
        )
    };
    Err(Error::RosTopic {
        path: path.to_path_buf(),
        topic: topic.to_string(),
        problem,
    })
}

fn kind_of(path: &Path) -> Result<BagKind> {
    if !path.exists() {
        return Err(Error::Io {
            path: path.to_path_buf(),
            error: std::io::Error::from(std::io::ErrorKind::NotFound),
        });
    }
    bag_kind(path).ok_or_else(|| Error::Bag {
        path: path.to_path_buf(),
        problem: "not a ROS recording (.bag, .db3, .mcap, or a folder with metadata.yaml)".into(),
    })
}

/// A reader of every ROS format through Python (the rosbags bridge of
/// `mtdata-bridge`): what [`read`] and [`inspect`] use for ROS1 `.bag`,
/// `.db3` and `ReaderChoice::Python`.
pub trait PythonReader: Send + Sync {
    /// The requested topics of the recording at `path`.
    fn read(&self, path: &Path, request: &BagRequest) -> Result<BagData>;
    /// What every channel of the recording at `path` holds, one row per
    /// channel ([`topic_rows`] merges them per topic).
    fn inspect(&self, path: &Path) -> Result<Vec<ChannelSeen>>;
}

static PYTHON_READER: std::sync::OnceLock<&'static dyn PythonReader> = std::sync::OnceLock::new();

/// Makes `reader` the one [`read`] and [`inspect`] use for what the native
/// reader cannot read, for the rest of the process. The first call wins;
/// later ones are ignored, so that every entry point may call it.
pub fn install_python_reader(reader: &'static dyn PythonReader) {
    let _ = PYTHON_READER.set(reader);
}

fn python_reader(path: &Path, kind: BagKind) -> Result<&'static dyn PythonReader> {
    PYTHON_READER.get().copied().ok_or_else(|| Error::NoPython {
        path: path.to_path_buf(),
        kind: kind.describe(),
    })
}

fn read_python(path: &Path, kind: BagKind, request: &BagRequest) -> Result<BagData> {
    let mut data = python_reader(path, kind)?.read(path, request)?;
    data.sort_by_log_time();
    Ok(data)
}

fn inspect_python(path: &Path, kind: BagKind) -> Result<Vec<TopicInfo>> {
    // One row per topic, however many connections carry it (ROS1 bags).
    Ok(topic_rows(python_reader(path, kind)?.inspect(path)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// This crate's tests never install a Python reader (only
    /// `mtdata-bridge` has one), so a ROS1 bag must be refused, naming it,
    /// and an MCAP must still read natively.
    #[test]
    fn without_a_python_reader_a_bag_is_refused_and_mcap_still_reads() {
        let fixtures =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/fixtures/ros/rosbag2");
        let bag = fixtures.join("../rosbag.js/example.bag");
        for choice in [ReaderChoice::Auto, ReaderChoice::Python] {
            let err = inspect(&bag, choice).expect_err("read a ROS1 bag without Python");
            assert!(matches!(err, Error::NoPython { .. }), "{err}");
            let text = err.to_string();
            assert!(
                text.contains("a ROS1 .bag") && text.contains("example.bag"),
                "{text}"
            );
        }
        let mcap = fixtures.join("mcap_talker/talker.mcap");
        let topics = inspect(&mcap, ReaderChoice::Auto).expect("the native MCAP reader");
        assert!(topics.iter().any(|t| t.topic == "/topic"), "{topics:?}");
    }
}
