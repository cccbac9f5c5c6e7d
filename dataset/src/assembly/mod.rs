//! One assembly for every source: streams in, sequences out.
//!
//! A source (a yarp session in [`crate::yarp_session`], a ROS recording in
//! [`crate::ros_bag`], an array dataset) turns its
//! bytes into [`SourceStreams`]: one numeric stream per joint group and one
//! stream of checked frames per image group, in layout order, with their
//! summaries. Everything after that is here and is the same for every
//! source: alignment onto the fixed-rate grid and the picked groups
//! ([`align`]), frame tracks ([`images`]), the command's encoding, the
//! layout's column order, and the summaries and sync reports. Sources import
//! the parsers below them and this module, never each other.

mod align;
pub(crate) mod images;
mod summary;

use std::path::Path;

use mtdata_align::{OnGap, Part};
use mtdata_ingest::NumericStream;
use mtdata_ingest::yarp::ParseOptions;
use mtdata_vocab::encoder::Encoder;

use crate::dataset::Sequence;
use crate::error::{Error, Result};
use crate::layout::{ChannelLayout, GroupKind};
use crate::sync_report::StreamTimes;

pub use align::align_streams;
pub(crate) use align::pick_spec;
pub(crate) use images::{ImageStream, PartFrames};
pub use summary::{
    CommandSummary, DroppedSummary, FrameSummary, GapSummary, InputSummary, SequenceSummary,
    StreamSummary,
};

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

/// What a source read from one input, in layout order: the joint groups'
/// streams, then the image groups'.
pub(crate) struct SourceStreams {
    /// The joint groups' streams, each cut to its group's channels.
    pub joints: Vec<NumericStream>,
    /// The image groups' checked frames, to pick from.
    pub images: Vec<ImageStream>,
    /// The image groups' stamps, as streams without values.
    pub image_stamps: Vec<NumericStream>,
    /// One summary per stream: joints, then images.
    pub summaries: Vec<StreamSummary>,
    /// Each stream's sender counters, where the format has them.
    pub seqs: Vec<Option<Vec<i64>>>,
}

/// The sequences of one input whose streams a source has read: aligned at
/// the run's rate, with picked groups and frame tracks, named `name` (or
/// `name#k` when gaps split it), part k's command `commands(parts)[k]`, and
/// the input's summary (`reader`: which reader read it, for ROS bags).
pub(crate) fn assemble(
    input: &Path,
    name: &str,
    read: SourceStreams,
    options: &IngestOptions<'_>,
    reader: Option<String>,
    commands: impl FnOnce(&[Part]) -> Result<Vec<Option<CommandSummary>>>,
) -> Result<(Vec<Sequence>, InputSummary)> {
    let SourceStreams {
        joints,
        images,
        image_stamps,
        mut summaries,
        seqs,
    } = read;
    let layout = options.layout;
    let max_gap_ns = (layout.max_gap_s * 1e9).round() as i64;
    let (parts, gaps, dropped, picked) = align_streams(input, &joints, &image_stamps, options)?;
    for (summary, offset) in summaries.iter_mut().zip(picked) {
        summary.pick_max_offset_ms = offset.map(|ns| ns as f64 / 1e6);
    }
    let commands = commands(&parts)?;
    let frames = images::frame_tracks(input, &parts, &images)?;
    let sequences = part_sequences(name, layout, &parts, frames, |k| {
        commands.get(k).and_then(Option::as_ref)
    });
    let all: Vec<&NumericStream> = joints.iter().chain(&image_stamps).collect();
    let seq_of = |i: usize| seqs.get(i).and_then(Option::as_deref);
    let times = stream_times(layout, &summaries, &all, &seq_of);
    let mut sequence_summaries = sequence_summaries(&sequences);
    for (summary, part) in sequence_summaries.iter_mut().zip(&parts) {
        summary.streams = crate::sync_report::report(&part.stamp_ns, &times, max_gap_ns);
    }
    let summary = InputSummary {
        input: input.to_path_buf(),
        reader,
        command: commands.into_iter().next().flatten(),
        streams: summaries,
        gaps,
        dropped_parts: dropped,
        sequences: sequence_summaries,
    };
    Ok((sequences, summary))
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
            words: Vec::new(),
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
        words: e.words.into_iter().map(|w| w.phrase).collect(),
        values,
        ignored: e.ignored,
    }))
}

/// One sequence per aligned part: named `name`, or `name#1`, `name#2`, ...
/// when gaps split the recording, with part k's command `command_of(k)`
/// and its frames `frames[k]` (none for a joint-only layout).
pub(crate) fn part_sequences<'c>(
    name: &str,
    layout: &ChannelLayout,
    parts: &[mtdata_align::Part],
    frames: Vec<PartFrames>,
    command_of: impl Fn(usize) -> Option<&'c CommandSummary>,
) -> Vec<Sequence> {
    let mut frames = frames.into_iter();
    parts
        .iter()
        .enumerate()
        .map(|(k, part)| {
            let command = command_of(k);
            let values = command.map(|c| c.values.clone()).unwrap_or_default();
            let frames_k = frames.next().unwrap_or_default();
            Sequence {
                id: if parts.len() > 1 {
                    format!("{name}#{}", k + 1)
                } else {
                    name.to_string()
                },
                command: command.map(|c| c.text.clone()),
                split: None,
                stamp_ns: part.stamp_ns.clone(),
                values: interleave(layout, part, &values, &frames_k.features),
                frames: frames_k.tracks,
            }
        })
        .collect()
}

/// Lays one part's stream values, the constant command values and the
/// image groups' feature values (`features[g]`: `steps x n` for image group
/// g, empty without features) out in layout column order.
pub(crate) fn interleave(
    layout: &ChannelLayout,
    part: &mtdata_align::Part,
    command: &[f64],
    features: &[Vec<f64>],
) -> Vec<f64> {
    let width: usize = layout.groups.iter().map(|g| g.channels.len()).sum();
    let mut values = Vec::with_capacity(part.len() * width);
    for step in 0..part.len() {
        let row = part.row(step);
        let mut offset = 0;
        let mut image = 0;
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
                // Frames are kept in the sequence's tracks; their features
                // (when the group has them) are its channels.
                GroupKind::Image => {
                    let f = features.get(image).map_or(&[][..], Vec::as_slice);
                    match f.get(step * n..(step + 1) * n) {
                        Some(cells) if n > 0 => values.extend_from_slice(cells),
                        _ => values.extend((0..n).map(|_| f64::NAN)),
                    }
                    image += 1;
                }
            }
        }
    }
    values
}
