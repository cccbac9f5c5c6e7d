//! The error type of the dataset pipeline: what a person needs to fix the input.

use std::path::PathBuf;

/// Errors of dataset building, reading and writing.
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
    /// An array dataset whose files do not make sequences: files that do
    /// not pair up, widths or lengths that differ, a description that does
    /// not decode. `at` is where in the file (`line 3`), when known.
    #[error("{problem}: {}{}", path.display(), at.as_deref().map_or_else(String::new, |a| format!(", {a}")))]
    Arrays {
        /// The file (or folder) at fault.
        path: PathBuf,
        /// Where in it, when known (`line 3`, `sequence 4`).
        at: Option<String>,
        /// What is wrong and how to fix it.
        problem: String,
    },
    /// A layout that does not parse or does not make sense.
    #[error("layout: {problem}: {source_name}")]
    Layout {
        /// The layout file (or `<shipped NAME>`).
        source_name: String,
        /// What is wrong and where.
        problem: String,
    },
    /// The layout was not given and the inputs do not say which shipped one fits.
    #[error("{problem}; give setting `layout` (a layout file, or a shipped layout: {shipped})")]
    NoLayout {
        /// Why no layout could be picked.
        problem: String,
        /// The shipped layouts' names.
        shipped: String,
    },
    /// An input the default layout, picked because none was given, does not fit.
    #[error(
        "no setting `layout` was given, so the shipped `{layout}` was used for {kind}, and it does not fit this recording; give setting `layout` with a layout file for it (start from `mtdata layouts show ros-example` or `icub43`), or another shipped layout ({shipped}). What did not fit: {error}"
    )]
    PickedLayout {
        /// The shipped layout that was picked.
        layout: String,
        /// What it was picked for: "yarp sessions" or "ROS recordings".
        kind: &'static str,
        /// The shipped layouts' names.
        shipped: String,
        /// What went wrong with it.
        error: Box<Error>,
    },
    /// A recording that cannot be parsed.
    #[error(transparent)]
    Ingest(#[from] mtdata_ingest::Error),
    /// An output that is refused or cannot be written.
    #[error(transparent)]
    Output(#[from] mtdata_output::Error),
    /// A vocab file that cannot be read.
    #[error(transparent)]
    Vocab(Box<mtdata_vocab::Error>),
    /// The streams of an input cannot be aligned.
    #[error("{error}: {}", input.display())]
    Align {
        /// The input session.
        input: PathBuf,
        /// Why (in the message, so not also a `source`).
        error: mtdata_align::Error,
    },
    /// Channels asked for (or needed by a model) that a dataset lacks.
    #[error("{problem}: {}", path.display())]
    Channels {
        /// The dataset.
        path: PathBuf,
        /// What is missing, and what there is.
        problem: String,
    },
    /// Synthetic data that cannot be generated as asked.
    #[error("synth: {problem}")]
    Synth {
        /// What is wrong and how to fix it.
        problem: String,
    },
    /// The layout needs a port that the session lacks.
    #[error("layout group `{group}` needs a port matching `{glob}`, but the session has none; found: {found}. Fix the group's yarp_port glob in the layout, or record that port: {}", input.display())]
    MissingPort {
        /// The input session.
        input: PathBuf,
        /// The layout group.
        group: String,
        /// Its glob.
        glob: String,
        /// The ports found, `name (folder, type)`.
        found: String,
    },
    /// More than one port matches a group's glob.
    #[error("layout group `{group}`: glob `{glob}` matches several ports ({matches}); make the glob match exactly one: {}", input.display())]
    AmbiguousPort {
        /// The input session.
        input: PathBuf,
        /// The layout group.
        group: String,
        /// Its glob.
        glob: String,
        /// The matching ports.
        matches: String,
    },
    /// A port with fewer values per sample than its group has channels.
    #[error("layout group `{group}` has {needed} channels but the port's samples have {width} values; remove channels from the group or choose another port: {}", path.display())]
    TooFewValues {
        /// The port's data.log.
        path: PathBuf,
        /// The layout group.
        group: String,
        /// Values per sample in the log.
        width: usize,
        /// Channels in the group.
        needed: usize,
    },
    /// The layout has a command group and no command was given for an input.
    #[error("no command for this input: give setting `command=TEXT`, setting `manifest=CSV` with a row for it, or put a command.txt (or words.txt) in the session folder: {}", input.display())]
    NoCommand {
        /// The input session.
        input: PathBuf,
    },
    /// A command that does not encode.
    #[error("command of {}: {error}{hint}", input.display())]
    Command {
        /// The input session.
        input: PathBuf,
        /// Why it does not encode (in the message, so not also a `source`).
        error: Box<mtdata_vocab::Error>,
        /// What else to try ("; if the recording uses another vocabulary,
        /// give setting `vocab`"), or empty.
        hint: String,
    },
    /// A manifest CSV problem.
    #[error("manifest line {line}: {problem}: {}", path.display())]
    Manifest {
        /// The manifest.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// What is wrong.
        problem: String,
    },
    /// Two sequences with one id.
    #[error(
        "two inputs give the sequence id `{id}` ({first} and {second}); give the sessions distinct folder names"
    )]
    DuplicateSequence {
        /// The id.
        id: String,
        /// First input.
        first: String,
        /// Second input.
        second: String,
    },
    /// The aligned recording has no part of at least 2 steps.
    #[error("no sequence of at least 2 steps remains after alignment ({detail}); lower setting `rate_hz` or check the recording: {}", input.display())]
    NothingLeft {
        /// The input.
        input: PathBuf,
        /// What was dropped.
        detail: String,
    },
    /// An output rate that is not a positive number.
    #[error("rate_hz must be a positive number of steps per second, found {rate_hz}")]
    Rate {
        /// The rate asked for.
        rate_hz: f64,
    },
    /// A camera frame that is missing, does not decode, or differs in size
    /// from the stream's other frames.
    #[error(
        "frame {frame} ({named_at}): {problem}; restore the frame, or give setting `lenient` to skip it (skips are counted in the ingest summary)"
    )]
    Frame {
        /// The frame's file, or its `topic#index` in a bag.
        frame: String,
        /// Where it was named: `data.log line 12`, `message 3`.
        named_at: String,
        /// What is wrong with it.
        problem: String,
    },
    /// An image stream none of whose frames could be used (each was skipped).
    #[error(
        "no usable frame in {source_name}: all {skipped} frames were skipped (the first, {first}); restore the frames, or take the image group out of the layout"
    )]
    NoFrames {
        /// The data.log or `bag (topic)`.
        source_name: String,
        /// Frames skipped.
        skipped: usize,
        /// The first skipped frame and why.
        first: String,
    },
    /// A frame name in a data.log that points outside its port folder.
    #[error("{problem} ({} {named_at}); a recording's frames must stay in their port folder, so fix that line of the data.log", data_log.display())]
    FramePath {
        /// The port's data.log.
        data_log: PathBuf,
        /// Where: `line 12` or `sample 12`.
        named_at: String,
        /// What the name is and why it is refused.
        problem: String,
    },
    /// The caller stopped the work (its progress callback said so).
    #[error("stopped before the end; nothing was written")]
    Cancelled,
    /// A path of another kind than the one wanted (a run folder given as
    /// DATASET, a dataset given to ingest): [`crate::kind::PathKind::wrong`].
    #[error("{message}")]
    WrongKind {
        /// What the path is, what was wanted and what to give.
        message: String,
        /// What was wanted there.
        wants: crate::kind::Wants,
    },
    /// A Parquet dataset that cannot be written or read.
    #[error("dataset: {message}: {}", path.display())]
    Dataset {
        /// The dataset file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
}

// Boxed: vocab errors carry the words found and suggested, which would
// make every `Result` of this crate large.
impl From<mtdata_vocab::Error> for Error {
    fn from(error: mtdata_vocab::Error) -> Self {
        Error::Vocab(Box::new(error))
    }
}

/// Result of the dataset pipeline.
pub type Result<T> = std::result::Result<T, Error>;
