//! `mtdata demo`: the paper's Case 1 end to end.

use std::fmt::Write as _;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use mtdata_learner::{ModelKind, Preset, Trainer, case1};
use mtdata_plot::run::{PlotInput, plot_run};
use mtdata_run::analysis::source::{RunSource, Weights};

use mtdata_run::folder::{RunFiles, save_checkpoint};

/// Reproduce the paper's Case 1: synthesise the data, train an MTRNN and an MTGRU with
/// Table I's settings (Algorithm 1, SGD at 1e-4, F 100, S 5, tau 1 / 20, alpha 0.9,
/// threshold 1e-3), print a Table II-style comparison and draw every plot.
///
/// Budgets:
///   paper  (default) 30 epochs, max_iter 2000: up to 120000 GD steps per model, about
///          3 minutes for both in a release build on 2 cores
///   quick  1 epoch, max_iter 5 (for CI: seconds even in a debug build; not trained)
///
/// Writes OUT/case1.parquet, OUT/runs/{mtrnn,mtgru}/ (run folders, as `mtdata train`
/// writes them, plus source.json), OUT/plots/{mtrnn,mtgru}/*.{png,svg} and OUT/table.md.
///
/// Example: mtdata demo
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct DemoArgs {
    /// How much training.
    #[arg(long, value_enum, default_value_t = Budget::Paper)]
    budget: Budget,
    /// The folder to write.
    #[arg(short, long, default_value = "demo-out", value_name = "DIR")]
    output: PathBuf,
    /// Run the paper's Case 2 study instead, on synthetic iCub demonstrations (into
    /// DIR/case2): synth icub, ingest, train MTRNN and MTGRU (Adam, batch schedule, until
    /// the loss stops falling), evaluate, and recognise the held-out repeat's commands from
    /// the first half of their motion by every method beside the raw-motion baseline; the
    /// same with one location held out; with --split commands, verb x noun pairs never
    /// trained, recognised among the whole grid and generated against their nominal
    /// demonstrations; results.json, a Table V-style table, and plots.
    /// quick: 3 verbs x 3 objects x 3 locations x 4 repeats, F 40, S 6 (MTGRU: F 60, tau_s 5,
    /// lr 8e-4, from a Ray Tune sweep, unless the set, sizes, encoder or decay are given)
    /// (a few minutes);
    /// paper: 9 x 9 x 6 locations x 2 repeats, Table IV sizes (hours; run it again with the
    /// same arguments to resume).
    #[arg(long)]
    case2: bool,
    /// With --case2: the most batch training steps (quick 4000, paper 5000); training
    /// stops earlier when the loss stops falling.
    #[arg(long, value_name = "N", requires = "case2")]
    steps: Option<usize>,
    /// With --case2: verbs of the set, as synth icub takes them (quick lift,push,point;
    /// paper all).
    #[arg(long, value_name = "LIST", requires = "case2")]
    verbs: Option<String>,
    /// With --case2: nouns (quick ball,cup,car; paper all). Also spelled --objects.
    #[arg(
        long = "nouns",
        alias = "objects",
        value_name = "LIST",
        requires = "case2"
    )]
    objects: Option<String>,
    /// With --case2: table locations (quick 3, paper 6).
    #[arg(long, value_name = "N", requires = "case2")]
    locations: Option<usize>,
    /// With --case2: demonstrations per command and location; the last is held out
    /// (quick 4, paper 2).
    #[arg(long, value_name = "N", requires = "case2")]
    repeats: Option<usize>,
    /// With --case2: seed of the generated set.
    #[arg(long, requires = "case2")]
    seed: Option<u64>,
    /// With --case2: fast context units (quick 40, MTGRU 60; paper 450).
    #[arg(long, value_name = "N", requires = "case2")]
    fast: Option<usize>,
    /// With --case2: slow context units (quick 6, paper 8).
    #[arg(long, value_name = "N", requires = "case2")]
    slow: Option<usize>,
    /// With --case2: the folder of committed units (each model of each split, trained in
    /// segments): finished ones are adopted and not trained again, partial ones continue,
    /// and each segment is written there when it ends. Default, for the paper budget in a
    /// checkout: docs/case2/paper.
    #[arg(long, value_name = "DIR", requires = "case2")]
    units: Option<PathBuf>,
    /// With --case2: the most GD steps per segment (paper 2500, about half an hour of MTGRU;
    /// quick: one segment).
    #[arg(long, value_name = "N", requires = "case2")]
    unit_steps: Option<u64>,
    /// With --case2: train at most N segments in this invocation, then stop (exit 0); the
    /// next invocation continues. For a session of bounded length.
    #[arg(long, value_name = "N", requires = "case2")]
    max_units: Option<usize>,
    /// With --case2: say which units are done, which are partial and what each costs, and
    /// exit (trains nothing).
    #[arg(long, requires = "case2")]
    status: bool,
    /// With --case2: which held-out tests to run, comma-separated: repeats (the last repeat
    /// of every command), locations (every demonstration at one location), commands
    /// (verb x noun pairs never trained: about a third of the grid, each verb and noun
    /// keeping at least two trained pairs; recognised among every pair of the grid and
    /// generated against their nominal demonstrations) [default: repeats,locations].
    #[arg(long, value_name = "LIST", requires = "case2")]
    split: Option<String>,
    /// With --case2 --split commands: the pairs to hold out, e.g. "lift ball,push cup"
    /// (default: a Latin-square choice, a third of the pairs).
    #[arg(long, value_name = "LIST", requires = "case2")]
    heldout_commands: Option<String>,
    /// With --case2: how commands become numbers, as ingest --encoder takes it: table3
    /// (Table III's two values, the paper's design) or onehot (one channel per verb and
    /// per noun) [default: table3].
    #[arg(long, value_name = "ENCODER", requires = "case2")]
    encoder: Option<String>,
    /// With --case2: decoupled weight decay on the learned slow initial states, as train
    /// --slow-init-decay [default: 0, the paper's free states].
    #[arg(long, value_name = "D", requires = "case2")]
    slow_init_decay: Option<f64>,
    /// With --case2: the models to train, comma-separated [default: mtrnn,mtgru].
    #[arg(long, value_name = "LIST", requires = "case2")]
    models: Option<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Budget {
    Paper,
    Quick,
}

