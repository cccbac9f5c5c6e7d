//! `mtdata train`: MTRNN / MTGRU training into a run folder.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, bail};
use mtdata_dataset::dataset::Dataset;
use mtdata_learner::{
    NormalizeMode, OptimizerKind, PLATEAU_FALL, Progress, Schedule, StopReason, TrainOverlay,
    TrainParams, TrainState, Trainer,
};
use mtdata_run::folder::RunFiles;
use mtdata_run::ops::eval::root_mean_square;
use mtdata_run::train::{Job, Start, Trained, Watch, resolve_checked, resumed_params, train};

use super::model_args::{ModelArg, PresetArg};
use super::outputs;
use super::stop::Stop;

/// Train an MTRNN or MTGRU (docs/guide/learner.md) on a dataset and write a run folder.
///
/// Settings start from a preset (the paper's Table I for case1, Table IV for case2), then
/// a --config TOML file, then the flags: each later one wins. The resolved settings are
/// checked once, before any data is touched, and saved as RUN/config.toml.
///
/// The run folder holds model.safetensors (the best weights by training loss, with the
/// learned slow initial states and metadata: model kind, sizes, tau, alpha, channels,
/// sequence ids, normalisation), last.safetensors (the last weights, the optimizer state,
/// the schedule position and the best weights: all --resume needs), config.toml, curve.csv
/// (epoch, sequence, iterations, loss, rmse, wall_ms), source.json (the dataset) and
/// metrics.json (best and last: loss, GD step, RMSE per sequence). eval, generate,
/// recognize, activity and plot use the best weights unless given --last.
///
/// --until-plateau N ends the batch schedule early, once the best training loss has not
/// fallen by more than 1% for N steps in a row (--steps stays the cap): a step counts as
/// progress when its loss is below 0.99 times that of the last step that did. The rule's
/// memory is in the checkpoint, so a resumed run stops at the same step. metrics.json's
/// "stopped" says why training ended ({"reason": "plateau" | "steps" | "epochs" |
/// "interrupted", "step": GD steps}; null while it runs), and so does the last line on
/// stderr. algorithm1 rejects it: it already ends each sequence at --threshold or
/// --max-iter.
///
/// "Best": in the batch schedule a step's loss is that of the weights before its update,
/// and the final weights are scored once more at the end; in algorithm1 the initial
/// weights and each epoch end are scored by the mean loss over all sequences.
///
/// The folder is checkpointed every --checkpoint-every seconds and at every algorithm1
/// epoch end, so a killed run loses at most that much; `--resume RUN` continues from the
/// last checkpoint exactly, to the same bits as an uninterrupted run. Ctrl-C (SIGINT),
/// SIGTERM and SIGHUP stop after the current GD step, save, and exit with 128 + the
/// signal (130, 143, 129). A second signal within 1 s is the same request; one after that
/// exits at once without saving, keeping the last checkpoint.
///
/// Examples:
///   mtdata synth case1 -o c1.parquet
///   mtdata train c1.parquet --model mtgru -o run
///   mtdata train c1.parquet --model mtrnn --optimizer adam --lr 1e-3 \
///       --schedule batch --steps 5000 -o run2
///   mtdata train c1.parquet --schedule batch --optimizer adam --lr 1e-2 \
///       --steps 20000 --until-plateau 200 -o run3
///   mtdata train c1.parquet --resume run
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct TrainArgs {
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
    /// Seconds of training between checkpoints (fractions allowed). A checkpoint is taken
    /// after the GD step in progress when the time is up: in the batch schedule, which has
    /// no epochs, only then; in algorithm1 also at every epoch end.
    #[arg(long, value_name = "SECONDS", default_value_t = 60.0)]
    checkpoint_every: f64,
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
    /// Print the result on stdout as JSON (the run folder, the speed, why it stopped, and
    /// RUN/metrics.json) instead of the summary.
    #[arg(long)]
    json: bool,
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
    /// Batch: stop when the best loss has not fallen by more than 1% in N steps in a row
    /// (--steps stays the cap). Not for algorithm1.
    #[arg(long, value_name = "N")]
    until_plateau: Option<usize>,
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
    /// Threads [default: all cores]. With several sequences the batch
    /// schedule gives each thread a sequence (results do not depend on the
    /// count); with one sequence, or Algorithm 1, a fast layer of F >= 256
    /// (Case 2) is split by rows over them, again with one thread's result
    /// bit for bit. The split is printed at the start.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Which channels are rescaled into [-0.9, 0.9]: auto (those outside [-1, 1]), always, never.
    #[arg(long, value_enum)]
    normalize: Option<NormalizeArg>,
    /// Keep every sequence's slow initial state at 0 instead of learning it.
    #[arg(long)]
    no_slow_init: bool,
    /// Decoupled weight decay on the learned slow initial states (AdamW's rule, on them
    /// only): each shrinks by 1 - lr x D after every update, so that what sequences share
    /// (the command) must come through the command inputs [default: 0, free states].
    #[arg(long, value_name = "D")]
    slow_init_decay: Option<f64>,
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
            until_plateau: self.until_plateau,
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
            slow_init_decay: self.slow_init_decay,
            ..TrainOverlay::default()
        }
    }
}

