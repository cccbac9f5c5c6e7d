//! Export to, and import from, the LeRobot v3.0 dataset format.
//!
//! Each sequence becomes an episode. `observation.state` holds the joint
//! channels (float32, named), `action` the next step's state (or the delta
//! to it, or other groups), and the episode's task is its recorded command.
//! The layout on disk is the one the `lerobot` package writes (see
//! `../shared/LEROBOT.md`): `meta/info.json`, `meta/stats.json`,
//! `meta/tasks.parquet`, `meta/episodes/chunk-*/file-*.parquet` and
//! `data/chunk-*/file-*.parquet`. Each image group of the dataset (camera
//! frames embedded with `ingest --embed-images`) becomes an
//! `observation.images.<group>` feature of dtype `image`.
//!
//! ```no_run
//! use mtdata_dataset::dataset::Dataset;
//! use mtdata_lerobot::{export, import, ExportOptions};
//!
//! let dataset = Dataset::read("x.parquet".as_ref())?;
//! let summary = export(&dataset, "lr".as_ref(), &ExportOptions::default())?;
//! println!("{} episodes, {} frames", summary.episodes, summary.frames);
//! let back = import("lr".as_ref(), None)?;
//! assert_eq!(back.dataset.sequences.len(), dataset.sequences.len());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod arrow_schema;
mod export;
mod frames;
mod images;
mod import;
mod info;
mod parquet;
mod stats;

use std::path::PathBuf;

pub use export::{ExportSummary, export, export_staged, is_export_entry};
pub use import::{ImportSummary, import};
pub use stats::FeatureStats;

/// The format version written and accepted.
pub const CODEBASE_VERSION: &str = "v3.0";

/// What `action` holds.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum ActionSpec {
    /// The next step's state; the last frame repeats its own.
    #[default]
    Next,
    /// The next step's state minus this one's (0 on the last frame).
    Delta,
    /// The values of these groups at the same step.
    Groups(Vec<String>),
}

impl ActionSpec {
    /// As written on the command line: `next`, `delta`, or groups
    /// separated by commas.
    pub fn parse(text: &str) -> ActionSpec {
        match text {
            "next" => ActionSpec::Next,
            "delta" => ActionSpec::Delta,
            groups => ActionSpec::Groups(
                groups
                    .split(',')
                    .map(|g| g.trim().to_owned())
                    .filter(|g| !g.is_empty())
                    .collect(),
            ),
        }
    }
}

/// What each episode's task is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TaskSource {
    /// The command as the vocab reads it from the command columns ("lift
    /// the ball"), so that every demonstration of a command shares one task;
    /// the recorded text, when there are no command columns.
    #[default]
    Command,
    /// The recorded transcript ("Lift the balls."), one task per wording.
    Transcript,
}

/// How to export.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportOptions {
    /// Groups that make `observation.state`; `None`: every non-command group.
    pub state_groups: Option<Vec<String>>,
    /// What `action` holds.
    pub action: ActionSpec,
    /// `robot_type` in info.json; `None`: the layout's `robot` (icub for
    /// the icub43 layouts), else null.
    pub robot_type: Option<String>,
    /// What each episode's task is; the transcript is kept per episode
    /// (`mtdata/transcript` in meta/episodes) either way.
    pub task: TaskSource,
    /// Frames per second; `None`: the dataset's `mtdata.rate_hz`.
    pub fps: Option<f64>,
    /// Replace an existing export at the target.
    pub force: bool,
    /// Files per chunk folder (the reference writer's default is 1000).
    pub chunks_size: usize,
    /// Size at which a new data file starts, MB (the reference's default is 100).
    pub data_files_size_in_mb: f64,
}

impl Default for ExportOptions {
    fn default() -> Self {
        ExportOptions {
            state_groups: None,
            action: ActionSpec::Next,
            robot_type: None,
            task: TaskSource::Command,
            fps: None,
            force: false,
            chunks_size: 1000,
            data_files_size_in_mb: 100.0,
        }
    }
}

/// Errors of the LeRobot export and import: what a person needs to fix.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file or folder could not be read or written.
    #[error("cannot access {}: {error}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The OS error (in the message, so not also a `source`).
        error: std::io::Error,
    },
    /// The export target is refused, or cannot be written.
    #[error(transparent)]
    Output(#[from] mtdata_output::Error),
    /// The dataset cannot become `observation.state`.
    #[error("no channels for observation.state: {problem}")]
    NoState {
        /// What there is.
        problem: String,
    },
    /// A group asked for that the dataset lacks.
    #[error("{option}: the dataset has no group `{group}` (groups: {available})")]
    UnknownGroup {
        /// The option (`--state`, `--action`).
        option: &'static str,
        /// The group asked for.
        group: String,
        /// The groups there are.
        available: String,
    },
    /// NaN or infinity in an exported value.
    #[error(
        "sequence `{sequence}` step {step}: `{channel}` is {value}; LeRobot stats and training need finite values, so fix or drop that sequence"
    )]
    NotFinite {
        /// Sequence id.
        sequence: String,
        /// Step, from 0.
        step: usize,
        /// Channel name.
        channel: String,
        /// The value.
        value: f64,
    },
    /// A sequence with no step.
    #[error("sequence `{sequence}` has no step; an episode needs at least one frame")]
    EmptySequence {
        /// Sequence id.
        sequence: String,
    },
    /// A sequence without a task.
    #[error(
        "sequence `{sequence}` has no command text and {why}; ingest with setting `command` so each episode gets its task"
    )]
    NoTask {
        /// Sequence id.
        sequence: String,
        /// Why its command columns do not decode.
        why: String,
    },
    /// Export options that cannot work.
    #[error("{problem}")]
    Options {
        /// What is wrong.
        problem: String,
    },
    /// The frame rate is missing or does not match the steps.
    #[error("fps: {problem}")]
    Fps {
        /// What is wrong.
        problem: String,
    },
    /// A Parquet file that cannot be written or read.
    #[error("parquet: {message}: {}", path.display())]
    Parquet {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// A folder that is not a LeRobot v3.0 dataset mtdata can read.
    #[error("not a LeRobot v3.0 dataset mtdata can import: {problem}: {}", path.display())]
    Format {
        /// The file or folder.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// An image group that cannot become an image feature.
    #[error("image group `{group}`: {problem}")]
    Images {
        /// The group.
        group: String,
        /// What is wrong and how to fix it.
        problem: String,
    },
    /// A vocab that cannot be read.
    #[error(transparent)]
    Vocab(Box<mtdata_vocab::Error>),
}

// Boxed for the same reason as in `mtdata_dataset::Error`: vocab errors are large.
impl From<mtdata_vocab::Error> for Error {
    fn from(error: mtdata_vocab::Error) -> Self {
        Error::Vocab(Box::new(error))
    }
}

/// Result of the LeRobot export and import.
pub type Result<T> = std::result::Result<T, Error>;

fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Error {
    let path = path.into();
    move |error| Error::Io { path, error }
}
