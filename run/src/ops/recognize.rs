//! Reading the commands of a dataset back from its motion with a run: the
//! default method chosen from what the data has, the answers scored, and
//! the JSON `mtdata recognize --json` prints.

use std::path::Path;

use mtdata_dataset::dataset::Dataset;
use mtdata_learner::RecognizeParams;

use super::Run;
use crate::analysis::codec::CommandCodec;
use crate::analysis::judged::{Judged, judge};
use crate::analysis::recognition::{
    Accuracy, Answer, CandidateSet, Method, Request, accuracy, recognise_all,
};
use crate::analysis::source::RunSource;
use crate::error::Result;
use crate::learn::train_data_for;

/// Gradient steps on the slow state per candidate finalist or start, by default.
pub const ITERATIONS: usize = 300;
/// Adam's learning rate on the slow state, by default.
pub const LR: f64 = 0.05;
/// The weight of the prior that keeps a candidate's fit near its start, by default.
pub const PRIOR: f64 = 1.0;

/// What to recognise, and how.
#[derive(Debug, Clone)]
pub struct Recognize {
    /// The method; `None` for the default: `candidates`, or `output` when
    /// the data has no command channels.
    pub method: Option<Method>,
    /// The commands `candidates` tries.
    pub candidates: CandidateSet,
    /// Observed fraction and the descent on the slow state.
    pub params: RecognizeParams,
}

/// The answers, with what produced them.
pub struct RecognitionReport {
    /// The method that ran.
    pub method: Method,
    /// The command channels hidden, when the data has them.
    pub commands: Option<CommandCodec>,
    /// One answer per sequence, in dataset order.
    pub answers: Vec<Answer>,
    /// Over the sequences with a recorded command the method can answer.
    pub accuracy: Option<Accuracy>,
    /// What was judged: training data or not, commands not judgeable, a
    /// vocab that differs, data far from training.
    pub judged: Judged,
    /// The settings.
    pub params: RecognizeParams,
}

impl Recognize {
    /// `method` (`None`: the default) from the first `observed` fraction of
    /// each sequence, with the default candidates and descent.
    pub fn new(method: Option<Method>, observed: f64) -> Recognize {
        Recognize {
            method,
            candidates: CandidateSet::Train,
            params: RecognizeParams {
                observed,
                iterations: ITERATIONS,
                lr: LR,
                hidden: Vec::new(),
                prior: PRIOR,
            },
        }
    }
}

impl Run {
    /// Recognises every sequence of `dataset` (read from `path`). `done` is
    /// called once per sequence recognised, from any thread.
    pub fn recognize(
        &self,
        dataset: &Dataset,
        path: &Path,
        request: &Recognize,
        done: &(dyn Fn() + Sync),
    ) -> Result<RecognitionReport> {
        let data = train_data_for(dataset, path, &self.model.channels)?;
        let commands = match CommandCodec::of_dataset(dataset, path)? {
            Some(c) => Some(c),
            None => RunSource::load(&self.dir)?
                .map(|s| CommandCodec::of_source(&s, &self.dir))
                .transpose()?
                .flatten(),
        };
        let method = request.method.unwrap_or(if commands.is_some() {
            Method::Candidates
        } else {
            Method::Output
        });
        let full = Request {
            method,
            candidates: request.candidates,
            params: request.params.clone(),
        };
        let (mut answers, train) = recognise_all(
            &self.model,
            &self.dir,
            dataset,
            &data.sequences,
            commands.as_ref(),
            &full,
            done,
        )?;
        let judged = judge(
            &self.model,
            &self.dir,
            self.weights,
            dataset,
            &data.sequences,
            commands.as_ref(),
            method,
            request.candidates,
            train,
            &mut answers,
        );
        Ok(RecognitionReport {
            method,
            accuracy: accuracy(&answers, &CommandCodec::slots_of(commands.as_ref())),
            judged,
            commands,
            answers,
            params: request.params.clone(),
        })
    }
}

impl RecognitionReport {
    /// What `mtdata recognize --json` prints.
    ///
    /// Per sequence `recorded_<slot>` and `decoded_<slot>` for every slot of
    /// the vocab (`recorded_verb`, `recorded_noun` for Table III), and per
    /// slot `<slot>_accuracy` beside `accuracy` (the whole description).
    pub fn to_json(&self, run: &Run) -> serde_json::Value {
        let slots = CommandCodec::slots_of(self.commands.as_ref());
        let items: Vec<serde_json::Value> = self
            .answers
            .iter()
            .map(|a| {
                let mut item = serde_json::json!({
                    "sequence": a.sequence,
                    "trained_sequence": a.trained,
                    "observed_frames": a.observed_frames,
                    "recorded": a.recorded.as_ref().map(|w| w.join(" ")),
                    "decoded": a.decoded.as_ref().map(|w| w.join(" ")),
                    "matches": a.right(),
                    "judgeable": a.judgeable,
                    "far_from_training": a.far,
                    "margin": a.margin,
                    "rmse_observed": a.rmse_observed,
                    "rmse_rest": a.rmse_rest,
                    "zero_state_rmse_observed": a.zero_rmse.map(|z| z.0),
                    "zero_state_rmse_rest": a.zero_rmse.and_then(|z| z.1),
                    "state": a.state,
                    "neighbour": a.neighbour,
                    "command_values": a.values,
                });
                for (k, slot) in slots.iter().enumerate() {
                    let word = |w: &Option<Vec<String>>| w.as_ref().and_then(|w| w.get(k).cloned());
                    item[format!("recorded_{slot}")] = word(&a.recorded).into();
                    item[format!("decoded_{slot}")] = word(&a.decoded).into();
                }
                item
            })
            .collect();
        let acc = self.accuracy.as_ref();
        let mut json = serde_json::json!({
            "model": run.kind(),
            "method": self.method.as_str(),
            "observed": self.params.observed,
            "iterations": self.params.iterations,
            "hidden_channels": self.commands.as_ref().map(|c| c.columns.clone()).unwrap_or_default(),
            "sequences": items,
            "commands_judged": acc.map_or(0, |a| a.judged),
            "judged": self.judged,
            "notes": self.judged.notes(),
            "accuracy": acc.map(|a| a.command),
            "slots": slots,
        });
        for (k, slot) in slots.iter().enumerate() {
            json[format!("{slot}_accuracy")] = acc.and_then(|a| a.slots.get(k)).map(|s| s.1).into();
        }
        json
    }
}
