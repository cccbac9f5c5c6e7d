//! The error type of runs: the dataset's, the learner's, and analyses that
//! cannot be done as asked.

/// Errors of learner runs and their analyses.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A dataset, layout or vocab problem.
    #[error(transparent)]
    Data(#[from] mtdata_dataset::Error),
    /// The learner refused (a model, parameters or data that do not fit).
    #[error(transparent)]
    Learner(#[from] mtdata_learner::Error),
    /// An analysis of a run that cannot be done as asked.
    #[error("{problem}")]
    Analysis {
        /// What is wrong, and what to do instead.
        problem: String,
    },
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
