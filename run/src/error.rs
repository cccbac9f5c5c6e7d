//! The error type of runs: the dataset's, the learner's, a run folder's,
//! and analyses that cannot be done as asked.

use std::path::PathBuf;

/// Errors of learner runs and their analyses.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A dataset, layout or vocab problem.
    #[error(transparent)]
    Data(#[from] mtdata_dataset::Error),
    /// The learner refused (a model, parameters or data that do not fit).
    #[error(transparent)]
    Learner(#[from] mtdata_learner::Error),
    /// A run folder that cannot be used as asked (it holds another run, has
    /// no checkpoint, is no run folder); the message says what to do.
    #[error("{problem}")]
    Folder {
        /// What is wrong, and what to do instead.
        problem: String,
    },
    /// A file of a run folder could not be read or written.
    #[error("cannot {action} {}: {error}", path.display())]
    Io {
        /// What was being done: "read", "create", "remove".
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The OS error.
        error: std::io::Error,
    },
    /// A malformed `curve.csv`.
    #[error("malformed curve: {problem}: {}", path.display())]
    Curve {
        /// The file.
        path: PathBuf,
        /// The row and what is wrong with it.
        problem: String,
    },
    /// An analysis of a run that cannot be done as asked.
    #[error("{problem}")]
    Analysis {
        /// What is wrong, and what to do instead.
        problem: String,
    },
}

impl Error {
    /// An [`Error::Analysis`] with this message.
    pub fn analysis(problem: impl Into<String>) -> Error {
        Error::Analysis {
            problem: problem.into(),
        }
    }

    /// Refuses `dir` when it is of a kind that is no run folder (a dataset,
    /// a session), saying what it is and what to give.
    pub fn unless_run(dir: &std::path::Path) -> Result<()> {
        match mtdata_dataset::kind::refusal(dir, mtdata_dataset::kind::Wants::Run) {
            Some(message) => Err(Error::folder(message)),
            None => Ok(()),
        }
    }

    /// An [`Error::Folder`] with this message.
    pub fn folder(problem: impl Into<String>) -> Error {
        Error::Folder {
            problem: problem.into(),
        }
    }
}

impl From<mtdata_vocab::Error> for Error {
    fn from(error: mtdata_vocab::Error) -> Self {
        Error::Data(error.into())
    }
}

impl From<mtdata_output::Error> for Error {
    fn from(error: mtdata_output::Error) -> Self {
        Error::Data(error.into())
    }
}

/// Result of runs and analyses.
pub type Result<T> = std::result::Result<T, Error>;
