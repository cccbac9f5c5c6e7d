//! Writing the three kinds of Parquet file, with polars for the pages and
//! [`super::arrow_schema`] for the declared Arrow types.

use std::io::{BufWriter, Write};
use std::path::Path;

use polars::prelude::*;

use super::arrow_schema::{self, ArrowType};
use super::frames::Frames;
use super::stats::{FeatureStats, QUANTILES};
use super::{Error, Result, io};

/// Where one episode's rows live.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct FileIndex {
    pub chunk: usize,
    pub file: usize,
}

fn fail(path: &Path) -> impl Fn(PolarsError) -> Error + '_ {
    move |e| Error::Parquet {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn write(path: &Path, mut frame: DataFrame, schema: String) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    let file = std::fs::File::create(path).map_err(io(path))?;
    let mut out = BufWriter::new(file);
    let metadata = KeyValueMetadata::from_static(vec![("ARROW:schema".to_owned(), schema)]);
    // Snappy, as the reference writer uses: fast to write and to read.
    ParquetWriter::new(&mut out)
        .with_compression(ParquetCompression::Snappy)
        .with_key_value_metadata(Some(metadata))
        .finish(&mut frame)
        .map_err(fail(path))?;
    out.flush().map_err(io(path))?;
    Ok(())
}

fn array(name: &str, values: &[f32], width: usize, path: &Path) -> Result<Column> {
    let flat = Series::new(name.into(), values);
    let shaped = flat
        .reshape_array(&[
            ReshapeDimension::Infer,
            ReshapeDimension::new_dimension(width as u64),
        ])
        .map_err(fail(path))?;
    Ok(shaped.into_column())
}

/// Writes frames `from..to` as one data file.
pub(crate) fn write_data(path: &Path, frames: &Frames, from: usize, to: usize) -> Result<()> {
    let ds = frames.state_names.len();
    let da = frames.action_names.len();
    let index: Vec<i64> = (from as i64..to as i64).collect();
    let columns = vec![
        array(
            "observation.state",
            &frames.state[from * ds..to * ds],
            ds,
            path,
        )?,
        array("action", &frames.action[from * da..to * da], da, path)?,
    ];
    let mut columns = columns;
    for image in &frames.images {
        let cells: Vec<&[u8]> = image.bytes[from..to].iter().map(Vec::as_slice).collect();
        columns.push(Column::new(image.name.as_str().into(), cells));
    }
    columns.extend([
        Column::new("timestamp".into(), &frames.timestamp[from..to]),
        Column::new("frame_index".into(), &frames.frame_index[from..to]),
        Column::new("episode_index".into(), &frames.episode_index[from..to]),
        Column::new("index".into(), index),
        Column::new("task_index".into(), &frames.task_index[from..to]),
    ]);
    let list = |n: usize| ArrowType::FixedSizeList(Box::new(ArrowType::Float32), n as i32);
    let mut types = vec![("observation.state", list(ds)), ("action", list(da))];
    types.extend(
        frames
            .images
            .iter()
            .map(|i| (i.name.as_str(), ArrowType::Binary)),
    );
    types.extend([
        ("timestamp", ArrowType::Float32),
        ("frame_index", ArrowType::Int64),
        ("episode_index", ArrowType::Int64),
        ("index", ArrowType::Int64),
        ("task_index", ArrowType::Int64),
    ]);
    let schema = arrow_schema::encode(&types, &[]);
    let frame = DataFrame::new_infer_height(columns).map_err(fail(path))?;
    write(path, frame, schema)
}

/// Writes `meta/tasks.parquet`: `task_index` and the task as the pandas index.
pub(crate) fn write_tasks(path: &Path, tasks: &[String]) -> Result<()> {
    let index: Vec<i64> = (0..tasks.len() as i64).collect();
    let names: Vec<&str> = tasks.iter().map(String::as_str).collect();
    let frame = DataFrame::new_infer_height(vec![
        Column::new("task_index".into(), index),
        Column::new("__index_level_0__".into(), names),
    ])
    .map_err(fail(path))?;
    // What pandas records for a DataFrame indexed by strings; `lerobot`
    // looks tasks up through that index (`tasks.loc[task]`, `.iloc[i].name`).
    let pandas = serde_json::json!({
        "index_columns": ["__index_level_0__"],
        "column_indexes": [{"name": null, "field_name": null, "pandas_type": "unicode",
                            "numpy_type": "object", "metadata": {"encoding": "UTF-8"}}],
        "columns": [
            {"name": "task_index", "field_name": "task_index", "pandas_type": "int64",
             "numpy_type": "int64", "metadata": null},
            {"name": null, "field_name": "__index_level_0__", "pandas_type": "unicode",
             "numpy_type": "object", "metadata": null}
        ],
        "creator": {"library": "mtdata", "version": mtdata_dataset::VERSION},
        "pandas_version": "2.2.3"
    });
    let schema = arrow_schema::encode(
        &[
            ("task_index", ArrowType::Int64),
            ("__index_level_0__", ArrowType::LargeUtf8),
        ],
        &[("pandas", pandas.to_string())],
    );
    write(path, frame, schema)
}

