//! The one error type of the ingest crate.

use std::path::PathBuf;

/// What went wrong on one line of a log, without knowing which file it is
/// (the byte parsers are sans-io; [`Error::Line`] adds the path).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Problem {
    /// A column that must be a number is not one.
    #[error("expected {what}, found `{found}`")]
    Expected {
        /// What the column should hold, e.g. "a sequence number".
        what: &'static str,
        /// The text found there (shortened).
        found: String,
    },
    /// The line ended before a required column.
    #[error("line ends before {what}")]
    Missing {
        /// The missing column.
        what: &'static str,
    },
    /// A NaN or infinite value, which would poison interpolation.
    #[error("non-finite value `{found}`")]
    NonFinite {
        /// The text found.
        found: String,
    },
    /// A line with another number of values than the lines before it.
    #[error("{found} values, but earlier lines have {expected}")]
    Width {
        /// Width set by the first sample.
        expected: usize,
        /// Width of this line.
        found: usize,
    },
    /// A `(` group that is never closed, or nested groups in the positions group.
    #[error("unbalanced or nested parentheses in the payload")]
    Parens,
    /// A stamp before the one before it (equal stamps are allowed).
    #[error(
        "stamp {stamp_s} is before the previous stamp {prev_s} (use setting `lenient` to reorder)"
    )]
    OutOfOrder {
        /// This line's stamp, seconds.
        stamp_s: String,
        /// The previous line's stamp, seconds.
        prev_s: String,
    },
    /// A line longer than the parser's limit.
    #[error("line longer than {limit} bytes")]
    TooLong {
        /// The limit in bytes.
        limit: usize,
    },
    /// An info.log line that is neither a type, a stamp nor a connection event.
    #[error("not an info.log line: `{found}`")]
    InfoLine {
        /// The text found (shortened).
        found: String,
    },
    /// An unknown `Type:` in info.log.
    #[error(
        "unknown data type `{found}` (expected Bottle, Image, Image:ppm, Image:jpg, Image:png, Depth or DepthCompressed)"
    )]
    DataType {
        /// The type found.
        found: String,
    },
}

/// Errors of the ingest crate. Each names the file and, where there is one, the line.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file or folder could not be read.
    #[error("cannot read {}: {error}", path.display())]
    Io {
        /// The path that failed.
        path: PathBuf,
        /// The OS error (in the message, so not also a `source`).
        error: std::io::Error,
    },
    /// A malformed line.
    #[error("{problem} at line {line}, column {column} of {}", path.display())]
    Line {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// 1-based byte column.
        column: usize,
        /// What is wrong.
        problem: Problem,
    },
    /// A data.log with no complete sample.
    #[error("no samples in {} (the file holds {lines} complete lines; was the port connected while recording?)", path.display())]
    Empty {
        /// The data.log.
        path: PathBuf,
        /// Complete lines read.
        lines: usize,
    },
    /// info.log does not start with a `Type:` line.
    #[error("info.log has no `Type:` line (a yarpdatadumper info.log starts with e.g. `Type: Bottle;`): {}", path.display())]
    NoType {
        /// The info.log.
        path: PathBuf,
    },
    /// A frame port where numbers were needed.
    #[error("port holds {data_type} frames, not numbers; point the layout group at a Bottle port: {}", path.display())]
    NotNumeric {
        /// The port's info.log.
        path: PathBuf,
        /// Its data type.
        data_type: String,
    },
    /// A folder with no yarpdatadumper port folders in it.
    #[error("no port folders (info.log + data.log) found under {}", path.display())]
    NoPorts {
        /// The folder searched.
        path: PathBuf,
    },
    /// A `.npy` or `.npz` file that cannot be read as a numeric array.
    #[error("{problem}: {}", path.display())]
    Array {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// A bag or MCAP file that cannot be read as a whole (truncated, corrupt, not a bag).
    #[error("{problem}: {}", path.display())]
    Bag {
        /// The bag file or folder.
        path: PathBuf,
        /// What is wrong, with the byte offset where known.
        problem: String,
    },
    /// A problem with one topic of a bag.
    #[error("topic {topic}: {problem}: {}", path.display())]
    RosTopic {
        /// The bag file or folder.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// What is wrong.
        problem: String,
    },
    /// A bag that needs the rosbags bridge in a build without Python.
    #[error("reading {kind} needs the rosbags bridge, but this program has none (mtdata without its `python` feature, or a program that never installed `mtdata-bridge`); give an .mcap file, or use a build with the bridge: {}", path.display())]
    NoPython {
        /// The bag.
        path: PathBuf,
        /// What kind of bag it is.
        kind: &'static str,
    },
    /// The embedded Python cannot import rosbags (or numpy).
    #[error("{problem}; fix: {fix} (run `mtdata doctor` for details)")]
    Python {
        /// What failed.
        problem: String,
        /// The command that fixes it.
        fix: String,
    },
}

/// Result of the ingest crate.
pub type Result<T> = std::result::Result<T, Error>;

/// Shortens a token for an error message, keeping it valid UTF-8.
pub(crate) fn shorten(bytes: &[u8]) -> String {
    const MAX: usize = 40;
    let text = String::from_utf8_lossy(bytes);
    if text.chars().count() <= MAX {
        text.into_owned()
    } else {
        let head: String = text.chars().take(MAX).collect();
        format!("{head}...")
    }
}
