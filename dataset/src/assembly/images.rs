//! Image groups in the assembly: a source's checked frames become a stream
//! of stamps to align and pick at (it moves no step), and each sequence gets
//! one track per image group, the frame picked at each of its steps. The
//! sources only read and check frames (yarp frame files, ROS image messages,
//! array stacks); what follows is the same for all of them.

use std::path::Path;

use mtdata_align::{Pick, PickSpec};
use mtdata_ingest::NumericStream;

use super::IngestOptions;
use super::align::pick_spec;
use super::summary::FrameSummary;
use crate::error::{Error, Result};
use crate::frames::{FrameStream, FrameTrack};
use crate::layout::Group;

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

/// An image stream from its checked frames: the stream to pick from, its
/// stamps as an alignment stream without values, and its frame summary.
pub(crate) fn image_parts(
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
pub(crate) fn no_frames(source_name: String, frames: &FrameStream) -> Error {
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

/// Per part, one track per image group: the frame picked at each step,
/// and the group's feature values at each step (`steps x features`, empty
/// for a group without `features`). Alignment has already cut every step
/// without a frame in tolerance out of the parts, so every step has one.
pub(crate) fn frame_tracks(
    input: &Path,
    parts: &[mtdata_align::Part],
    images: &[ImageStream],
) -> Result<Vec<PartFrames>> {
    parts
        .iter()
        .map(|part| {
            let mut frames = PartFrames::default();
            for image in images {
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
                frames.features.push(image.frames.features_at(&indices));
                frames.tracks.push(image.frames.track(&image.group, &indices));
            }
            Ok(frames)
        })
        .collect()
}

/// One part's frames: a track per image group, and its feature values.
#[derive(Debug, Default)]
pub(crate) struct PartFrames {
    /// The frame picked at each step, per image group.
    pub tracks: Vec<FrameTrack>,
    /// `steps x features` values per image group (empty without features).
    pub features: Vec<Vec<f64>>,
}
