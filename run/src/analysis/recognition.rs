//! Reading the commands of a dataset back from its motion with a trained
//! run, by one of four [`Method`]s, and scoring them against the recorded
//! commands. The numeric work is `mtdata_learner::recognize`; this module
//! knows the words: which training sequence showed which command, what a
//! candidate's values are, and how values decode.
//!
//! Sequences are recognised in parallel (rayon), one per thread; by
//! `candidates`, all sequences and candidates at once, as the columns of the
//! learner's block passes.

use std::path::Path;

use mtdata_learner::{
    Candidate, Model, RawNearest, RecognizeParams, SequenceData, recognize,
    recognize_candidates_all, recognize_nearest,
};
use rayon::prelude::*;
use serde::Serialize;
use serde::ser::SerializeMap;

use super::codec::CommandCodec;
use super::source::RunSource;
use crate::error::{Error, Result};
use crate::learn::train_data_for;
use mtdata_dataset::dataset::Dataset;

/// How a command is read from the motion (see `mtdata_learner::recognize`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Analysis by synthesis: the candidate command that best explains the motion.
    Candidates,
    /// The command of the nearest learned slow state.
    Nearest,
    /// The mean of the network's command outputs (the reference).
    Output,
    /// No network: the nearest training sequence by raw observed motion.
    RawNearest,
    /// No network, slot by slot: the verb (slot 0) of the nearest training
    /// sequence by raw observed motion, and every other slot's word from the
    /// nearest one among those with another verb, so that it can name a
    /// combination no training sequence showed.
    RawPerSlot,
}

impl Method {
    /// Every method, the default first.
    pub const ALL: [Method; 5] = [
        Method::Candidates,
        Method::Nearest,
        Method::Output,
        Method::RawNearest,
        Method::RawPerSlot,
    ];

    /// Its name on the command line and in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Candidates => "candidates",
            Method::Nearest => "nearest",
            Method::Output => "output",
            Method::RawNearest => "raw-nearest",
            Method::RawPerSlot => "raw-per-slot",
        }
    }
}

/// Which commands `candidates` tries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CandidateSet {
    /// The commands of the training set.
    Train,
    /// Every combination of the vocabulary's words, one per slot (verb x
    /// noun for Table III).
    Vocab,
    /// Every combination of the words in the training set, slot by slot,
    /// whether or not a training sequence showed it (81 on a 9 x 9 grid).
    Grid,
}

/// A command's canonical words, one per slot of the vocab (verb, noun).
pub type Words = Vec<String>;

/// One sequence's answer.
#[derive(Debug, Clone, PartialEq)]
pub struct Answer {
    /// Sequence id.
    pub sequence: String,
    /// Whether it was a training sequence of the run.
    pub trained: bool,
    /// The recorded command, when it has one the vocab parses.
    pub recorded: Option<Words>,
    /// The recognised command.
    pub decoded: Option<Words>,
    /// Confidence in [0, 1] (candidates, nearest: the margin to the runner-up).
    pub margin: Option<f64>,
    /// Observed-motion RMSE of the fitted state, model units (model methods).
    pub rmse_observed: Option<f64>,
    /// RMSE of the closed-loop rest from the fitted state (output only).
    pub rmse_rest: Option<f64>,
    /// The same two from p = 0, the baseline (output only).
    pub zero_rmse: Option<(f64, Option<f64>)>,
    /// The fitted slow state (model methods).
    pub state: Option<Vec<f64>>,
    /// The training sequence the answer came from (nearest, raw-nearest).
    pub neighbour: Option<String>,
    /// The command channels' values read (output only), data units.
    pub values: Option<Vec<f64>>,
    /// Frames observed.
    pub observed_frames: usize,
    /// Whether its recorded command is one the method can answer (see
    /// [`super::judged`]); only these count towards the accuracy.
    pub judgeable: bool,
    /// Whether the run fits it far worse than its training data.
    pub far: bool,
}

