//! The bridge between datasets and the learner: a Parquet dataset's
//! sequences as [`TrainData`], Case 1 as a dataset, and predictions written
//! back in the dataset schema so every tool that reads datasets reads them.

use std::path::Path;

use mtdata_learner::{SequenceData, SequenceEval, TrainData};
use nalgebra::DMatrix;

use crate::error::Result;
use mtdata_dataset::Error as DataError;
use mtdata_dataset::dataset::{Dataset, Sequence};

/// Picks the dataset's channels to train on: all of them, or those named in
/// `select` (a full name such as `head.neck_pitch`, or a group such as `head`
/// for all its channels), in dataset order.
pub fn select_channels(dataset: &Dataset, path: &Path, select: &[String]) -> Result<Vec<usize>> {
    if select.is_empty() {
        return Ok((0..dataset.channels.len()).collect());
    }
    // A name selects itself, a group every `group.channel` of it.
    let selects =
        |want: &str, c: &str| c == want || c.split_once('.').is_some_and(|(g, _)| g == want);
    for want in select {
        let known = dataset.channels.iter().any(|c| selects(want, c));
        if !known {
            return Err(DataError::Channels {
                path: path.to_path_buf(),
                problem: format!(
                    "no channel or group `{want}`; the dataset has {}",
                    summarize(&dataset.channels)
                ),
            }
            .into());
        }
    }
    Ok(dataset
        .channels
        .iter()
        .enumerate()
        .filter(|(_, c)| select.iter().any(|w| selects(w, c)))
        .map(|(i, _)| i)
        .collect())
}

/// Channel names, shortened when there are many.
fn summarize(channels: &[String]) -> String {
    if channels.len() <= 12 {
        return channels.join(", ");
    }
    format!(
        "{}, ... ({} channels)",
        channels[..10].join(", "),
        channels.len()
    )
}

/// The dataset's sequences over the channels at `columns`, as the learner's data.
pub fn train_data(dataset: &Dataset, columns: &[usize]) -> TrainData {
    let width = dataset.channels.len();
    let sequences = dataset
        .sequences
        .iter()
        .map(|s| SequenceData {
            id: s.id.clone(),
            values: DMatrix::from_fn(s.len(), columns.len(), |t, c| {
                s.values[t * width + columns[c]]
            }),
        })
        .collect();
    TrainData {
        channels: columns
            .iter()
            .map(|&i| dataset.channels[i].clone())
            .collect(),
        sequences,
    }
}

/// Reads a dataset and picks the channels named `channels` exactly (a model's),
/// saying which are missing.
pub fn train_data_for(dataset: &Dataset, path: &Path, channels: &[String]) -> Result<TrainData> {
    let mut columns = Vec::with_capacity(channels.len());
    let mut missing = Vec::new();
    for name in channels {
        match dataset.channels.iter().position(|c| c == name) {
            Some(i) => columns.push(i),
            None => missing.push(name.clone()),
        }
    }
    if !missing.is_empty() {
        return Err(DataError::Channels {
            path: path.to_path_buf(),
            problem: format!(
                "the model was trained on channels this dataset lacks: {}",
                summarize(&missing)
            ),
        }
        .into());
    }
    Ok(train_data(dataset, &columns))
}

/// Steps of synthetic data are this far apart: Case 1 has no physical rate,
/// and 10 Hz matches the icub43 layout.
pub const SYNTH_STEP_NS: i64 = 100_000_000;

/// Learner data as a dataset (stamps every [`SYNTH_STEP_NS`] from 0), with
/// `meta` attached.
pub fn dataset_from(data: &TrainData, meta: mtdata_dataset::meta::Meta) -> Dataset {
    let sequences = data
        .sequences
        .iter()
        .map(|s| {
            let (t_len, d) = s.values.shape();
            Sequence {
                id: s.id.clone(),
                command: None,
                split: None,
                stamp_ns: (0..t_len as i64).map(|k| k * SYNTH_STEP_NS).collect(),
                values: (0..t_len)
                    .flat_map(|t| (0..d).map(move |c| (t, c)))
                    .map(|(t, c)| s.values[(t, c)])
                    .collect(),
                frames: Vec::new(),
            }
        })
        .collect();
    Dataset {
        channels: data.channels.clone(),
        sequences,
        meta,
    }
}

/// The paper's Case 1 as a dataset, with the metadata `mtdata synth case1`
/// records (version, the synthetic set's name, the nominal rate).
pub fn case1_dataset() -> Dataset {
    let meta = mtdata_dataset::meta::Meta {
        synth: Some("case1".to_owned()),
        rate_hz: Some(1e9 / SYNTH_STEP_NS as f64),
        ..mtdata_dataset::meta::Meta::new()
    };
    dataset_from(&mtdata_learner::case1(), meta)
}

/// Predictions in the dataset schema, data units: step 0 is the recorded
/// first frame (the network's input), steps 1.. the network's predictions.
/// Stamps and commands are the source's.
pub fn predictions_dataset(
    source: &Dataset,
    data: &TrainData,
    evals: &[SequenceEval],
    meta: mtdata_dataset::meta::Meta,
) -> Dataset {
    let sequences = data
        .sequences
        .iter()
        .zip(evals)
        .map(|(s, e)| {
            let (t_len, d) = s.values.shape();
            let original = source.sequences.iter().find(|o| o.id == s.id);
            let values = (0..t_len)
                .flat_map(|t| (0..d).map(move |c| (t, c)))
                .map(|(t, c)| {
                    if t == 0 {
                        s.values[(0, c)]
                    } else {
                        e.predictions_data[(t - 1, c)]
                    }
                })
                .collect();
            Sequence {
                id: s.id.clone(),
                command: original.and_then(|o| o.command.clone()),
                split: original.and_then(|o| o.split.clone()),
                stamp_ns: original.map_or_else(
                    || (0..t_len as i64).map(|k| k * SYNTH_STEP_NS).collect(),
                    |o| o.stamp_ns.clone(),
                ),
                values,
                frames: Vec::new(),
            }
        })
        .collect();
    Dataset {
        channels: data.channels.clone(),
        sequences,
        meta,
    }
}
