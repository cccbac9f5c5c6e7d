//! `mtdata ingest` as one call: recordings (iCub sessions and ROS bags,
//! mixed) to a [`Dataset`] with its metadata, exactly as the CLI writes it.
//!
//! [`IngestSettings`] holds what the CLI's flags say, as values, with the
//! CLI's defaults. [`ingest`] resolves the layout, vocab and encoder, gives
//! each input its command, converts each input (a session folder with
//! [`ingest_yarp`], a bag with [`ingest_ros`]), refuses two inputs that give
//! one sequence id, and records the footer. Progress and cancellation go
//! through a callback, so the caller decides how to show them.
//!
//! ```no_run
//! use mtdata_dataset::pipeline::{IngestSettings, ingest};
//!
//! let settings = IngestSettings {
//!     command: Some("grasp the ball".into()),
//!     ..IngestSettings::default()
//! };
//! let ingested = ingest(&["session".into()], &settings, &mut |_| std::ops::ControlFlow::Continue(()))?;
//! ingested.dataset.write("grasp.parquet".as_ref())?;
//! # Ok::<(), mtdata_dataset::Error>(())
//! ```

use std::collections::HashMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use mtdata_align::OnGap;
use mtdata_ingest::ros::{ReaderChoice, StampSource};
use mtdata_ingest::yarp::ParseOptions;
use mtdata_vocab::Vocab;
use mtdata_vocab::encoder::{Encoder, EncoderChoice};

use crate::assembly::{IngestOptions, InputSummary};
use crate::command_source::{Manifest, command_for};
use crate::dataset::Dataset;
use crate::error::{Error, Result};
use crate::kind::{self, Wants};
use crate::layout::{
    ArrayForm, ChannelLayout, DEFAULT_PAIRED, DEFAULT_ROS, DEFAULT_STACKED, DEFAULT_YARP,
    shipped_names,
};
use crate::meta::Meta;
use crate::ros_bag::{RosOptions, ingest_ros};
use crate::yarp_session::ingest_yarp;

/// What an ingest reads besides its inputs. The defaults are the CLI's.
#[derive(Debug, Clone, PartialEq)]
pub struct IngestSettings {
    /// A shipped layout name (`icub43`) or a layout TOML file; `None` picks
    /// `icub43` for yarp sessions and `icub43-ros` for ROS recordings.
    pub layout: Option<String>,
    /// The output rate, Hz; `None` takes the layout's.
    pub rate_hz: Option<f64>,
    /// What a gap does: split the recording, or fail.
    pub on_gap: OnGap,
    /// Skip (and report) malformed lines and reorder out-of-order stamps.
    pub lenient: bool,
    /// The spoken command of every input.
    pub command: Option<String>,
    /// A CSV `input,command` giving each input's command.
    pub manifest: Option<PathBuf>,
    /// A vocab TOML file; `None` is the shipped Table III.
    pub vocab: Option<PathBuf>,
    /// How commands become numbers: `table3`, `onehot`, `word2vec:PATH`, `glove:PATH`.
    pub encoder: String,
    /// Fail on command words the vocab does not know.
    pub strict_words: bool,
    /// ROS bags: which reader.
    pub reader: ReaderChoice,
    /// ROS bags: which time a sample has.
    pub stamp: StampSource,
    /// Image groups store each chosen frame's PNG or JPEG bytes
    /// (`group.image`), so the dataset stands alone.
    pub embed_images: bool,
    /// Array datasets: keep only this split (`train`, `test`). The vocab is
    /// still built from every split's sentences, so each split's file
    /// encodes the same words the same way.
    pub split: Option<String>,
}

impl Default for IngestSettings {
    fn default() -> Self {
        IngestSettings {
            layout: None,
            rate_hz: None,
            on_gap: OnGap::Split,
            lenient: false,
            command: None,
            manifest: None,
            vocab: None,
            encoder: "table3".into(),
            strict_words: false,
            reader: ReaderChoice::Auto,
            stamp: StampSource::Header,
            embed_images: false,
            split: None,
        }
    }
}

