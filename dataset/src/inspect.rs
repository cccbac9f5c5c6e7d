//! What a recording holds, stream by stream, before any alignment.

use std::path::Path;

use mtdata_ingest::yarp::{ParseOptions, Samples, discover_ports};
use serde::Serialize;

use crate::error::Result;

/// One stream of a recording.
#[derive(Debug, Clone, Serialize)]
pub struct StreamInfo {
    /// Folder relative to the session.
    pub folder: String,
    /// Port name from info.log.
    pub port: Option<String>,
    /// Data type from info.log.
    pub data_type: String,
    /// Samples read.
    pub samples: usize,
    /// Rate, jitter, longest interval, largest gap and dropped packets
    /// (flattened into the row's JSON).
    #[serde(flatten)]
    pub sync: StreamSync,
    /// First to last sample, s.
    pub duration_s: f64,
    /// Values per sample (None for frame streams).
    pub width: Option<usize>,
    /// Stamp columns detected.
    pub stamp_columns: u8,
    /// Disconnect..reconnect holes in info.log.
    pub disconnects: usize,
    /// Sample intervals longer than `max_gap_s`.
    pub spacing_gaps: usize,
    /// Places where seq jumps.
    pub seq_jumps: usize,
    /// Line number of a cut-off last line.
    pub truncated_tail: Option<usize>,
    /// Lines skipped (--lenient).
    pub skipped: usize,
    /// Why data.log could not be read, if it could not.
    pub error: Option<String>,
}

/// Lists every port of a yarp session. A data.log that fails to parse is
/// reported in its row, not as a failure of the whole listing.
pub fn inspect_yarp(input: &Path, parse: &ParseOptions, max_gap_s: f64) -> Result<Vec<StreamInfo>> {
    let max_gap_ns = (max_gap_s * 1e9) as i64;
    let mut rows = Vec::new();
    for port in discover_ports(input)? {
        let mut row = StreamInfo {
            folder: port.rel.clone(),
            port: port.name().map(str::to_string),
            data_type: port.info.data_type.to_string(),
            samples: 0,
            sync: StreamSync::default(),
            duration_s: 0.0,
            width: None,
            stamp_columns: 0,
            disconnects: port.info.holes_ns().len(),
            spacing_gaps: 0,
            seq_jumps: 0,
            truncated_tail: None,
            skipped: 0,
            error: None,
        };
        match port.read_data(parse) {
            Err(e) => row.error = Some(e.to_string()),
            Ok(log) => {
                let stamps = &log.stamp_ns;
                row.spacing_gaps = stamps
                    .windows(2)
                    .filter(|w| w[1] - w[0] > max_gap_ns)
                    .count();
                row.sync = StreamSync::of(stamps, Some(&log.seq), max_gap_ns);
                row.samples = log.len();
                row.duration_s = match (stamps.first(), stamps.last()) {
                    (Some(a), Some(b)) => (b - a) as f64 / 1e9,
                    _ => 0.0,
                };
                row.width = match log.samples {
                    Samples::Numbers { width, .. } => Some(width),
                    Samples::Frames { .. } => None,
                };
                row.stamp_columns = log.report.stamp_columns;
                row.seq_jumps = log.report.seq_jumps;
                row.truncated_tail = log.report.truncated_tail;
                row.skipped = log.report.skipped.len();
            }
        }
        rows.push(row);
    }
    Ok(rows)
}

/// How well one stream was recorded: its rate, stamp jitter, dropped
/// packets and gaps, from its stamps (and seq counters, where it has them).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, serde::Deserialize)]
pub struct StreamSync {
    /// 1 / median sample interval, Hz.
    pub rate_hz: Option<f64>,
    /// Standard deviation of the sample intervals up to `max_gap_s`, ms.
    pub jitter_ms: Option<f64>,
    /// The longest interval up to `max_gap_s`, ms.
    pub max_interval_ms: Option<f64>,
    /// The longest interval of all, s.
    pub largest_gap_s: Option<f64>,
    /// Packets the seq counter skips over (`None`: the stream has no counter).
    pub dropped_packets: Option<u64>,
}