/// Preset, then config file, then flags.
fn resolve_args(args: &TrainArgs) -> anyhow::Result<TrainParams> {
    let config = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            Some(TrainOverlay::from_toml(&text).with_context(|| path.display().to_string())?)
        }
        None => None,
    };
    Ok(resolve_checked(
        args.preset.preset(),
        config.as_ref(),
        &args.flags.overlay(),
    )?)
}

pub fn run(args: TrainArgs) -> anyhow::Result<()> {
    let every = args.checkpoint_every;
    if !(every.is_finite() && every > 0.0) {
        bail!("--checkpoint-every {every}: give a number of seconds > 0, e.g. 60 or 0.5");
    }
    let (params, start) = match &args.resume {
        Some(run) => {
            let files = RunFiles::new(run);
            if files.optimizer.exists() && !files.last.exists() {
                super::report::note(format!(
                    "{} is a run folder from before last.safetensors; its model.safetensors holds the last weights, so the best weights are tracked from here on",
                    run.display()
                ));
            }
            (
                resumed_params(run, &args.flags.overlay())?,
                Start::Resume { run },
            )
        }
        None => {
            let params = resolve_args(&args)?;
            let Some(out) = &args.output else {
                bail!("give the run folder to write with -o RUN");
            };
            let mut inputs = vec![args.dataset.as_path()];
            inputs.extend(args.config.as_deref());
            outputs::own_files_dir(out, &inputs)?;
            let start = Start::Fresh {
                out,
                force: args.force,
                channels: &args.channels,
            };
            (params, start)
        }
    };
    let job = Job {
        dataset: &args.dataset,
        start,
        params,
        checkpoint_every: Duration::from_secs_f64(every),
    };

    let run_dir = match &job.start {
        Start::Fresh { out, .. } => out.display().to_string(),
        Start::Resume { run } => run.display().to_string(),
    };
    let stop = Stop::on_signals(format!(
        "{run_dir} keeps its last checkpoint; continue with: mtdata train {} --resume {run_dir}",
        args.dataset.display()
    ));
    let mut bar = Bar::new(&job.params);
    let trained = train(&job, &mut bar, stop.flag())?;
    bar.bar.finish_and_clear();
    let Trained {
        files,
        params,
        evals,
        stopped,
        state,
    } = trained;
    let finished = stopped != StopReason::Interrupted;
    let what = if finished {
        "trained".to_owned()
    } else {
        format!(
            "stopped by {} (continue with --resume), saved",
            stop.signal_name()
        )
    };
    if args.json && finished {
        let metrics: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&files.metrics)?)?;
        let json = serde_json::json!({
            "run": files.dir,
            "model": params.model.as_str(),
            "sequences": evals.last.trained.len(),
            "steps": state.optimizer.step,
            "seconds": state.wall_ms / 1e3,
            "ms_per_step": state.wall_ms / state.optimizer.step.max(1) as f64,
            "stopped": stop_line(&params, &state, stopped),
            "metrics": metrics,
        });
        println!("{json:#}");
        return Ok(());
    }
    if finished && super::report::quiet() {
        return Ok(());
    }
    println!(
        "{what} {} in {}: {}, {} GD steps, {:.1} s ({:.3} ms per GD step)",
        params.model.as_str(),
        files.dir.display(),
        super::report::plural(evals.last.trained.len(), "sequence", "sequences"),
        state.optimizer.step,
        state.wall_ms / 1e3,
        state.wall_ms / state.optimizer.step.max(1) as f64
    );
    let best = match &state.best {
        Some(b) => format!("loss {:.4e} after {} GD steps", b.loss, b.step),
        None => "no finite loss yet: the last weights".into(),
    };
    for (name, file, e, about) in [
        ("best", "model.safetensors", &evals.best, best),
        (
            "last",
            "last.safetensors",
            &evals.last,
            format!("loss {:.4e}", evals.last.loss()),
        ),
    ] {
        println!(
            "  {name} ({file}): {about}; rmse {:.4} (alpha {}), open loop {:.4}; data units {:.4}",
            root_mean_square(e.trained.iter().map(|t| t.rmse)),
            params.alpha,
            root_mean_square(e.open.iter().map(|o| o.rmse)),
            root_mean_square(e.trained.iter().map(|t| t.rmse_data)),
        );
        // One line per sequence only when asked: 36 sequences made 75 lines.
        if !super::report::verbose() {
            continue;
        }
        for (t, o) in e.trained.iter().zip(&e.open) {
            println!(
                "    {}: rmse {:.4} (alpha {}), open loop {:.4}; data units {:.4}",
                t.sequence, t.rmse, params.alpha, o.rmse, t.rmse_data
            );
        }
    }
    if !super::report::verbose() && evals.last.trained.len() > 1 {
        super::report::note(format!(
            "RMSE is the root mean square over the {} sequences; -v lists each one (metrics.json has them)",
            evals.last.trained.len()
        ));
    }
    if finished {
        super::report::status(stop_line(&params, &state, stopped));
    } else {
        return Err(stop
            .interrupted(format!(
                "interrupted by {} after {} GD steps; continue with: mtdata train {} --resume {}",
                stop.signal_name(),
                state.optimizer.step,
                args.dataset.display(),
                files.dir.display()
            ))
            .into());
    }
    Ok(())
}