impl IngestSettings {
    /// The per-input options of a run with these settings.
    fn options<'a>(
        &self,
        layout: &'a ChannelLayout,
        rate_hz: f64,
        encoder: &'a dyn Encoder,
    ) -> IngestOptions<'a> {
        IngestOptions {
            layout,
            rate_hz,
            on_gap: self.on_gap,
            parse: ParseOptions {
                lenient: self.lenient,
                ..ParseOptions::default()
            },
            encoder,
            strict_words: self.strict_words,
            embed_images: self.embed_images,
        }
    }

    /// The files the settings read (manifest, vocab, layout, embeddings):
    /// with the inputs, what an output must not overwrite.
    pub fn files_read(&self) -> Vec<&Path> {
        let mut files: Vec<&Path> = Vec::new();
        files.extend(self.manifest.as_deref());
        files.extend(self.vocab.as_deref());
        files.extend(self.layout.as_deref().map(Path::new));
        if let Some((_, path)) = self.encoder.split_once(':') {
            files.push(Path::new(path));
        }
        files
    }
}

/// An ingest's result: the dataset, and what each input gave.
#[derive(Debug)]
pub struct Ingested {
    /// The dataset, metadata included: what `mtdata ingest` writes.
    pub dataset: Dataset,
    /// One summary per input, in input order (also in the metadata).
    pub summaries: Vec<InputSummary>,
    /// The rate of the sequences, Hz.
    pub rate_hz: f64,
    /// The vocab TOML built from an array dataset's own sentences (no
    /// setting `vocab` given), to write beside the output.
    pub built_vocab: Option<String>,
}

/// Where an ingest is: called before each input is read. Returning
/// `ControlFlow::Break` stops the ingest with [`Error::Cancelled`].
#[derive(Debug, Clone, Copy)]
pub struct IngestProgress<'a> {
    /// Inputs done so far.
    pub done: usize,
    /// Inputs in all.
    pub total: usize,
    /// The input about to be read (`None` once all are done).
    pub input: Option<&'a Path>,
}

