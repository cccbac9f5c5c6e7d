//! One ROS recording in, aligned sequences out: the layout's `ros_topic`s
//! are read (natively for MCAP, else through rosbags), joints picked by
//! name, streams aligned exactly as for yarp sessions, and the command taken
//! from the given command or manifest, or the command group's
//! `std_msgs/String` topic.

use std::path::Path;

use mtdata_ingest::NumericStream;
use mtdata_ingest::ros::{self, BagRequest, ReaderChoice, StampSource};

use crate::camera::{bag_frames, frame_tracks};
use crate::dataset::Sequence;
use crate::error::{Error, Result};
use crate::layout::RosPick;
use crate::yarp_session::{
    CommandSummary, IngestOptions, InputSummary, StreamSummary, align_streams, encode_command,
    input_name, part_sequences, sequence_summaries, stream_times,
};

/// ROS-specific settings of an ingest run.
#[derive(Debug, Clone, Copy, Default)]
pub struct RosOptions {
    /// Native MCAP or rosbags.
    pub reader: ReaderChoice,
    /// `header.stamp` or the log time.
    pub stamp: StampSource,
}

/// The sequence id of a bag: its file name without the extension (so
/// `demo.bag`, `demo.db3`, `demo.mcap` and a `demo/` folder agree).
pub fn bag_name(input: &Path) -> String {
    // A bag folder's metadata.yaml stands for its folder.
    let input = ros::bag_root(input);
    if input.is_file()
        && let Some(stem) = input.file_stem()
    {
        return stem.to_string_lossy().into_owned();
    }
    input_name(input)
}

/// Converts one ROS recording (see [`mtdata_ingest::ros::bag_kind`]).
pub fn ingest_ros(
    input: &Path,
    command: Option<(String, String)>,
    options: &IngestOptions<'_>,
    ros_options: &RosOptions,
) -> Result<(Vec<Sequence>, InputSummary)> {
    let layout = options.layout;
    let mut request = BagRequest::default();
    for group in layout.joint_groups() {
        let Some(topic) = &group.ros_topic else {
            return Err(Error::Layout {
                source_name: layout.source.clone(),
                problem: format!(
                    "joint group `{}` has no ros_topic, which a ROS bag needs",
                    group.name
                ),
            });
        };
        if !request.joint_topics.contains(topic) {
            request.joint_topics.push(topic.clone());
        }
    }
    for group in layout.image_groups() {
        let Some(topic) = &group.ros_topic else {
            return Err(Error::Layout {
                source_name: layout.source.clone(),
                problem: format!(
                    "image group `{}` has no ros_topic, which a ROS bag needs",
                    group.name
                ),
            });
        };
        if !request.image_topics.contains(topic) {
            request.image_topics.push(topic.clone());
        }
    }
    // An explicit --command or manifest row wins over the recorded one.
    let command_group = layout.command_group();
    let command_topic = match (&command, command_group) {
        (None, Some(g)) => g.ros_topic.clone(),
        _ => None,
    };
    if let Some(topic) = &command_topic {
        request.string_topics.push(topic.clone());
    }
    let data = ros::read(input, &request, ros_options.reader)?;
    let max_gap_ns = (layout.max_gap_s * 1e9).round() as i64;
    let mut streams: Vec<NumericStream> = Vec::new();
    let mut summaries = Vec::new();
    for group in layout.joint_groups() {
        let topic = group.ros_topic.clone().unwrap_or_default();
        let Some(batch) = data.joints.iter().find(|j| j.topic == topic) else {
            continue;
        };
        let selected = batch.select_counted(
            group.joint_names(),
            ros_options.stamp,
            options.parse.lenient,
            input,
        )?;
        let stream = selected.stream;
        summaries.push(StreamSummary::of_bag(
            &group.name,
            topic,
            input.to_path_buf(),
            batch.name_sets.first().map_or(0, Vec::len),
            selected.reordered,
            selected.duplicates_dropped,
            &stream.stamp_ns,
            max_gap_ns,
        ));
        streams.push(stream);
    }
    let mut images = Vec::new();
    let mut image_streams = Vec::new();
    for group in layout.image_groups() {
        let topic = group.ros_topic.clone().unwrap_or_default();
        let Some(batch) = data.images.iter().find(|i| i.topic == topic) else {
            continue;
        };
        let (image, stream, summary) =
            bag_frames(input, batch, group, options, ros_options, max_gap_ns)?;
        summaries.push(summary);
        image_streams.push(stream);
        images.push(image);
    }
    let (parts, gaps, dropped, picked) = align_streams(input, &streams, &image_streams, options)?;
    for (summary, offset) in summaries.iter_mut().zip(picked) {
        summary.pick_max_offset_ms = offset.map(|ns| ns as f64 / 1e6);
    }
    // One command per part: the same one, unless picked per part from the topic.
    let mut commands: Vec<Option<CommandSummary>> = Vec::with_capacity(parts.len());
    match (&command_topic, data.strings.first()) {
        (Some(topic), Some(texts)) => {
            if texts.texts.is_empty() {
                return Err(Error::Ingest(mtdata_ingest::Error::RosTopic {
                    path: input.to_path_buf(),
                    topic: topic.clone(),
                    problem: "the command topic has no messages; give the command with setting `command=TEXT`".into(),
                }));
            }
            let pick = command_group.map_or(RosPick::First, |g| g.ros_pick);
            for part in &parts {
                let start = part.stamp_ns.first().copied().unwrap_or(0);
                let index = match pick {
                    RosPick::First => 0,
                    RosPick::Nearest => texts
                        .log_ns
                        .iter()
                        .enumerate()
                        .min_by_key(|(_, t)| t.abs_diff(start))
                        .map_or(0, |(i, _)| i),
                };
                let (Some(text), Some(t)) = (texts.texts.get(index), texts.log_ns.get(index))
                else {
                    continue;
                };
                let origin = format!("{topic} message {index} at {:.6} s", *t as f64 * 1e-9);
                commands.push(encode_command(
                    input,
                    Some((text.trim().to_string(), origin)),
                    options,
                )?);
            }
        }
        _ => {
            let one = encode_command(input, command, options)?;
            commands.resize(parts.len(), one);
        }
    }
    let tracks = frame_tracks(input, &parts, &images)?;
    let sequences = part_sequences(&bag_name(input), layout, &parts, tracks, |k| {
        commands.get(k).and_then(Option::as_ref)
    });
    // Bags carry no sender counters.
    let all: Vec<&NumericStream> = streams.iter().chain(&image_streams).collect();
    let times = stream_times(layout, &summaries, &all, &|_| None);
    let mut sequence_summaries = sequence_summaries(&sequences);
    for (summary, part) in sequence_summaries.iter_mut().zip(&parts) {
        summary.streams = crate::sync_report::report(&part.stamp_ns, &times, max_gap_ns);
    }
    let summary = InputSummary {
        input: input.to_path_buf(),
        reader: Some(data.reader),
        command: commands.into_iter().next().flatten(),
        streams: summaries,
        gaps,
        dropped_parts: dropped,
        sequences: sequence_summaries,
    };
    Ok((sequences, summary))
}
