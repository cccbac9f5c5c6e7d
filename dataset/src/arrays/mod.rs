//! Array datasets as a source: other labs' robot datasets kept as plain
//! arrays rather than recordings, read by the layout's `[arrays]` table.
//!
//! - [`paired`]: one text file per sequence and modality,
//!   `INPUT/target/<modality>_<split>/<session>/<name>.txt`, paired by
//!   relative name; the language modality's one-hot rows are the
//!   descriptions ([`language`]).
//! - [`stacked`]: `N x T x D` arrays per split (`.npy`, `.npz`), an image
//!   stack `N x T x H x W x C` as an image group, and a descriptions list.
//!
//! Arrays carry no clock: step k is at `k / rate_hz` seconds from 0, and
//! nothing is resampled. Without setting `vocab`, the descriptions build
//! their own vocab ([`built_vocab`]). The records then become sequences
//! through the [assembly](crate::assembly): command encoding, the layout's
//! column order, frame tracks and the summaries, as for every source.

pub mod built_vocab;
pub mod language;
pub mod paired;
pub mod stacked;

use std::path::{Path, PathBuf};

use mtdata_align::Part;

use crate::assembly::{
    IngestOptions, InputSummary, PartFrames, StreamSummary, encode_command, part_sequences,
    sequence_summaries,
};
use crate::dataset::Sequence;
use crate::error::{Error, Result};
use crate::frames::{FrameData, FrameSource, check_frames};
use crate::layout::{ArrayForm, ArraysSpec, ChannelLayout, Group, GroupKind};
pub use language::Description;

/// One sequence as the arrays hold it, before assembly.
#[derive(Debug, Clone)]
pub struct Record {
    /// Its id: `split/session/name` (paired) or `split/index` (stacked).
    pub id: String,
    /// Its split, from the folder name.
    pub split: Option<String>,
    /// Steps (rows).
    pub steps: usize,
    /// One block per joint group, in layout order.
    pub arrays: Vec<Block>,
    /// One block per image group, in layout order.
    pub images: Vec<ImageBlock>,
    /// Its description, where the dataset has them.
    pub description: Option<Description>,
    /// The files it was read from.
    pub files: Vec<PathBuf>,
}

/// A joint group's values of one sequence.
#[derive(Debug, Clone)]
pub struct Block {
    /// The array (modality) name.
    pub array: String,
    /// The file.
    pub path: PathBuf,
    /// Values per step.
    pub cols: usize,
    /// `steps x cols`, row-major.
    pub values: Vec<f64>,
}

/// An image group's frames of one sequence.
#[derive(Debug, Clone)]
pub struct ImageBlock {
    /// The array name.
    pub array: String,
    /// The file.
    pub path: PathBuf,
    /// The sequence's index in the stack.
    pub sequence: usize,
    /// Height, width, channels.
    pub shape: [usize; 3],
    /// `steps x H x W x C` bytes.
    pub bytes: Vec<u8>,
}

/// The form of array dataset at `path`, judged from what is in it: paired
/// `<modality>_<split>` folders (under `target/` or at the top), or
/// `.npy` / `.npz` files (at the top or in split folders).
pub fn form_of(path: &Path) -> Option<ArrayForm> {
    if !path.is_dir() {
        return None;
    }
    let target = paired::target_dir(path);
    let paired = std::fs::read_dir(&target).is_ok_and(|entries| {
        let dirs: Vec<String> = entries
            .filter_map(|e| e.ok())
            .filter(|e| e.path().is_dir())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        !dirs.is_empty()
            && dirs
                .iter()
                .any(|d| d.ends_with("_train") || d.ends_with("_test"))
            && dirs.iter().all(|d| d.contains('_'))
    });
    if paired {
        return Some(ArrayForm::Paired);
    }
    match stacked::splits(path) {
        Ok(splits) if !splits.is_empty() => Some(ArrayForm::Stacked),
        _ => None,
    }
}