struct Row {
    kind: ModelKind,
    rmse: f64,
    rmse_open: f64,
    ms_per_step: f64,
    steps: u64,
    seconds: f64,
}

fn train_one(
    kind: ModelKind,
    budget: Budget,
    out: &Path,
    dataset: &mtdata_dataset::dataset::Dataset,
    data_path: &Path,
    stop: &super::stop::Stop,
) -> anyhow::Result<Row> {
    let mut params = Preset::Case1.params(kind);
    if budget == Budget::Quick {
        params.epochs = 1;
        params.max_iter = 5;
    }
    let valid = params.check()?;
    let data = case1();
    let files = RunFiles::new(&out.join("runs").join(kind.as_str()));
    files.prepare(true)?;
    std::fs::write(&files.config, params.to_toml())
        .with_context(|| format!("cannot write {}", files.config.display()))?;
    let mut trainer = Trainer::new(valid, &data, None)?;
    let total = (params.epochs * params.max_iter * data.sequences.len()) as u64;
    let bar = super::report::bar(
        total,
        &format!(
            "{} {{bar:30}} {{pos}}/{{len}} GD steps (at most) {{elapsed}} {{msg}}",
            kind.as_str()
        ),
    );
    let started = Instant::now();
    let report = trainer.run(|p| {
        if stop.flag().load(std::sync::atomic::Ordering::SeqCst) {
            return ControlFlow::Break(());
        }
        if p.epoch_end {
            return ControlFlow::Continue(());
        }
        // Algorithm 1 may skip ahead at the threshold; count the budget it used.
        let at = ((p.epoch * data.sequences.len() + p.sequence.unwrap_or(0)) * params.max_iter
            + p.iteration) as u64;
        bar.set_position(at);
        if p.iteration % 50 == 0 {
            bar.set_message(format!(
                "epoch {} {} loss {:.3e}",
                p.epoch,
                p.sequence_id.unwrap_or(""),
                p.loss
            ));
        }
        ControlFlow::Continue(())
    })?;
    bar.finish_and_clear();
    let seconds = started.elapsed().as_secs_f64();
    RunSource::of(dataset, data_path).save(&files.dir)?;
    let evals = save_checkpoint(
        &files,
        &trainer,
        &params,
        &report.curve,
        Some(report.stopped),
        &data,
    )?;
    if report.stopped == mtdata_learner::StopReason::Interrupted {
        return Err(stop
            .interrupted(format!(
                "interrupted by {} after {} GD steps; the run is saved in {}: continue it with mtdata train {} --resume {} (the demo itself starts over)",
                stop.signal_name(),
                trainer.state().optimizer.step,
                files.dir.display(),
                data_path.display(),
                files.dir.display()
            ))
            .into());
    }
    let (trained, open) = (evals.best.trained, evals.best.open);
    let mean = |e: &[mtdata_learner::SequenceEval]| {
        (e.iter().map(|s| s.loss).sum::<f64>() / e.len().max(1) as f64).sqrt()
    };
    let steps = trainer.state().optimizer.step;
    Ok(Row {
        kind,
        rmse: mean(&trained),
        rmse_open: mean(&open),
        ms_per_step: trainer.state().wall_ms / steps.max(1) as f64,
        steps,
        seconds,
    })
}

