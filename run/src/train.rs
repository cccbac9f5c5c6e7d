//! Training into a run folder, fresh or resumed: the settings checked
//! before any data is read, the folder claimed only once the data is known
//! good, a checkpoint every so often, and a stop token that ends training
//! after the GD step in progress with everything saved.
//!
//! The CLI's `mtdata train` and Python's `mtdata.train` are this call with
//! a progress display and a Ctrl-C handler around it.

use std::ops::ControlFlow;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use mtdata_dataset::dataset::Dataset;
use mtdata_learner::{
    ModelKind, Preset, Progress, StopReason, Team, TrainOverlay, TrainParams, TrainState, Trainer,
};
use mtdata_output::write_atomic;

use crate::analysis::source::RunSource;
use crate::error::{Error, Result};
use crate::folder::{RunEvals, RunFiles, save_checkpoint};
use crate::learn::{select_channels, train_data, train_data_for};

/// Where a training starts.
#[derive(Debug, Clone, Copy)]
pub enum Start<'a> {
    /// A new run in the folder `out`.
    Fresh {
        /// The run folder.
        out: &'a Path,
        /// Replace the files of a run already there.
        force: bool,
        /// Channels (names or groups) to train on; empty for all.
        channels: &'a [String],
    },
    /// Continue the run in this folder from its last checkpoint.
    Resume {
        /// The run folder.
        run: &'a Path,
    },
}

/// One training to do.
#[derive(Debug, Clone)]
pub struct Job<'a> {
    /// The dataset file (written by `ingest` or `synth`).
    pub dataset: &'a Path,
    /// A new run or a resumed one.
    pub start: Start<'a>,
    /// The settings; for a resumed run those of [`resumed_params`].
    pub params: TrainParams,
    /// Training time between checkpoints.
    pub checkpoint_every: Duration,
}

/// What a training did.
pub struct Trained {
    /// The run folder's files.
    pub files: RunFiles,
    /// The settings it ran with (as in `config.toml`).
    pub params: TrainParams,
    /// The best and the last weights, evaluated on the training data.
    pub evals: RunEvals,
    /// Why it stopped ([`StopReason::Interrupted`]: by the stop token).
    pub stopped: StopReason,
    /// The state at the end: GD steps, time, the best loss.
    pub state: TrainState,
}

/// What a caller sees of a training: the trainer once made, then every GD
/// step (or Algorithm 1 epoch end). Both default to nothing.
pub trait Watch {
    /// The trainer is made (its thread split is known) and the data read.
    fn started(&mut self, _trainer: &Trainer, _dataset: &Dataset) {}
    /// A GD step (or an epoch end) is done.
    fn step(&mut self, _progress: &Progress) {}
}

/// A [`Watch`] that sees nothing.
impl Watch for () {}

/// The settings of a fresh run: the `preset` for the model kind asked
/// for (MTRNN unless `config` or `flags` say otherwise), on all cores, then
/// `config` (a settings file), then `flags`: each later one wins.
pub fn resolve(preset: Preset, config: Option<&TrainOverlay>, flags: &TrainOverlay) -> TrainParams {
    // The model kind picks the preset's defaults, so find it first.
    let model = flags
        .model
        .or(config.and_then(|c| c.model))
        .unwrap_or(ModelKind::Mtrnn);
    let mut params = preset.params(model);
    params.threads = Team::all_cores();
    if let Some(config) = config {
        params.apply(config);
    }
    params.apply(flags);
    params
}

/// [`resolve`], then refuses a setting the config or the flags give that
/// the resolved schedule does not use (`steps` under algorithm1, `epochs`
/// under batch, ...).
pub fn resolve_checked(
    preset: Preset,
    config: Option<&TrainOverlay>,
    flags: &TrainOverlay,
) -> Result<TrainParams> {
    let params = resolve(preset, config, flags);
    if let Some(config) = config {
        config.check_applies(params.schedule)?;
    }
    flags.check_applies(params.schedule)?;
    Ok(params)
}

/// The settings of the run in `run` (its `config.toml`), with `overlay`
/// applied: what `--resume` trains with.
pub fn resumed_params(run: &Path, overlay: &TrainOverlay) -> Result<TrainParams> {
    let files = RunFiles::new(run);
    let text = std::fs::read_to_string(&files.config).map_err(|error| {
        Error::folder(format!(
            "cannot read {} ({error}); is {} a run folder?",
            files.config.display(),
            run.display()
        ))
    })?;
    let mut params = TrainParams::from_toml(&text)
        .map_err(|e| Error::folder(format!("{}: {e}", files.config.display())))?;
    params.apply(overlay);
    overlay.check_applies(params.schedule)?;
    Ok(params)
}

/// Runs `job`, telling `watch` what happens. Once
/// `stop` is set, training ends after the step in progress, the run is
/// saved, and the result says [`StopReason::Interrupted`]; `--resume`
/// continues it to the same bits as an uninterrupted run.
pub fn train(job: &Job, watch: &mut dyn Watch, stop: &AtomicBool) -> Result<Trained> {
    let params = job.params.clone();
    // Checked before any data is read: a bad setting fails at once.
    let valid = params.check()?;
    let files = match job.start {
        Start::Fresh { out, force, .. } => {
            mtdata_output::Target::dir(out, |_| true).check(&[job.dataset], true)?;
            let files = RunFiles::new(out);
            files.refuse_a_run(force)?;
            files
        }
        Start::Resume { run } => RunFiles::new(run),
    };
    let dataset = Dataset::read(job.dataset)?;
    let (mut trainer, mut curve) = match job.start {
        Start::Resume { .. } => {
            let (model, state, curve) = files.load_resume()?;
            let data = train_data_for(&dataset, job.dataset, &model.channels)?;
            (Trainer::resume(valid, &data, model, state)?, curve)
        }
        Start::Fresh {
            force, channels, ..
        } => {
            let columns = select_channels(&dataset, job.dataset, channels)?;
            let data = train_data(&dataset, &columns);
            let trainer = Trainer::new(valid, &data, None)?;
            // Only now that the data is known good may `force` clear the folder.
            files.prepare(force)?;
            (trainer, Vec::new())
        }
    };
    write_atomic(&files.config, params.to_toml().as_bytes())?;
    RunSource::of(&dataset, job.dataset).save(&files.dir)?;
    let data = train_data_for(&dataset, job.dataset, &trainer.model().channels)?;
    watch.started(&trainer, &dataset);

    let mut saved = Instant::now();
    loop {
        let report = trainer.run(|p| {
            watch.step(p);
            let checkpoint = (p.epoch_end && p.epoch + 1 < params.epochs)
                || saved.elapsed() >= job.checkpoint_every;
            if stop.load(Ordering::SeqCst) || checkpoint {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })?;
        curve.extend(report.curve);
        let stopping = stop.load(Ordering::SeqCst);
        // A pause for a checkpoint is no stop: metrics.json says null then.
        let stopped = (report.finished || stopping).then_some(report.stopped);
        let evals = save_checkpoint(&files, &trainer, &params, &curve, stopped, &data)?;
        saved = Instant::now();
        if report.finished || stopping {
            return Ok(Trained {
                files,
                params,
                evals,
                stopped: report.stopped,
                state: trainer.state().clone(),
            });
        }
    }
}