impl StreamSync {
    /// The figures of a stream with sample `stamps` (unix ns, increasing)
    /// and, where it has them, its `seq` counters (`-1`: none attached).
    pub fn of(stamps: &[i64], seq: Option<&[i64]>, max_gap_ns: i64) -> StreamSync {
        let mut intervals: Vec<i64> = stamps.windows(2).map(|w| w[1] - w[0]).collect();
        let (jitter_ms, max_interval_ms) = jitter(&intervals, max_gap_ns);
        let largest_gap_s = intervals.iter().max().map(|&d| d as f64 / 1e9);
        intervals.sort_unstable();
        let rate_hz = intervals
            .get(intervals.len() / 2)
            .filter(|&&d| d > 0)
            .map(|&d| 1e9 / d as f64);
        let dropped_packets = seq.map(|seq| {
            seq.windows(2)
                .filter(|w| w[0] >= 0 && w[1] > w[0] + 1)
                .map(|w| (w[1] - w[0] - 1) as u64)
                .sum()
        });
        StreamSync {
            rate_hz,
            jitter_ms,
            max_interval_ms,
            largest_gap_s,
            dropped_packets,
        }
    }
}

/// (standard deviation, maximum) of the intervals no longer than
/// `max_gap_ns`, ms; `None` without two such intervals.
fn jitter(intervals: &[i64], max_gap_ns: i64) -> (Option<f64>, Option<f64>) {
    let kept: Vec<f64> = intervals
        .iter()
        .filter(|&&d| d <= max_gap_ns)
        .map(|&d| d as f64 / 1e6)
        .collect();
    if kept.len() < 2 {
        return (None, kept.first().copied());
    }
    let mean = kept.iter().sum::<f64>() / kept.len() as f64;
    let var = kept.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (kept.len() - 1) as f64;
    (Some(var.sqrt()), kept.iter().copied().reduce(f64::max))
}

/// One sequence of a dataset.
#[derive(Debug, Clone, Serialize)]
pub struct SequenceInfo {
    /// Its id.
    pub sequence: String,
    /// The command.
    pub command: Option<String>,
    /// Steps.
    pub steps: usize,
    /// First to last step, s.
    pub duration_s: f64,
}

/// One channel of a dataset, over all sequences.
#[derive(Debug, Clone, Serialize)]
pub struct ChannelInfo {
    /// `group.channel`.
    pub name: String,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Mean value.
    pub mean: f64,
}

/// What a Parquet dataset holds.
#[derive(Debug, Clone, Serialize)]
pub struct DatasetInfo {
    /// Sequences in file order.
    pub sequences: Vec<SequenceInfo>,
    /// Channels in column order.
    pub channels: Vec<ChannelInfo>,
    /// Layout name and rate from the metadata.
    pub layout: Option<String>,
    /// Output rate from the metadata.
    pub rate_hz: Option<f64>,
    /// Each sequence's sync report, from `mtdata.sources` (empty for a
    /// dataset written before ingest recorded one, or not by ingest).
    pub sync: Vec<SequenceReport>,
}

/// One sequence's sync report.
#[derive(Debug, Clone, Serialize)]
pub struct SequenceReport {
    /// The sequence.
    pub sequence: String,
    /// Its streams' figures.
    pub streams: Vec<crate::sync_report::SequenceSync>,
}

/// The sync reports the footer's sources hold, in their order.
fn sync_reports(sources: Option<&serde_json::Value>) -> Vec<SequenceReport> {
    let inputs = sources
        .and_then(|s| s.as_array())
        .map_or(&[][..], Vec::as_slice);
    inputs
        .iter()
        .filter_map(|input| input.get("sequences")?.as_array())
        .flatten()
        .filter_map(|seq| {
            let streams = serde_json::from_value(seq.get("streams")?.clone()).ok()?;
            Some(SequenceReport {
                sequence: seq.get("id")?.as_str()?.to_owned(),
                streams,
            })
        })
        .collect()
}