/// The progress bar of a training.
pub(super) struct Bar<'a> {
    params: &'a TrainParams,
    pub(super) bar: indicatif::ProgressBar,
    sequences: usize,
}

impl<'a> Bar<'a> {
    /// A bar for a training with `params`, drawn once it starts.
    pub(super) fn new(params: &'a TrainParams) -> Bar<'a> {
        Bar {
            params,
            bar: indicatif::ProgressBar::hidden(),
            sequences: 0,
        }
    }
}

impl Watch for Bar<'_> {
    fn started(&mut self, trainer: &Trainer, dataset: &Dataset) {
        super::report::status(format!("threads: {}", trainer.split()));
        self.sequences = dataset.sequences.len();
        self.bar = progress_bar(self.params, self.sequences);
    }

    fn step(&mut self, p: &Progress) {
        let (bar, n_seq) = (&self.bar, self.sequences);
        if p.epoch_end {
            bar.set_position(((p.epoch + 1) * n_seq) as u64);
            return;
        }
        let seq = p.sequence_id.unwrap_or("all");
        bar.set_message(format!(
            "seq {seq}  iter {}  loss {:.3e}",
            p.iteration, p.loss
        ));
        match p.sequence {
            None => bar.set_position(p.iteration as u64),
            Some(i) => bar.set_position((p.epoch * n_seq + i) as u64),
        }
    }
}