/// Reads an array dataset with `layout` (which has an `[arrays]` table):
/// the layout widened to what the arrays hold (groups found in a paired
/// dataset, channels named by index), and the records.
pub fn read(input: &Path, layout: &ChannelLayout) -> Result<(ChannelLayout, Vec<Record>)> {
    let spec: &ArraysSpec = layout.arrays.as_ref().ok_or_else(|| Error::Layout {
        source_name: layout.source.clone(),
        problem: "an array dataset needs a layout with an [arrays] table (start from `mtdata layouts show paired` or `stacked`)".into(),
    })?;
    let mut layout = layout.clone();
    let joints: Vec<String> = layout
        .joint_groups()
        .filter_map(|g| g.array.clone())
        .collect();
    let images: Vec<String> = layout
        .image_groups()
        .filter_map(|g| g.array.clone())
        .collect();
    let records = match spec.form {
        ArrayForm::Paired => {
            let modalities = if joints.is_empty() {
                let found = paired::modality_folders(&paired::target_dir(input))?;
                let found: Vec<String> =
                    found.into_keys().filter(|m| m != spec.language()).collect();
                for m in &found {
                    layout.groups.push(Group::array_group(m));
                }
                found
            } else {
                joints
            };
            if !images.is_empty() {
                return Err(Error::Layout {
                    source_name: layout.source.clone(),
                    problem: "a paired dataset has no image stacks; remove the image group (stacked datasets have them)".into(),
                });
            }
            paired::read(input, &layout, spec, &modalities)?
        }
        ArrayForm::Stacked => stacked::read(input, &layout, spec, &joints, &images)?,
    };
    let Some(first) = records.first() else {
        return Err(Error::Arrays {
            path: input.to_path_buf(),
            at: None,
            problem: "no sequences: the folders hold no array files".into(),
        });
    };
    let widths: Vec<(usize, PathBuf)> = first
        .arrays
        .iter()
        .map(|b| (b.cols, b.path.clone()))
        .collect();
    for record in &records {
        if record.steps < 2 {
            return Err(Error::Arrays {
                path: record.files.first().cloned().unwrap_or_default(),
                at: None,
                problem: format!("{} step(s): a sequence needs at least 2", record.steps),
            });
        }
        for (block, (width, first_path)) in record.arrays.iter().zip(&widths) {
            if block.cols != *width {
                return Err(Error::Arrays {
                    path: block.path.clone(),
                    at: None,
                    problem: format!(
                        "{} columns, but {} has {width}; every sequence of a modality has the same columns",
                        block.cols,
                        first_path.display()
                    ),
                });
            }
        }
    }
    let joint_groups = layout
        .groups
        .iter_mut()
        .filter(|g| g.kind == GroupKind::Joints);
    for (group, (width, path)) in joint_groups.zip(&widths) {
        if group.channels.is_empty() {
            group.channels = (0..*width).map(|i| i.to_string()).collect();
        } else if group.channels.len() != *width {
            return Err(Error::Arrays {
                path: path.clone(),
                at: None,
                problem: format!(
                    "{width} columns, but the layout's group `{}` names {} channels; name them all, or leave `channels` out to name them by index",
                    group.name,
                    group.channels.len()
                ),
            });
        }
    }
    Ok((layout, records))
}