impl Answer {
    /// Whether every slot matches the recorded command; `None` when
    /// it has none, or one the method cannot answer (not judgeable).
    pub fn right(&self) -> Option<bool> {
        if !self.judgeable {
            return None;
        }
        Some(self.recorded.as_ref()? == self.decoded.as_ref()?)
    }
}

/// Fractions right, over the sequences with a recorded command. In JSON:
/// `command`, then one key per slot (`verb`, `noun`, ...), then `judged`.
#[derive(Debug, Clone, PartialEq)]
pub struct Accuracy {
    /// Every slot right: the whole description.
    pub command: f64,
    /// Per slot, in slot order: (name, fraction right).
    pub slots: Vec<(String, f64)>,
    /// Sequences judged.
    pub judged: usize,
}

impl Accuracy {
    /// The fraction right of the slot called `name`.
    pub fn slot(&self, name: &str) -> Option<f64> {
        self.slots.iter().find(|(s, _)| s == name).map(|(_, a)| *a)
    }

    /// Slot 0 (the verb of Table III).
    pub fn verb(&self) -> f64 {
        self.slots.first().map_or(0.0, |s| s.1)
    }

    /// Slot 1 (the noun of Table III).
    pub fn noun(&self) -> f64 {
        self.slots.get(1).map_or(0.0, |s| s.1)
    }
}

impl Serialize for Accuracy {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.slots.len() + 2))?;
        map.serialize_entry("command", &self.command)?;
        for (name, right) in &self.slots {
            map.serialize_entry(name, right)?;
        }
        map.serialize_entry("judged", &self.judged)?;
        map.end()
    }
}

/// Accuracy of `answers`, per slot of `slots` (the vocab's slot names);
/// `None` when no sequence has a recorded command that the method can
/// answer.
pub fn accuracy(answers: &[Answer], slots: &[&str]) -> Option<Accuracy> {
    let judged: Vec<(&Words, Option<&Words>)> = answers
        .iter()
        .filter(|a| a.judgeable)
        .filter_map(|a| Some((a.recorded.as_ref()?, a.decoded.as_ref())))
        .collect();
    if judged.is_empty() {
        return None;
    }
    let n = judged.len() as f64;
    let count = |f: &dyn Fn(&Words, &Words) -> bool| {
        judged
            .iter()
            .filter(|(r, d)| d.is_some_and(|d| f(r, d)))
            .count() as f64
            / n
    };
    Some(Accuracy {
        command: count(&|r, d| r == d),
        slots: slots
            .iter()
            .enumerate()
            .map(|(k, name)| ((*name).to_owned(), count(&|r, d| r.get(k) == d.get(k))))
            .collect(),
        judged: judged.len(),
    })
}

/// What to recognise, and how.
#[derive(Debug, Clone)]
pub struct Request {
    /// The method.
    pub method: Method,
    /// Candidates' commands (method `candidates`).
    pub candidates: CandidateSet,
    /// Observed fraction and the descent on p; `hidden` is filled in from
    /// the command channels.
    pub params: RecognizeParams,
}

/// The run's training set: its sequences in the model's channels, each
/// one's command, the command of each of the model's `slow_init` rows, and
/// the vocab it was recorded with. Read once per recognition: the methods
/// that need it and [`super::judged`] share it.
pub struct TrainingSet {
    pub(crate) data: Vec<SequenceData>,
    pub(crate) commands: Vec<Option<Words>>,
    row_commands: Vec<Option<Words>>,
    pub(crate) vocab: Option<String>,
}

impl TrainingSet {
    /// The training sequences' distinct commands, in the order first seen.
    pub(crate) fn distinct_commands(&self) -> Vec<Words> {
        let mut out: Vec<Words> = Vec::new();
        for w in self.commands.iter().flatten() {
            if !out.contains(w) {
                out.push(w.clone());
            }
        }
        out
    }

    /// Every combination of the training set's words, slot by slot, each
    /// slot's words in the order first seen.
    pub(crate) fn grid(&self) -> Vec<Words> {
        let commands = self.distinct_commands();
        let width = commands.first().map_or(0, Vec::len);
        let mut slots: Vec<Vec<String>> = vec![Vec::new(); width];
        for c in &commands {
            for (words, w) in slots.iter_mut().zip(c) {
                if !words.contains(w) {
                    words.push(w.clone());
                }
            }
        }
        product(&slots)
    }
}

