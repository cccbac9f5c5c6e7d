//! Hand-derived cases; each comment shows how the expected numbers follow.
#![allow(clippy::unwrap_used)]

mod errors;
mod gaps;
mod values;

use crate::{AlignSpec, OnGap, StreamRef};

pub(super) const MS: i64 = 1_000_000;

pub(super) fn spec(rate_hz: f64, max_gap_ns: i64) -> AlignSpec {
    AlignSpec {
        rate_hz,
        max_gap_ns,
        on_gap: OnGap::Split,
    }
}

pub(super) fn stream<'a>(
    name: &'a str,
    stamp_ns: &'a [i64],
    width: usize,
    values: &'a [f64],
) -> StreamRef<'a> {
    StreamRef {
        name,
        stamp_ns,
        width,
        values,
        holes: &[],
    }
}

/// Stamps every `step_ms` from `from_ms` to `to_ms` inclusive.
pub(super) fn every(from_ms: i64, to_ms: i64, step_ms: i64) -> Vec<i64> {
    (from_ms..=to_ms)
        .step_by(step_ms as usize)
        .map(|t| t * MS)
        .collect()
}

/// Value = sample index, width 1.
pub(super) fn index_values(n: usize) -> Vec<f64> {
    (0..n).map(|i| i as f64).collect()
}
