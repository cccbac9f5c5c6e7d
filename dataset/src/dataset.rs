//! The Parquet dataset: one row per aligned step.
//!
//! Columns: `sequence` (Utf8), `step` (UInt32), `stamp_ns` (Int64, unix),
//! `time_s` (Float64, from the sequence start), `command` (Utf8, nullable),
//! then one Float64 column per layout channel, `group.channel`, then per
//! image group `group.stamp_ns` (Int64, the chosen frame's stamp),
//! `group.frame` (Utf8, its reference) and, when images are embedded,
//! `group.image` (Binary, PNG or JPEG bytes). File-level
//! key-value metadata carries the layout, vocab, sources and version under
//! `mtdata.*` keys, read and written as one [`Meta`](crate::meta::Meta). In
//! this crate polars lives in this module only (the LeRobot crate and the
//! Python package use it for their own Parquet and Arrow work).

use std::io::Write;
use std::path::Path;

use polars::prelude::*;

use crate::error::{Error, Result};
pub use crate::frames::FrameTrack;

/// The fixed columns before the channels.
pub const FIXED_COLUMNS: [&str; 5] = ["sequence", "step", "stamp_ns", "time_s", "command"];

/// The column of each row's split (`train`, `test`), after `command`:
/// written only when a sequence has a split (array datasets whose folders
/// name one), so datasets without splits keep their columns.
pub const SPLIT_COLUMN: &str = "split";

/// One aligned sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct Sequence {
    /// Its id: the input's name, `#1`, `#2`, ... for split parts.
    pub id: String,
    /// The command text, where there is one.
    pub command: Option<String>,
    /// The split it belongs to (`train`, `test`), where the input names one.
    pub split: Option<String>,
    /// Step times, unix ns.
    pub stamp_ns: Vec<i64>,
    /// Row-major steps x channels.
    pub values: Vec<f64>,
    /// One track of chosen camera frames per image group, in layout order
    /// (empty for a joint-only dataset).
    pub frames: Vec<FrameTrack>,
}

impl Sequence {
    /// Number of steps.
    pub fn len(&self) -> usize {
        self.stamp_ns.len()
    }

    /// True when it has no step.
    pub fn is_empty(&self) -> bool {
        self.stamp_ns.is_empty()
    }

    /// Each step's time from the sequence start, seconds: the `time_s`
    /// column, computed in one place for Parquet and CSV alike.
    pub fn time_s(&self) -> impl Iterator<Item = f64> + '_ {
        let start = self.stamp_ns.first().copied().unwrap_or(0);
        self.stamp_ns
            .iter()
            .map(move |&t| (t - start) as f64 * 1e-9)
    }

    /// Duration from first to last step, seconds (divided, not multiplied by 1e-9, so
    /// that 4.1 s prints as 4.1 and not 4.1000000000000005).
    pub fn duration_s(&self) -> f64 {
        match (self.stamp_ns.first(), self.stamp_ns.last()) {
            (Some(a), Some(b)) => (b - a) as f64 / 1e9,
            _ => 0.0,
        }
    }
}

/// A dataset in memory: channel names, sequences, metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// Channel column names, `group.channel`.
    pub channels: Vec<String>,
    /// The sequences in file order.
    pub sequences: Vec<Sequence>,
    /// What the file says about itself (the footer's `mtdata.*` keys).
    pub meta: crate::meta::Meta,
}

impl Dataset {
    /// The rows as a polars frame: the columns of the file, in its order.
    pub fn to_frame(&self) -> PolarsResult<DataFrame> {
        let rows: usize = self.sequences.iter().map(Sequence::len).sum();
        let width = self.channels.len();
        let mut sequence = Vec::with_capacity(rows);
        let mut step = Vec::with_capacity(rows);
        let mut stamp_ns = Vec::with_capacity(rows);
        let mut time_s = Vec::with_capacity(rows);
        let mut command = Vec::with_capacity(rows);
        let with_split = self.sequences.iter().any(|s| s.split.is_some());
        let mut split = Vec::with_capacity(if with_split { rows } else { 0 });
        let mut channels: Vec<Vec<f64>> = (0..width).map(|_| Vec::with_capacity(rows)).collect();
        for seq in &self.sequences {
            for (k, &t) in seq.stamp_ns.iter().enumerate() {
                sequence.push(seq.id.as_str());
                step.push(k as u32);
                stamp_ns.push(t);
                command.push(seq.command.as_deref());
                if with_split {
                    split.push(seq.split.as_deref());
                }
            }
            time_s.extend(seq.time_s());
            for (c, column) in channels.iter_mut().enumerate() {
                column.extend(seq.values.iter().skip(c).step_by(width.max(1)));
            }
        }
        let mut columns = vec![
            Column::new("sequence".into(), sequence),
            Column::new("step".into(), step),
            Column::new("stamp_ns".into(), stamp_ns),
            Column::new("time_s".into(), time_s),
            Column::new("command".into(), command),
        ];
        if with_split {
            columns.push(Column::new(SPLIT_COLUMN.into(), split));
        }
        for (name, values) in self.channels.iter().zip(channels) {
            columns.push(Column::new(name.as_str().into(), values));
        }
        columns.extend(self.frame_columns()?);
        DataFrame::new_infer_height(columns)
    }