/// The end-of-run line: where training stopped and which rule stopped it.
fn stop_line(params: &TrainParams, state: &TrainState, stopped: StopReason) -> String {
    let step = state.optimizer.step;
    let fall = PLATEAU_FALL * 100.0;
    let n = params.until_plateau.unwrap_or(0);
    let why = match stopped {
        StopReason::Plateau => format!("best loss fell < {fall}% in the last {n} steps"),
        StopReason::Steps => match state.plateau {
            Some(mark) => format!(
                "reached --steps {}; the best loss last fell by > {fall}% at step {}, so --until-plateau {n} was not reached",
                params.steps, mark.step
            ),
            None => format!("reached --steps {}", params.steps),
        },
        StopReason::Epochs => format!("reached --epochs {}", params.epochs),
        StopReason::Interrupted => "interrupted".into(),
    };
    format!("stopped at step {step}: {why}")
}

fn progress_bar(params: &TrainParams, sequences: usize) -> indicatif::ProgressBar {
    let (len, unit) = match params.schedule {
        Schedule::Algorithm1 => ((params.epochs * sequences) as u64, "sequence-epochs"),
        Schedule::Batch => (params.steps as u64, "steps"),
    };
    super::report::bar(
        len,
        &format!("{{bar:30}} {{pos}}/{{len}} {unit} {{elapsed}} {{msg}}"),
    )
}

/// `train --help` with each setting's effective default: the presets' values
/// (case1, the default preset, and case2 where it differs), which the doc
/// comments cannot know.
pub(super) fn preset_defaults(command: clap::Command) -> clap::Command {
    use mtdata_learner::{ModelKind, Preset};
    let one = Preset::Case1.params(ModelKind::Mtrnn);
    let two = Preset::Case2.params(ModelKind::Mtrnn);
    let show = |p: &TrainParams, id: &str| -> String {
        match id {
            "model" => p.model.as_str().to_owned(),
            "optimizer" => match p.optimizer {
                OptimizerKind::Sgd => "sgd".into(),
                OptimizerKind::Adam => "adam".into(),
            },
            "lr" => format!("{:e}", p.lr),
            "schedule" => match p.schedule {
                Schedule::Algorithm1 => "algorithm1".into(),
                Schedule::Batch => "batch".into(),
            },
            "epochs" => p.epochs.to_string(),
            "steps" => p.steps.to_string(),
            "max_iter" => p.max_iter.to_string(),
            "threshold" => format!("{:e}", p.threshold),
            "alpha" => p.alpha.to_string(),
            "fast" => p.fast.to_string(),
            "slow" => p.slow.to_string(),
            "tau_fast" => p.tau_fast.to_string(),
            "tau_slow" => p.tau_slow.to_string(),
            "clip" => p.clip.map_or("none".into(), |c| c.to_string()),
            "seed" => p.seed.to_string(),
            "normalize" => match p.normalize {
                NormalizeMode::Auto => "auto".into(),
                NormalizeMode::Always => "always".into(),
                NormalizeMode::Never => "never".into(),
            },
            _ => String::new(),
        }
    };
    let ids = [
        "model",
        "optimizer",
        "lr",
        "schedule",
        "epochs",
        "steps",
        "max_iter",
        "threshold",
        "alpha",
        "fast",
        "slow",
        "tau_fast",
        "tau_slow",
        "clip",
        "seed",
        "normalize",
    ];
    ids.iter().fold(command, |command, id| {
        let (a, b) = (show(&one, id), show(&two, id));
        let default = if a == b {
            format!("[default: {a}, from the preset]")
        } else {
            format!("[default: {a} from preset case1, {b} from case2]")
        };
        command.mut_arg(*id, |arg| {
            let help = arg.get_help().map(ToString::to_string).unwrap_or_default();
            let long = arg.get_long_help().map(ToString::to_string);
            let arg = arg.help(format!("{help} {default}"));
            match long {
                Some(long) => arg.long_help(format!("{long} {default}")),
                None => arg,
            }
        })
    })
}
