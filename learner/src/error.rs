//! Errors of the learner: invalid settings, malformed training data,
//! checkpoints that cannot be read or do not match, and I/O.
//!
//! Every message names the field, sequence or tensor concerned and says what
//! would be accepted, so the person reading it knows what to change.

use std::path::PathBuf;

/// Result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;

/// Everything that can go wrong in this crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A training setting is outside its allowed range.
    #[error("invalid setting `{field}={value}`: must be {allowed}")]
    InvalidParam {
        /// Setting name as written in TOML and on the command line.
        field: &'static str,
        /// The rejected value, formatted.
        value: String,
        /// What would be accepted, e.g. "a number >= 1".
        allowed: &'static str,
    },

    /// A TOML config could not be parsed or has an unknown key.
    #[error("invalid training config: {message}")]
    Config {
        /// The TOML parser's message (includes line and column).
        message: String,
    },

    /// The training data has no sequences.
    #[error(
        "the dataset has no sequences; a training set needs at least one sequence of 2 or more steps"
    )]
    NoSequences,

    /// The training data has no channels.
    #[error("the dataset has no channels; select at least one numeric channel")]
    NoChannels,

    /// A sequence is too short to predict anything.
    #[error("sequence `{sequence}` has {steps} step(s); every sequence needs at least 2 steps")]
    TooShort {
        /// Sequence id.
        sequence: String,
        /// Its number of steps.
        steps: usize,
    },

    /// A sequence's width differs from the channel list.
    #[error(
        "sequence `{sequence}` has {found} columns but the dataset has {expected} channels; all sequences must have the same channels"
    )]
    WidthMismatch {
        /// Sequence id.
        sequence: String,
        /// Number of channels.
        expected: usize,
        /// Number of columns in this sequence.
        found: usize,
    },

    /// A value is NaN or infinite.
    #[error(
        "sequence `{sequence}`, step {step}, channel `{channel}` is {value}; fill or drop non-finite values before training"
    )]
    NonFinite {
        /// Sequence id.
        sequence: String,
        /// Row (time step, from 0).
        step: usize,
        /// Channel name.
        channel: String,
        /// The value found.
        value: f64,
    },

    /// Two sequences share an id, so their slow initial states would clash.
    #[error("sequence id `{sequence}` appears twice; sequence ids must be unique")]
    DuplicateSequence {
        /// The repeated id.
        sequence: String,
    },

    /// A given normalisation range is unusable.
    #[error(
        "normalisation range for channel `{channel}` is [{min}, {max}]: needs finite min <= max, and one range per channel ({expected} channels)"
    )]
    BadRange {
        /// Channel name (or index when the count is wrong).
        channel: String,
        /// Lower bound given.
        min: f64,
        /// Upper bound given.
        max: f64,
        /// Number of channels expected.
        expected: usize,
    },

    /// Data and model disagree (channels, sizes).
    #[error("{what}: model has {model}, data has {data}")]
    Mismatch {
        /// What differs.
        what: &'static str,
        /// The model's value.
        model: String,
        /// The data's value.
        data: String,
    },

    /// A checkpoint file is malformed or does not match the settings.
    #[error("bad checkpoint: {message}: {}", path.display())]
    Checkpoint {
        /// What is wrong, e.g. "tensor `fast.bias` has shape \\[3\\] but expected \\[4\\]".
        message: String,
        /// The file.
        path: PathBuf,
    },

    /// Reading or writing a file failed.
    #[error("cannot {action}: {error}: {}", path.display())]
    Io {
        /// What was being done, e.g. "write checkpoint".
        action: &'static str,
        /// Underlying error (in the message, so not also a `source`).
        error: std::io::Error,
        /// The file.
        path: PathBuf,
    },

    /// An analysis request that cannot be met (PCA, generation, recognition).
    #[error("{problem}")]
    Analysis {
        /// What is wrong and what would work.
        problem: String,
    },

    /// The rayon thread pool could not be built.
    #[error("cannot start {threads} training threads: {message}")]
    ThreadPool {
        /// Requested threads.
        threads: usize,
        /// rayon's message.
        message: String,
    },
}

/// An output that could not be written (see `mtdata_output`) as the
/// learner's [`Error::Io`].
impl From<mtdata_output::Error> for Error {
    fn from(error: mtdata_output::Error) -> Self {
        match error {
            mtdata_output::Error::Io {
                action,
                error,
                path,
            } => Error::Io {
                action,
                error,
                path,
            },
            other => Error::Io {
                action: "write",
                error: std::io::Error::other(other.to_string()),
                path: std::path::PathBuf::new(),
            },
        }
    }
}