    /// The columns of the file: the fixed ones, the channels, and two per
    /// image group (three with embedded images).
    pub fn column_count(&self) -> usize {
        let split = usize::from(self.sequences.iter().any(|s| s.split.is_some()));
        FIXED_COLUMNS.len() + split + self.channels.len() + self.column_names_of_images().len()
    }

    /// Every column of the file, in its order: the fixed ones, `split` when
    /// a sequence has one, the channels, the image groups'.
    pub fn column_names(&self) -> Vec<String> {
        let split = self.sequences.iter().any(|s| s.split.is_some());
        FIXED_COLUMNS
            .iter()
            .map(|c| (*c).to_owned())
            .chain(split.then(|| SPLIT_COLUMN.to_owned()))
            .chain(self.channels.iter().cloned())
            .chain(self.column_names_of_images())
            .collect()
    }

    /// The image groups' columns, in file order: `group.stamp_ns`,
    /// `group.frame` and, embedded, `group.image`.
    pub fn column_names_of_images(&self) -> Vec<String> {
        self.image_groups()
            .iter()
            .flat_map(|(g, embedded)| {
                let mut names = vec![format!("{g}.stamp_ns"), format!("{g}.frame")];
                if *embedded {
                    names.push(format!("{g}.image"));
                }
                names
            })
            .collect()
    }

    /// The image groups, from the first sequence (every sequence has the same).
    pub fn image_groups(&self) -> Vec<(&str, bool)> {
        self.sequences.first().map_or_else(Vec::new, |s| {
            s.frames
                .iter()
                .map(|f| (f.group.as_str(), f.image.is_some()))
                .collect()
        })
    }

    /// `group.stamp_ns`, `group.frame` and, embedded, `group.image` per image group.
    fn frame_columns(&self) -> PolarsResult<Vec<Column>> {
        let groups = self.image_groups();
        let mut columns = Vec::new();
        for (g, (group, embedded)) in groups.iter().enumerate() {
            let tracks: Vec<&FrameTrack> = self
                .sequences
                .iter()
                .map(|s| {
                    s.frames
                        .get(g)
                        .filter(|t| {
                            t.group == *group
                                && t.image.is_some() == *embedded
                                && t.stamp_ns.len() == s.len()
                        })
                        .ok_or_else(|| {
                            polars_err!(ComputeError: "sequence `{}` has no frame track `{group}` of its length, as the other sequences do", s.id)
                        })
                })
                .collect::<PolarsResult<_>>()?;
            let stamps: Vec<i64> = tracks
                .iter()
                .flat_map(|t| t.stamp_ns.iter().copied())
                .collect();
            let refs: Vec<&str> = tracks
                .iter()
                .flat_map(|t| t.frame.iter().map(String::as_str))
                .collect();
            columns.push(Column::new(format!("{group}.stamp_ns").into(), stamps));
            columns.push(Column::new(format!("{group}.frame").into(), refs));
            if *embedded {
                let bytes: Vec<&[u8]> = tracks
                    .iter()
                    .flat_map(|t| t.image.iter().flatten().map(Vec::as_slice))
                    .collect();
                columns.push(Column::new(format!("{group}.image").into(), bytes));
            }
        }
        Ok(columns)
    }

    /// Writes the dataset atomically (see `mtdata_output::AtomicFile`): a
    /// failure or a kill leaves no partial file and an existing one untouched.
    pub fn write(&self, path: &Path) -> Result<()> {
        let mut file = mtdata_output::AtomicFile::create(path)?;
        self.write_to(&mut file, path)?;
        file.commit()?;
        Ok(())
    }

    /// Writes the dataset's Parquet bytes to `out` (`path` names errors).
    pub fn write_to(&self, out: &mut impl std::io::Write, path: &Path) -> Result<()> {
        let fail = |message: String| Error::Dataset {
            path: path.to_path_buf(),
            message,
        };
        let mut frame = self.to_frame().map_err(|e| fail(e.to_string()))?;
        let metadata = KeyValueMetadata::from_static(self.meta.to_pairs());
        ParquetWriter::new(out)
            .with_key_value_metadata(Some(metadata))
            .finish(&mut frame)
            .map_err(|e| fail(e.to_string()))?;
        Ok(())
    }

