//! Where streams must not be interpolated, and the pieces of the timeline
//! that remain.

use crate::{Gap, GapCause, StreamRef};

/// A break at `index`: never interpolate between samples `index` and `index + 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Break {
    pub index: usize,
    pub cause: GapCause,
}

/// Breaks of one stream, sorted by index, at most one per index.
///
/// The stream must already be validated (non-empty, strictly increasing).
pub(crate) fn stream_breaks(stream: &StreamRef<'_>, max_gap_ns: i64) -> Vec<Break> {
    let stamps = stream.stamp_ns;
    let n = stamps.len();
    // max_gap_ns > 0 was validated; unsigned differences cannot overflow for
    // stamps at opposite ends of the i64 range.
    let max_gap = max_gap_ns.unsigned_abs();
    let mut breaks: Vec<Break> = stamps
        .windows(2)
        .enumerate()
        .filter(|(_, pair)| pair[1].abs_diff(pair[0]) > max_gap)
        .map(|(index, _)| Break {
            index,
            cause: GapCause::Spacing,
        })
        .collect();
    for hole in stream.holes {
        // i128 keeps the midpoint exact for holes spanning the whole i64 range.
        let (start, end) = (i128::from(hole.start_ns), i128::from(hole.end_ns));
        let mid = start + (end - start) / 2;
        let at_or_before = stamps.partition_point(|&s| i128::from(s) <= mid);
        // A hole before the first or after the last sample separates nothing.
        if at_or_before > 0 && at_or_before < n {
            breaks.push(Break {
                index: at_or_before - 1,
                cause: GapCause::Hole,
            });
        }
    }
    // When a hole and wide spacing coincide, report the hole: it names the
    // actual cause from the log, while the spacing is only its symptom.
    breaks.sort_by_key(|b| (b.index, b.cause != GapCause::Hole));
    breaks.dedup_by_key(|b| b.index);
    breaks
}

/// The [`Gap`] a break stands for.
pub(crate) fn gap_of(stream: &StreamRef<'_>, brk: Break) -> Gap {
    Gap {
        stream: stream.name.to_owned(),
        after_ns: stream.stamp_ns[brk.index],
        before_ns: stream.stamp_ns[brk.index + 1],
        cause: brk.cause,
    }
}

/// Sorts gaps into time order; ties keep input stream order (sort is stable).
pub(crate) fn sort_gaps(gaps: &mut [Gap]) {
    gaps.sort_by_key(|g| (g.after_ns, g.before_ns));
}

/// Merges the open intervals `(after_ns, before_ns)` of `gaps` (which must be
/// in time order) into disjoint sorted open intervals.
///
/// Touching intervals are merged too: the single shared instant between them
/// could never hold 2 steps.
pub(crate) fn merge_forbidden(gaps: &[Gap]) -> Vec<(i64, i64)> {
    let mut merged: Vec<(i64, i64)> = Vec::with_capacity(gaps.len());
    for gap in gaps {
        match merged.last_mut() {
            Some(last) if gap.after_ns <= last.1 => last.1 = last.1.max(gap.before_ns),
            _ => merged.push((gap.after_ns, gap.before_ns)),
        }
    }
    merged
}

/// Closed pieces of `[window_start, window_end]` outside the open intervals
/// `forbidden` (disjoint and sorted).
pub(crate) fn pieces(
    window_start: i64,
    window_end: i64,
    forbidden: &[(i64, i64)],
) -> Vec<(i64, i64)> {
    let mut out = Vec::with_capacity(forbidden.len() + 1);
    let mut cursor = window_start;
    for &(open_start, open_end) in forbidden {
        if open_start >= window_end {
            break;
        }
        if open_end <= cursor {
            // Entirely before the window (or ends exactly on its start, which
            // stays allowed because the interval is open).
            continue;
        }
        if open_start >= cursor {
            out.push((cursor, open_start));
        }
        cursor = open_end;
        if cursor > window_end {
            return out;
        }
    }
    out.push((cursor, window_end));
    out
}

/// Index range `first..=last` of the samples inside `[start, end]`, if any.
pub(crate) fn samples_within(stamps: &[i64], start: i64, end: i64) -> Option<(usize, usize)> {
    let first = stamps.partition_point(|&s| s < start);
    let past_last = stamps.partition_point(|&s| s <= end);
    (first < past_last).then(|| (first, past_last - 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pieces_cover_window_outside_forbidden() {
        // Window [0, 100]; (10, 20) and (30, 40) are cut out.
        assert_eq!(
            pieces(0, 100, &[(10, 20), (30, 40)]),
            [(0, 10), (20, 30), (40, 100)]
        );
        // An interval straddling the window start moves the start.
        assert_eq!(pieces(0, 100, &[(-5, 20)]), [(20, 100)]);
        // One straddling the end leaves no final piece.
        assert_eq!(pieces(0, 100, &[(10, 20), (90, 200)]), [(0, 10), (20, 90)]);
        // Intervals outside the window do nothing.
        assert_eq!(pieces(0, 100, &[(-20, -10), (100, 200)]), [(0, 100)]);
        // Ending on the window start keeps that instant (open interval).
        assert_eq!(pieces(0, 100, &[(-20, 0)]), [(0, 100)]);
        // Covering the whole window leaves nothing.
        assert!(pieces(0, 100, &[(-1, 101)]).is_empty());
    }

    #[test]
    fn merge_joins_overlapping_and_touching() {
        let gap = |a, b| Gap {
            stream: "s".into(),
            after_ns: a,
            before_ns: b,
            cause: GapCause::Spacing,
        };
        let gaps = [gap(0, 10), gap(5, 8), gap(10, 20), gap(30, 40), gap(35, 50)];
        assert_eq!(merge_forbidden(&gaps), [(0, 20), (30, 50)]);
    }

    #[test]
    fn samples_within_is_inclusive() {
        let stamps = [0, 10, 20, 30];
        assert_eq!(samples_within(&stamps, 10, 20), Some((1, 2)));
        assert_eq!(samples_within(&stamps, 11, 19), None);
        assert_eq!(samples_within(&stamps, -5, 100), Some((0, 3)));
    }
}
