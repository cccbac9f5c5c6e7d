//! The export: frames, statistics, file plan, then every file into a
//! temporary folder beside the target, renamed into place at the end.

use std::path::{Path, PathBuf};

use super::frames::{self, Frames};
use super::info::{self, file_path};
use super::parquet::{self, EpisodeRow, FileIndex};
use super::stats::FeatureStats;
use super::{Error, ExportOptions, Result, io};
use mtdata_dataset::dataset::Dataset;

/// What an export wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportSummary {
    /// The dataset folder.
    pub dir: PathBuf,
    /// Episodes (one per sequence).
    pub episodes: usize,
    /// Frames in all episodes.
    pub frames: usize,
    /// The distinct tasks, by task_index.
    pub tasks: Vec<String>,
    /// Data files written.
    pub data_files: usize,
    /// `observation.state` names.
    pub state_names: Vec<String>,
    /// `action` names.
    pub action_names: Vec<String>,
    /// Frames per second.
    pub fps: f64,
    /// The image features, `observation.images.<group>`, with their
    /// `[height, width, channels]`.
    pub images: Vec<(String, [usize; 3])>,
}

impl ExportSummary {
    /// What `mtdata export lerobot --json` prints (and Python's
    /// `export_lerobot` returns).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "output": self.dir,
            "episodes": self.episodes,
            "frames": self.frames,
            "tasks": self.tasks,
            "data_files": self.data_files,
            "fps": self.fps,
            "observation.state": self.state_names,
            "action": self.action_names,
            "images": self.images.iter().map(|(n, s)| serde_json::json!({"feature": n, "shape": s})).collect::<Vec<_>>(),
        })
    }
}

/// Exports `dataset` as a LeRobot v3.0 dataset in the folder `dir`.
///
/// Nothing is written at `dir` unless the whole export succeeds (the folder
/// is built as `DIR.mtdata-tmp` and renamed); an existing, non-empty `dir` is
/// refused unless `options.force`, and even then only when it holds nothing
/// but a LeRobot dataset's entries (see [`is_export_entry`]).
pub fn export(dataset: &Dataset, dir: &Path, options: &ExportOptions) -> Result<ExportSummary> {
    let (staged, summary) = export_staged(dataset, dir, options)?;
    staged.commit()?;
    Ok(summary)
}