    /// Reads a dataset written by [`Dataset::write`] (or any Parquet file
    /// with the same columns): sequences in first-appearance order. A
    /// folder of dataset files is read as one ([`Dataset::read_dir`]); a
    /// path of another kind (a run folder, a session) is refused with what
    /// it is and what to give ([`crate::kind`]).
    pub fn read(path: &Path) -> Result<Dataset> {
        use crate::kind::{PathKind, Wants};
        match PathKind::of(path) {
            PathKind::DatasetFile | PathKind::Missing => {}
            PathKind::DatasetFolder { .. } => return Dataset::read_dir(path),
            other => {
                return Err(Error::WrongKind {
                    message: other.wrong(path, Wants::Dataset),
                    wants: Wants::Dataset,
                });
            }
        }
        let fail = |message: String| Error::Dataset {
            path: path.to_path_buf(),
            message,
        };
        let file = std::fs::File::open(path).map_err(|error| Error::Io {
            path: path.to_path_buf(),
            error,
        })?;
        let mut reader = ParquetReader::new(file);
        let pairs: Vec<(String, String)> = reader
            .get_metadata()
            .map_err(|e| fail(e.to_string()))?
            .key_value_metadata()
            .as_ref()
            .map(|kv| {
                kv.iter()
                    .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                    .collect()
            })
            .unwrap_or_default();
        let meta = crate::meta::Meta::from_pairs(pairs).map_err(|e| {
            fail(format!(
                "{e}; the file's footer was changed after it was written, so write it again with the command that made it"
            ))
        })?;
        let frame = reader.finish().map_err(|e| fail(e.to_string()))?;
        let names: Vec<String> = frame
            .get_column_names()
            .iter()
            .map(|s| s.to_string())
            .collect();
        for fixed in FIXED_COLUMNS {
            if !names.iter().any(|n| n == fixed) {
                return Err(fail(format!(
                    "missing column `{fixed}` (found: {})",
                    mtdata_output::message::list(&names, mtdata_output::message::LIST_MAX)
                )));
            }
        }
        let images = image_columns(&frame);
        let is_image_column = |n: &str| {
            images.iter().any(|(g, _)| {
                n.strip_prefix(g.as_str())
                    .is_some_and(|rest| matches!(rest, ".stamp_ns" | ".frame" | ".image"))
            })
        };
        let channels: Vec<String> = names
            .iter()
            .filter(|n| {
                !FIXED_COLUMNS.contains(&n.as_str())
                    && n.as_str() != SPLIT_COLUMN
                    && !is_image_column(n)
            })
            .cloned()
            .collect();
        let col = |name: &str| frame.column(name).map_err(|e| fail(e.to_string()));
        let ids = col("sequence")?
            .str()
            .map_err(|e| fail(e.to_string()))?
            .clone();
        let stamps = col("stamp_ns")?
            .i64()
            .map_err(|e| fail(e.to_string()))?
            .clone();
        let commands = col("command")?
            .str()
            .map_err(|e| fail(e.to_string()))?
            .clone();
        let splits = match frame.column(SPLIT_COLUMN) {
            Ok(c) => Some(
                c.str()
                    .map_err(|e| fail(format!("column `split`: {e}")))?
                    .clone(),
            ),
            Err(_) => None,
        };
        let mut channel_data = Vec::with_capacity(channels.len());
        for name in &channels {
            let values = col(name)?
                .cast(&DataType::Float64)
                .map_err(|e| fail(e.to_string()))?;
            let values = values.f64().map_err(|e| fail(e.to_string()))?.clone();
            channel_data.push(values);
        }
        let mut sequences: Vec<Sequence> = Vec::new();
        for row in 0..frame.height() {
            let id = ids
                .get(row)
                .ok_or_else(|| fail(format!("null sequence id at row {row}")))?;
            if sequences.last().is_none_or(|s| s.id != id) {
                if sequences.iter().any(|s| s.id == id) {
                    return Err(fail(format!(
                        "rows of sequence `{id}` are not contiguous (row {row})"
                    )));
                }
                sequences.push(Sequence {
                    id: id.to_string(),
                    command: commands.get(row).map(str::to_string),
                    split: splits.as_ref().and_then(|s| s.get(row)).map(str::to_string),
                    stamp_ns: Vec::new(),
                    values: Vec::new(),
                    frames: images
                        .iter()
                        .map(|(group, embedded)| FrameTrack {
                            group: group.clone(),
                            image: embedded.then(Vec::new),
                            ..FrameTrack::default()
                        })
                        .collect(),
                });
            }
            let Some(seq) = sequences.last_mut() else {
                continue;
            };
            seq.stamp_ns.push(
                stamps
                    .get(row)
                    .ok_or_else(|| fail(format!("null stamp_ns at row {row}")))?,
            );
            for (name, values) in channels.iter().zip(&channel_data) {
                let v = values
                    .get(row)
                    .ok_or_else(|| fail(format!("null `{name}` at row {row}")))?;
                seq.values.push(v);
            }
        }
        read_frames(&frame, &images, &mut sequences).map_err(fail)?;
        Ok(Dataset {
            channels,
            sequences,
            meta,
        })
    }

