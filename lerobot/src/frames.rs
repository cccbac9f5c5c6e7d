//! A dataset as LeRobot frames: which channels make state and action, each
//! episode's task, and the checks (finite values, steps 1/fps apart) made
//! before anything is written.

use mtdata_vocab::Vocab;
use mtdata_vocab::encoder::{Encoder, from_record};

use super::{ActionSpec, Error, ExportOptions, Result, TaskSource};
use mtdata_dataset::dataset::{Dataset, Sequence};
use mtdata_dataset::layout::ChannelLayout;

/// Steps further than this from 1/fps apart are refused, seconds: the
/// tolerance `LeRobotDataset` applies to timestamps by default.
const TOLERANCE_S: f64 = 1e-4;

/// One episode: a half-open range of frames.
#[derive(Debug, Clone)]
pub(crate) struct Episode {
    pub from: usize,
    pub to: usize,
    pub task_index: usize,
    /// The sequence id, kept so that an import gives it back.
    pub sequence: String,
    /// The recorded command text, when there is one.
    pub transcript: Option<String>,
}

/// Every frame of the export, columns row-major where a feature is a vector.
#[derive(Debug, Clone)]
pub(crate) struct Frames {
    pub state_names: Vec<String>,
    pub action_names: Vec<String>,
    pub state: Vec<f32>,
    pub action: Vec<f32>,
    pub timestamp: Vec<f32>,
    pub frame_index: Vec<i64>,
    pub episode_index: Vec<i64>,
    pub task_index: Vec<i64>,
    pub episodes: Vec<Episode>,
    pub tasks: Vec<String>,
    pub fps: f64,
    /// One per image group, `observation.images.<group>`.
    pub images: Vec<super::images::ImageFeature>,
}

impl Frames {
    pub fn len(&self) -> usize {
        self.timestamp.len()
    }
}

/// The command columns: recorded in the metadata, else the layout's.
pub(crate) fn command_columns(dataset: &Dataset) -> Vec<String> {
    if let Some(columns) = &dataset.meta.command_columns {
        return columns.clone();
    }
    dataset
        .meta
        .layout
        .as_deref()
        .and_then(|text| ChannelLayout::from_toml(text, "the dataset's layout").ok())
        .map(|layout| layout.command_columns())
        .unwrap_or_default()
}

/// Channel indices per group (the prefix before the first `.`), in column order.
fn groups(dataset: &Dataset) -> Vec<(String, Vec<usize>)> {
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, name) in dataset.channels.iter().enumerate() {
        let group = name.split('.').next().unwrap_or(name);
        match groups.iter_mut().find(|(g, _)| g == group) {
            Some((_, idx)) => idx.push(i),
            None => groups.push((group.to_owned(), vec![i])),
        }
    }
    groups
}

fn pick(
    all: &[(String, Vec<usize>)],
    wanted: &[String],
    option: &'static str,
) -> Result<Vec<usize>> {
    let mut out = Vec::new();
    for group in wanted {
        let Some((_, idx)) = all.iter().find(|(g, _)| g == group) else {
            let available: Vec<&str> = all.iter().map(|(g, _)| g.as_str()).collect();
            return Err(Error::UnknownGroup {
                option,
                group: group.clone(),
                available: mtdata_output::message::list(
                    &available,
                    mtdata_output::message::LIST_MAX,
                ),
            });
        };
        out.extend(idx);
    }
    Ok(out)
}

