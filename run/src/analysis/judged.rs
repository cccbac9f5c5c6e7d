//! What a recognition judged, beside its answers: which sequences were in
//! the run's training data (by their values, not only their names), which
//! recorded commands no answer of the method could match (not judgeable:
//! neither right nor wrong), whether the data's vocab is the run's, and
//! which sequences the run fits far worse than its training data.
//!
//! A score of 0/8 on commands the run never saw, or 100% on its own
//! training set, reads as a finding unless the report says so.

use std::collections::HashSet;
use std::hash::{Hash, Hasher};
use std::path::Path;

use mtdata_dataset::dataset::Dataset;
use mtdata_learner::{Model, SequenceData};
use mtdata_vocab::Vocab;
use serde::Serialize;

use super::codec::CommandCodec;
use super::recognition::{Answer, CandidateSet, Method, TrainingSet, Words, training_set};
use super::source::Weights;

/// An observed error this many times the run's training RMSE is far from
/// the training distribution.
pub const FAR_FACTOR: f64 = 10.0;

/// What a recognition judged.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Judged {
    /// How `trained` was decided: "content" (a hash of each sequence's
    /// values in the model's channels against the run's training data), or
    /// "name" when the training data could not be read.
    pub trained_by: &'static str,
    /// How many of the sequences were in the training data.
    pub trained: usize,
    /// How many sequences in all.
    pub sequences: usize,
    /// What the method can answer: "the training set's 4 commands", "any
    /// verb x noun of the vocab".
    pub candidates: String,
    /// Recorded commands that the method cannot answer, with how many
    /// sequences have each: those sequences are not judgeable.
    pub unanswerable: Vec<(String, usize)>,
    /// Sequences whose recorded command the method cannot answer.
    pub not_judgeable: usize,
    /// How the data's vocab differs from the run's, when it does.
    pub vocab_differs: Option<String>,
    /// Root mean square over the run's training sequences of their RMSE
    /// (model units, from metrics.json), when it is known.
    pub training_rmse: Option<f64>,
    /// Sequences whose observed RMSE is more than [`FAR_FACTOR`] times
    /// `training_rmse`.
    pub far: usize,
}

/// A hash of a sequence's values (shape and bits).
fn content_hash(seq: &SequenceData) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    seq.values.shape().hash(&mut h);
    for v in seq.values.iter() {
        v.to_bits().hash(&mut h);
    }
    h.finish()
}

/// The run's training RMSE for `weights`, from its metrics.json.
fn training_rmse(run: &Path, weights: Weights) -> Option<f64> {
    let text = std::fs::read_to_string(run.join("metrics.json")).ok()?;
    let json: serde_json::Value = serde_json::from_str(&text).ok()?;
    let key = match weights {
        Weights::Best => "best",
        Weights::Last => "last",
    };
    let rmses: Vec<f64> = json[key]["sequences"]
        .as_array()?
        .iter()
        .filter_map(|s| s["rmse"].as_f64())
        .collect();
    if rmses.is_empty() {
        return None;
    }
    Some(crate::ops::eval::root_mean_square(rmses))
}

/// The words of `vocab` as (slot, phrase) with values, for a comparison.
fn words_of(vocab: &Vocab) -> Vec<(String, String, f64)> {
    vocab
        .slots()
        .iter()
        .flat_map(|s| {
            s.entries
                .iter()
                .map(move |e| (s.name.clone(), e.phrase.clone(), e.value))
        })
        .collect()
}

/// How the data's vocab (TOML) differs from the run's, in a line.
fn vocab_difference(data: &str, run: &str) -> Option<String> {
    let (a, b) = (
        Vocab::from_toml_str(data, "the dataset").ok()?,
        Vocab::from_toml_str(run, "the run").ok()?,
    );
    let (wa, wb) = (words_of(&a), words_of(&b));
    if wa == wb {
        return None;
    }
    let phrase = |w: &(String, String, f64)| w.1.clone();
    let only = |x: &[(String, String, f64)], y: &[(String, String, f64)]| -> Vec<String> {
        x.iter()
            .filter(|w| !y.iter().any(|v| v.0 == w.0 && v.1 == w.1))
            .map(phrase)
            .collect()
    };
    let moved: Vec<String> = wa
        .iter()
        .filter(|w| {
            wb.iter()
                .any(|v| v.0 == w.0 && v.1 == w.1 && v.2.to_bits() != w.2.to_bits())
        })
        .map(phrase)
        .collect();
    let mut parts = Vec::new();
    for (what, list) in [
        ("words only in the dataset's vocab", only(&wa, &wb)),
        ("words only in the run's", only(&wb, &wa)),
        ("words with other values", moved),
    ] {
        if !list.is_empty() {
            parts.push(format!(
                "{what}: {}",
                mtdata_output::message::list(&list, 10)
            ));
        }
    }
    Some(parts.join("; "))
}

