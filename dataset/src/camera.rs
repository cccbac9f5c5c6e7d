//! Image groups at ingest: a yarp image port's frame files, or a ROS image
//! topic's messages, checked (see [`crate::frames`]) and made into a stream
//! to pick frames from, and the per-step tracks of the frames picked.

use std::path::Path;

use mtdata_align::{Pick, PickSpec};
use mtdata_ingest::NumericStream;
use mtdata_ingest::ros::{self, StampSource};
use mtdata_ingest::yarp::{Port, Samples};

use crate::error::{Error, Result};
use crate::frames::{FrameData, FrameSource, FrameStream, FrameTrack, check_frames, frame_file};
use crate::layout::Group;
use crate::ros_bag::RosOptions;
use crate::yarp_session::{FrameSummary, IngestOptions, StreamSummary, pick_spec};

/// An image group's stream, ready for alignment and picking.
pub(crate) struct ImageStream {
    /// The layout group.
    pub group: String,
    /// The frames kept.
    pub frames: FrameStream,
    /// How its frames are picked.
    pub spec: PickSpec,
    /// The sender's counters of the frames kept (`-1`: none), where the format has them.
    pub seq: Vec<i64>,
}

/// A yarp image port read and its frames checked: the stream to pick from,
/// its stamps as an alignment stream with no values, and its summary.
pub(crate) fn read_yarp_frames(
    port: &Port,
    group: &Group,
    options: &IngestOptions<'_>,
    max_gap_ns: i64,
) -> Result<(ImageStream, NumericStream, StreamSummary)> {
    let log = port.read_data(&options.parse)?;
    let data_log = port.data_path();
    let Samples::Frames { files, .. } = &log.samples else {
        return Err(Error::Layout {
            source_name: options.layout.source.clone(),
            problem: format!(
                "image group `{}` matches port {} ({}), whose info.log type is `{}`, not an image; point its yarp_port at a camera port",
                group.name,
                port.name().unwrap_or_default(),
                port.rel,
                port.info.data_type
            ),
        });
    };
    if log.is_empty() {
        return Err(mtdata_ingest::Error::Empty {
            path: data_log,
            lines: log.report.lines,
        }
        .into());
    }
    // Sample k is on line k + 1 unless lenient parsing dropped or moved lines.
    let report = &log.report;
    let exact = report.skipped.is_empty()
        && report.reordered == 0
        && report.duplicates_dropped == 0
        && report.lines == log.len();
    let at = |k: usize| {
        if exact {
            format!("line {}", k + 1)
        } else {
            format!("sample {}", k + 1)
        }
    };
    let mut sources = Vec::with_capacity(files.len());
    for (k, name) in files.iter().enumerate() {
        let path = frame_file(&port.dir, name).map_err(|problem| Error::FramePath {
            data_log: data_log.clone(),
            named_at: at(k),
            problem,
        })?;
        let reference = match port.rel.as_str() {
            "." | "" => name.clone(),
            rel => format!("{rel}/{name}"),
        };
        sources.push(FrameSource {
            reference,
            named_at: format!("{} {}", data_log.display(), at(k)),
            data: FrameData::File(path),
        });
    }
    let frames = check_frames(
        &log.stamp_ns,
        sources.into_iter(),
        options.embed_images,
        options.parse.lenient,
    )?;
    if frames.stamp_ns.is_empty() {
        return Err(no_frames(data_log.display().to_string(), &frames));
    }
    let seq: Vec<i64> = frames.kept.iter().map(|&k| log.seq[k]).collect();
    let source = port.name().unwrap_or(&port.rel).to_string();
    let (image, stream, frames_summary) = image_parts(
        group,
        frames,
        seq,
        &source,
        port.info.holes_ns(),
        options,
        max_gap_ns,
    );
    let summary = StreamSummary {
        frames: Some(frames_summary),
        ..StreamSummary::of_yarp(
            &group.name,
            source,
            data_log,
            0,
            report,
            &stream.stamp_ns,
            &image.seq,
            max_gap_ns,
        )
    };
    Ok((image, stream, summary))
}