/// One row of `meta/episodes/`.
pub(crate) struct EpisodeRow<'a> {
    pub task: &'a str,
    /// `mtdata/sequence`: the sequence id, for an import.
    pub sequence: &'a str,
    /// `mtdata/transcript`: the recorded command text (null when none).
    pub transcript: Option<&'a str>,
    pub length: usize,
    pub data: FileIndex,
    pub from: usize,
    pub to: usize,
    pub meta: FileIndex,
    pub stats: Vec<(String, FeatureStats)>,
}

/// Writes rows of `meta/episodes/`, `first` being the first row's episode index.
pub(crate) fn write_episodes(path: &Path, first: usize, rows: &[EpisodeRow]) -> Result<()> {
    let ints = |f: &dyn Fn(&EpisodeRow) -> usize| -> Vec<i64> {
        rows.iter().map(|r| f(r) as i64).collect()
    };
    let mut columns = vec![
        Column::new(
            "episode_index".into(),
            (first as i64..(first + rows.len()) as i64).collect::<Vec<_>>(),
        ),
        Column::new(
            "tasks".into(),
            rows.iter()
                .map(|r| Series::new("".into(), [r.task]))
                .collect::<Vec<_>>(),
        ),
        Column::new("length".into(), ints(&|r| r.length)),
        Column::new("data/chunk_index".into(), ints(&|r| r.data.chunk)),
        Column::new("data/file_index".into(), ints(&|r| r.data.file)),
        Column::new("dataset_from_index".into(), ints(&|r| r.from)),
        Column::new("dataset_to_index".into(), ints(&|r| r.to)),
    ];
    let mut types = vec![
        ("episode_index".to_owned(), ArrowType::Int64),
        (
            "tasks".to_owned(),
            ArrowType::List(Box::new(ArrowType::Utf8)),
        ),
    ];
    for name in [
        "length",
        "data/chunk_index",
        "data/file_index",
        "dataset_from_index",
        "dataset_to_index",
    ] {
        types.push((name.to_owned(), ArrowType::Int64));
    }
    let Some(template) = rows.first() else {
        return Ok(());
    };
    for (f, (feature, stats)) in template.stats.iter().enumerate() {
        let keys = ["min", "max", "mean", "std", "count"]
            .into_iter()
            .chain(QUANTILES.iter().map(|(k, _)| *k));
        for (k, key) in keys.enumerate() {
            let name = format!("stats/{feature}/{key}");
            let integer = key == "count" || (stats.integer && k < 2);
            let cells: Vec<Series> = rows
                .iter()
                .map(|r| {
                    let s = &r.stats[f].1;
                    let values: &[f64] = match k {
                        0 => &s.min,
                        1 => &s.max,
                        2 => &s.mean,
                        3 => &s.std,
                        4 => &[],
                        q => &s.quantiles[q - 5],
                    };
                    if k == 4 {
                        Series::new("".into(), [s.count as i64])
                    } else if integer {
                        Series::new(
                            "".into(),
                            values.iter().map(|v| *v as i64).collect::<Vec<_>>(),
                        )
                    } else {
                        Series::new("".into(), values)
                    }
                })
                .collect();
            columns.push(Column::new(name.as_str().into(), cells));
            let item = if integer {
                ArrowType::Int64
            } else {
                ArrowType::Float64
            };
            types.push((name, ArrowType::List(Box::new(item))));
        }
    }
    columns.push(Column::new(
        "mtdata/sequence".into(),
        rows.iter().map(|r| r.sequence).collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        "mtdata/transcript".into(),
        rows.iter().map(|r| r.transcript).collect::<Vec<_>>(),
    ));
    types.push(("mtdata/sequence".to_owned(), ArrowType::Utf8));
    types.push(("mtdata/transcript".to_owned(), ArrowType::Utf8));
    columns.push(Column::new(
        "meta/episodes/chunk_index".into(),
        ints(&|r| r.meta.chunk),
    ));
    columns.push(Column::new(
        "meta/episodes/file_index".into(),
        ints(&|r| r.meta.file),
    ));
    types.push(("meta/episodes/chunk_index".to_owned(), ArrowType::Int64));
    types.push(("meta/episodes/file_index".to_owned(), ArrowType::Int64));
    let declared: Vec<(&str, ArrowType)> =
        types.iter().map(|(n, t)| (n.as_str(), t.clone())).collect();
    let frame = DataFrame::new_infer_height(columns).map_err(fail(path))?;
    write(path, frame, arrow_schema::encode(&declared, &[]))
}