/// The canonical command recorded for sequence `id` of `dataset`, when it
/// has one the vocab parses.
fn recorded(dataset: &Dataset, commands: &CommandCodec, id: &str) -> Option<Words> {
    dataset
        .sequences
        .iter()
        .find(|s| s.id == id)
        .and_then(|s| s.command.as_deref())
        .and_then(|t| commands.canonical(t))
}

/// Reads the training set of the run in `run`; its commands are decoded
/// with `commands` (none without it).
pub(crate) fn training_set(
    model: &Model,
    run: &Path,
    commands: Option<&CommandCodec>,
) -> Result<TrainingSet> {
    let source = RunSource::load(run)?.ok_or_else(|| Error::Analysis {
        problem: format!(
            "{} has no source.json, so its training sequences' commands are unknown; this method needs them (try setting `method=output`)",
            run.display()
        ),
    })?;
    let dataset = Dataset::read(&source.dataset).map_err(|e| Error::Analysis {
        problem: format!(
            "cannot read the run's training dataset {} (named in {}/source.json): {e}",
            source.dataset.display(),
            run.display()
        ),
    })?;
    let data = train_data_for(&dataset, &source.dataset, &model.channels)?;
    let of = |id: &str| {
        data.sequences
            .iter()
            .any(|s| s.id == id)
            .then(|| commands.and_then(|c| recorded(&dataset, c, id)))
            .flatten()
    };
    let row_commands = model.sequences.iter().map(|id| of(id)).collect();
    let commands = data.sequences.iter().map(|s| of(&s.id)).collect();
    Ok(TrainingSet {
        data: data.sequences,
        commands,
        row_commands,
        vocab: source.vocab,
    })
}

