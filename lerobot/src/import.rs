//! The import: a LeRobot v3.0 folder (state, action, tasks) back into a
//! [`Dataset`], so LeRobot recordings can train MTRNN/MTGRU.
//!
//! Episodes become sequences with the ids an mtdata export recorded
//! (`mtdata/sequence` in meta/episodes), else `episode_000000`, ...; the
//! command text is the recorded transcript, else the task. The layout name
//! an export recorded comes back too. When every task parses with the vocab, the command columns
//! `command.verb`, `command.noun` come first, as in `icub43`. `action` is
//! dropped when it is the next state or the delta to it (it adds nothing),
//! else kept as `action.*` channels. Values come back as stored: float32.
//! Each `observation.images.<group>` image feature (a binary column of
//! encoded frames, as an mtdata export writes it) comes back as the image
//! group `<group>` with its bytes embedded; its frame stamps are the steps'
//! and its references `observation.images.<group>#<index>`.

use std::path::{Path, PathBuf};

use mtdata_vocab::Vocab;
use mtdata_vocab::encoder::{Encoder, TableEncoder};
use polars::prelude::*;
use serde_json::Value;

use super::{CODEBASE_VERSION, Error, Result, io};
use mtdata_dataset::dataset::{Dataset, FrameTrack, Sequence};

/// What an import read.
#[derive(Debug, Clone)]
pub struct ImportSummary {
    /// The dataset.
    pub dataset: Dataset,
    /// Frames read.
    pub frames: usize,
    /// The tasks, by task_index.
    pub tasks: Vec<String>,
    /// Tasks the vocab does not parse, with why (then no command columns).
    pub unparsed: Vec<(String, String)>,
    /// `next`, `delta` (both dropped) or `kept`.
    pub action: &'static str,
}

fn format(path: &Path, problem: impl Into<String>) -> Error {
    Error::Format {
        path: path.to_path_buf(),
        problem: problem.into(),
    }
}

fn read_frame(path: &Path) -> Result<DataFrame> {
    let file = std::fs::File::open(path).map_err(io(path))?;
    ParquetReader::new(file)
        .finish()
        .map_err(|e| format(path, e.to_string()))
}

/// A vector feature's names from info.json: a list, `{"motors": [...]}`, or none.
fn names(feature: &Value, width: usize, prefix: &str) -> Vec<String> {
    let list = match &feature["names"] {
        Value::Array(a) => Some(a.clone()),
        Value::Object(o) => o.values().next().and_then(|v| v.as_array().cloned()),
        _ => None,
    };
    let given: Vec<String> = list
        .unwrap_or_default()
        .iter()
        .filter_map(|v| v.as_str().map(str::to_owned))
        .collect();
    if given.len() != width {
        return (0..width).map(|i| format!("{prefix}.{i}")).collect();
    }
    // mtdata channels are `group.channel`; names without a group get one.
    given
        .into_iter()
        .map(|n| {
            if n.contains('.') {
                n
            } else {
                format!("{prefix}.{n}")
            }
        })
        .collect()
}

/// Flattened f64 values of a list or fixed-size-list column, checked for `width`.
fn vectors(frame: &DataFrame, name: &str, width: usize, path: &Path) -> Result<Vec<f64>> {
    let fail = |e: PolarsError| format(path, format!("column `{name}`: {e}"));
    let column = frame
        .column(name)
        .map_err(|_| format(path, format!("no `{name}` column")))?
        .as_materialized_series();
    let inner = match column.dtype() {
        DataType::Array(_, _) => column.array().map_err(fail)?.get_inner(),
        DataType::List(_) => column.list().map_err(fail)?.get_inner(),
        other => return Err(format(path, format!("`{name}` is {other}, not a list"))),
    };
    let inner = inner.cast(&DataType::Float64).map_err(fail)?;
    let values: Vec<f64> = inner
        .f64()
        .map_err(fail)?
        .iter()
        .map(|v| v.unwrap_or(f64::NAN))
        .collect();
    if frame.height().checked_mul(width) != Some(values.len()) {
        return Err(format(
            path,
            format!("`{name}` has rows of a width other than {width}, its shape in info.json"),
        ));
    }
    Ok(values)
}

fn ints(frame: &DataFrame, name: &str, path: &Path) -> Result<Vec<i64>> {
    let fail = |e: PolarsError| format(path, format!("column `{name}`: {e}"));
    let column = frame
        .column(name)
        .map_err(|_| format(path, format!("no `{name}` column")))?;
    let cast = column.cast(&DataType::Int64).map_err(fail)?;
    let values = cast.i64().map_err(fail)?;
    values
        .iter()
        .enumerate()
        .map(|(row, v)| v.ok_or_else(|| format(path, format!("null `{name}` at row {row}"))))
        .collect()
}

