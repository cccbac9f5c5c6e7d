//! One recording in, aligned sequences out: port matching, parsing,
//! alignment, command encoding. Pure glue over the library crates.

use std::path::{Path, PathBuf};

use mtdata_align::{AlignSpec, GapCause, Hole, OnGap, Pick, PickSpec, StreamRef};
use mtdata_ingest::NumericStream;
use mtdata_ingest::yarp::{ParseOptions, ParseReport, Port, discover_ports};
use mtdata_vocab::encoder::Encoder;
use serde::Serialize;

use crate::camera::{frame_tracks, read_yarp_frames};
use crate::dataset::Sequence;
use crate::error::{Error, Result};
use crate::frames::{FrameShape, FrameTrack};
use crate::inspect::StreamSync;
use crate::layout::{AlignPolicy, ChannelLayout, GroupKind, port_glob};
use crate::sync_report::{SequenceSync, StreamTimes};

/// Settings of one ingest run, shared by all inputs.
#[derive(Debug, Clone)]
pub struct IngestOptions<'a> {
    /// The layout.
    pub layout: &'a ChannelLayout,
    /// Output rate (the layout's unless overridden).
    pub rate_hz: f64,
    /// What a gap does.
    pub on_gap: OnGap,
    /// Parser strictness.
    pub parse: ParseOptions,
    /// How commands become values (the vocab's table, or word vectors).
    pub encoder: &'a dyn Encoder,
    /// Unknown words in a command are errors.
    pub strict_words: bool,
    /// Image groups store each chosen frame's encoded bytes, not only its reference.
    pub embed_images: bool,
}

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
    /// Canonical verb and noun, when the layout encodes one.
    pub verb: Option<String>,
    /// Canonical noun.
    pub noun: Option<String>,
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
    /// A yarp port's stream with stamps `stamp_ns` and counters `seq`: what
    /// its parse report counted, and its sync figures.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn of_yarp(
        group: &str,
        port: String,
        path: PathBuf,
        width: usize,
        report: &ParseReport,
        stamp_ns: &[i64],
        seq: &[i64],
        max_gap_ns: i64,
    ) -> StreamSummary {
        StreamSummary {
            group: group.to_owned(),
            port,
            path,
            samples: stamp_ns.len(),
            width,
            stamp_columns: report.stamp_columns,
            skipped: report
                .skipped
                .iter()
                .map(|(l, p)| (*l, p.to_string()))
                .collect(),
            truncated_tail: report.truncated_tail,
            reordered: report.reordered,
            duplicates_dropped: report.duplicates_dropped,
            seq_jumps: report.seq_jumps,
            sync: StreamSync::of(stamp_ns, Some(seq), max_gap_ns),
            pick_max_offset_ms: None,
            frames: None,
        }
    }

    /// A bag topic's stream with stamps `stamp_ns`. Bags have no lines to
    /// skip and carry no sender counter to count drops by.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn of_bag(
        group: &str,
        topic: String,
        path: PathBuf,
        width: usize,
        reordered: usize,
        duplicates_dropped: usize,
        stamp_ns: &[i64],
        max_gap_ns: i64,
    ) -> StreamSummary {
        StreamSummary {
            group: group.to_owned(),
            port: topic,
            path,
            samples: stamp_ns.len(),
            width,
            stamp_columns: 1,
            skipped: Vec::new(),
            truncated_tail: None,
            reordered,
            duplicates_dropped,
            seq_jumps: 0,
            sync: StreamSync::of(stamp_ns, None, max_gap_ns),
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

/// The id of an input: its file or folder name.
pub fn input_name(input: &Path) -> String {
    // `.` or `..` have no name of their own; their canonical path does.
    let canonical = std::fs::canonicalize(input).ok();
    let path = canonical.as_deref().unwrap_or(input);
    path.file_name().map_or_else(
        || input.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// Converts one yarpdatadumper session.
pub fn ingest_yarp(
    input: &Path,
    command: Option<(String, String)>,
    options: &IngestOptions<'_>,
) -> Result<(Vec<Sequence>, InputSummary)> {
    let layout = options.layout;
    // Ports first: a missing or unreadable input is the error to show, not its missing command.
    let ports = discover_ports(input)?;
    let command = encode_command(input, command, options)?;
    let mut streams: Vec<NumericStream> = Vec::new();
    let mut summaries = Vec::new();
    let mut seqs: Vec<Vec<i64>> = Vec::new();
    let max_gap_ns = (layout.max_gap_s * 1e9).round() as i64;
    for group in layout.joint_groups() {
        let port = match_port(input, &ports, group)?;
        let (mut stream, log) = port.read_stream(&options.parse)?;
        if stream.width < group.channels.len() {
            return Err(Error::TooFewValues {
                path: port.data_path(),
                group: group.name.clone(),
                width: stream.width,
                needed: group.channels.len(),
            });
        }
        summaries.push(StreamSummary::of_yarp(
            &group.name,
            stream.source.clone(),
            port.data_path(),
            stream.width,
            &log.report,
            &stream.stamp_ns,
            &log.seq,
            max_gap_ns,
        ));
        stream.truncate_width(group.channels.len());
        streams.push(stream);
        seqs.push(log.seq);
    }
    let mut images = Vec::new();
    let mut image_streams = Vec::new();
    for group in layout.image_groups() {
        let port = match_port(input, &ports, group)?;
        let (image, stream, summary) = read_yarp_frames(port, group, options, max_gap_ns)?;
        summaries.push(summary);
        image_streams.push(stream);
        seqs.push(image.seq.clone());
        images.push(image);
    }
    let (parts, gaps, dropped, picked) = align_streams(input, &streams, &image_streams, options)?;
    for (summary, offset) in summaries.iter_mut().zip(picked) {
        summary.pick_max_offset_ms = offset.map(|ns| ns as f64 / 1e6);
    }
    let tracks = frame_tracks(input, &parts, &images)?;
    let sequences = part_sequences(&input_name(input), layout, &parts, tracks, |_| {
        command.as_ref()
    });
    let all: Vec<&NumericStream> = streams.iter().chain(&image_streams).collect();
    let seq_of = |i: usize| seqs.get(i).map(Vec::as_slice);
    let times = stream_times(layout, &summaries, &all, &seq_of);
    let mut sequence_summaries = sequence_summaries(&sequences);
    for (summary, part) in sequence_summaries.iter_mut().zip(&parts) {
        summary.streams = crate::sync_report::report(&part.stamp_ns, &times, max_gap_ns);
    }
    let summary = InputSummary {
        input: input.to_path_buf(),
        reader: None,
        command,
        streams: summaries,
        gaps,
        dropped_parts: dropped,
        sequences: sequence_summaries,
    };
    Ok((sequences, summary))
}

/// What the sync report needs of each stream: `streams` are the joint
/// groups' then the image groups' (as `summaries` are), `seq_of(i)` the
/// counters of stream i where the format has them.
pub(crate) fn stream_times<'a>(
    layout: &ChannelLayout,
    summaries: &'a [StreamSummary],
    streams: &[&'a NumericStream],
    seq_of: &dyn Fn(usize) -> Option<&'a [i64]>,
) -> Vec<StreamTimes<'a>> {
    let groups: Vec<&crate::layout::Group> =
        layout.joint_groups().chain(layout.image_groups()).collect();
    summaries
        .iter()
        .zip(streams)
        .zip(&groups)
        .enumerate()
        .map(|(i, ((summary, stream), group))| StreamTimes {
            group: &summary.group,
            port: &summary.port,
            stamp_ns: &stream.stamp_ns,
            seq: seq_of(i),
            pick: pick_spec(group, layout),
        })
        .collect()
}

/// The summary line of each sequence written (their sync reports are
/// filled in by the caller, which has the streams).
pub(crate) fn sequence_summaries(sequences: &[Sequence]) -> Vec<SequenceSummary> {
    sequences
        .iter()
        .map(|s| SequenceSummary {
            id: s.id.clone(),
            steps: s.len(),
            duration_s: s.duration_s(),
            streams: Vec::new(),
        })
        .collect()
}

pub(crate) fn encode_command(
    input: &Path,
    command: Option<(String, String)>,
    options: &IngestOptions<'_>,
) -> Result<Option<CommandSummary>> {
    let needs = options.layout.command_group().is_some();
    let Some((text, origin)) = command else {
        return if needs {
            Err(Error::NoCommand {
                input: input.to_path_buf(),
            })
        } else {
            Ok(None)
        };
    };
    if !needs {
        return Ok(Some(CommandSummary {
            text,
            origin,
            verb: None,
            noun: None,
            values: Vec::new(),
            ignored: Vec::new(),
        }));
    }
    let (e, values) = options
        .encoder
        .encode(&text, options.strict_words)
        .map_err(|error| Error::Command {
            input: input.to_path_buf(),
            error: Box::new(error),
            hint: String::new(),
        })?;
    Ok(Some(CommandSummary {
        text,
        origin,
        verb: Some(e.verb),
        noun: Some(e.noun),
        values,
        ignored: e.ignored,
    }))
}

pub(crate) fn match_port<'p>(
    input: &Path,
    ports: &'p [Port],
    group: &crate::layout::Group,
) -> Result<&'p Port> {
    let Some(glob_text) = group.yarp_port.clone() else {
        return Err(Error::Layout {
            source_name: group.name.clone(),
            problem: "this group has no yarp_port, which a yarpdatadumper session needs (ros_topic is for ROS bags)".into(),
        });
    };
    let glob = port_glob(&glob_text).map_err(|e| Error::Layout {
        source_name: group.name.clone(),
        problem: e.to_string(),
    })?;
    let matches: Vec<&Port> = ports
        .iter()
        .filter(|p| p.name().is_some_and(|n| glob.is_match(n)))
        .collect();
    match matches.as_slice() {
        [one] => Ok(one),
        [] => Err(Error::MissingPort {
            input: input.to_path_buf(),
            group: group.name.clone(),
            glob: glob_text,
            found: cut(ports
                .iter()
                .map(|p| {
                    format!(
                        "{} ({}, {})",
                        p.name().unwrap_or("<no port in info.log>"),
                        p.rel,
                        p.info.data_type
                    )
                })
                .collect::<Vec<_>>()),
        }),
        many => Err(Error::AmbiguousPort {
            input: input.to_path_buf(),
            group: group.name.clone(),
            glob: glob_text,
            matches: cut(many
                .iter()
                .map(|p| format!("{} ({})", p.name().unwrap_or_default(), p.rel))
                .collect::<Vec<_>>()),
        }),
    }
}

/// A list for a message: at most ten items and how many more.
fn cut(items: Vec<String>) -> String {
    mtdata_output::message::list(&items, mtdata_output::message::LIST_MAX)
}

/// The parts, the gaps, the dropped pieces, and for each stream the
/// largest step-to-sample distance when it is picked (ns; `None`: linear).
type Aligned = (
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
    let groups: Vec<&crate::layout::Group> =
        layout.joint_groups().chain(layout.image_groups()).collect();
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
pub(crate) fn pick_spec(group: &crate::layout::Group, layout: &ChannelLayout) -> Option<PickSpec> {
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

/// One sequence per aligned part: named `name`, or `name#1`, `name#2`, ...
/// when gaps split the recording, with part k's command `command_of(k)`
/// and its frame tracks `tracks[k]` (none for a joint-only layout).
pub(crate) fn part_sequences<'c>(
    name: &str,
    layout: &ChannelLayout,
    parts: &[mtdata_align::Part],
    tracks: Vec<Vec<FrameTrack>>,
    command_of: impl Fn(usize) -> Option<&'c CommandSummary>,
) -> Vec<Sequence> {
    let mut tracks = tracks.into_iter();
    parts
        .iter()
        .enumerate()
        .map(|(k, part)| {
            let command = command_of(k);
            let values = command.map(|c| c.values.clone()).unwrap_or_default();
            Sequence {
                id: if parts.len() > 1 {
                    format!("{name}#{}", k + 1)
                } else {
                    name.to_string()
                },
                command: command.map(|c| c.text.clone()),
                stamp_ns: part.stamp_ns.clone(),
                values: interleave(layout, part, &values),
                frames: tracks.next().unwrap_or_default(),
            }
        })
        .collect()
}

/// Lays one part's stream values and the constant command values out in
/// layout column order.
pub(crate) fn interleave(
    layout: &ChannelLayout,
    part: &mtdata_align::Part,
    command: &[f64],
) -> Vec<f64> {
    let width: usize = layout.groups.iter().map(|g| g.channels.len()).sum();
    let mut values = Vec::with_capacity(part.len() * width);
    for step in 0..part.len() {
        let row = part.row(step);
        let mut offset = 0;
        for group in &layout.groups {
            let n = group.channels.len();
            match group.kind {
                GroupKind::Command => {
                    values.extend((0..n).map(|i| command.get(i).copied().unwrap_or(f64::NAN)))
                }
                GroupKind::Joints => {
                    values.extend_from_slice(&row[offset..offset + n]);
                    offset += n;
                }
                // Frames are kept in the sequence's tracks, not its values.
                GroupKind::Image => {}
            }
        }
    }
    values
}