/// [`export`] without the final rename: the finished folder waits under its
/// temporary name until the caller commits it (dropped, it is removed), so a
/// command that writes several outputs publishes them together at its end.
pub fn export_staged(
    dataset: &Dataset,
    dir: &Path,
    options: &ExportOptions,
) -> Result<(mtdata_output::AtomicDir, ExportSummary)> {
    if options.chunks_size == 0
        || !(options.data_files_size_in_mb.is_finite() && options.data_files_size_in_mb > 0.0)
    {
        return Err(Error::Options {
            problem: format!(
                "chunks_size ({}) and data_files_size_in_mb ({}) must be positive",
                options.chunks_size, options.data_files_size_in_mb
            ),
        });
    }
    let dir = mtdata_output::Target::dir(dir, is_export_entry)
        .check(&[], options.force)?
        .path()
        .to_path_buf();
    let dir = dir.as_path();
    let frames = frames::build(dataset, options)?;
    let limit = options.data_files_size_in_mb * 1024.0 * 1024.0;
    let image_bytes: usize = frames
        .images
        .iter()
        .map(|i| i.bytes.iter().map(Vec::len).sum::<usize>() / i.bytes.len().max(1))
        .sum();
    let frame_bytes =
        4 * (frames.state_names.len() + frames.action_names.len()) + 4 + 4 * 8 + image_bytes;
    let lengths: Vec<usize> = frames.episodes.iter().map(|e| e.to - e.from).collect();
    let data_plan = plan(&lengths, frame_bytes as f64, limit, options.chunks_size);
    // A row of meta/episodes is mostly its stats: 9 lists per feature of its width.
    let row_bytes = 8 * 9 * (frames.state_names.len() + frames.action_names.len() + 5) + 256;
    let meta_plan = plan(
        &vec![1; lengths.len()],
        row_bytes as f64,
        limit,
        options.chunks_size,
    );

    let tmp = mtdata_output::AtomicDir::create(dir)?;
    let root = tmp.path();

    let mut data_files = 0;
    for (first, last) in runs(&data_plan) {
        let at = data_plan[first];
        let from = frames.episodes[first].from;
        let to = frames.episodes[last].to;
        let path = root.join(file_path("data", at.chunk, at.file));
        parquet::write_data(&path, &frames, from, to)?;
        data_files += 1;
    }
    let rows: Vec<EpisodeRow> = frames
        .episodes
        .iter()
        .enumerate()
        .map(|(e, ep)| EpisodeRow {
            task: &frames.tasks[ep.task_index],
            sequence: &ep.sequence,
            transcript: ep.transcript.as_deref(),
            length: ep.to - ep.from,
            data: data_plan[e],
            from: ep.from,
            to: ep.to,
            meta: meta_plan[e],
            stats: feature_stats(&frames, e..e + 1, ep.from, ep.to),
        })
        .collect();
    for (first, last) in runs(&meta_plan) {
        let at = meta_plan[first];
        let path = root.join(file_path("meta/episodes", at.chunk, at.file));
        parquet::write_episodes(&path, first, &rows[first..=last])?;
    }
    parquet::write_tasks(&root.join("meta/tasks.parquet"), &frames.tasks)?;
    let stats = feature_stats(&frames, 0..frames.episodes.len(), 0, frames.len());
    write_text(&root.join("meta/stats.json"), &info::stats_json(&stats))?;
    write_text(
        &root.join("meta/info.json"),
        &info::info_json(
            &frames,
            options,
            robot_type(dataset, options).as_deref(),
            dataset.meta.layout_name.as_deref(),
        ),
    )?;

    let summary = ExportSummary {
        dir: dir.to_path_buf(),
        episodes: frames.episodes.len(),
        frames: frames.len(),
        tasks: frames.tasks,
        data_files,
        state_names: frames.state_names,
        action_names: frames.action_names,
        fps: frames.fps,
        images: frames
            .images
            .iter()
            .map(|i| {
                let s = i.shape;
                (
                    i.name.clone(),
                    [s.height as usize, s.width as usize, usize::from(s.channels)],
                )
            })
            .collect(),
    };
    Ok((tmp, summary))
}

/// The entries of a LeRobot dataset folder, which `--force` may replace.
pub fn is_export_entry(entry: &Path) -> bool {
    let name = entry.file_name().and_then(|n| n.to_str()).unwrap_or("");
    matches!(name, "meta" | "data" | "videos" | "images" | "README.md")
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    std::fs::write(path, text).map_err(io(path))
}

/// Stats of frames `from..to` (episodes `episodes`) for every feature, in feature order.
fn feature_stats(
    frames: &Frames,
    episodes: std::ops::Range<usize>,
    from: usize,
    to: usize,
) -> Vec<(String, FeatureStats)> {
    let widen = |v: &[f32]| v.iter().map(|x| f64::from(*x)).collect::<Vec<_>>();
    let ints = |v: &[i64]| v.iter().map(|x| *x as f64).collect::<Vec<_>>();
    let ds = frames.state_names.len();
    let da = frames.action_names.len();
    let index: Vec<f64> = (from..to).map(|i| i as f64).collect();
    let mut out = vec![
        (
            "observation.state".to_owned(),
            FeatureStats::compute(&widen(&frames.state[from * ds..to * ds]), ds, false),
        ),
        (
            "action".to_owned(),
            FeatureStats::compute(&widen(&frames.action[from * da..to * da]), da, false),
        ),
    ];
    out.extend(frames.images.iter().map(|i| {
        (
            i.name.clone(),
            super::images::stats(i, episodes.clone(), to - from),
        )
    }));
    let columns = [
        ("timestamp", widen(&frames.timestamp[from..to]), false),
        ("frame_index", ints(&frames.frame_index[from..to]), true),
        ("episode_index", ints(&frames.episode_index[from..to]), true),
        ("index", index, true),
        ("task_index", ints(&frames.task_index[from..to]), true),
    ];
    out.extend(columns.into_iter().map(|(name, values, integer)| {
        (name.to_owned(), FeatureStats::compute(&values, 1, integer))
    }));
    out
}