/// Summarises a dataset written by `mtdata ingest`.
pub fn describe_dataset(path: &Path) -> Result<DatasetInfo> {
    let dataset = crate::dataset::Dataset::read(path)?;
    let width = dataset.channels.len();
    let mut channels: Vec<ChannelInfo> = dataset
        .channels
        .iter()
        .map(|name| ChannelInfo {
            name: name.clone(),
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            mean: 0.0,
        })
        .collect();
    let mut rows = 0usize;
    for seq in &dataset.sequences {
        for row in seq.values.chunks_exact(width.max(1)) {
            for (c, &v) in channels.iter_mut().zip(row) {
                c.min = c.min.min(v);
                c.max = c.max.max(v);
                c.mean += v;
            }
            rows += 1;
        }
    }
    for c in &mut channels {
        c.mean /= rows.max(1) as f64;
    }
    Ok(DatasetInfo {
        sequences: dataset
            .sequences
            .iter()
            .map(|s| SequenceInfo {
                sequence: s.id.clone(),
                command: s.command.clone(),
                steps: s.len(),
                duration_s: s.duration_s(),
            })
            .collect(),
        channels,
        layout: dataset.meta.layout_name.clone(),
        rate_hz: dataset.meta.rate_hz,
        sync: sync_reports(dataset.meta.sources.as_ref()),
    })
}

/// Lists every topic of a ROS recording.
pub fn inspect_bag(
    input: &Path,
    reader: mtdata_ingest::ros::ReaderChoice,
) -> Result<Vec<mtdata_ingest::ros::TopicInfo>> {
    Ok(mtdata_ingest::ros::inspect(input, reader)?)
}

/// How [`inspect`] reads its input.
#[derive(Debug, Clone)]
pub struct InspectOptions {
    /// yarp sessions: how lines are parsed (`lenient` skips malformed ones).
    pub parse: ParseOptions,
    /// yarp sessions: sample intervals longer than this count as gaps, s.
    pub max_gap_s: f64,
    /// ROS recordings: which reader.
    pub reader: mtdata_ingest::ros::ReaderChoice,
}

impl Default for InspectOptions {
    fn default() -> Self {
        InspectOptions {
            parse: ParseOptions::default(),
            max_gap_s: 0.5,
            reader: mtdata_ingest::ros::ReaderChoice::Auto,
        }
    }
}

/// What `mtdata inspect` found, by the kind of input.
#[derive(Debug, Clone)]
pub enum Inspection {
    /// A `.parquet` dataset: its sequences and channels.
    Dataset(DatasetInfo),
    /// A ROS recording: one row per topic.
    Bag(Vec<mtdata_ingest::ros::TopicInfo>),
    /// A yarp session: one row per port.
    Session(Vec<StreamInfo>),
    /// An array dataset: its form, splits, modalities and descriptions.
    Arrays(ArraysInfo),
}

/// What an array dataset holds, as `inspect` reports it.
#[derive(Debug, Clone, Serialize)]
pub struct ArraysInfo {
    /// `paired` or `stacked`: the shipped layout that reads it.
    pub form: String,
    /// Always `None`: arrays carry no clock, so steps come at the layout's rate.
    pub stamps: Option<()>,
    /// The layout's rate, Hz: step k is at k / rate_hz.
    pub rate_hz: f64,
    /// Per split (`-` for none): sequences and the fewest and most steps.
    pub splits: Vec<SplitInfo>,
    /// Per joint group: its array and columns.
    pub modalities: Vec<(String, String, usize)>,
    /// Per image group: its array and frame shape (height, width, channels).
    pub images: Vec<(String, String, [usize; 3])>,
    /// The first sequence's description: its sentences, canonical first.
    pub example: Option<Vec<String>>,
    /// Words per sentence, fewest and most.
    pub words: Option<(usize, usize)>,
}

