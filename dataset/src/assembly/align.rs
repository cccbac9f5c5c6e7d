//! Streams onto the fixed-rate grid: linear groups resampled by
//! `mtdata-align`, picked groups (`nearest`, `previous`, and every image
//! group) given the whole sample chosen at each step, and the gaps and
//! dropped parts reported in the recording's own seconds.

use std::path::Path;

use mtdata_align::{AlignSpec, GapCause, Hole, OnGap, Pick, PickSpec, StreamRef};
use mtdata_ingest::NumericStream;

use super::IngestOptions;
use super::summary::{DroppedSummary, GapSummary};
use crate::error::{Error, Result};
use crate::layout::{AlignPolicy, ChannelLayout, Group};

/// The parts, the gaps, the dropped pieces, and for each stream the
/// largest step-to-sample distance when it is picked (ns; `None`: linear).
pub(crate) type Aligned = (
    Vec<mtdata_align::Part>,
    Vec<GapSummary>,
    Vec<DroppedSummary>,
    Vec<Option<u64>>,
);

/// Aligns the streams (the layout's joint groups, in order), then picks
/// the image groups' frames (`frames`, streams without values, in layout
/// order) at the steps. The frames do not move the steps: a joint column
/// is the same with a camera as without, and a step with no frame within
/// its group's tolerance is a gap. An input whose every part is too short
/// is an error.
pub fn align_streams(
    input: &Path,
    streams: &[NumericStream],
    frames: &[NumericStream],
    options: &IngestOptions<'_>,
) -> Result<Aligned> {
    let holes: Vec<Vec<Hole>> = streams
        .iter()
        .map(|s| {
            s.holes_ns
                .iter()
                .map(|&(start_ns, end_ns)| Hole { start_ns, end_ns })
                .collect()
        })
        .collect();
    let refs: Vec<StreamRef<'_>> = streams
        .iter()
        .zip(&holes)
        .map(|(s, h)| StreamRef {
            name: &s.source,
            stamp_ns: &s.stamp_ns,
            width: s.width,
            values: &s.values,
            holes: h,
        })
        .collect();
    let spec = AlignSpec {
        rate_hz: options.rate_hz,
        max_gap_ns: (options.layout.max_gap_s * 1e9).round() as i64,
        on_gap: options.on_gap,
    };
    let mut alignment = mtdata_align::align(&refs, &spec).map_err(|error| Error::Align {
        input: input.to_path_buf(),
        error,
    })?;
    let all: Vec<&NumericStream> = streams.iter().chain(frames).collect();
    let picked = pick_groups(input, &all, options, &mut alignment)?;
    let seconds = |ns: i64| ns as f64 / 1e9;
    // Where the recording starts: its earliest sample, of any stream.
    let origin_ns = streams
        .iter()
        .filter_map(|s| s.stamp_ns.first().copied())
        .min()
        .unwrap_or(0);
    let since = |ns: i64| seconds(ns - origin_ns);
    let gaps = alignment
        .gaps
        .iter()
        .map(|g| GapSummary {
            stream: g.stream.clone(),
            after_s: seconds(g.after_ns),
            after_session_s: since(g.after_ns),
            duration_s: seconds(g.before_ns - g.after_ns),
            cause: match g.cause {
                GapCause::Hole => "disconnect",
                GapCause::Spacing => "spacing",
            },
        })
        .collect();
    let dropped: Vec<DroppedSummary> = alignment
        .dropped
        .iter()
        .map(|d| DroppedSummary {
            start_s: seconds(d.start_ns),
            end_s: seconds(d.end_ns),
            start_session_s: since(d.start_ns),
            end_session_s: since(d.end_ns),
            steps: d.steps,
        })
        .collect();
    if alignment.parts.is_empty() {
        let detail = format!(
            "{} part(s) shorter than 2 steps at {} Hz",
            dropped.len(),
            options.rate_hz
        );
        return Err(Error::NothingLeft {
            input: input.to_path_buf(),
            detail,
        });
    }
    Ok((alignment.parts, gaps, dropped, picked))
}

/// Replaces the interpolated values of every `nearest` / `previous` group
/// (streams follow `layout.joint_groups()`, then `layout.image_groups()`,
/// whose streams have no values) by the whole sample it picks at
/// each step. A step without a sample within the tolerance is a gap: the
/// part is split there, or, with `--on-gap error`, the ingest fails naming
/// the stream, the step and the nearest sample. Linear groups keep their
/// values bit for bit.
fn pick_groups(
    input: &Path,
    streams: &[&NumericStream],
    options: &IngestOptions<'_>,
    alignment: &mut mtdata_align::Alignment,
) -> Result<Vec<Option<u64>>> {
    let layout = options.layout;
    let groups: Vec<&Group> = layout.joint_groups().chain(layout.image_groups()).collect();
    let mut picked = Vec::new();
    let mut column = 0;
    for (i, (stream, group)) in streams.iter().zip(&groups).enumerate() {
        if let Some(spec) = pick_spec(group, layout) {
            picked.push((i, stream, column, spec));
        }
        column += stream.width;
    }
    let mut max_offset: Vec<Option<u64>> = vec![None; streams.len()];
    if picked.is_empty() {
        return Ok(max_offset);
    }
    let mut parts = Vec::new();
    for mut part in std::mem::take(&mut alignment.parts) {
        let mut missed = vec![false; part.len()];
        // |step - chosen sample| per picked stream, for the steps kept.
        let mut offsets: Vec<(usize, Vec<u64>)> = Vec::new();
        for (i, stream, column, spec) in &picked {
            let chosen = mtdata_align::pick(&stream.stamp_ns, &part.stamp_ns, spec);
            if options.on_gap == OnGap::Error {
                mtdata_align::first_miss(
                    &stream.source,
                    &stream.stamp_ns,
                    &part.stamp_ns,
                    &chosen,
                    spec.tolerance_ns,
                )
                .map_err(|error| Error::Align {
                    input: input.to_path_buf(),
                    error,
                })?;
            }
            let w = stream.width;
            offsets.push((
                *i,
                chosen
                    .iter()
                    .map(|c| c.map_or(0, |c| c.offset_ns.unsigned_abs()))
                    .collect(),
            ));
            for (k, c) in chosen.iter().enumerate() {
                match c {
                    Some(c) => {
                        let at = k * part.width + column;
                        part.values[at..at + w]
                            .copy_from_slice(&stream.values[c.index * w..(c.index + 1) * w]);
                    }
                    None => missed[k] = true,
                }
            }
        }
        for (i, off) in offsets {
            let kept_max = off
                .iter()
                .zip(&missed)
                .filter(|(_, m)| !**m)
                .map(|(o, _)| *o)
                .max();
            max_offset[i] = max_offset[i].max(kept_max);
        }
        let (kept, dropped) = mtdata_align::split_at_misses(&part, &missed);
        parts.extend(kept);
        alignment.dropped.extend(dropped);
    }
    alignment.parts = parts;
    alignment.dropped.sort_by_key(|d| d.start_ns);
    Ok(max_offset)
}

/// How a group's samples are picked at the steps; `None` for a linear group.
pub(crate) fn pick_spec(group: &Group, layout: &ChannelLayout) -> Option<PickSpec> {
    let pick = match group.align() {
        AlignPolicy::Linear => return None,
        AlignPolicy::Nearest => Pick::Nearest,
        AlignPolicy::Previous => Pick::Previous,
    };
    let tolerance_s = group.tolerance_s.unwrap_or(layout.max_gap_s);
    Some(PickSpec {
        pick,
        tolerance_ns: (tolerance_s * 1e9).round() as i64,
    })
}