/// Converts `inputs` (session folders and ROS recordings, in any mix) into
/// one dataset, as `mtdata ingest` does.
pub fn ingest(
    inputs: &[PathBuf],
    settings: &IngestSettings,
    progress: &mut dyn FnMut(IngestProgress<'_>) -> ControlFlow<()>,
) -> Result<Ingested> {
    for input in inputs {
        kind::expect(input, Wants::Recording)?;
        if input.is_file() && input.extension().is_some_and(|e| e == "npy" || e == "npz") {
            return Err(Error::WrongKind {
                message: kind::PathKind::of(input).wrong(input, Wants::Recording),
                wants: Wants::Recording,
            });
        }
    }
    let array_layout = match &settings.layout {
        Some(name) => Some(ChannelLayout::resolve(name)?).filter(|l| l.arrays.is_some()),
        None => pick_array_layout(inputs)?
            .map(ChannelLayout::resolve)
            .transpose()?,
    };
    if let Some(layout) = array_layout {
        return ingest_arrays(inputs, settings, layout, progress);
    }
    if let Some(split) = &settings.split {
        return Err(Error::Layout {
            source_name: settings
                .layout
                .clone()
                .unwrap_or_else(|| "the picked layout".into()),
            problem: format!(
                "setting `split` ({split}) picks a split of an array dataset, and these inputs are recordings, which have none; leave it out"
            ),
        });
    }
    let vocab = Vocab::load_or_table3(settings.vocab.as_deref())?;
    let choice: EncoderChoice = settings.encoder.parse()?;
    let encoder = choice.build(vocab)?;
    let (name, picked) = match &settings.layout {
        Some(name) => (name.as_str(), None),
        None => {
            let picked = pick_layout(inputs)?;
            (picked.0, Some(picked))
        }
    };
    let layout = ChannelLayout::resolve(name)?.for_encoder(encoder.as_ref());
    let rate_hz = settings.rate_hz.unwrap_or(layout.rate_hz);
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(Error::Rate { rate_hz });
    }
    let manifest = settings
        .manifest
        .as_deref()
        .map(Manifest::load)
        .transpose()?;
    let options = settings.options(&layout, rate_hz, encoder.as_ref());
    let ros_options = RosOptions {
        reader: settings.reader,
        stamp: settings.stamp,
    };
    let mut sequences = Vec::new();
    let mut summaries = Vec::new();
    let mut seen: HashMap<String, String> = HashMap::new();
    for (done, input) in inputs.iter().enumerate() {
        report(progress, done, inputs.len(), Some(input))?;
        let command = command_for(input, settings.command.as_deref(), manifest.as_ref())?;
        let converted = if mtdata_ingest::ros::bag_kind(input).is_some() {
            ingest_ros(input, command, &options, &ros_options)
        } else {
            ingest_yarp(input, command, &options)
        };
        let converted = converted.map_err(|error| match error {
            Error::Command { input, error, .. } if settings.vocab.is_none() => {
                let hint = vocab_hint(&input, &error);
                Error::Command { input, error, hint }
            }
            other => other,
        });
        let (seqs, summary) = converted.map_err(|error| match picked {
            Some((layout, kind)) if misfit(&error) => Error::PickedLayout {
                layout: layout.to_owned(),
                kind,
                shipped: shipped_names(),
                error: Box::new(error),
            },
            _ => error,
        })?;
        refuse_duplicates(&mut seen, &seqs, input)?;
        sequences.extend(seqs);
        summaries.push(summary);
    }
    let done = Done {
        layout: &layout,
        rate_hz,
        encoder: encoder.as_ref(),
        built_vocab: None,
    };
    done.finish(inputs.len(), progress, sequences, summaries)
}

/// Tells `progress` where the ingest is; [`Error::Cancelled`] when it says stop.
fn report(
    progress: &mut dyn FnMut(IngestProgress<'_>) -> ControlFlow<()>,
    done: usize,
    total: usize,
    input: Option<&Path>,
) -> Result<()> {
    match progress(IngestProgress { done, total, input }) {
        ControlFlow::Break(()) => Err(Error::Cancelled),
        ControlFlow::Continue(()) => Ok(()),
    }
}

/// What every ingest ends with: the last progress call, then the dataset
/// and its footer.
struct Done<'a> {
    layout: &'a ChannelLayout,
    rate_hz: f64,
    encoder: &'a dyn Encoder,
    built_vocab: Option<String>,
}

impl Done<'_> {
    fn finish(
        self,
        total: usize,
        progress: &mut dyn FnMut(IngestProgress<'_>) -> ControlFlow<()>,
        sequences: Vec<crate::dataset::Sequence>,
        summaries: Vec<InputSummary>,
    ) -> Result<Ingested> {
        report(progress, total, total, None)?;
        let dataset = Dataset {
            channels: self.layout.column_names(),
            sequences,
            meta: meta(self.layout, self.rate_hz, self.encoder, &summaries),
        };
        Ok(Ingested {
            dataset,
            summaries,
            rate_hz: self.rate_hz,
            built_vocab: self.built_vocab,
        })
    }
}

/// Refuses a sequence id that an earlier input already gave.
fn refuse_duplicates(
    seen: &mut HashMap<String, String>,
    seqs: &[crate::dataset::Sequence],
    input: &Path,
) -> Result<()> {
    for seq in seqs {
        if let Some(first) = seen.insert(seq.id.clone(), input.display().to_string()) {
            return Err(Error::DuplicateSequence {
                id: seq.id.clone(),
                first,
                second: input.display().to_string(),
            });
        }
    }
    Ok(())
}

