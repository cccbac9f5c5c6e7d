//! ROS recordings: ROS1 `.bag`, ROS2 bag folders (`metadata.yaml` + `.db3`
//! or `.mcap`), single `.db3` files and plain `.mcap` files.
//!
//! Two readers fill the same [`BagData`]: the native MCAP reader
//! ([`mcap`], schema-driven CDR / ROS1 decoding, no Python) and, with the
//! `python` feature, the `rosbags` bridge ([`python`]: the Python library's
//! `AnyReader` in an embedded interpreter, which reads every format).
//! `.mcap` files go to the native reader unless the caller asks otherwise.

pub mod bag1;
pub mod batch;
pub mod cdr;
pub mod mcap;
pub mod mcap_records;
pub mod plan;
#[cfg(feature = "python")]
pub mod python;
pub mod schema;

use std::path::Path;

pub use batch::{BagData, JointStates, Request, StampSource, Strings, TopicInfo};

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

/// The kind of ROS recording at `path`, or None when it is not one (a yarp session).
pub fn bag_kind(path: &Path) -> Option<BagKind> {
    if path.is_dir() {
        return path
            .join("metadata.yaml")
            .is_file()
            .then_some(BagKind::Ros2Folder);
    }
    match path.extension()?.to_str()? {
        "bag" => Some(BagKind::Ros1),
        "db3" => Some(BagKind::Db3),
        "mcap" => Some(BagKind::Mcap),
        _ => None,
    }
}

/// Which reader to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReaderChoice {
    /// Native for `.mcap` files, rosbags for the rest.
    #[default]
    Auto,
    /// The native MCAP reader (`.mcap` files, or a ROS2 folder holding one).
    Native,
    /// The rosbags bridge.
    Python,
}

/// The `.mcap` file the native reader reads for `path`.
fn native_file(path: &Path, kind: BagKind) -> Result<std::path::PathBuf> {
    match kind {
        BagKind::Mcap => Ok(path.to_path_buf()),
        BagKind::Ros2Folder => {
            let entries = std::fs::read_dir(path).map_err(|error| Error::Io {
                path: path.to_path_buf(),
                error,
            })?;
            let mcaps: Vec<_> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
                .collect();
            match mcaps.as_slice() {
                [one] => Ok(one.clone()),
                _ => Err(Error::Bag {
                    path: path.to_path_buf(),
                    problem: format!(
                        "the native reader needs exactly one .mcap file in a bag folder, found {}; use --reader python",
                        mcaps.len()
                    ),
                }),
            }
        }
        BagKind::Ros1 | BagKind::Db3 => Err(Error::Bag {
            path: path.to_path_buf(),
            problem: format!(
                "the native reader reads MCAP only, not {}; use --reader python",
                kind.describe()
            ),
        }),
    }
}

fn use_native(kind: BagKind, choice: ReaderChoice) -> bool {
    match choice {
        ReaderChoice::Auto => kind == BagKind::Mcap,
        ReaderChoice::Native => true,
        ReaderChoice::Python => false,
    }
}

/// Reads the requested topics of the recording at `path`.
pub fn read(path: &Path, request: &Request, choice: ReaderChoice) -> Result<BagData> {
    let kind = kind_of(path)?;
    if use_native(kind, choice) {
        return mcap::read(&native_file(path, kind)?, request);
    }
    if kind == BagKind::Ros1 {
        bag1::check_record_lengths(path)?;
    }
    read_python(path, kind, request)
}

/// Every topic of the recording at `path`.
pub fn inspect(path: &Path, choice: ReaderChoice) -> Result<Vec<TopicInfo>> {
    let kind = kind_of(path)?;
    if use_native(kind, choice) {
        return mcap::inspect(&native_file(path, kind)?);
    }
    if kind == BagKind::Ros1 {
        bag1::check_record_lengths(path)?;
    }
    inspect_python(path, kind)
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

#[cfg(feature = "python")]
fn read_python(path: &Path, _kind: BagKind, request: &Request) -> Result<BagData> {
    python::read(path, request)
}

#[cfg(not(feature = "python"))]
fn read_python(path: &Path, kind: BagKind, _request: &Request) -> Result<BagData> {
    Err(Error::NoPython {
        path: path.to_path_buf(),
        kind: kind.describe(),
    })
}

#[cfg(feature = "python")]
fn inspect_python(path: &Path, _kind: BagKind) -> Result<Vec<TopicInfo>> {
    python::inspect(path)
}

#[cfg(not(feature = "python"))]
fn inspect_python(path: &Path, kind: BagKind) -> Result<Vec<TopicInfo>> {
    Err(Error::NoPython {
        path: path.to_path_buf(),
        kind: kind.describe(),
    })
}