fn tasks(dir: &Path) -> Result<Vec<String>> {
    let path = dir.join("meta/tasks.parquet");
    let frame = read_frame(&path)?;
    let index = ints(&frame, "task_index", &path)?;
    let text = ["__index_level_0__", "task"]
        .iter()
        .find_map(|n| frame.column(n).ok())
        .ok_or_else(|| format(&path, "no task text column (`__index_level_0__` or `task`)"))?;
    let text = text.str().map_err(|e| format(&path, e.to_string()))?;
    let mut out = vec![String::new(); index.len()];
    for (row, &i) in index.iter().enumerate() {
        let slot = usize::try_from(i)
            .ok()
            .and_then(|i| out.get_mut(i))
            .ok_or_else(|| format(&path, format!("task_index {i} out of range")))?;
        *slot = text.get(row).unwrap_or_default().to_owned();
    }
    Ok(out)
}

/// The `chunk-*/file-*.parquet` files under `root`, in the reference
/// reader's order: sorted paths, chunk then file.
fn chunk_files(root: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for chunk in std::fs::read_dir(root).map_err(io(root))? {
        let chunk = chunk.map_err(io(root))?.path();
        if chunk.is_dir() {
            for file in std::fs::read_dir(&chunk).map_err(io(&chunk))? {
                let file = file.map_err(io(&chunk))?.path();
                if file.extension().is_some_and(|e| e == "parquet") {
                    files.push(file);
                }
            }
        }
    }
    files.sort();
    Ok(files)
}

/// An episode's recorded sequence id and transcript, by episode index.
type Recorded = std::collections::HashMap<i64, (Option<String>, Option<String>)>;

/// What an mtdata export recorded per episode in meta/episodes
/// (`mtdata/sequence`, `mtdata/transcript`), by episode index; empty for
/// other writers' datasets.
fn recorded_episodes(dir: &Path) -> Result<Recorded> {
    let mut out = Recorded::new();
    let meta = dir.join("meta/episodes");
    if !meta.is_dir() {
        return Ok(out);
    }
    for path in chunk_files(&meta)? {
        let frame = read_frame(&path)?;
        let index = ints(&frame, "episode_index", &path)?;
        let text = |name: &str| -> Result<Vec<Option<String>>> {
            let Ok(column) = frame.column(name) else {
                return Ok(vec![None; index.len()]);
            };
            let column = column
                .str()
                .map_err(|e| format(&path, format!("column `{name}`: {e}")))?;
            Ok(column.iter().map(|v| v.map(str::to_owned)).collect())
        };
        let (sequence, transcript) = (text("mtdata/sequence")?, text("mtdata/transcript")?);
        for (row, i) in index.into_iter().enumerate() {
            out.insert(i, (sequence[row].clone(), transcript[row].clone()));
        }
    }
    Ok(out)
}