/// Recognises every sequence of `data` (the model's channels, from
/// `dataset`), whose command channels `commands` describes. Without
/// commands only [`Method::Output`] runs, and only fits the slow state.
/// `done` is called once per sequence recognised, from any thread. Returns
/// the answers, and the run's training set when the method read it.
pub fn recognise_all(
    model: &Model,
    run: &Path,
    dataset: &Dataset,
    data: &[SequenceData],
    commands: Option<&CommandCodec>,
    request: &Request,
    done: &(dyn Fn() + Sync),
) -> Result<(Vec<Answer>, Option<TrainingSet>)> {
    let hidden = match commands {
        Some(c) => c.indices(&model.channels).ok_or_else(|| Error::Analysis {
            problem: format!(
                "the model was not trained on the command channels {:?}, so it cannot recognise commands; train it on them, or use setting `method=output` to fit the slow state only",
                c.columns
            ),
        })?,
        None if request.method == Method::Output => Vec::new(),
        None => {
            return Err(Error::Analysis {
                problem: format!(
                    "the dataset has no command channels (mtdata.command_columns), so method {} has no command to recognise; setting `method=output` fits the slow state only",
                    request.method.as_str()
                ),
            });
        }
    };
    let params = RecognizeParams {
        hidden: hidden.clone(),
        ..request.params.clone()
    };
    let blank = |seq: &SequenceData, n_obs: usize| Answer {
        sequence: seq.id.clone(),
        trained: model.sequences.contains(&seq.id),
        recorded: commands.and_then(|c| recorded(dataset, c, &seq.id)),
        decoded: None,
        margin: None,
        rmse_observed: None,
        rmse_rest: None,
        zero_rmse: None,
        state: None,
        neighbour: None,
        values: None,
        observed_frames: n_obs,
        judgeable: true,
        far: false,
    };
    let frames = |seq: &SequenceData| {
        mtdata_learner::recognize::observed_frames(params.observed, seq.values.nrows())
    };
    let train = match (request.method, commands) {
        (Method::Output, _) | (_, None) => None,
        (_, Some(c)) => Some(training_set(model, run, Some(c))?),
    };
    let answers: Vec<Answer> = match request.method {
        Method::Output => {
            let fits: Vec<_> = data
                .par_iter()
                .map(|seq| {
                    let r = recognize(model, seq, &params);
                    done();
                    r
                })
                .collect::<std::result::Result<_, _>>()?;
            fits.into_iter()
                .zip(data)
                .map(|(r, seq)| {
                    let decoded = match commands {
                        Some(c) => {
                            let d = c.decode(&r.hidden_mean_data)?;
                            Some(d.phrases().into_iter().map(str::to_owned).collect())
                        }
                        None => None,
                    };
                    Ok(Answer {
                        decoded,
                        rmse_observed: Some(r.rmse_observed),
                        rmse_rest: r.rmse_rest,
                        zero_rmse: Some((r.zero_rmse_observed, r.zero_rmse_rest)),
                        state: Some(r.state),
                        values: Some(r.hidden_mean_data),
                        ..blank(seq, r.observed_frames)
                    })
                })
                .collect::<Result<_>>()?
        }
        Method::RawNearest | Method::RawPerSlot => {
            let train = train.as_ref().ok_or_else(no_training)?;
            let joints: Vec<usize> = (0..model.channels.len())
                .filter(|c| !hidden.contains(c))
                .collect();
            let raw = RawNearest::fit(
                &train.data,
                &joints,
                params.observed,
                mtdata_learner::recognize::RAW_POINTS,
            )?;
            data.iter()
                .map(|seq| {
                    let dist = raw.distances(seq)?;
                    let i = nearest_where(&dist, |_| true).ok_or_else(no_training)?;
                    let decoded = match (request.method, &train.commands[i]) {
                        (Method::RawPerSlot, Some(nearest)) => {
                            let verb = &nearest[0];
                            let other = nearest_where(&dist, |j| {
                                train.commands[j].as_ref().is_some_and(|c| c[0] != *verb)
                            });
                            // With one verb only, the nearest sequence's words.
                            let rest = other.unwrap_or(i);
                            train.commands[rest].as_ref().map(|c| {
                                let mut words = c.clone();
                                words[0] = verb.clone();
                                words
                            })
                        }
                        (_, c) => c.clone(),
                    };
                    done();
                    Ok(Answer {
                        decoded,
                        neighbour: Some(train.data[i].id.clone()),
                        ..blank(seq, frames(seq))
                    })
                })
                .collect::<Result<_>>()?
        }
        Method::Nearest => {
            let train = train.as_ref().ok_or_else(no_training)?;
            // The command of each slow_init row, as a label for the margin.
            let labels = &train.row_commands;
            let keys = label_keys(labels);
            let fits: Vec<_> = data
                .par_iter()
                .map(|seq| {
                    let r = recognize_nearest(model, seq, &params, Some(&keys));
                    done();
                    r
                })
                .collect::<std::result::Result<_, _>>()?;
            fits.into_iter()
                .zip(data)
                .map(|(r, seq)| Answer {
                    decoded: labels[r.row].clone(),
                    margin: r.margin,
                    rmse_observed: Some(r.rmse_observed),
                    state: Some(r.state),
                    neighbour: Some(model.sequences[r.row].clone()),
                    ..blank(seq, r.observed_frames)
                })
                .collect()
        }
        Method::Candidates => {
            let train = train.as_ref().ok_or_else(no_training)?;
            let commands = commands.ok_or_else(no_training)?;
            let words = candidate_words(commands, train, request.candidates);
            let candidates: Vec<Candidate> = words
                .iter()
                .map(|w| {
                    let starts = candidate_rows(&train.row_commands, w, request.candidates)
                        .into_iter()
                        .map(|row| mtdata_learner::recognize::learned_state(model, row))
                        .collect();
                    Ok(Candidate {
                        values: commands.encode(&w.join(" "))?,
                        starts,
                    })
                })
                .collect::<Result<_>>()?;
            // Every sequence's candidates are the columns of the same block
            // passes, spread over the threads by the learner.
            // The bar counts sequences: it moves one whenever another
            // sequence's share of all the fits' iterations is done.
            let ticked = std::sync::Mutex::new(0usize);
            let n = data.len();
            let tick_to = |due: usize| {
                let mut t = ticked
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
                while *t < due.min(n) {
                    *t += 1;
                    done();
                }
            };
            let progress = |its: usize, total: usize| {
                tick_to((its * n).checked_div(total).unwrap_or(n));
            };
            let fits = recognize_candidates_all(model, data, &params, &candidates, &progress)?;
            tick_to(n);
            fits.into_iter()
                .zip(data)
                .map(|(r, seq)| Answer {
                    decoded: Some(words[r.best].clone()),
                    margin: Some(r.margin),
                    rmse_observed: r.rmse.get(r.best).copied(),
                    state: Some(r.state),
                    ..blank(seq, r.observed_frames)
                })
                .collect()
        }
    };
    Ok((answers, train))
}

