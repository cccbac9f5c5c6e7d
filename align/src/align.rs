//! The [`align`] entry point: validate, find gaps, cut pieces, resample.

use crate::breaks::{gap_of, merge_forbidden, pieces, samples_within, sort_gaps, stream_breaks};
use crate::interp::{fill_stream, step_stamps};
use crate::{
    AlignSpec, Alignment, DroppedPart, Error, Gap, OnGap, Part, Result, StreamRef, StreamSpan,
};

/// Highest rate whose period is still at least 1 ns, so rounded step stamps
/// stay strictly increasing.
const MAX_RATE_HZ: f64 = 1e9;

/// Resamples `streams` onto one fixed-rate timeline at `spec.rate_hz`.
///
/// The timeline covers only the span where every stream has data, and is cut
/// at every gap of any stream (see [`AlignSpec`] and [`OnGap`]). Within each
/// part a step uses only samples between the part's bounding gaps, so no
/// stream is ever interpolated across one of its own gaps. Pieces that give
/// fewer than 2 steps are listed in [`Alignment::dropped`].
///
/// # Errors
/// - [`Error::NoStreams`], [`Error::InvalidRate`], [`Error::InvalidMaxGap`]
///   for a bad call.
/// - [`Error::EmptyStream`], [`Error::Shape`], [`Error::NotIncreasing`],
///   [`Error::BadHole`] for a bad stream.
/// - [`Error::Gap`] for the earliest gap when `spec.on_gap` is [`OnGap::Error`].
/// - [`Error::NoOverlap`] when no instant is covered by all streams.
pub fn align(streams: &[StreamRef<'_>], spec: &AlignSpec) -> Result<Alignment> {
    validate_spec(streams, spec)?;
    for stream in streams {
        validate_stream(stream)?;
    }

    let mut gaps: Vec<Gap> = streams
        .iter()
        .flat_map(|s| {
            stream_breaks(s, spec.max_gap_ns)
                .into_iter()
                .map(move |b| gap_of(s, b))
        })
        .collect();
    sort_gaps(&mut gaps);
    if spec.on_gap == OnGap::Error
        && let Some(first) = gaps.first()
    {
        return Err(Error::Gap {
            stream: first.stream.clone(),
            origin_ns: streams
                .iter()
                .filter_map(|s| s.stamp_ns.first().copied())
                .min()
                .unwrap_or(0),
            after_ns: first.after_ns,
            before_ns: first.before_ns,
            cause: first.cause,
        });
    }

    let (window_start, window_end) = common_window(streams)?;
    let forbidden = merge_forbidden(&gaps);
    let width: usize = streams.iter().map(|s| s.width).sum();

    let mut out = Alignment {
        gaps,
        ..Alignment::default()
    };
    for (piece_start, piece_end) in pieces(window_start, window_end, &forbidden) {
        let steps = piece_window(streams, piece_start, piece_end)
            .map(|(t0, t_end)| step_stamps(t0, t_end, spec.rate_hz))
            .unwrap_or_default();
        if steps.len() < 2 {
            out.dropped.push(DroppedPart {
                start_ns: piece_start,
                end_ns: piece_end,
                steps: steps.len(),
            });
            continue;
        }
        out.parts.push(resample(streams, steps, width));
    }
    Ok(out)
}

fn validate_spec(streams: &[StreamRef<'_>], spec: &AlignSpec) -> Result<()> {
    if streams.is_empty() {
        return Err(Error::NoStreams);
    }
    let rate_hz = spec.rate_hz;
    if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= MAX_RATE_HZ) {
        return Err(Error::InvalidRate { rate_hz });
    }
    if spec.max_gap_ns <= 0 {
        return Err(Error::InvalidMaxGap {
            max_gap_ns: spec.max_gap_ns,
        });
    }
    Ok(())
}

fn validate_stream(stream: &StreamRef<'_>) -> Result<()> {
    let name = || stream.name.to_owned();
    let samples = stream.stamp_ns.len();
    if samples == 0 {
        return Err(Error::EmptyStream { stream: name() });
    }
    if samples.checked_mul(stream.width) != Some(stream.values.len()) {
        return Err(Error::Shape {
            stream: name(),
            samples,
            width: stream.width,
            values: stream.values.len(),
        });
    }
    if let Some(index) = stream.stamp_ns.windows(2).position(|p| p[1] <= p[0]) {
        return Err(Error::NotIncreasing {
            stream: name(),
            index: index + 1,
            prev_ns: stream.stamp_ns[index],
            next_ns: stream.stamp_ns[index + 1],
        });
    }
    if let Some(hole) = stream.holes.iter().find(|h| h.end_ns < h.start_ns) {
        return Err(Error::BadHole {
            stream: name(),
            start_ns: hole.start_ns,
            end_ns: hole.end_ns,
        });
    }
    Ok(())
}

/// `[latest first stamp, earliest last stamp]` over validated, non-empty streams.
fn common_window(streams: &[StreamRef<'_>]) -> Result<(i64, i64)> {
    let spans: Vec<StreamSpan> = streams
        .iter()
        .map(|s| StreamSpan {
            stream: s.name.to_owned(),
            first_ns: s.stamp_ns.first().copied().unwrap_or(i64::MAX),
            last_ns: s.stamp_ns.last().copied().unwrap_or(i64::MIN),
        })
        .collect();
    let start = spans.iter().map(|s| s.first_ns).max().unwrap_or(i64::MAX);
    let end = spans.iter().map(|s| s.last_ns).min().unwrap_or(i64::MIN);
    if start > end {
        return Err(Error::NoOverlap { spans });
    }
    Ok((start, end))
}

/// Part window of the piece `[start, end]`: the piece itself. Its bounds are
/// the global window's or a gap's edge samples, and no stream has a break
/// inside it, so every stream brackets every step of the piece; trimming to
/// each stream's samples inside the piece would drop up to one sample
/// interval of the slowest stream at each end for nothing. `None` when some
/// stream has no sample in the piece (it cannot then bracket it).
fn piece_window(streams: &[StreamRef<'_>], start: i64, end: i64) -> Option<(i64, i64)> {
    for stream in streams {
        samples_within(stream.stamp_ns, start, end)?;
    }
    (start <= end).then_some((start, end))
}

/// Interpolates every stream at `steps` into one part.
fn resample(streams: &[StreamRef<'_>], steps: Vec<i64>, width: usize) -> Part {
    let mut values = vec![0.0; steps.len() * width];
    let mut column = 0;
    for stream in streams {
        fill_stream(stream, &steps, &mut values, width, column);
        column += stream.width;
    }
    Part {
        stamp_ns: steps,
        width,
        values,
    }
}