/// Builds the frames, checking everything that could fail later.
pub(crate) fn build(dataset: &Dataset, options: &ExportOptions) -> Result<Frames> {
    let all = groups(dataset);
    let commands = command_columns(dataset);
    let state_idx: Vec<usize> = match &options.state_groups {
        Some(wanted) => pick(&all, wanted, "setting `state`")?,
        None => (0..dataset.channels.len())
            .filter(|&i| !commands.contains(&dataset.channels[i]))
            .collect(),
    };
    if state_idx.is_empty() {
        return Err(Error::NoState {
            problem: format!(
                "the dataset's only channels are command columns ({}); export needs joint channels",
                if dataset.channels.is_empty() {
                    "none at all".to_owned()
                } else {
                    dataset.channels.join(", ")
                }
            ),
        });
    }
    let action_idx = match &options.action {
        ActionSpec::Groups(wanted) => Some(pick(&all, wanted, "setting `action`")?),
        _ => None,
    };
    let fps = fps(dataset, options)?;
    let mut tasks = TaskTable::new(dataset, &commands);
    let width = dataset.channels.len();
    let rows: usize = dataset.sequences.iter().map(Sequence::len).sum();
    let name = |idx: &[usize]| -> Vec<String> {
        idx.iter().map(|&i| dataset.channels[i].clone()).collect()
    };
    let mut frames = Frames {
        state_names: name(&state_idx),
        action_names: name(action_idx.as_deref().unwrap_or(&state_idx)),
        state: Vec::with_capacity(rows * state_idx.len()),
        action: Vec::with_capacity(rows * state_idx.len()),
        timestamp: Vec::with_capacity(rows),
        frame_index: Vec::with_capacity(rows),
        episode_index: Vec::with_capacity(rows),
        task_index: Vec::with_capacity(rows),
        episodes: Vec::with_capacity(dataset.sequences.len()),
        tasks: Vec::new(),
        fps,
        images: super::images::build(dataset)?,
    };
    for (e, seq) in dataset.sequences.iter().enumerate() {
        if seq.is_empty() {
            return Err(Error::EmptySequence {
                sequence: seq.id.clone(),
            });
        }
        check_steps(seq, fps)?;
        let used: Vec<usize> = state_idx
            .iter()
            .chain(action_idx.iter().flatten())
            .copied()
            .collect();
        for (k, row) in seq.values.chunks(width).enumerate() {
            if let Some(&c) = used.iter().find(|&&c| !row[c].is_finite()) {
                return Err(Error::NotFinite {
                    sequence: seq.id.clone(),
                    step: k,
                    channel: dataset.channels[c].clone(),
                    value: row[c],
                });
            }
        }
        // The recorded text, trimmed; the task comes from it or the command columns.
        let transcript = seq
            .command
            .as_deref()
            .map(str::trim)
            .filter(|t| !t.is_empty());
        let task_index = tasks.index_of(seq, transcript, options.task)?;
        let from = frames.len();
        let n = seq.len();
        let row = |k: usize| &seq.values[k * width..(k + 1) * width];
        for (k, time_s) in seq.time_s().enumerate() {
            let now = row(k);
            frames
                .state
                .extend(state_idx.iter().map(|&c| now[c] as f32));
            let next = row((k + 1).min(n - 1));
            match (&options.action, &action_idx) {
                (_, Some(idx)) => frames.action.extend(idx.iter().map(|&c| now[c] as f32)),
                (ActionSpec::Delta, None) => frames
                    .action
                    .extend(state_idx.iter().map(|&c| (next[c] - now[c]) as f32)),
                _ => frames
                    .action
                    .extend(state_idx.iter().map(|&c| next[c] as f32)),
            }
            frames.timestamp.push(time_s as f32);
            frames.frame_index.push(k as i64);
            frames.episode_index.push(e as i64);
            frames.task_index.push(task_index as i64);
        }
        frames.episodes.push(Episode {
            from,
            to: frames.len(),
            task_index,
            sequence: seq.id.clone(),
            transcript: transcript.map(str::to_owned),
        });
    }
    frames.tasks = tasks.tasks;
    Ok(frames)
}

fn fps(dataset: &Dataset, options: &ExportOptions) -> Result<f64> {
    let fps = match options.fps {
        Some(fps) => fps,
        None => {
            let Some(rate_hz) = dataset.meta.rate_hz else {
                return Err(Error::Fps {
                    problem: "the dataset records no rate; give setting `fps`".into(),
                });
            };
            rate_hz
        }
    };
    if !(fps.is_finite() && fps > 0.0) {
        return Err(Error::Fps {
            problem: format!("must be a positive number, found {fps}"),
        });
    }
    Ok(fps)
}