/// Reads the LeRobot v3.0 dataset in `dir`; tasks are encoded by `vocab`
/// (default: the shipped Table III) where every one parses.
pub fn import(dir: &Path, vocab: Option<Vocab>) -> Result<ImportSummary> {
    let info_path = dir.join("meta/info.json");
    let text = std::fs::read_to_string(&info_path).map_err(io(&info_path))?;
    let info: Value = serde_json::from_str(&text).map_err(|e| format(&info_path, e.to_string()))?;
    if info["codebase_version"] != CODEBASE_VERSION {
        return Err(format(
            &info_path,
            format!(
                "codebase_version is {}, not \"{CODEBASE_VERSION}\"; convert it with lerobot's v30 converter first",
                info["codebase_version"]
            ),
        ));
    }
    let fps = info["fps"]
        .as_f64()
        .filter(|f| *f > 0.0)
        .ok_or_else(|| format(&info_path, "no positive `fps`"))?;
    let width = |key: &str| -> Option<usize> {
        info["features"][key]["shape"][0]
            .as_u64()
            .map(|w| w as usize)
    };
    let state_width = width("observation.state")
        .ok_or_else(|| format(&info_path, "no `observation.state` feature with a shape"))?;
    let action_width = width("action");
    let image_features: Vec<String> = info["features"]
        .as_object()
        .map(|f| {
            f.iter()
                .filter(|(k, v)| k.starts_with("observation.images.") && v["dtype"] == "image")
                .map(|(k, _)| k.clone())
                .collect()
        })
        .unwrap_or_default();
    let tasks = tasks(dir)?;

    let data = dir.join("data");
    let files = chunk_files(&data)?;
    if files.is_empty() {
        return Err(format(&data, "no chunk-*/file-*.parquet data file"));
    }

    let mut episodes: Vec<RawEpisode> = Vec::new();
    for path in &files {
        let frame = read_frame(path)?;
        let state = vectors(&frame, "observation.state", state_width, path)?;
        let action = match action_width {
            Some(w) => vectors(&frame, "action", w, path)?,
            None => Vec::new(),
        };
        let episode = ints(&frame, "episode_index", path)?;
        let task = ints(&frame, "task_index", path)?;
        let time = frame
            .column("timestamp")
            .and_then(|c| c.cast(&DataType::Float64))
            .map_err(|e| format(path, format!("column `timestamp`: {e}")))?;
        let time = time.f64().map_err(|e| format(path, e.to_string()))?.clone();
        let aw = action_width.unwrap_or(0);
        let mut images = Vec::with_capacity(image_features.len());
        for name in &image_features {
            let column = frame
                .column(name)
                .map_err(|e| format(path, format!("column `{name}`: {e}")))?;
            let bytes = column.binary().map_err(|e| {
                format(
                    path,
                    format!("image column `{name}` is not a binary column of encoded frames ({e}); mtdata reads the images of its own exports only"),
                )
            })?;
            images.push(bytes.clone());
        }
        for row in 0..frame.height() {
            if episodes.last().is_none_or(|e| e.0 != episode[row]) {
                if episodes.iter().any(|e| e.0 == episode[row]) {
                    return Err(format(
                        path,
                        format!("rows of episode {} are not contiguous", episode[row]),
                    ));
                }
                episodes.push((
                    episode[row],
                    task[row],
                    vec![],
                    vec![],
                    vec![],
                    vec![Vec::new(); image_features.len()],
                ));
            }
            let Some(e) = episodes.last_mut() else {
                continue;
            };
            e.2.push(time.get(row).unwrap_or(f64::NAN));
            e.3.extend_from_slice(&state[row * state_width..(row + 1) * state_width]);
            e.4.extend_from_slice(&action[row * aw..(row + 1) * aw]);
            for (out, column) in e.5.iter_mut().zip(&images) {
                let bytes = column
                    .get(row)
                    .ok_or_else(|| format(path, format!("row {row}: a null image")))?;
                out.push(bytes.to_vec());
            }
        }
    }
    // The widths are checked against the data only where there are rows:
    // without any, a width from info.json would size the names unchecked.
    if episodes.is_empty() {
        return Err(format(&data, "the data files hold no frames"));
    }
    let state_names = names(&info["features"]["observation.state"], state_width, "state");
    let action = match action_width {
        None => "none",
        Some(w) if w == state_width && episodes.iter().all(|e| is_next(&e.3, &e.4, w, false)) => {
            "next"
        }
        Some(w) if w == state_width && episodes.iter().all(|e| is_next(&e.3, &e.4, w, true)) => {
            "delta"
        }
        Some(_) => "kept",
    };
    let action_names = match action_width {
        Some(w) if action == "kept" => names(&info["features"]["action"], w, "action")
            .into_iter()
            .map(|n| {
                if n.starts_with("action.") {
                    n
                } else {
                    format!("action.{n}")
                }
            })
            .collect(),
        _ => Vec::new(),
    };

    let vocab = vocab.unwrap_or_else(Vocab::table3);
    let encoder = TableEncoder::new(vocab);
    let mut unparsed = Vec::new();
    let mut encoded = Vec::with_capacity(tasks.len());
    for task in &tasks {
        match encoder.encode(task, false) {
            Ok((_, values)) => encoded.push(values),
            Err(e) => unparsed.push((task.clone(), e.to_string())),
        }
    }
    // One column per slot of the vocab: `command.verb`, `command.noun` for Table III.
    let commands = if unparsed.is_empty() {
        encoder
            .channel_names()
            .iter()
            .map(|n| format!("command.{n}"))
            .collect()
    } else {
        Vec::new()
    };

    let mut channels = commands.clone();
    channels.extend(state_names);
    channels.extend(action_names);
    let recorded = recorded_episodes(dir)?;
    let mut sequences = Vec::with_capacity(episodes.len());
    let mut frames = 0;
    for (index, task, time, state, act, imgs) in episodes {
        let task_i = usize::try_from(task)
            .ok()
            .filter(|t| *t < tasks.len())
            .ok_or_else(|| {
                format(
                    dir,
                    format!("episode {index}: task_index {task} not in meta/tasks.parquet"),
                )
            })?;
        let n = time.len();
        let mut values = Vec::with_capacity(n * channels.len());
        for k in 0..n {
            if !commands.is_empty() {
                values.extend_from_slice(&encoded[task_i]);
            }
            values.extend_from_slice(&state[k * state_width..(k + 1) * state_width]);
            if action == "kept" {
                let aw = action_width.unwrap_or(0);
                values.extend_from_slice(&act[k * aw..(k + 1) * aw]);
            }
        }
        let (id, transcript) = recorded.get(&index).cloned().unwrap_or_default();
        let stamp_ns: Vec<i64> = time.iter().map(|t| (t * 1e9).round() as i64).collect();
        let first = frames;
        let tracks = image_features
            .iter()
            .zip(imgs)
            .map(|(name, bytes)| FrameTrack {
                group: name
                    .strip_prefix("observation.images.")
                    .unwrap_or(name)
                    .to_owned(),
                stamp_ns: stamp_ns.clone(),
                frame: (0..n).map(|k| format!("{name}#{}", first + k)).collect(),
                image: Some(bytes),
            })
            .collect();
        frames += n;
        sequences.push(Sequence {
            id: id.unwrap_or_else(|| format!("episode_{index:06}")),
            command: Some(transcript.unwrap_or_else(|| tasks[task_i].clone())),
            split: None,
            stamp_ns,
            values,
            frames: tracks,
        });
    }
    let mut meta = mtdata_dataset::meta::Meta {
        rate_hz: Some(fps),
        lerobot: Some(
            serde_json::json!({"source": dir, "robot_type": info["robot_type"], "action": action}),
        ),
        layout_name: info["mtdata"]["layout"].as_str().map(str::to_owned),
        ..mtdata_dataset::meta::Meta::new()
    };
    if !commands.is_empty() {
        meta.set_commands(&encoder, commands.clone());
    }
    Ok(ImportSummary {
        dataset: Dataset {
            channels,
            sequences,
            meta,
        },
        frames,
        tasks,
        unparsed,
        action,
    })
}