/// Judges `answers` (of `data`, from `dataset`) in place: each one's
/// `trained` by content and `judgeable`, and the summary. `train` is the
/// run's training set when the recognition read it; otherwise it is read
/// here, and without it `trained` falls back to the sequences' names.
#[allow(clippy::too_many_arguments)]
pub fn judge(
    model: &Model,
    run: &Path,
    weights: Weights,
    dataset: &Dataset,
    data: &[SequenceData],
    commands: Option<&CommandCodec>,
    method: Method,
    candidates: CandidateSet,
    train: Option<TrainingSet>,
    answers: &mut [Answer],
) -> Judged {
    let train = train.or_else(|| training_set(model, run, commands).ok());
    let trained_by = if train.is_some() { "content" } else { "name" };
    // The content of the training sequences the model learned.
    let hashes: Option<HashSet<u64>> = train.as_ref().map(|t| {
        t.data
            .iter()
            .filter(|s| model.sequences.contains(&s.id))
            .map(content_hash)
            .collect()
    });
    for (a, seq) in answers.iter_mut().zip(data) {
        a.trained = match &hashes {
            Some(h) => h.contains(&content_hash(seq)),
            None => model.sequences.contains(&seq.id),
        };
    }
    // What the method can answer: the training set's commands, except the
    // output method (any vocab values), candidates over the vocab, and the
    // methods that answer any pair of the training set's words.
    let grid = matches!(
        (method, candidates),
        (Method::RawPerSlot, _) | (Method::Candidates, CandidateSet::Grid)
    );
    let answerable: Option<Vec<Words>> = match (method, candidates) {
        (Method::Output, _) | (Method::Candidates, CandidateSet::Vocab) => None,
        _ if grid => train.as_ref().map(TrainingSet::grid),
        _ => train.as_ref().map(TrainingSet::distinct_commands),
    };
    let answerable = answerable.as_deref();
    let slots = CommandCodec::slots_of(commands);
    let crossed = slots
        .iter()
        .map(|s| format!("{s}s"))
        .collect::<Vec<_>>()
        .join(" x ");
    let candidates_text = match answerable {
        Some(c) if grid => format!(
            "the {} of the training set's {crossed}",
            if slots.len() == 2 {
                mtdata_output::message::plural(c.len(), "pair", "pairs")
            } else {
                mtdata_output::message::plural(c.len(), "combination", "combinations")
            }
        ),
        Some(c) => format!(
            "the training set's {}",
            mtdata_output::message::plural(c.len(), "command", "commands")
        ),
        None => format!("any {} of the vocab", slots.join(" x ")),
    };
    let mut unanswerable: Vec<(String, usize)> = Vec::new();
    for a in answers.iter_mut() {
        let judgeable = match (&a.recorded, answerable) {
            (Some(r), Some(c)) => c.contains(r),
            (Some(_), None) => true,
            (None, _) => false,
        };
        if !judgeable && let Some(words) = &a.recorded {
            let text = words.join(" ");
            match unanswerable.iter_mut().find(|(t, _)| *t == text) {
                Some((_, k)) => *k += 1,
                None => unanswerable.push((text, 1)),
            }
        }
        a.judgeable = judgeable;
    }
    let vocab_differs = match (
        &dataset.meta.vocab,
        train.as_ref().and_then(|t| t.vocab.as_ref()),
    ) {
        (Some(d), Some(r)) if d != r => vocab_difference(d, r),
        _ => None,
    };
    let rmse = training_rmse(run, weights);
    let mut far = 0;
    for a in answers.iter_mut() {
        a.far = matches!((a.rmse_observed, rmse), (Some(o), Some(t)) if o > FAR_FACTOR * t);
        far += usize::from(a.far);
    }
    Judged {
        trained_by,
        trained: answers.iter().filter(|a| a.trained).count(),
        sequences: answers.len(),
        candidates: candidates_text,
        not_judgeable: unanswerable.iter().map(|(_, k)| k).sum(),
        unanswerable,
        vocab_differs,
        training_rmse: rmse,
        far,
    }
}

impl Judged {
    /// The notes a reader of the answers needs, one line each: data that
    /// was trained on, commands not judgeable, a vocab that differs, data
    /// far from training. Empty when there is nothing to say.
    pub fn notes(&self) -> Vec<String> {
        let mut notes = Vec::new();
        if self.trained > 0 {
            let how = if self.trained_by == "content" {
                "the same values"
            } else {
                "by name; the training data could not be read to compare values"
            };
            let what = if self.trained == self.sequences {
                "this scores the training set, not held-out data".to_owned()
            } else {
                format!("{} are held out", self.sequences - self.trained)
            };
            notes.push(format!(
                "{} of {} were in the run's training data ({how}): {what}",
                self.trained, self.sequences
            ));
        }
        if self.not_judgeable > 0 {
            let list: Vec<String> = self
                .unanswerable
                .iter()
                .map(|(c, k)| format!("{c} ({k})"))
                .collect();
            notes.push(format!(
                "{} not judgeable: the recorded commands {} are not among the candidates ({}); they count as neither right nor wrong",
                mtdata_output::message::plural(self.not_judgeable, "sequence", "sequences"),
                mtdata_output::message::list(&list, 10),
                self.candidates
            ));
        }
        if let Some(d) = &self.vocab_differs {
            notes.push(format!("the dataset's vocab differs from the run's: {d}"));
        }
        if self.far > 0
            && let Some(t) = self.training_rmse
        {
            notes.push(format!(
                "{} far from the training data: observed RMSE over {FAR_FACTOR}x the run's training RMSE {t:.4}; another robot, layout or normalisation? Their answers are unreliable",
                mtdata_output::message::plural(self.far, "sequence is", "sequences are")
            ));
        }
        notes
    }
}