fn check_steps(seq: &Sequence, fps: f64) -> Result<()> {
    let period_s = 1.0 / fps;
    for (k, pair) in seq.stamp_ns.windows(2).enumerate() {
        let step_s = (pair[1] - pair[0]) as f64 * 1e-9;
        if (step_s - period_s).abs() > TOLERANCE_S {
            return Err(Error::Fps {
                problem: format!(
                    "sequence `{}` step {} is {step_s} s after the previous, but 1/fps is {period_s} s; give the dataset's own rate as setting `fps`, or re-ingest with setting `rate_hz`",
                    seq.id,
                    k + 1
                ),
            });
        }
    }
    Ok(())
}

/// Distinct tasks in first-seen order. A sequence's task is its command
/// columns decoded by the dataset's vocab ("lift the ball"), else its
/// command text; with [`TaskSource::Transcript`] the text comes first.
struct TaskTable<'a> {
    dataset: &'a Dataset,
    commands: &'a [String],
    tasks: Vec<String>,
    /// Built from the metadata on first use, once for all sequences.
    encoder: std::cell::OnceCell<std::result::Result<Box<dyn Encoder>, String>>,
}

impl<'a> TaskTable<'a> {
    fn new(dataset: &'a Dataset, commands: &'a [String]) -> Self {
        TaskTable {
            dataset,
            commands,
            tasks: Vec::new(),
            encoder: std::cell::OnceCell::new(),
        }
    }

    /// The task index of `seq`, whose trimmed, non-empty command text is `text`.
    fn index_of(
        &mut self,
        seq: &Sequence,
        text: Option<&str>,
        source: TaskSource,
    ) -> Result<usize> {
        let no_task = |why| Error::NoTask {
            sequence: seq.id.clone(),
            why,
        };
        let task = match (source, text) {
            (TaskSource::Transcript, Some(text)) => text.to_owned(),
            (TaskSource::Transcript, None) => self.decode(seq).map_err(no_task)?,
            // No command columns to decode: the recorded text is the command.
            (TaskSource::Command, Some(text)) if self.commands.is_empty() => text.to_owned(),
            (TaskSource::Command, _) => self.decode(seq).map_err(no_task)?,
        };
        Ok(match self.tasks.iter().position(|t| *t == task) {
            Some(i) => i,
            None => {
                self.tasks.push(task);
                self.tasks.len() - 1
            }
        })
    }

    /// The encoder the dataset's metadata describes.
    fn build_encoder(&self) -> std::result::Result<Box<dyn Encoder>, String> {
        let missing =
            |what: &str| format!("the dataset records no {what} to decode its command columns");
        let meta = &self.dataset.meta;
        let vocab_text = meta.vocab.as_deref().ok_or_else(|| missing("vocab"))?;
        let record = meta
            .encoder_record
            .as_ref()
            .ok_or_else(|| missing("encoder record"))?;
        let vocab =
            Vocab::from_toml_str(vocab_text, "the dataset's vocab").map_err(|e| e.to_string())?;
        from_record(vocab, record).map_err(|e| e.to_string())
    }

    fn decode(&self, seq: &Sequence) -> std::result::Result<String, String> {
        if self.commands.is_empty() {
            return Err("the dataset has no command columns".into());
        }
        let encoder = self
            .encoder
            .get_or_init(|| self.build_encoder())
            .as_deref()
            .map_err(String::clone)?;
        let mut values = Vec::with_capacity(self.commands.len());
        for column in self.commands {
            let Some(c) = self.dataset.channels.iter().position(|ch| ch == column) else {
                return Err(format!("command column `{column}` is missing"));
            };
            values.push(seq.values.get(c).copied().unwrap_or(f64::NAN));
        }
        let decoded = encoder.decode(&values).map_err(|e| e.to_string())?;
        Ok(decoded.command())
    }
}