/// Assigns each episode a file as the reference writer does: an episode
/// never spans files, and a new file starts when the current one's size
/// plus this episode's would reach `limit` bytes; a chunk folder holds
/// `chunks_size` files. Sizes are estimated from the raw column bytes (the
/// reference measures the compressed file so far), so files stay under the limit.
pub(crate) fn plan(
    lengths: &[usize],
    unit_bytes: f64,
    limit: f64,
    chunks_size: usize,
) -> Vec<FileIndex> {
    let mut at = FileIndex { chunk: 0, file: 0 };
    let mut size = 0.0;
    let mut out = Vec::with_capacity(lengths.len());
    for (e, &n) in lengths.iter().enumerate() {
        let grow = unit_bytes * n as f64;
        if e > 0 && size + grow >= limit {
            at = if at.file + 1 == chunks_size {
                FileIndex {
                    chunk: at.chunk + 1,
                    file: 0,
                }
            } else {
                FileIndex {
                    chunk: at.chunk,
                    file: at.file + 1,
                }
            };
            size = 0.0;
        }
        size += grow;
        out.push(at);
    }
    out
}

/// Runs of consecutive equal entries, as (first, last) indices.
fn runs(plan: &[FileIndex]) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = Vec::new();
    for (i, at) in plan.iter().enumerate() {
        match out.last_mut() {
            Some((first, last)) if plan[*first] == *at => *last = i,
            _ => out.push((i, i)),
        }
    }
    out
}

/// The robot_type to record: the option, else the `robot` of the dataset's
/// layout (its recorded text, else the shipped layout of that name).
fn robot_type(dataset: &Dataset, options: &ExportOptions) -> Option<String> {
    use mtdata_dataset::layout::{ChannelLayout, shipped};
    if let Some(robot) = &options.robot_type {
        return Some(robot.clone());
    }
    let robot_of = |text: &str| {
        ChannelLayout::from_toml(text, "the dataset's layout")
            .ok()?
            .robot
    };
    dataset
        .meta
        .layout
        .as_deref()
        .and_then(robot_of)
        .or_else(|| {
            let name = dataset.meta.layout_name.as_deref()?;
            robot_of(shipped(name)?)
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plan_starts_files_and_chunks_like_the_reference() {
        // 10-byte frames, 25-byte limit, 2 files per chunk. Episode 0 (20 B)
        // opens file 0. Episode 1: 20 + 20 >= 25, new file 1. Episode 2:
        // 20 + 20 >= 25 again, and chunk 0 is full, so chunk 1 file 0.
        // Episode 3 (10 B): 20 + 10 >= 25, chunk 1 file 1.
        let plan = plan(&[2, 2, 2, 1], 10.0, 25.0, 2);
        let at: Vec<(usize, usize)> = plan.iter().map(|f| (f.chunk, f.file)).collect();
        assert_eq!(at, vec![(0, 0), (0, 1), (1, 0), (1, 1)]);
        assert_eq!(runs(&plan), vec![(0, 0), (1, 1), (2, 2), (3, 3)]);
        let one = super::plan(&[5, 5, 5], 1.0, 1e9, 1000);
        assert_eq!(runs(&one), vec![(0, 2)]);
    }
}