/// An image stream from its checked frames: the stream to pick from, its
/// stamps as an alignment stream without values, and its frame summary.
fn image_parts(
    group: &Group,
    frames: FrameStream,
    seq: Vec<i64>,
    source: &str,
    holes_ns: Vec<(i64, i64)>,
    options: &IngestOptions<'_>,
    max_gap_ns: i64,
) -> (ImageStream, NumericStream, FrameSummary) {
    let summary = FrameSummary {
        shape: frames.shape,
        skipped: frames.skipped.clone(),
        raw_bytes: frames.raw_bytes,
        embedded: options.embed_images,
    };
    let stream = NumericStream {
        source: source.to_owned(),
        stamp_ns: frames.stamp_ns.clone(),
        width: 0,
        values: Vec::new(),
        holes_ns,
    };
    let spec = pick_spec(group, options.layout).unwrap_or(PickSpec {
        pick: Pick::Nearest,
        tolerance_ns: max_gap_ns,
    });
    let image = ImageStream {
        group: group.name.clone(),
        frames,
        spec,
        seq,
    };
    (image, stream, summary)
}

/// The error of a stream whose every frame was skipped.
fn no_frames(source_name: String, frames: &FrameStream) -> Error {
    let first = frames
        .skipped
        .first()
        .map_or_else(String::new, |(f, why)| format!("{f}: {why}"));
    Error::NoFrames {
        source_name,
        skipped: frames.skipped.len(),
        first,
    }
}

/// Per part, one track per image group: the frame picked at each step.
/// Alignment has already cut every step without a frame in tolerance out
/// of the parts, so every step has one.
pub(crate) fn frame_tracks(
    input: &Path,
    parts: &[mtdata_align::Part],
    images: &[ImageStream],
) -> Result<Vec<Vec<FrameTrack>>> {
    parts
        .iter()
        .map(|part| {
            images
                .iter()
                .map(|image| {
                    let chosen = mtdata_align::pick(&image.frames.stamp_ns, &part.stamp_ns, &image.spec);
                    let indices: Option<Vec<usize>> =
                        chosen.iter().map(|c| c.map(|c| c.index)).collect();
                    let indices = indices.ok_or_else(|| Error::Dataset {
                        path: input.to_path_buf(),
                        message: format!(
                            "internal: a step of image group `{}` has no frame after alignment; please report this",
                            image.group
                        ),
                    })?;
                    Ok(image.frames.track(&image.group, &indices))
                })
                .collect()
        })
        .collect()
}

/// An image topic's frames in stamp order, checked (and with
/// `embed_images` encoded): the stream to pick from, its stamps as an
/// alignment stream without values, and its summary. A frame's reference
/// is `topic#index`, its place in the topic in log-time order.
pub(crate) fn bag_frames(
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
        ..StreamSummary::of_bag(
            &group.name,
            batch.topic.clone(),
            input.to_path_buf(),
            0,
            reordered,
            duplicates_dropped,
            &stream.stamp_ns,
            max_gap_ns,
        )
    };
    Ok((image, stream, summary))
}

/// A raw `sensor_msgs/Image` as pixels: `rgb8`, `bgr8`, `rgba8`, `bgra8`
/// and `mono8` (rows `step` bytes apart); other encodings are refused.
pub fn raw_pixels(
    raw: &ros::RawImage,
    data: &[u8],
) -> std::result::Result<image::DynamicImage, String> {
    let channels = match raw.encoding.as_str() {
        "rgb8" | "bgr8" => 3,
        "rgba8" | "bgra8" => 4,
        "mono8" | "8UC1" => 1,
        other => {
            return Err(format!(
                "image encoding `{other}` is not supported (rgb8, bgr8, rgba8, bgra8, mono8 are)"
            ));
        }
    };
    let (w, h) = (raw.width as usize, raw.height as usize);
    let row = w * channels;
    let step = raw.step as usize;
    if step < row || data.len() < step * h.saturating_sub(1) + row {
        return Err(format!(
            "a {}x{} {} image needs {} bytes in rows of at least {row}, but it has {} bytes and step {step}",
            raw.width,
            raw.height,
            raw.encoding,
            step * h.saturating_sub(1) + row,
            data.len()
        ));
    }
    let mut pixels = Vec::with_capacity(row * h);
    for r in 0..h {
        pixels.extend_from_slice(&data[r * step..r * step + row]);
    }
    if raw.encoding.starts_with("bgr") {
        pixels.chunks_exact_mut(channels).for_each(|p| p.swap(0, 2));
    }
    let too_big = || format!("a {}x{} image is too large", raw.width, raw.height);
    Ok(match channels {
        3 => image::DynamicImage::ImageRgb8(
            image::RgbImage::from_raw(raw.width, raw.height, pixels).ok_or_else(too_big)?,
        ),
        4 => image::DynamicImage::ImageRgba8(
            image::RgbaImage::from_raw(raw.width, raw.height, pixels).ok_or_else(too_big)?,
        ),
        _ => image::DynamicImage::ImageLuma8(
            image::GrayImage::from_raw(raw.width, raw.height, pixels).ok_or_else(too_big)?,
        ),
    })
}