/// The records as sequences, one input summary each: the command encoded,
/// the values in layout order at `k / rate_hz`, frames as tracks.
pub fn assemble(
    records: &[Record],
    options: &IngestOptions<'_>,
) -> Result<(Vec<Sequence>, Vec<InputSummary>)> {
    let layout = options.layout;
    let image_groups: Vec<&Group> = layout.image_groups().collect();
    let mut sequences = Vec::with_capacity(records.len());
    let mut summaries = Vec::with_capacity(records.len());
    for record in records {
        let input = record.files.first().cloned().unwrap_or_default();
        let stamp_ns: Vec<i64> = (0..record.steps)
            .map(|k| (k as f64 * 1e9 / options.rate_hz).round() as i64)
            .collect();
        let width: usize = record.arrays.iter().map(|b| b.cols).sum();
        let mut values = Vec::with_capacity(record.steps * width);
        for t in 0..record.steps {
            for block in &record.arrays {
                let row = &block.values[t * block.cols..(t + 1) * block.cols];
                if let Some(c) = row.iter().position(|v| !v.is_finite()) {
                    return Err(Error::Arrays {
                        path: block.path.clone(),
                        at: Some(format!(
                            "sequence {}, step {t}, column {}",
                            record.id,
                            c + 1
                        )),
                        problem: format!(
                            "a non-finite value ({}), which would poison training",
                            row[c]
                        ),
                    });
                }
                values.extend_from_slice(row);
            }
        }
        let part = Part {
            stamp_ns: stamp_ns.clone(),
            width,
            values,
        };
        let command = match &record.description {
            // A command error names the description's own file and line.
            Some(d) => encode_command(
                Path::new(&d.origin),
                Some((d.text(), d.origin.clone())),
                options,
            )?,
            None => encode_command(&input, None, options)?,
        };
        let mut frames = PartFrames::default();
        for (group, block) in image_groups.iter().zip(&record.images) {
            let (track, features) = frame_track(group, block, &stamp_ns, options)?;
            frames.tracks.push(track);
            frames.features.push(features);
        }
        let mut seqs = part_sequences(&record.id, layout, &[part], vec![frames], |_| {
            command.as_ref()
        });
        for s in &mut seqs {
            s.split = record.split.clone();
        }
        let max_gap_ns = (layout.max_gap_s * 1e9).round() as i64;
        let streams = layout
            .joint_groups()
            .zip(&record.arrays)
            .map(|(g, b)| StreamSummary {
                stamp_columns: 0,
                ..StreamSummary::new(
                    &g.name,
                    b.array.clone(),
                    b.path.clone(),
                    b.cols,
                    &stamp_ns,
                    None,
                    max_gap_ns,
                )
            })
            .collect();
        summaries.push(InputSummary {
            input,
            reader: Some(reader_name(record)),
            command,
            streams,
            gaps: Vec::new(),
            dropped_parts: Vec::new(),
            sequences: sequence_summaries(&seqs),
        });
        sequences.extend(seqs);
    }
    Ok((sequences, summaries))
}

/// What read a record: `numpy text` or `npy`.
fn reader_name(record: &Record) -> String {
    let npy = record
        .files
        .first()
        .is_some_and(|f| f.extension().is_some_and(|e| e == "npy" || e == "npz"));
    if npy {
        "npy (no stamps)"
    } else {
        "numpy text (no stamps)"
    }
    .to_owned()
}

/// An image group's frames of one sequence, checked (and encoded as PNG
/// with `--embed-images`), one per step, and their feature values.
fn frame_track(
    group: &Group,
    block: &ImageBlock,
    stamp_ns: &[i64],
    options: &IngestOptions<'_>,
) -> Result<(crate::frames::FrameTrack, Vec<f64>)> {
    let [h, w, c] = block.shape;
    let size = h * w * c;
    let file = block
        .path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut sources = Vec::with_capacity(stamp_ns.len());
    for t in 0..stamp_ns.len() {
        let pixels = block.bytes[t * size..(t + 1) * size].to_vec();
        let (w32, h32) = (w as u32, h as u32);
        let image = match c {
            1 => image::GrayImage::from_raw(w32, h32, pixels).map(image::DynamicImage::ImageLuma8),
            3 => image::RgbImage::from_raw(w32, h32, pixels).map(image::DynamicImage::ImageRgb8),
            _ => image::RgbaImage::from_raw(w32, h32, pixels).map(image::DynamicImage::ImageRgba8),
        };
        let data = match image {
            Some(img) => FrameData::Raw(img),
            None => FrameData::Invalid(format!("a {h}x{w}x{c} frame is too large")),
        };
        sources.push(FrameSource {
            reference: format!("{file}#{},{t}", block.sequence),
            named_at: format!(
                "{} sequence {} step {t}",
                block.path.display(),
                block.sequence
            ),
            data,
        });
    }
    let frames = check_frames(
        stamp_ns,
        sources.into_iter(),
        options.embed_images,
        false,
        group.features,
    )?;
    let all: Vec<usize> = (0..frames.stamp_ns.len()).collect();
    Ok((frames.track(&group.name, &all), frames.features_at(&all)))
}

/// Where array datasets get their vocab: `slots` and a dataset name, for
/// [`built_vocab::build`].
pub fn slots_of(layout: &ChannelLayout) -> Vec<String> {
    layout
        .arrays
        .as_ref()
        .map(ArraysSpec::slots)
        .unwrap_or_default()
}
