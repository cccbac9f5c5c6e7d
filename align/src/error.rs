//! Errors of [`align`](crate::align), worded so the input can be fixed.

use std::fmt::Write as _;

use crate::{GapCause, ns_to_s};

/// Result with this crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// Time range of one stream, carried by [`Error::NoOverlap`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StreamSpan {
    /// Stream name.
    pub stream: String,
    /// First sample stamp, unix ns.
    pub first_ns: i64,
    /// Last sample stamp, unix ns.
    pub last_ns: i64,
}

/// Why streams could not be aligned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// The stream list was empty.
    #[error("no streams to align: pass at least one stream")]
    NoStreams,

    /// `rate_hz` is unusable.
    #[error(
        "output rate {rate_hz} Hz is invalid: it must be finite, above 0 and at most 1e9 Hz \
         (one step per nanosecond)"
    )]
    InvalidRate {
        /// The rejected rate.
        rate_hz: f64,
    },

    /// `max_gap_ns` is unusable.
    #[error("max gap {max_gap_ns} ns is invalid: it must be above 0 ns")]
    InvalidMaxGap {
        /// The rejected threshold.
        max_gap_ns: i64,
    },

    /// A stream has no samples.
    #[error("stream {stream} has no samples: leave it out or check that it was recorded")]
    EmptyStream {
        /// Stream name.
        stream: String,
    },

    /// `values.len()` does not match `stamp_ns.len() * width`.
    #[error(
        "stream {stream} has {values} values for {samples} samples of width {width}; \
         expected samples x width values"
    )]
    Shape {
        /// Stream name.
        stream: String,
        /// Number of stamps.
        samples: usize,
        /// Declared channels per sample.
        width: usize,
        /// Number of values given.
        values: usize,
    },

    /// Stamps are not strictly increasing.
    #[error(
        "stream {stream}: sample {index} at {next_ns} ns is not after sample {} at {prev_ns} ns; \
         stamps must be strictly increasing (sort the samples and drop duplicates)",
        .index.saturating_sub(1)
    )]
    NotIncreasing {
        /// Stream name.
        stream: String,
        /// Index of the offending sample (the later one, always >= 1).
        index: usize,
        /// Stamp of sample `index - 1`.
        prev_ns: i64,
        /// Stamp of sample `index`.
        next_ns: i64,
    },

    /// A hole ends before it starts.
    #[error(
        "stream {stream}: hole ends at {end_ns} ns, before it starts at {start_ns} ns; \
         swap or drop it"
    )]
    BadHole {
        /// Stream name.
        stream: String,
        /// Hole start.
        start_ns: i64,
        /// Hole end.
        end_ns: i64,
    },

    /// A gap was found and the policy was [`OnGap::Error`](crate::OnGap::Error).
    #[error(
        "stream {stream} has a gap of {:.3} s ({cause}) after its sample at {:.3} s into the recording (unix time {:.6} s); \
         give setting `on_gap=split` to split the recording there instead",
        gap_s(.after_ns, .before_ns),
        (*.after_ns - *.origin_ns) as f64 * 1e-9,
        *.after_ns as f64 * 1e-9
    )]
    Gap {
        /// Stream with the earliest gap.
        stream: String,
        /// The recording's first sample (of any stream), unix ns.
        origin_ns: i64,
        /// Last sample before the gap.
        after_ns: i64,
        /// First sample after the gap.
        before_ns: i64,
        /// Why it is a gap.
        cause: GapCause,
    },

    /// A step of a picked stream (nearest or previous sample) has no sample
    /// within the tolerance, and the gap policy is [`OnGap::Error`](crate::OnGap::Error).
    #[error(
        "stream {stream} has no sample within {:.6} s of step {step} at {:.3} s into the aligned recording (unix time {:.9} s){}; \
         give setting `on_gap=split` to split the recording there, or widen the group's tolerance_s",
        ns_to_s(tolerance_ns.unsigned_abs()),
        (*.step_ns - *.start_ns) as f64 * 1e-9,
        *.step_ns as f64 / 1e9,
        match .nearest_ns { Some(d) => format!(" (the nearest is {:.9} s away)", ns_to_s(*d)), None => String::new() }
    )]
    NoSampleNear {
        /// The picked stream.
        stream: String,
        /// The step's index on the grid (0: the first step).
        step: usize,
        /// The grid's first step, unix ns.
        start_ns: i64,
        /// The step that found no sample, unix ns.
        step_ns: i64,
        /// How far the nearest sample was, ns (`None`: the stream has none).
        nearest_ns: Option<u64>,
        /// The tolerance, ns.
        tolerance_ns: i64,
    },

    /// No instant is covered by every stream.
    #[error(
        "streams do not overlap in time: the latest first sample is after the earliest last \
         sample; check they come from the same recording ({})",
        format_spans(.spans)
    )]
    NoOverlap {
        /// Each stream's first and last stamp, in input order.
        spans: Vec<StreamSpan>,
    },
}

/// Length of a gap in seconds, for [`Error::Gap`].
fn gap_s(after_ns: &i64, before_ns: &i64) -> f64 {
    ns_to_s(before_ns.abs_diff(*after_ns))
}

/// `name first..last ns` for every stream, for [`Error::NoOverlap`].
fn format_spans(spans: &[StreamSpan]) -> String {
    let mut out = String::new();
    for (i, span) in spans.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        // Writing to a String cannot fail.
        let _ = write!(
            out,
            "{} {}..{} ns",
            span.stream, span.first_ns, span.last_ns
        );
    }
    out
}
