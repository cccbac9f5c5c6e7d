//! `mtdata train`: MTRNN / MTGRU training into a run folder.

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, bail};
use mtdata::dataset::Dataset;
use mtdata::learn::{select_channels, train_data, train_data_for};
use mtdata_learner::{
    Model, ModelKind, NormalizeMode, OptimizerKind, Schedule, TrainOverlay, TrainParams,
    TrainState, Trainer,
};

use super::model_args::{ModelArg, PresetArg};
use super::run_dir::{RunFiles, save_run};

/// Train an MTRNN or MTGRU (MODEL.md) on a dataset and write a run folder.
///
/// Settings start from a preset (the paper's Table I for case1, Table IV for case2), then
/// a --config TOML file, then the flags: each later one wins. The resolved settings are
/// checked once, before any data is touched, and saved as RUN/config.toml.
///
/// The run folder holds model.safetensors (all weights, the learned slow initial states,
/// and metadata: model kind, sizes, tau, alpha, channels, sequence ids, normalisation),
/// optimizer.safetensors (for --resume), config.toml, curve.csv (epoch, sequence,
/// iterations, loss, rmse, wall_ms) and metrics.json. Ctrl-C stops after the current GD
/// step and saves a complete checkpoint; `--resume RUN` continues it exactly.
///
/// Examples:
///   mtdata synth case1 -o c1.parquet
///   mtdata train c1.parquet --model mtgru -o run
///   mtdata train c1.parquet --model mtrnn --optimizer adam --lr 1e-3 --schedule batch --steps 5000 -o run2
///   mtdata train c1.parquet --resume run
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// A dataset written by `mtdata ingest` or `mtdata synth`.
    #[arg(value_name = "DATASET")]
    dataset: PathBuf,
    /// The run folder to write.
    #[arg(short, long, value_name = "RUN", required_unless_present = "resume")]
    output: Option<PathBuf>,
    /// Continue the run in this folder (its config.toml; flags given here override it).
    #[arg(long, value_name = "RUN", conflicts_with_all = ["output", "preset", "config"])]
    resume: Option<PathBuf>,
    /// Replace an existing run folder's files.
    #[arg(long)]
    force: bool,
    /// Channels to train on: names (head.neck_pitch) or groups (head), comma-separated.
    /// Default: every channel of the dataset.
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    channels: Vec<String>,
    /// Starting settings: the paper's Case 1 (Table I) or Case 2 (Table IV).
    #[arg(long, value_enum, default_value_t = PresetArg::Case1)]
    preset: PresetArg,
    /// A TOML file of settings (the keys of config.toml), applied over the preset.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    #[command(flatten)]
    flags: Flags,
}