fn table(rows: &[Row], budget: Budget) -> String {
    let mut t = String::new();
    let budget = match budget {
        Budget::Paper => "paper",
        Budget::Quick => "quick",
    };
    let _ = writeln!(t, "Case 1 (Table II style), budget {budget}");
    let _ = writeln!(
        t,
        "| model | RMSE, alpha 0.9 | RMSE, open loop | ms per GD step | GD steps | paper's error | paper's ms per GD step |"
    );
    let _ = writeln!(t, "|---|---|---|---|---|---|---|");
    for r in rows {
        let (err, ms) = Preset::Case1.paper_result(r.kind);
        let _ = writeln!(
            t,
            "| {} | {:.4} | {:.4} | {:.3} | {} ({:.0} s) | {err} | {ms} |",
            r.kind.as_str().to_uppercase(),
            r.rmse,
            r.rmse_open,
            r.ms_per_step,
            r.steps,
            r.seconds
        );
    }
    let _ = writeln!(
        t,
        "\nOur RMSE is per element in model units (docs/guide/learner.md: sqrt of the mean squared error over\n\
         steps 1..T-1 and both channels, averaged over the two sequences). The paper does not\n\
         define its error measure (its values exceed 1 for data in [-1, 1]), so the columns are\n\
         not comparable. Its times are Theano on a GRID K520 GPU; ours are one CPU thread."
    );
    t
}

pub fn run(args: DemoArgs) -> anyhow::Result<()> {
    if args.case2 {
        let quick = args.budget == Budget::Quick;
        let overrides = super::demo_case2::Overrides {
            verbs: args.verbs,
            objects: args.objects,
            locations: args.locations,
            repeats: args.repeats,
            seed: args.seed,
            steps: args.steps,
            fast: args.fast,
            slow: args.slow,
            split: args.split,
            heldout_commands: args.heldout_commands,
            encoder: args.encoder,
            models: args.models,
            slow_init_decay: args.slow_init_decay,
        };
        let flags = super::demo_case2::UnitFlags {
            units: args.units.clone(),
            unit_steps: args.unit_steps,
            max_units: args.max_units,
        };
        if args.status {
            return super::demo_case2::status(quick, &overrides, &flags);
        }
        return super::demo_case2::run(quick, &overrides, &flags, &args.output.join("case2"));
    }
    let out = &args.output;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let data_path = out.join("case1.parquet");
    let dataset = mtdata_run::learn::case1_dataset();
    dataset.write(&data_path)?;
    super::report::done(format!(
        "wrote {} (Case 1: 2 sequences of 100 steps)",
        data_path.display()
    ));
    let mut rows = Vec::new();
    let stop = super::stop::Stop::on_signals(format!(
        "the runs in {} keep what they saved",
        out.join("runs").display()
    ));
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let row = train_one(kind, args.budget, out, &dataset, &data_path, &stop)?;
        println!(
            "trained {} in {:.1} s: {} GD steps, RMSE {:.4}",
            kind.as_str(),
            row.seconds,
            row.steps,
            row.rmse
        );
        let run = out.join("runs").join(kind.as_str());
        let title = kind.as_str().to_uppercase();
        let input = PlotInput {
            run: &run,
            dataset: Some((&dataset, &data_path)),
            sequence: None,
            title: &title,
            weights: Weights::Best,
        };
        let dir = out.join("plots").join(kind.as_str());
        let files = plot_run(&input, &dir)?;
        println!("  {} plots in {}", files.len(), dir.display());
        rows.push(row);
    }
    let mut text = table(&rows, args.budget);
    let (claims, md) = super::demo_claims::case1(out, &case1())?;
    text += &md;
    mtdata_output::write_atomic(
        &out.join("claims.json"),
        serde_json::to_string_pretty(&claims)?.as_bytes(),
    )?;
    std::fs::write(out.join("table.md"), &text)
        .with_context(|| format!("cannot write {}", out.join("table.md").display()))?;
    println!("\n{text}");
    Ok(())
}