/// Index of the smallest of `dist` among the indices `keep` accepts.
fn nearest_where(dist: &[f64], keep: impl Fn(usize) -> bool) -> Option<usize> {
    (0..dist.len())
        .filter(|&j| keep(j))
        .min_by(|&a, &b| dist[a].total_cmp(&dist[b]))
}

fn no_training() -> Error {
    Error::Analysis {
        problem: "internal: the training set or the commands were not loaded".to_owned(),
    }
}

/// A small integer per distinct label (unlabelled rows get their own).
fn label_keys(labels: &[Option<Words>]) -> Vec<usize> {
    let mut seen: Vec<&Words> = Vec::new();
    labels
        .iter()
        .enumerate()
        .map(|(row, l)| match l {
            Some(w) => match seen.iter().position(|s| *s == w) {
                Some(k) => k,
                None => {
                    seen.push(w);
                    seen.len() - 1
                }
            },
            None => usize::MAX - row,
        })
        .collect()
}

/// The `slow_init` rows whose learned states start a candidate's fits.
/// Over the grid, for every candidate alike, the rows that share a word
/// with it in some slot (its own among them when it was trained): a pair never
/// trained has no rows of its own, and giving the trained ones only theirs
/// would let a trained pair's state, which already holds its motion, decide
/// instead of the command. Otherwise the rows of its command, or the rows
/// sharing a word when it has none.
fn candidate_rows(rows: &[Option<Words>], w: &Words, set: CandidateSet) -> Vec<usize> {
    let of = |keep: &dyn Fn(&Words) -> bool| -> Vec<usize> {
        (0..rows.len())
            .filter(|&r| rows[r].as_ref().is_some_and(keep))
            .collect()
    };
    let sharing = || of(&|c| c.iter().zip(w).any(|(a, b)| a == b));
    if set == CandidateSet::Grid {
        return sharing();
    }
    let same = of(&|c| c == w);
    if same.is_empty() { sharing() } else { same }
}

/// The candidates' words: the training set's distinct commands in the
/// order first seen, every combination of the training set's words, or
/// every combination of the vocab's words.
fn candidate_words(commands: &CommandCodec, train: &TrainingSet, set: CandidateSet) -> Vec<Words> {
    match set {
        CandidateSet::Train => train.distinct_commands(),
        CandidateSet::Grid => train.grid(),
        CandidateSet::Vocab => {
            let slots: Vec<Vec<String>> = commands
                .encoder
                .vocab()
                .slots()
                .iter()
                .map(|s| s.entries.iter().map(|e| e.phrase.clone()).collect())
                .collect();
            product(&slots)
        }
    }
}

/// Every combination of one word per slot, the first slot slowest.
fn product(slots: &[Vec<String>]) -> Vec<Words> {
    slots.iter().fold(vec![Vec::new()], |acc, words| {
        acc.iter()
            .flat_map(|prefix| {
                words.iter().map(move |w| {
                    let mut next = prefix.clone();
                    next.push(w.clone());
                    next
                })
            })
            .collect()
    })
}
