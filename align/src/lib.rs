//! Put several multi-rate timestamped numeric streams onto one fixed-rate
//! timeline.
//!
//! Robot recordings mix streams sampled at different rates (joint states at
//! 100 Hz, a camera feature at 30 Hz, a force sensor at 1 kHz). [`align`]
//! resamples all of them at the instants of one fixed-rate clock by linear
//! interpolation, concatenating every stream's channels into one row per step.
//!
//! It never interpolates across a gap. A gap is either a known [`Hole`] (a
//! disconnect..reconnect interval from a log) or two consecutive samples that
//! are further apart than [`AlignSpec::max_gap_ns`]. With [`OnGap::Split`] the
//! recording is cut into [`Part`]s at every gap of any stream; with
//! [`OnGap::Error`] the first gap is an error.
//!
//! Main types:
//! - [`StreamRef`]: one borrowed input stream (stamps, row-major values, holes).
//! - [`AlignSpec`]: output rate, gap threshold and gap policy.
//! - [`Alignment`]: the aligned [`Part`]s, the [`DroppedPart`]s that were too
//!   short to keep, and every [`Gap`] found.
//!
//! Streams whose samples must not be blended (camera frames) are picked
//! instead: [`pick`] gives each step of a part one whole sample, the nearest
//! or the latest at or before it, within a tolerance; a step without one is
//! a miss, which [`split_at_misses`] cuts out as a gap would be.
//!
//! Steps of a part sit at `t0 + round(k * 1e9 / rate_hz)` ns, computed from
//! `k` each time so there is no drift. A step that falls exactly on an input
//! stamp returns that input sample bit for bit.
//!
//! # Example
//!
//! ```
//! use mtdata_align::{align, AlignSpec, OnGap, StreamRef};
//!
//! // A joint at 10 Hz and a 2-channel sensor at 5 Hz, both over 0..=200 ms.
//! let joint = StreamRef {
//!     name: "/robot/joint",
//!     stamp_ns: &[0, 100_000_000, 200_000_000],
//!     width: 1,
//!     values: &[0.0, 1.0, 2.0],
//!     holes: &[],
//! };
//! let sensor = StreamRef {
//!     name: "/robot/sensor",
//!     stamp_ns: &[0, 200_000_000],
//!     width: 2,
//!     values: &[10.0, 0.0, 20.0, -4.0],
//!     holes: &[],
//! };
//! let spec = AlignSpec { rate_hz: 10.0, max_gap_ns: 500_000_000, on_gap: OnGap::Split };
//!
//! let out = align(&[joint, sensor], &spec)?;
//! assert_eq!(out.parts.len(), 1);
//! let part = &out.parts[0];
//! assert_eq!(part.stamp_ns, [0, 100_000_000, 200_000_000]);
//! assert_eq!(part.width, 3);
//! // At 100 ms the sensor is half way between its two samples.
//! assert_eq!(part.row(1), [1.0, 15.0, -2.0]);
//! assert!(out.gaps.is_empty() && out.dropped.is_empty());
//! # Ok::<(), mtdata_align::Error>(())
//! ```

mod align;
mod breaks;
mod error;
mod interp;
mod pick;

#[cfg(test)]
mod proptests;
#[cfg(test)]
mod tests;

pub use align::align;
pub use error::{Error, Result, StreamSpan};
pub use pick::{Chosen, Pick, PickSpec, first_miss, pick, split_at_misses};

use std::fmt;

/// A hole in one stream's recording, e.g. a disconnect..reconnect interval
/// from a log (times in unix ns).
///
/// Only the hole's midpoint matters: the stream is never interpolated between
/// the last sample at or before the midpoint and the first sample after it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Hole {
    /// Start of the hole, unix ns.
    pub start_ns: i64,
    /// End of the hole, unix ns; must not be before `start_ns`.
    pub end_ns: i64,
}

/// One input stream, borrowed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamRef<'a> {
    /// Name used in messages, e.g. `"/icubSim/head/state:o"`.
    pub name: &'a str,
    /// Sample times in unix ns, strictly increasing.
    pub stamp_ns: &'a [i64],
    /// Number of channels this stream contributes to each output row.
    pub width: usize,
    /// Row-major samples: sample `i` is `values[i * width..(i + 1) * width]`.
    pub values: &'a [f64],
    /// Known holes in the recording (may be empty, any order).
    pub holes: &'a [Hole],
}

/// What to do when a stream has a gap.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnGap {
    /// Cut the recording into separate parts at every gap.
    Split,
    /// Fail with [`Error::Gap`] naming the earliest gap.
    Error,
}

/// How to align.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlignSpec {
    /// Output rate; finite, > 0 and at most 1e9 (one step per ns).
    pub rate_hz: f64,
    /// Two consecutive samples of one stream further apart than this are a gap.
    pub max_gap_ns: i64,
    /// Gap policy.
    pub on_gap: OnGap,
}

/// Result of [`align`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Alignment {
    /// Aligned parts, in time order, each with at least 2 steps.
    pub parts: Vec<Part>,
    /// Pieces between gaps that were too short to give 2 steps, in time order.
    pub dropped: Vec<DroppedPart>,
    /// Every gap found in any stream, in time order.
    pub gaps: Vec<Gap>,
}

/// One contiguous stretch of aligned data.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Part {
    /// Step times, absolute unix ns, strictly increasing.
    pub stamp_ns: Vec<i64>,
    /// Channels per step: the sum of the stream widths.
    pub width: usize,
    /// Row-major `steps x width`; streams' channels concatenated in input order.
    pub values: Vec<f64>,
}

impl Part {
    /// Number of steps.
    pub fn len(&self) -> usize {
        self.stamp_ns.len()
    }

    /// True when the part has no steps.
    pub fn is_empty(&self) -> bool {
        self.stamp_ns.is_empty()
    }

    /// All channels at one step.
    ///
    /// # Panics
    /// If `step >= self.len()`.
    pub fn row(&self, step: usize) -> &[f64] {
        &self.values[step * self.width..(step + 1) * self.width]
    }

    /// Time from the first to the last step, in seconds (0 for fewer than 2 steps).
    pub fn duration_s(&self) -> f64 {
        match (self.stamp_ns.first(), self.stamp_ns.last()) {
            (Some(first), Some(last)) => ns_to_s(last.abs_diff(*first)),
            _ => 0.0,
        }
    }
}

/// A piece of the recording between gaps that gave fewer than 2 steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DroppedPart {
    /// Start of the piece between gaps, unix ns.
    pub start_ns: i64,
    /// End of the piece between gaps, unix ns.
    pub end_ns: i64,
    /// Steps the piece would have had (0 or 1).
    pub steps: usize,
}

/// A place where one stream must not be interpolated.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Gap {
    /// Name of the stream with the gap.
    pub stream: String,
    /// Stamp of the last sample before the gap, unix ns.
    pub after_ns: i64,
    /// Stamp of the first sample after the gap, unix ns.
    pub before_ns: i64,
    /// Why this is a gap.
    pub cause: GapCause,
}

/// Why a [`Gap`] was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GapCause {
    /// A [`Hole`] listed in [`StreamRef::holes`].
    Hole,
    /// Two consecutive samples further apart than [`AlignSpec::max_gap_ns`].
    Spacing,
}

impl fmt::Display for GapCause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            GapCause::Hole => "a disconnect in the log",
            GapCause::Spacing => "samples further apart than the maximum gap (max_gap_s)",
        })
    }
}

/// Nanoseconds to seconds for messages and durations.
fn ns_to_s(ns: u64) -> f64 {
    ns as f64 / 1e9
}