/// The shipped array layout (`paired`, `stacked`) for inputs given without
/// a layout, when every input is an array dataset of one form; `None` when
/// none is. Array datasets mixed with recordings need separate ingests.
fn pick_array_layout(inputs: &[PathBuf]) -> Result<Option<&'static str>> {
    let forms: Vec<Option<ArrayForm>> = inputs.iter().map(|i| crate::arrays::form_of(i)).collect();
    let arrays = forms.iter().filter(|f| f.is_some()).count();
    if arrays == 0 {
        return Ok(None);
    }
    if arrays < inputs.len() {
        return Err(Error::NoLayout {
            problem: format!(
                "the inputs mix {arrays} array datasets with {} recordings; ingest them separately",
                inputs.len() - arrays
            ),
            shipped: shipped_names(),
        });
    }
    let paired = forms.iter().all(|f| *f == Some(ArrayForm::Paired));
    let stacked = forms.iter().all(|f| *f == Some(ArrayForm::Stacked));
    match (paired, stacked) {
        (true, _) => Ok(Some(DEFAULT_PAIRED)),
        (_, true) => Ok(Some(DEFAULT_STACKED)),
        _ => Err(Error::NoLayout {
            problem: "the inputs mix paired and stacked array datasets".into(),
            shipped: shipped_names(),
        }),
    }
}

/// `ingest` for array datasets: every input read with the array layout
/// (widened to what the arrays hold), the vocab given or built from the
/// descriptions, then each record assembled into a sequence.
fn ingest_arrays(
    inputs: &[PathBuf],
    settings: &IngestSettings,
    base: ChannelLayout,
    progress: &mut dyn FnMut(IngestProgress<'_>) -> ControlFlow<()>,
) -> Result<Ingested> {
    if settings.command.is_some() || settings.manifest.is_some() {
        return Err(Error::Layout {
            source_name: base.source.clone(),
            problem: "an array dataset's descriptions come from its own files (language folders, descriptions.txt), so settings `command` and `manifest` do not apply; leave them out".into(),
        });
    }
    let mut layout: Option<ChannelLayout> = None;
    let mut read = Vec::with_capacity(inputs.len());
    for (done, input) in inputs.iter().enumerate() {
        report(progress, done, inputs.len(), Some(input))?;
        let (widened, records) = crate::arrays::read(input, &base)?;
        if let Some(first) = &layout
            && first.column_names() != widened.column_names()
        {
            return Err(Error::Arrays {
                path: input.clone(),
                at: None,
                problem: format!(
                    "its arrays make the columns {}, but {} made {}; ingest datasets of different shapes separately",
                    widened.column_names().join(", "),
                    inputs[0].display(),
                    first.column_names().join(", ")
                ),
            });
        }
        layout = Some(widened);
        read.push(records);
    }
    let layout = layout.unwrap_or(base);
    // Borrowed, not copied: the records hold every array and image stack.
    let all: Vec<&crate::arrays::Record> = read.iter().flatten().collect();
    let (vocab, built_vocab) = match (&settings.vocab, layout.command_group()) {
        (Some(path), _) => (Vocab::load(path)?, None),
        (None, Some(_)) if all.iter().any(|r| r.description.is_some()) => {
            let name = inputs
                .first()
                .map(|i| crate::assembly::input_name(i))
                .unwrap_or_default();
            let text =
                crate::arrays::built_vocab::build(&all, &crate::arrays::slots_of(&layout), &name)?;
            let vocab = Vocab::from_toml_str(&text, &format!("<built from {name}>"))?;
            (vocab, Some(text))
        }
        (None, _) => (Vocab::table3(), None),
    };
    if let Some(split) = &settings.split {
        let found: std::collections::BTreeSet<&str> =
            all.iter().filter_map(|r| r.split.as_deref()).collect();
        if !found.contains(split.as_str()) {
            return Err(Error::Arrays {
                path: inputs.first().cloned().unwrap_or_default(),
                at: None,
                problem: format!(
                    "no split `{split}`; the dataset's splits are {}",
                    if found.is_empty() {
                        "none (its folders name no split)".to_owned()
                    } else {
                        found.into_iter().collect::<Vec<_>>().join(", ")
                    }
                ),
            });
        }
        drop(all);
        for records in &mut read {
            records.retain(|r| r.split.as_deref() == Some(split.as_str()));
        }
    }
    let choice: EncoderChoice = settings.encoder.parse()?;
    let encoder = choice.build(vocab)?;
    let layout = layout.for_encoder(encoder.as_ref());
    let rate_hz = settings.rate_hz.unwrap_or(layout.rate_hz);
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(Error::Rate { rate_hz });
    }
    let options = settings.options(&layout, rate_hz, encoder.as_ref());
    let mut sequences = Vec::new();
    let mut summaries = Vec::new();
    let mut seen: HashMap<String, String> = HashMap::new();
    for (input, records) in inputs.iter().zip(&read) {
        let (seqs, sums) = crate::arrays::assemble(records, &options)?;
        refuse_duplicates(&mut seen, &seqs, input)?;
        sequences.extend(seqs);
        summaries.extend(sums);
    }
    let done = Done {
        layout: &layout,
        rate_hz,
        encoder: encoder.as_ref(),
        built_vocab,
    };
    done.finish(inputs.len(), progress, sequences, summaries)
}

