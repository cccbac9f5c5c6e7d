//! What can go wrong when writing an output.

use std::path::PathBuf;

/// Why an output was refused or could not be written. The messages say what
/// is wrong; the caller adds which option changes it.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An I/O call failed.
    #[error("cannot {action} {}: {error}", path.display())]
    Io {
        /// What was being done.
        action: &'static str,
        /// The OS error.
        error: std::io::Error,
        /// The file or folder.
        path: PathBuf,
    },
    /// The output exists and replacing it was not allowed.
    #[error("the output already exists: {}", path.display())]
    Exists {
        /// The existing output.
        path: PathBuf,
    },
    /// The output is one of the command's inputs.
    #[error("the output is also an input, so writing it would destroy the input: {}", path.display())]
    IsInput {
        /// The resolved path of both.
        path: PathBuf,
    },
    /// The output lies inside a recording (a yarp port folder, a ROS bag folder) that is an input.
    #[error(
        "the output lies inside the input recording {}, which must stay as recorded; write it elsewhere: {}",
        recording.display(),
        path.display()
    )]
    InsideInput {
        /// The resolved output path.
        path: PathBuf,
        /// The recording folder it lies in.
        recording: PathBuf,
    },
    /// The output folder holds an input, which replacing it would delete.
    #[error(
        "the output folder holds the input {}, which replacing the folder would delete; choose another output: {}",
        input.display(),
        path.display()
    )]
    HoldsInput {
        /// The resolved output path.
        path: PathBuf,
        /// The input inside it.
        input: PathBuf,
    },
    /// The output is a folder where a file is written, or the other way round.
    #[error("the output should be {expected} but is {found}: {}", path.display())]
    WrongKind {
        /// "a file" or "a folder".
        expected: &'static str,
        /// What is there.
        found: &'static str,
        /// The path.
        path: PathBuf,
    },
    /// The existing output holds something this command did not write, and is never replaced.
    #[error(
        "the output holds {what} that this command did not write, so it is never replaced; choose another output: {}",
        path.display()
    )]
    NotOurs {
        /// What was found, e.g. "the file notes.txt".
        what: String,
        /// The existing output.
        path: PathBuf,
    },
}

/// `Result` with this crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

pub(crate) fn io(
    action: &'static str,
    path: &std::path::Path,
) -> impl FnOnce(std::io::Error) -> Error {
    let path = path.to_path_buf();
    move |error| Error::Io {
        action,
        error,
        path,
    }
}
