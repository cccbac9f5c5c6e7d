//! A closed-loop rollout from a training sequence's learned slow state and
//! its first frame, optionally driven by another command.

use std::path::Path;

use mtdata_dataset::dataset::{Dataset, Sequence};
use mtdata_dataset::meta::Meta;
use mtdata_learner::{GenerateRequest, generate};

use super::Run;
use crate::analysis::codec::CommandCodec;
use crate::error::{Error, Result};
use crate::learn::{SYNTH_STEP_NS, train_data_for};

/// What to generate.
#[derive(Debug, Clone)]
pub struct Rollout {
    /// The training sequence whose slow state and first frame start it.
    pub sequence: String,
    /// Frames to produce, the first included (default: the sequence's length).
    pub steps: Option<usize>,
    /// Mixing ratio: 1 is pure closed loop.
    pub alpha: f64,
    /// Pin the command channels to this command's encoding.
    pub command: Option<String>,
}

impl Run {
    /// Generates `rollout` from the training `dataset` (read from `path`):
    /// a dataset in data units of one sequence (frame 0 the recorded first
    /// frame, then the predictions; pinned channels keep their value).
    pub fn generate(&self, dataset: &Dataset, path: &Path, rollout: &Rollout) -> Result<Dataset> {
        let model = &self.model;
        let id = &rollout.sequence;
        let data = train_data_for(dataset, path, &model.channels)?;
        let Some(row) = model.sequences.iter().position(|s| s == id) else {
            return Err(Error::analysis(format!(
                "`{id}` is not a training sequence of {} (they are {}); to start from a new recording, infer its state with `mtdata recognize`",
                self.dir.display(),
                mtdata_output::message::list(&model.sequences, mtdata_output::message::LIST_MAX)
            )));
        };
        let Some(seq) = data.sequences.iter().find(|s| s.id == *id) else {
            return Err(Error::analysis(format!(
                "sequence `{id}` is not in {}",
                path.display()
            )));
        };
        let mut pinned = Vec::new();
        if let Some(text) = &rollout.command {
            let Some(commands) = CommandCodec::of_dataset(dataset, path)? else {
                return Err(Error::analysis(format!(
                    "{} has no command channels to drive with a command",
                    path.display()
                )));
            };
            let Some(idx) = commands.indices(&model.channels) else {
                return Err(Error::analysis(format!(
                    "the model was not trained on the command channels {}",
                    commands.columns.join(", ")
                )));
            };
            pinned = idx.into_iter().zip(commands.encode(text)?).collect();
        }
        let steps = rollout.steps.unwrap_or(seq.values.nrows());
        let req = GenerateRequest {
            slow_init_row: Some(row),
            slow_state: None,
            recording: seq.values.clone(),
            steps,
            alpha: rollout.alpha,
            pinned,
        };
        let frames = generate(model, &req)?;
        let source = dataset.sequences.iter().find(|s| s.id == *id);
        let (t0, dt) = source
            .and_then(|s| {
                Some((
                    *s.stamp_ns.first()?,
                    s.stamp_ns.get(1)? - s.stamp_ns.first()?,
                ))
            })
            .unwrap_or((0, SYNTH_STEP_NS));
        let d = model.channels.len();
        let sequence = Sequence {
            id: id.clone(),
            command: rollout
                .command
                .clone()
                .or_else(|| source.and_then(|s| s.command.clone())),
            split: source.and_then(|s| s.split.clone()),
            stamp_ns: (0..steps as i64).map(|k| t0 + k * dt).collect(),
            values: (0..steps)
                .flat_map(|t| (0..d).map(move |c| (t, c)))
                .map(|(t, c)| frames[(t, c)])
                .collect(),
            frames: Vec::new(),
        };
        let meta = Meta {
            generated: Some(serde_json::json!({
                "run": self.dir,
                "dataset": path,
                "sequence": id,
                "alpha": rollout.alpha,
                "steps": steps,
                "command": rollout.command,
            })),
            ..dataset.meta.carried_over(true)
        };
        Ok(Dataset {
            channels: model.channels.clone(),
            sequences: vec![sequence],
            meta,
        })
    }
}