/// What to try when a command does not encode with Table III (no setting
/// `vocab` given) because of words it does not know: another vocabulary,
/// the one `synth icub --vocab` left beside the sessions if there is one.
fn vocab_hint(input: &Path, error: &mtdata_vocab::Error) -> String {
    if !error.to_string().contains("unknown word") {
        return String::new();
    }
    let beside = input
        .parent()
        .map(|p| p.join("vocab.toml"))
        .filter(|p| p.is_file());
    match beside {
        Some(v) => format!(
            "; these sessions were made with the vocabulary {}: give setting `vocab={}`",
            v.display(),
            v.display()
        ),
        None => "; no setting `vocab` was given, so Table III was used: if the recording uses another vocabulary, give setting `vocab` with its file".to_owned(),
    }
}

/// The shipped layout for inputs given without one, and what it is for:
/// `icub43` for yarp sessions, `icub43-ros` for ROS recordings. Mixed
/// inputs need a layout that names both ports and topics.
fn pick_layout(inputs: &[PathBuf]) -> Result<(&'static str, &'static str)> {
    let ros = inputs
        .iter()
        .filter(|i| mtdata_ingest::ros::bag_kind(i).is_some())
        .count();
    match ros {
        0 => Ok((DEFAULT_YARP, "yarp sessions")),
        n if n == inputs.len() => Ok((DEFAULT_ROS, "ROS recordings")),
        n => Err(Error::NoLayout {
            problem: format!(
                "the inputs mix {n} ROS recordings and {} yarp sessions, and no shipped layout reads both",
                inputs.len() - n
            ),
            shipped: shipped_names(),
        }),
    }
}

/// An error that says the layout does not fit the recording (a port or
/// topic it names is not there), rather than that the recording is bad.
fn misfit(error: &Error) -> bool {
    matches!(
        error,
        Error::Layout { .. }
            | Error::MissingPort { .. }
            | Error::Ingest(mtdata_ingest::Error::RosTopic { .. })
    )
}

/// The footer of an ingested dataset.
fn meta(
    layout: &ChannelLayout,
    rate_hz: f64,
    encoder: &dyn Encoder,
    summaries: &[InputSummary],
) -> Meta {
    let mut meta = Meta {
        layout: Some(layout.source_text.clone()),
        layout_name: Some(layout.name.clone()),
        rate_hz: Some(rate_hz),
        sources: serde_json::to_value(summaries).ok(),
        ..Meta::new()
    };
    meta.set_commands(encoder, layout.command_columns());
    meta
}
