//! The context layers' activations over a dataset and their principal
//! components, as a dataset with `fast.i`, `slow.i`, `fast_pc.i` and
//! `slow_pc.i` channels.

use std::path::Path;

use mtdata_dataset::dataset::{Dataset, Sequence};
use mtdata_dataset::meta::Meta;
use mtdata_learner::{Pca, TrainData, activity};
use nalgebra::DMatrix;

use super::Run;
use crate::error::{Error, Result};
use crate::learn::{SYNTH_STEP_NS, train_data_for};

/// What to record.
#[derive(Debug, Clone)]
pub struct ActivityRequest {
    /// Sequence ids to record; empty for all.
    pub sequences: Vec<String>,
    /// Principal components per layer, at least 1.
    pub components: usize,
    /// Mixing ratio (default: the trained one).
    pub alpha: Option<f64>,
}

/// The recorded activity and how much variance each layer's components explain.
pub struct Activity {
    /// The dataset to write.
    pub dataset: Dataset,
    /// Fast layer units.
    pub fast_units: usize,
    /// Slow layer units.
    pub slow_units: usize,
    /// Explained variance ratio of each fast-layer component.
    pub fast_explained: Vec<f64>,
    /// Explained variance ratio of each slow-layer component.
    pub slow_explained: Vec<f64>,
}

fn stack(blocks: &[&DMatrix<f64>]) -> DMatrix<f64> {
    let rows = blocks.iter().map(|b| b.nrows()).sum();
    let cols = blocks.first().map_or(0, |b| b.ncols());
    let mut m = DMatrix::zeros(rows, cols);
    let mut r = 0;
    for b in blocks {
        m.view_mut((r, 0), b.shape()).copy_from(b);
        r += b.nrows();
    }
    m
}

impl Run {
    /// Records the Cf/Cs activations of `dataset` (read from `path`) and
    /// their principal components over all the sequences recorded.
    pub fn activity(
        &self,
        dataset: &Dataset,
        path: &Path,
        request: &ActivityRequest,
    ) -> Result<Activity> {
        if request.components == 0 {
            return Err(Error::analysis("components must be at least 1"));
        }
        let model = &self.model;
        let mut data = train_data_for(dataset, path, &model.channels)?;
        if !request.sequences.is_empty() {
            for id in &request.sequences {
                if !data.sequences.iter().any(|s| s.id == *id) {
                    return Err(Error::analysis(format!(
                        "no sequence `{id}` in {}; it has {}",
                        path.display(),
                        mtdata_output::message::list(&data.ids(), mtdata_output::message::LIST_MAX)
                    )));
                }
            }
            data = TrainData {
                channels: data.channels,
                sequences: data
                    .sequences
                    .into_iter()
                    .filter(|s| request.sequences.contains(&s.id))
                    .collect(),
            };
        }
        let alpha = request.alpha.unwrap_or(model.alpha);
        let acts = activity(model, &data, alpha)?;
        let fast_pca = Pca::fit(
            &stack(&acts.iter().map(|a| &a.fast).collect::<Vec<_>>()),
            request.components,
        )?;
        let slow_pca = Pca::fit(
            &stack(&acts.iter().map(|a| &a.slow).collect::<Vec<_>>()),
            request.components,
        )?;
        let (f, s) = acts
            .first()
            .map_or((0, 0), |a| (a.fast.ncols(), a.slow.ncols()));
        let mut channels: Vec<String> = (0..f).map(|i| format!("fast.{i}")).collect();
        channels.extend((0..s).map(|i| format!("slow.{i}")));
        channels.extend((0..fast_pca.len()).map(|i| format!("fast_pc.{i}")));
        channels.extend((0..slow_pca.len()).map(|i| format!("slow_pc.{i}")));
        let mut sequences = Vec::new();
        for a in &acts {
            let fp = fast_pca.transform(&a.fast)?;
            let sp = slow_pca.transform(&a.slow)?;
            let source = dataset.sequences.iter().find(|q| q.id == a.sequence);
            let mut values = Vec::with_capacity(a.fast.nrows() * channels.len());
            for k in 0..a.fast.nrows() {
                values.extend(a.fast.row(k).iter());
                values.extend(a.slow.row(k).iter());
                values.extend(fp.row(k).iter());
                values.extend(sp.row(k).iter());
            }
            sequences.push(Sequence {
                id: a.sequence.clone(),
                command: source.and_then(|q| q.command.clone()),
                split: source.and_then(|q| q.split.clone()),
                stamp_ns: source.map_or_else(
                    || {
                        (0..a.fast.nrows() as i64)
                            .map(|k| k * SYNTH_STEP_NS)
                            .collect()
                    },
                    |q| q.stamp_ns.clone(),
                ),
                values,
                frames: Vec::new(),
            });
        }
        let meta = Meta {
            activity: Some(serde_json::json!({
                "run": self.dir,
                "dataset": path,
                "model": self.kind(),
                "alpha": alpha,
                "rows": "row k: the state that predicts frame k; row 0 the initial state",
                "fast_pca": fast_pca,
                "slow_pca": slow_pca,
            })),
            ..Meta::new()
        };
        Ok(Activity {
            dataset: Dataset {
                channels,
                sequences,
                meta,
            },
            fast_units: f,
            slow_units: s,
            fast_explained: fast_pca.explained_variance_ratio.clone(),
            slow_explained: slow_pca.explained_variance_ratio.clone(),
        })
    }
}