    /// Writes the rows as CSV (the dataset's columns, `time_s` and values
    /// printed in Rust's shortest round-trip form), for goldens and diffs.
    pub fn write_csv<W: Write>(&self, out: W) -> std::result::Result<(), csv::Error> {
        let mut w = csv::Writer::from_writer(out);
        let mut header: Vec<&str> = FIXED_COLUMNS.to_vec();
        header.extend(self.channels.iter().map(String::as_str));
        // Frame stamps and references; embedded bytes stay in Parquet only.
        let images: Vec<String> = self
            .image_groups()
            .iter()
            .flat_map(|(g, _)| [format!("{g}.stamp_ns"), format!("{g}.frame")])
            .collect();
        header.extend(images.iter().map(String::as_str));
        w.write_record(&header)?;
        let width = self.channels.len();
        for seq in &self.sequences {
            for (k, (&t, time_s)) in seq.stamp_ns.iter().zip(seq.time_s()).enumerate() {
                let mut record = vec![
                    seq.id.clone(),
                    k.to_string(),
                    t.to_string(),
                    time_s.to_string(),
                    seq.command.clone().unwrap_or_default(),
                ];
                record.extend(
                    seq.values[k * width..(k + 1) * width]
                        .iter()
                        .map(f64::to_string),
                );
                for track in &seq.frames {
                    record.push(track.stamp_ns[k].to_string());
                    record.push(track.frame[k].clone());
                }
                w.write_record(&record)?;
            }
        }
        w.flush()?;
        Ok(())
    }
}

/// The image groups of a frame: every `group.frame` Utf8 column with its
/// `group.stamp_ns` Int64 column, and whether a `group.image` Binary column
/// holds the bytes, in column order.
fn image_columns(frame: &DataFrame) -> Vec<(String, bool)> {
    frame
        .columns()
        .iter()
        .filter(|c| c.dtype() == &DataType::String)
        .filter_map(|c| c.name().strip_suffix(".frame").map(str::to_owned))
        .filter(|g| {
            frame
                .column(&format!("{g}.stamp_ns"))
                .is_ok_and(|c| c.dtype() == &DataType::Int64)
        })
        .map(|g| {
            let embedded = frame
                .column(&format!("{g}.image"))
                .is_ok_and(|c| c.dtype() == &DataType::Binary);
            (g, embedded)
        })
        .collect()
}

/// Fills each sequence's frame tracks (one per image group of `images`,
/// as [`image_columns`] found them) from the image columns, row by row in
/// sequence order (the rows of a sequence are contiguous).
fn read_frames(
    frame: &DataFrame,
    images: &[(String, bool)],
    sequences: &mut [Sequence],
) -> std::result::Result<(), String> {
    for (g, (group, embedded)) in images.iter().enumerate() {
        let column = |suffix: &str| {
            frame
                .column(&format!("{group}.{suffix}"))
                .map_err(|e| e.to_string())
        };
        let stamps = column("stamp_ns")?
            .i64()
            .map_err(|e| e.to_string())?
            .clone();
        let refs = column("frame")?.str().map_err(|e| e.to_string())?.clone();
        let bytes = match *embedded {
            true => Some(
                column("image")?
                    .binary()
                    .map_err(|e| e.to_string())?
                    .clone(),
            ),
            false => None,
        };
        let mut row = 0;
        for seq in sequences.iter_mut() {
            let track = &mut seq.frames[g];
            for _ in 0..seq.stamp_ns.len() {
                let null = |what: &str| format!("null `{group}.{what}` at row {row}");
                track
                    .stamp_ns
                    .push(stamps.get(row).ok_or_else(|| null("stamp_ns"))?);
                track
                    .frame
                    .push(refs.get(row).ok_or_else(|| null("frame"))?.to_owned());
                if let (Some(all), Some(bytes)) = (track.image.as_mut(), &bytes) {
                    all.push(bytes.get(row).ok_or_else(|| null("image"))?.to_vec());
                }
                row += 1;
            }
        }
    }
    Ok(())
}
