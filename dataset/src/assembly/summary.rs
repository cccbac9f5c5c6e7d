//! What an ingest did to each input, for the printed summary and `--json`:
//! the streams read, the gaps, the parts dropped and the sequences written.

use std::path::PathBuf;

use serde::Serialize;

use crate::frames::FrameShape;
use crate::inspect::StreamSync;
use crate::sync_report::SequenceSync;

/// What happened to one input, for the summary and `--json`.
#[derive(Debug, Clone, Serialize)]
pub struct InputSummary {
    /// The input path.
    pub input: PathBuf,
    /// For ROS bags: the reader that read it (`native mcap ...`, `rosbags 0.11.9`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reader: Option<String>,
    /// The command, if any.
    pub command: Option<CommandSummary>,
    /// The streams used.
    pub streams: Vec<StreamSummary>,
    /// Gaps found (never interpolated across).
    pub gaps: Vec<GapSummary>,
    /// Parts too short to keep, `(start_s, steps)` from the recording's first step.
    pub dropped_parts: Vec<DroppedSummary>,
    /// The sequences written.
    pub sequences: Vec<SequenceSummary>,
}

/// A command and its encoding.
#[derive(Debug, Clone, Serialize)]
pub struct CommandSummary {
    /// The text as recorded.
    pub text: String,
    /// Where it came from (`--command`, a file).
    pub origin: String,
    /// The canonical word of each slot (verb, noun, ...), in slot order,
    /// when the layout encodes the command; empty otherwise.
    pub words: Vec<String>,
    /// Encoded values.
    pub values: Vec<f64>,
    /// Words the vocab does not know, ignored.
    pub ignored: Vec<String>,
}

/// One stream used by the layout.
#[derive(Debug, Clone, Serialize)]
pub struct StreamSummary {
    /// Layout group.
    pub group: String,
    /// Port name.
    pub port: String,
    /// The data.log.
    pub path: PathBuf,
    /// Samples read.
    pub samples: usize,
    /// Values per sample in the log (the group uses the first ones).
    pub width: usize,
    /// Stamp columns detected.
    pub stamp_columns: u8,
    /// Lines skipped with --lenient: `(line, why)`.
    pub skipped: Vec<(usize, String)>,
    /// A cut-off last line, skipped.
    pub truncated_tail: Option<usize>,
    /// Samples moved to restore stamp order (--lenient).
    pub reordered: usize,
    /// Samples dropped for a repeated stamp (--lenient).
    pub duplicates_dropped: usize,
    /// Places where seq jumps (dropped packets).
    pub seq_jumps: usize,
    /// How well the stream was recorded: rate, jitter, dropped packets, gaps.
    pub sync: StreamSync,
    /// For a picked group (`align = "nearest"` or `"previous"`): the largest
    /// distance from a step to its chosen sample, ms.
    pub pick_max_offset_ms: Option<f64>,
    /// For an image group: the frames' shape and what was skipped.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frames: Option<FrameSummary>,
}

impl StreamSummary {
    /// A stream of `width` values per sample (0 for frames) with stamps
    /// `stamp_ns` and, where the format has them, sender counters `seq`:
    /// its sync figures, with nothing skipped, moved or dropped. Sources
    /// fill in what their parser counted.
    pub fn new(
        group: &str,
        port: String,
        path: PathBuf,
        width: usize,
        stamp_ns: &[i64],
        seq: Option<&[i64]>,
        max_gap_ns: i64,
    ) -> StreamSummary {
        StreamSummary {
            group: group.to_owned(),
            port,
            path,
            samples: stamp_ns.len(),
            width,
            stamp_columns: 1,
            skipped: Vec::new(),
            truncated_tail: None,
            reordered: 0,
            duplicates_dropped: 0,
            seq_jumps: 0,
            sync: StreamSync::of(stamp_ns, seq, max_gap_ns),
            pick_max_offset_ms: None,
            frames: None,
        }
    }
}

/// What an image stream's frames are.
#[derive(Debug, Clone, Serialize)]
pub struct FrameSummary {
    /// Height, width and channels of every frame.
    pub shape: Option<FrameShape>,
    /// Frames skipped under setting `lenient`: `(frame, why)`.
    pub skipped: Vec<(String, String)>,
    /// Bytes of all the stream's frames as recorded.
    pub raw_bytes: u64,
    /// Whether the dataset holds the frames' bytes (`group.image`).
    pub embedded: bool,
}

/// A gap.
#[derive(Debug, Clone, Serialize)]
pub struct GapSummary {
    /// Port whose samples are apart.
    pub stream: String,
    /// Last sample before, unix s.
    pub after_s: f64,
    /// The same, seconds since the recording's first sample.
    pub after_session_s: f64,
    /// Gap length, s.
    pub duration_s: f64,
    /// `disconnect` (info.log) or `spacing` (> max_gap_s).
    pub cause: &'static str,
}

/// A part dropped for being shorter than 2 steps.
#[derive(Debug, Clone, Serialize)]
pub struct DroppedSummary {
    /// Start, unix s.
    pub start_s: f64,
    /// End, unix s.
    pub end_s: f64,
    /// Start, seconds since the recording's first sample.
    pub start_session_s: f64,
    /// End, seconds since the recording's first sample.
    pub end_session_s: f64,
    /// Steps it would have had.
    pub steps: usize,
}

/// One written sequence.
#[derive(Debug, Clone, Serialize)]
pub struct SequenceSummary {
    /// Its id.
    pub id: String,
    /// Steps.
    pub steps: usize,
    /// First to last step, s.
    pub duration_s: f64,
    /// Its sync report: each stream's figures over the sequence's span.
    pub streams: Vec<SequenceSync>,
}