/// Every setting as an optional flag.
#[derive(Debug, clap::Args)]
struct Flags {
    /// Recurrent unit of the context layers.
    #[arg(long, value_enum)]
    model: Option<ModelArg>,
    /// Parameter update rule (sgd is the paper's).
    #[arg(long, value_enum)]
    optimizer: Option<OptimizerArg>,
    /// Learning rate (paper: 1e-4).
    #[arg(long, value_name = "ETA")]
    lr: Option<f64>,
    /// algorithm1: per sequence until loss < threshold or max-iter steps; batch: all sequences per step.
    #[arg(long, value_enum)]
    schedule: Option<ScheduleArg>,
    /// Passes over the sequences (algorithm1).
    #[arg(long, value_name = "N")]
    epochs: Option<usize>,
    /// GD steps (batch).
    #[arg(long, value_name = "N")]
    steps: Option<usize>,
    /// Most GD steps per sequence per epoch (algorithm1).
    #[arg(long, value_name = "N")]
    max_iter: Option<usize>,
    /// Loss below which algorithm1 moves to the next sequence.
    #[arg(long, value_name = "LOSS")]
    threshold: Option<f64>,
    /// Mixing ratio of the network's own prediction into its input (0 = teacher forcing).
    #[arg(long, value_name = "A")]
    alpha: Option<f64>,
    /// Fast context units (Cf).
    #[arg(long, value_name = "N")]
    fast: Option<usize>,
    /// Slow context units (Cs).
    #[arg(long, value_name = "N")]
    slow: Option<usize>,
    /// Time constant of the fast layer.
    #[arg(long, value_name = "TAU")]
    tau_fast: Option<f64>,
    /// Time constant of the slow layer.
    #[arg(long, value_name = "TAU")]
    tau_slow: Option<f64>,
    /// Global-norm gradient clipping threshold.
    #[arg(long, value_name = "NORM")]
    clip: Option<f64>,
    /// Seed of the weight initialisation.
    #[arg(long)]
    seed: Option<u64>,
    /// Threads: one sequence each in the batch schedule (results do not
    /// depend on it); the rest split an MTGRU's fast layer when F >= 256
    /// (Case 2), which changes results by float rounding only.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Which channels are rescaled into [-0.9, 0.9]: auto (those outside [-1, 1]), always, never.
    #[arg(long, value_enum)]
    normalize: Option<NormalizeArg>,
    /// Keep every sequence's slow initial state at 0 instead of learning it.
    #[arg(long)]
    no_slow_init: bool,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum OptimizerArg {
    Sgd,
    Adam,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum ScheduleArg {
    Algorithm1,
    Batch,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum NormalizeArg {
    Auto,
    Always,
    Never,
}

impl Flags {
    fn overlay(&self) -> TrainOverlay {
        TrainOverlay {
            model: self.model.map(ModelArg::kind),
            optimizer: self.optimizer.map(|o| match o {
                OptimizerArg::Sgd => OptimizerKind::Sgd,
                OptimizerArg::Adam => OptimizerKind::Adam,
            }),
            schedule: self.schedule.map(|s| match s {
                ScheduleArg::Algorithm1 => Schedule::Algorithm1,
                ScheduleArg::Batch => Schedule::Batch,
            }),
            normalize: self.normalize.map(|n| match n {
                NormalizeArg::Auto => NormalizeMode::Auto,
                NormalizeArg::Always => NormalizeMode::Always,
                NormalizeArg::Never => NormalizeMode::Never,
            }),
            lr: self.lr,
            epochs: self.epochs,
            steps: self.steps,
            max_iter: self.max_iter,
            threshold: self.threshold,
            alpha: self.alpha,
            fast: self.fast,
            slow: self.slow,
            tau_fast: self.tau_fast,
            tau_slow: self.tau_slow,
            clip: self.clip,
            seed: self.seed,
            threads: self.threads,
            learn_slow_init: self.no_slow_init.then_some(false),
            ..TrainOverlay::default()
        }
    }
}

/// Preset, then config file, then flags.
fn resolve(args: &Args) -> anyhow::Result<TrainParams> {
    let preset = args.preset.preset();
    let config = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            Some(TrainOverlay::from_toml(&text).with_context(|| path.display().to_string())?)
        }
        None => None,
    };
    // The model kind picks the preset's defaults, so find it first.
    let flags = args.flags.overlay();
    let model = flags
        .model
        .or(config.as_ref().and_then(|c| c.model))
        .unwrap_or(ModelKind::Mtrnn);
    let mut params = preset.params(model);
    if let Some(config) = &config {
        params.apply(config);
    }
    params.apply(&flags);
    Ok(params)
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let (files, params, resumed) = match &args.resume {
        Some(run) => {
            let files = RunFiles::new(run);
            let text = std::fs::read_to_string(&files.config).with_context(|| {
                format!(
                    "cannot read {}; is {} a run folder?",
                    files.config.display(),
                    run.display()
                )
            })?;
            let mut params = TrainParams::from_toml(&text)
                .with_context(|| files.config.display().to_string())?;
            params.apply(&args.flags.overlay());
            (files, params, true)
        }
        None => {
            let params = resolve(&args)?;
            let Some(out) = &args.output else {
                bail!("give the run folder to write with -o RUN");
            };
            (RunFiles::new(out), params, false)
        }
    };
    // Checked before any data is read: a typo in a flag fails at once.
    let valid = params.check()?;
    let dataset = Dataset::read(&args.dataset)?;
    let mut trainer = if resumed {
        let model = Model::load(&files.model)?;
        let state = TrainState::load(&files.optimizer)?;
        let data = train_data_for(&dataset, &args.dataset, &model.channels)?;
        Trainer::resume(valid, &data, model, state)?
    } else {
        files.prepare(args.force)?;
        let columns = select_channels(&dataset, &args.dataset, &args.channels)?;
        let data = train_data(&dataset, &columns);
        Trainer::new(valid, &data, None)?
    };
    std::fs::write(&files.config, params.to_toml())
        .with_context(|| format!("cannot write {}", files.config.display()))?;

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        // A second handler cannot be installed (tests call run once per
        // process), and without one Ctrl-C still ends the process, with
        // the last checkpoint intact because every write is atomic.
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let bar = progress_bar(&params, dataset.sequences.len());
    let report = trainer.run(|p| {
        let seq = p.sequence_id.unwrap_or("all");
        bar.set_message(format!(
            "seq {seq}  iter {}  loss {:.3e}",
            p.iteration, p.loss
        ));
        if p.sequence.is_none() {
            bar.set_position(p.iteration as u64);
        } else {
            bar.set_position((p.epoch * dataset.sequences.len() + p.sequence.unwrap_or(0)) as u64);
        }
        if stop.load(Ordering::SeqCst) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })?;
    bar.finish_and_clear();

    let data = train_data_for(&dataset, &args.dataset, &trainer.model().channels)?;
    let (trained, open) = save_run(
        &files,
        &trainer,
        &params,
        &report,
        resumed,
        &data,
        &dataset,
        &args.dataset,
    )?;
    let state = trainer.state();

    let what = if report.finished {
        "trained"
    } else {
        "stopped by Ctrl-C (continue with --resume), saved"
    };
    println!(
        "{what} {} in {}: {} sequences, {} GD steps, {:.1} s ({:.3} ms per GD step)",
        params.model.as_str(),
        files.dir.display(),
        trained.len(),
        state.optimizer.step,
        state.wall_ms / 1e3,
        state.wall_ms / state.optimizer.step.max(1) as f64
    );
    for (t, o) in trained.iter().zip(&open) {
        println!(
            "  {}: rmse {:.4} (alpha {}), open loop {:.4}; data units {:.4}",
            t.sequence, t.rmse, params.alpha, o.rmse, t.rmse_data
        );
    }
    Ok(())
}

fn progress_bar(params: &TrainParams, sequences: usize) -> indicatif::ProgressBar {
    let (len, unit) = match params.schedule {
        Schedule::Algorithm1 => ((params.epochs * sequences) as u64, "sequence-epochs"),
        Schedule::Batch => (params.steps as u64, "steps"),
    };
    let bar = indicatif::ProgressBar::new(len);
    let template = format!("{{bar:30}} {{pos}}/{{len}} {unit} {{elapsed}} {{msg}}");
    bar.set_style(
        indicatif::ProgressStyle::with_template(&template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}