/// An episode as read: (episode_index, task_index, timestamps, state rows,
/// action rows, per image feature its frames' bytes).
type RawEpisode = (i64, i64, Vec<f64>, Vec<f64>, Vec<f64>, Vec<Vec<Vec<u8>>>);

/// Whether `action` is the next state (or, with `delta`, the difference to
/// it), the last frame repeating its own, to float32 precision.
fn is_next(state: &[f64], action: &[f64], width: usize, delta: bool) -> bool {
    let n = state.len() / width.max(1);
    (0..n).all(|k| {
        let next = (k + 1).min(n.saturating_sub(1));
        (0..width).all(|c| {
            let now = state[k * width + c];
            let then = state[next * width + c];
            let want = if delta { then - now } else { then };
            let got = action[k * width + c];
            // float32 rounding of both states, relative to their size.
            (got - want).abs() <= 1e-6 * now.abs().max(then.abs()).max(1.0)
        })
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::{ExportOptions, export};

    /// A real export of two 6-step sequences of two joints.
    fn exported() -> (tempfile::TempDir, PathBuf) {
        let sequence = |id: &str, command: &str| Sequence {
            id: id.to_string(),
            command: Some(command.to_string()),
            split: None,
            stamp_ns: (0..6).map(|k| k * 100_000_000).collect(),
            values: (0..12).map(|k| f64::from(k) * 0.1).collect(),
            frames: Vec::new(),
        };
        let dataset = Dataset {
            channels: vec!["arm.j0".to_string(), "arm.j1".to_string()],
            sequences: vec![
                sequence("a", "touch the ball"),
                sequence("b", "push the box"),
            ],
            meta: mtdata_dataset::meta::Meta {
                rate_hz: Some(10.0),
                ..Default::default()
            },
        };
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("lr");
        export(&dataset, &dir, &ExportOptions::default()).unwrap();
        (root, dir)
    }

    fn set_state_width(dir: &Path, width: u64) {
        let path = dir.join("meta/info.json");
        let mut info: Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        info["features"]["observation.state"]["shape"][0] = width.into();
        std::fs::write(&path, info.to_string()).unwrap();
    }

    #[test]
    fn a_huge_state_width_is_an_error_before_names_are_made() {
        // shape [2^62]: the default names `state.0 ..` were made for the
        // declared width before any row was read (an endless allocation),
        // and rows x width overflowed.
        let (_root, dir) = exported();
        assert!(import(&dir, None).is_ok());
        set_state_width(&dir, 1 << 62);
        let err = import(&dir, None).unwrap_err().to_string();
        assert!(
            err.contains("width other than 4611686018427387904"),
            "{err}"
        );
    }

    #[test]
    fn data_without_frames_is_an_error() {
        // With no rows a declared width cannot be checked, so it is refused.
        let (_root, dir) = exported();
        let data = dir.join("data/chunk-000/file-000.parquet");
        let mut frame = read_frame(&data).unwrap().head(Some(0));
        let file = std::fs::File::create(&data).unwrap();
        ParquetWriter::new(file).finish(&mut frame).unwrap();
        set_state_width(&dir, 1 << 40);
        let err = import(&dir, None).unwrap_err().to_string();
        assert!(err.contains("no frames"), "{err}");
    }
}