/// One split of an array dataset.
#[derive(Debug, Clone, Serialize)]
pub struct SplitInfo {
    /// Its name.
    pub split: String,
    /// Sequences.
    pub sequences: usize,
    /// Fewest steps of a sequence.
    pub min_steps: usize,
    /// Most steps.
    pub max_steps: usize,
}

/// Reads an array dataset with its shipped layout and describes it.
pub fn describe_arrays(input: &Path, form: crate::layout::ArrayForm) -> Result<ArraysInfo> {
    use crate::layout::{ArrayForm, ChannelLayout, DEFAULT_PAIRED, DEFAULT_STACKED};
    let name = match form {
        ArrayForm::Paired => DEFAULT_PAIRED,
        ArrayForm::Stacked => DEFAULT_STACKED,
    };
    let layout = ChannelLayout::resolve(name)?;
    let (layout, records) = crate::arrays::read(input, &layout)?;
    let mut splits: std::collections::BTreeMap<String, SplitInfo> = Default::default();
    for r in &records {
        let key = r.split.clone().unwrap_or_else(|| "-".into());
        let e = splits.entry(key.clone()).or_insert(SplitInfo {
            split: key,
            sequences: 0,
            min_steps: usize::MAX,
            max_steps: 0,
        });
        e.sequences += 1;
        e.min_steps = e.min_steps.min(r.steps);
        e.max_steps = e.max_steps.max(r.steps);
    }
    let first = records.first();
    let modalities = layout
        .joint_groups()
        .zip(first.map(|r| r.arrays.as_slice()).unwrap_or_default())
        .map(|(g, b)| (g.name.clone(), b.array.clone(), b.cols))
        .collect();
    let images = layout
        .image_groups()
        .zip(first.map(|r| r.images.as_slice()).unwrap_or_default())
        .map(|(g, b)| (g.name.clone(), b.array.clone(), b.shape))
        .collect();
    let sentences = records
        .iter()
        .filter_map(|r| r.description.as_ref())
        .flat_map(|d| d.sentences.iter().map(Vec::len));
    let words = sentences.fold(None, |acc: Option<(usize, usize)>, n| {
        Some(acc.map_or((n, n), |(a, b)| (a.min(n), b.max(n))))
    });
    let example = first
        .and_then(|r| r.description.as_ref())
        .map(|d| d.sentences.iter().map(|s| s.join(" ")).collect());
    Ok(ArraysInfo {
        form: name.to_owned(),
        stamps: None,
        rate_hz: layout.rate_hz,
        splits: splits.into_values().collect(),
        modalities,
        images,
        example,
        words,
    })
}

impl Inspection {
    /// The `--json` form: the dataset's description, or
    /// `{"input", "topics"}` for a bag and `{"input", "streams"}` for a session.
    pub fn to_json(&self, input: &Path) -> serde_json::Value {
        match self {
            Inspection::Dataset(info) => serde_json::to_value(info).unwrap_or_default(),
            Inspection::Bag(topics) => serde_json::json!({ "input": input, "topics": topics }),
            Inspection::Session(streams) => {
                serde_json::json!({ "input": input, "streams": streams })
            }
            Inspection::Arrays(info) => serde_json::json!({ "input": input, "arrays": info }),
        }
    }
}

/// Inspects a dataset (`.parquet`), a ROS recording or a yarp session,
/// whichever `input` is.
pub fn inspect(input: &Path, options: &InspectOptions) -> Result<Inspection> {
    crate::kind::expect(input, crate::kind::Wants::Inspectable)?;
    if input.extension().is_some_and(|e| e == "parquet") {
        return Ok(Inspection::Dataset(describe_dataset(input)?));
    }
    if mtdata_ingest::ros::bag_kind(input).is_some() {
        return Ok(Inspection::Bag(inspect_bag(input, options.reader)?));
    }
    if let Some(form) = crate::arrays::form_of(input) {
        return Ok(Inspection::Arrays(describe_arrays(input, form)?));
    }
    Ok(Inspection::Session(inspect_yarp(
        input,
        &options.parse,
        options.max_gap_s,
    )?))
}
