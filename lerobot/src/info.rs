//! `meta/info.json` and `meta/stats.json`, keys in the order the reference
//! writer uses (serde_json's own map would sort them).

use serde::Serialize;
use serde::ser::SerializeMap;
use serde_json::{Value, json};

use super::frames::Frames;
use super::stats::FeatureStats;
use super::{CODEBASE_VERSION, ExportOptions};

/// The data file name pattern (also `meta/episodes/` with that prefix).
pub(crate) const DATA_PATH: &str = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet";

/// `chunk-XXX/file-YYY.parquet` below `prefix`.
pub(crate) fn file_path(prefix: &str, chunk: usize, file: usize) -> String {
    format!("{prefix}/chunk-{chunk:03}/file-{file:03}.parquet")
}

/// The features in column order: (name, dtype, shape, names).
pub(crate) fn features(frames: &Frames) -> Vec<(String, &'static str, Vec<usize>, Value)> {
    let mut out = vec![
        (
            "observation.state".to_owned(),
            "float32",
            vec![frames.state_names.len()],
            json!(frames.state_names),
        ),
        (
            "action".to_owned(),
            "float32",
            vec![frames.action_names.len()],
            json!(frames.action_names),
        ),
    ];
    for image in &frames.images {
        let s = image.shape;
        out.push((
            image.name.clone(),
            "image",
            vec![s.height as usize, s.width as usize, usize::from(s.channels)],
            json!(["height", "width", "channels"]),
        ));
    }
    for (name, dtype) in [
        ("timestamp", "float32"),
        ("frame_index", "int64"),
        ("episode_index", "int64"),
        ("index", "int64"),
        ("task_index", "int64"),
    ] {
        out.push((name.to_owned(), dtype, vec![1], Value::Null));
    }
    out
}

/// A map serialized in the order given (a `serde_json::Value` map would sort).
pub(crate) struct Ordered(pub Vec<(String, Json)>);

/// A value of an [`Ordered`] map: plain JSON or another ordered map.
pub(crate) enum Json {
    Value(Value),
    Map(Ordered),
}

impl From<Value> for Json {
    fn from(value: Value) -> Self {
        Json::Value(value)
    }
}

impl Serialize for Ordered {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            match v {
                Json::Value(v) => map.serialize_entry(k, v)?,
                Json::Map(m) => map.serialize_entry(k, m)?,
            }
        }
        map.end()
    }
}

/// A number as JSON: an integer when it is whole (LeRobot writes `fps: 10`).
fn number(x: f64) -> Value {
    if x.fract() == 0.0 && x.abs() < 1e15 {
        json!(x as i64)
    } else {
        json!(x)
    }
}

/// The text of `meta/info.json`.
/// `robot_type` is the resolved one (the option, else the layout's robot);
/// `layout` the dataset's layout name, recorded under `mtdata` so that an
/// import gives it back (the `lerobot` package ignores keys it does not use).
pub(crate) fn info_json(
    frames: &Frames,
    options: &ExportOptions,
    robot_type: Option<&str>,
    layout: Option<&str>,
) -> String {
    let features: Vec<(String, Json)> = features(frames)
        .into_iter()
        .map(|(name, dtype, shape, names)| {
            let feature = Ordered(vec![
                ("dtype".into(), json!(dtype).into()),
                ("shape".into(), json!(shape).into()),
                ("names".into(), names.into()),
            ]);
            (name, Json::Map(feature))
        })
        .collect();
    let episodes = frames.episodes.len();
    let info = Ordered(vec![
        ("codebase_version".into(), json!(CODEBASE_VERSION).into()),
        ("robot_type".into(), json!(robot_type).into()),
        ("total_episodes".into(), json!(episodes).into()),
        ("total_frames".into(), json!(frames.len()).into()),
        ("total_tasks".into(), json!(frames.tasks.len()).into()),
        ("chunks_size".into(), json!(options.chunks_size).into()),
        (
            "data_files_size_in_mb".into(),
            number(options.data_files_size_in_mb).into(),
        ),
        ("video_files_size_in_mb".into(), json!(200).into()),
        ("fps".into(), number(frames.fps).into()),
        (
            "splits".into(),
            json!({"train": format!("0:{episodes}")}).into(),
        ),
        ("data_path".into(), json!(DATA_PATH).into()),
        ("video_path".into(), Value::Null.into()),
        ("features".into(), Json::Map(Ordered(features))),
        ("mtdata".into(), json!({ "layout": layout }).into()),
    ]);
    pretty(&info)
}

/// The text of `meta/stats.json`: (feature, stats) in feature order.
pub(crate) fn stats_json(stats: &[(String, FeatureStats)]) -> String {
    let entries = stats
        .iter()
        .map(|(name, s)| (name.clone(), s.to_json().into()))
        .collect();
    pretty(&Ordered(entries))
}

fn pretty(value: &impl Serialize) -> String {
    // Serializing a map of JSON values cannot fail.
    let mut text = serde_json::to_string_pretty(value).unwrap_or_default();
    text.push('\n');
    text
}
