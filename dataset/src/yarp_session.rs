//! A yarpdatadumper session as a source: each layout group's port matched
//! by its `yarp_port` glob, its `data.log` parsed (image ports' frame files
//! checked), and the streams handed to the [assembly](crate::assembly).

use std::path::{Path, PathBuf};

use mtdata_ingest::NumericStream;
use mtdata_ingest::yarp::{ParseReport, Port, Samples, discover_ports};

use crate::assembly::images::{ImageStream, image_parts, no_frames};
use crate::assembly::{
    IngestOptions, InputSummary, SourceStreams, StreamSummary, assemble, encode_command, input_name,
};
use crate::dataset::Sequence;
use crate::error::{Error, Result};
use crate::frames::{FrameData, FrameSource, check_frames, frame_file};
use crate::layout::{Group, port_glob};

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
    let max_gap_ns = (layout.max_gap_s * 1e9).round() as i64;
    let mut read = SourceStreams {
        joints: Vec::new(),
        images: Vec::new(),
        image_stamps: Vec::new(),
        summaries: Vec::new(),
        seqs: Vec::new(),
    };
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
        read.summaries.push(yarp_summary(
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
        read.joints.push(stream);
        read.seqs.push(Some(log.seq));
    }
    for group in layout.image_groups() {
        let port = match_port(input, &ports, group)?;
        let (image, stream, summary) = read_yarp_frames(port, group, options, max_gap_ns)?;
        read.summaries.push(summary);
        read.image_stamps.push(stream);
        read.seqs.push(Some(image.seq.clone()));
        read.images.push(image);
    }
    assemble(input, &input_name(input), read, options, None, |parts| {
        Ok(vec![command; parts.len()])
    })
}

/// A yarp image port read and its frames checked: the stream to pick from,
/// its stamps as an alignment stream with no values, and its summary.
fn read_yarp_frames(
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
        group.features,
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
        ..yarp_summary(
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

/// A yarp port's stream summary: its sync figures over stamps `stamp_ns`
/// and counters `seq`, and what its parse report counted.
#[allow(clippy::too_many_arguments)]
fn yarp_summary(
    group: &str,
    source: String,
    path: PathBuf,
    width: usize,
    report: &ParseReport,
    stamp_ns: &[i64],
    seq: &[i64],
    max_gap_ns: i64,
) -> StreamSummary {
    let summary = StreamSummary::new(group, source, path, width, stamp_ns, Some(seq), max_gap_ns);
    StreamSummary {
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
        ..summary
    }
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
