//! One ROS recording in, aligned sequences out: the layout's `ros_topic`s
//! are read (natively for MCAP, else through rosbags), joints picked by
//! name, streams aligned exactly as for yarp sessions, and the command taken
//! from the given command or manifest, or the command group's
//! `std_msgs/String` topic. Image topics' messages are checked as frames;
//! the streams then go to the [assembly](crate::assembly).

use std::path::Path;

use mtdata_ingest::NumericStream;
use mtdata_ingest::ros::{self, BagRequest, ReaderChoice, StampSource};

use crate::assembly::images::{ImageStream, image_parts, no_frames};
use crate::assembly::{
    CommandSummary, IngestOptions, InputSummary, SourceStreams, StreamSummary, assemble,
    encode_command, input_name,
};
use crate::dataset::Sequence;
use crate::error::{Error, Result};
use crate::frames::{FrameData, FrameSource, check_frames, raw_pixels};
use crate::layout::{Group, RosPick};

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
    let mut read = SourceStreams {
        joints: Vec::new(),
        images: Vec::new(),
        image_stamps: Vec::new(),
        summaries: Vec::new(),
        seqs: Vec::new(),
    };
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
        read.summaries.push(StreamSummary {
            reordered: selected.reordered,
            duplicates_dropped: selected.duplicates_dropped,
            ..StreamSummary::new(
                &group.name,
                topic,
                input.to_path_buf(),
                batch.name_sets.first().map_or(0, Vec::len),
                &stream.stamp_ns,
                None,
                max_gap_ns,
            )
        });
        read.joints.push(stream);
        // Bags carry no sender counters.
        read.seqs.push(None);
    }
    for group in layout.image_groups() {
        let topic = group.ros_topic.clone().unwrap_or_default();
        let Some(batch) = data.images.iter().find(|i| i.topic == topic) else {
            continue;
        };
        let (image, stream, summary) =
            bag_frames(input, batch, group, options, ros_options, max_gap_ns)?;
        read.summaries.push(summary);
        read.image_stamps.push(stream);
        read.seqs.push(None);
        read.images.push(image);
    }
    // One command per part: the same one, unless picked per part from the topic.
    let commands = |parts: &[mtdata_align::Part]| -> Result<Vec<Option<CommandSummary>>> {
        let mut commands = Vec::with_capacity(parts.len());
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
                for part in parts {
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
        Ok(commands)
    };
    let reader = Some(data.reader.clone());
    assemble(input, &bag_name(input), read, options, reader, commands)
}

/// An image topic's frames in stamp order, checked (and with
/// `embed_images` encoded): the stream to pick from, its stamps as an
/// alignment stream without values, and its summary. A frame's reference
/// is `topic#index`, its place in the topic in log-time order.
fn bag_frames(
    input: &Path,
    batch: &ros::Images,
    group: &Group,
    options: &IngestOptions<'_>,
    ros_options: &RosOptions,
    max_gap_ns: i64,
) -> Result<(ImageStream, NumericStream, StreamSummary)> {
    let stamps = match ros_options.stamp {
        StampSource::Header => &batch.header_ns,
        StampSource::Log => &batch.log_ns,
    };
    // Stamp order; of frames with one stamp, the last in the topic is kept.
    let mut order: Vec<usize> = (0..stamps.len()).collect();
    order.sort_by_key(|&i| stamps[i]);
    let reordered = order.iter().enumerate().filter(|(k, i)| *k != **i).count();
    let before = order.len();
    order.reverse();
    order.dedup_by_key(|i| stamps[*i]);
    order.reverse();
    let duplicates_dropped = before - order.len();
    let mut decoded = Vec::with_capacity(order.len());
    for &i in &order {
        let frame = &batch.frames[i];
        let reference = format!("{}#{i}", batch.topic);
        let named_at = format!("{} message {i} of {}", input.display(), batch.topic);
        let data = match &frame.raw {
            Some(raw) => match raw_pixels(raw, &frame.data) {
                Ok(img) => FrameData::Raw(img),
                Err(problem) if options.parse.lenient => FrameData::Invalid(problem),
                Err(problem) => {
                    return Err(Error::Frame {
                        frame: reference,
                        named_at,
                        problem,
                    });
                }
            },
            None => FrameData::Encoded(&frame.data),
        };
        decoded.push(FrameSource {
            reference,
            named_at,
            data,
        });
    }
    let sorted: Vec<i64> = order.iter().map(|&i| stamps[i]).collect();
    let frames = check_frames(
        &sorted,
        decoded.into_iter(),
        options.embed_images,
        options.parse.lenient,
        group.features,
    )?;
    if frames.stamp_ns.is_empty() {
        return Err(no_frames(
            format!("{} ({})", input.display(), batch.topic),
            &frames,
        ));
    }
    let (image, stream, frames_summary) = image_parts(
        group,
        frames,
        Vec::new(),
        &batch.topic,
        Vec::new(),
        options,
        max_gap_ns,
    );
    let summary = StreamSummary {
        frames: Some(frames_summary),
        reordered,
        duplicates_dropped,
        ..StreamSummary::new(
            &group.name,
            batch.topic.clone(),
            input.to_path_buf(),
            0,
            &stream.stamp_ns,
            None,
            max_gap_ns,
        )
    };
    Ok((image, stream, summary))
}
