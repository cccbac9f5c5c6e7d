//! One study of `demo --case2`: train both models on a training set (or
//! resume them), evaluate them on a held-out set, recognise its commands by
//! every method beside the raw-motion baseline, and summarise convergence.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context;
use mtdata_dataset::dataset::Dataset;
use mtdata_learner::{ModelKind, StopReason, TrainOverlay};
use mtdata_run::analysis::recognition::{CandidateSet, Method};
use mtdata_run::analysis::source::Weights;
use mtdata_run::ops::Run;
use mtdata_run::ops::recognize::Recognize;
use mtdata_run::train::{Job, Start, resumed_params, train as run_train};
use serde_json::{Value, json};

use super::plan::Plan;
use super::units::{Adopted, Finished, Recipe, Segment, Units};
use crate::cli::stop::Stop;
use crate::cli::train::Bar;

/// Fraction of each held-out demonstration observed by recognition.
pub const OBSERVED: f64 = 0.5;

/// Methods that use the model, the default first.
const METHODS: [Method; 3] = [Method::Candidates, Method::Nearest, Method::Output];

pub struct Study {
    /// Key in results.json.
    pub name: &'static str,
    /// Where its runs, recognitions and plots go.
    pub dir: PathBuf,
    pub train: PathBuf,
    pub heldout: PathBuf,
    /// Training and held-out sequences.
    pub sizes: (usize, usize),
    /// Draw each model's figures.
    pub plots: bool,
    /// Also recognise training sequences, fully observed, from this set.
    pub train_recognition: Option<PathBuf>,
    /// The held-out-commands split: the pairs never trained. Recognition
    /// then tries every pair of the grid and is scored for seen and unseen
    /// pairs apart, beside the raw-per-slot baseline too, and the unseen
    /// pairs are generated.
    pub unseen: Option<super::unseen::Unseen>,
}

/// A dataset and the path it was read from.
struct Data {
    dataset: Dataset,
    path: PathBuf,
}

impl Data {
    fn read(path: &Path) -> anyhow::Result<Data> {
        Ok(Data {
            dataset: Dataset::read(path)?,
            path: path.to_path_buf(),
        })
    }
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

fn read_json(path: &Path) -> anyhow::Result<Value> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("malformed {}", path.display()))
}

/// `{"command", "verb", "noun"}` of a `recognize --json` output.
fn accuracy(rec: &Value) -> Value {
    json!({
        "command": rec["accuracy"],
        "verb": rec["verb_accuracy"],
        "noun": rec["noun_accuracy"],
        "judged": rec["commands_judged"],
    })
}

/// What `recognize RUN DATA --method M [--candidates grid] --json`
/// prints, kept as a file for plots.
fn recognise(
    run: &Run,
    data: &Data,
    (method, candidates): (Method, CandidateSet),
    observed: f64,
    keep: &Path,
) -> anyhow::Result<Value> {
    super::super::report::status(format!(
        "recognize {} ({}{}, observed {observed}) on {}",
        run.dir.display(),
        method.as_str(),
        if candidates == CandidateSet::Grid && method == Method::Candidates {
            " among every pair of the grid"
        } else {
            ""
        },
        data.path.display()
    ));
    let mut request = Recognize::new(Some(method), observed);
    request.candidates = candidates;
    let found = run.recognize(&data.dataset, &data.path, &request, &|| {})?;
    let json = found.to_json(run);
    mtdata_output::write_atomic(keep, format!("{json:#}").as_bytes())?;
    Ok(json)
}

/// Where a study keeps its units, and how much it may train now.
pub struct UnitPlan {
    /// The committed units, when the study keeps them.
    pub units: Option<Units>,
    /// The most GD steps per segment (`None`: one segment).
    pub unit_steps: Option<u64>,
    /// Segments still allowed in this invocation (`None`: no limit).
    pub budget: std::cell::Cell<Option<usize>>,
}

/// A study stopped because `--max-units` segments were trained: not an
/// error; the units are committed and the next invocation continues.
#[derive(Debug)]
pub struct Paused;

impl std::fmt::Display for Paused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("paused after the units --max-units allowed")
    }
}

impl std::error::Error for Paused {}

/// The recipe of `split`'s units. The thread count is the machine's and
/// leaves the results as they are (sequences are summed in fixed blocks,
/// whatever the threads), so it is not part of it.
pub fn recipe(split: &str, plan: &Plan, kind: ModelKind) -> Recipe {
    let train: String = plan
        .params(kind)
        .to_toml()
        .lines()
        .filter(|l| !l.starts_with("threads "))
        .map(|l| format!("{l}\n"))
        .collect();
    Recipe {
        split: split.to_owned(),
        set: plan.set_json(),
        train,
        observed: OBSERVED,
    }
}

/// Whether the run in `run` reached the end of `steps` (or a plateau).
fn at_end(run: &Path, steps: usize) -> bool {
    read_json(&run.join("metrics.json")).is_ok_and(|m| {
        m["finished"] == true
            && (m["stopped"]["reason"] == "plateau"
                || m["gd_steps"].as_u64().is_some_and(|n| n >= steps as u64))
    })
}

/// How `train` left a unit.
pub enum Trained {
    /// Finished earlier (kept, or adopted from the committed units).
    Kept {
        /// Adopted from the committed units, recognitions included.
        adopted: bool,
    },
    /// Finished now; the last segment, to record when the unit is committed.
    Now(Segment),
}

/// Trains `kind` into `run` in segments of `units.unit_steps`, resuming an
/// unfinished run trained with the same settings, keeping a finished one,
/// and adopting a committed unit of the same recipe. Commits each segment
/// that leaves training unfinished.
#[allow(clippy::too_many_arguments)]
fn train(
    kind: ModelKind,
    data: &Path,
    run: &Path,
    rec_dir: &Path,
    split: &str,
    plan: &Plan,
    stop: &Stop,
    units: &UnitPlan,
) -> anyhow::Result<Trained> {
    let params = plan.params(kind);
    let total = params.steps;
    let stamp = run.with_extension("settings");
    let wanted = format!("{}\n{}", s(data), params.to_toml());
    let recipe = recipe(split, plan, kind);
    let name = kind.as_str();
    let mut same = std::fs::read_to_string(&stamp).is_ok_and(|t| t == wanted);
    if let Some(u) = &units.units {
        let source = |dir: &Path| -> anyhow::Result<()> {
            let dataset = Dataset::read(data)?;
            mtdata_run::analysis::source::RunSource::of(&dataset, data).save(dir)?;
            Ok(())
        };
        // A local run of these settings that got further than the
        // committed checkpoint (a segment stopped midway) continues as it is.
        let local_step = same
            .then(|| mtdata_learner::Checkpoint::load(&run.join("last.safetensors")).ok())
            .flatten()
            .map(|c| c.state.optimizer.step);
        match u.adopt(split, name, &recipe, run, rec_dir, local_step, &source)? {
            Adopted::Done => {
                mtdata_output::write_atomic(&stamp, wanted.as_bytes())?;
                super::super::report::status(format!(
                    "{split}/{name}: finished in {}: adopted, nothing to train",
                    u.dir.display()
                ));
                return Ok(Trained::Kept { adopted: true });
            }
            Adopted::Partial(step) => {
                mtdata_output::write_atomic(&stamp, wanted.as_bytes())?;
                same = true;
                super::super::report::status(format!(
                    "{split}/{name}: continues from the committed GD step {step} in {}",
                    u.dir.display()
                ));
            }
            Adopted::Nothing(Some(why)) => super::super::report::warning(format!(
                "{split}/{name} in {} is not reused ({why}), and this study's results will not replace it; give --units another folder to keep them",
                u.dir.display()
            )),
            Adopted::Nothing(None) => {}
        }
    }
    if same && at_end(run, total) {
        super::super::report::status(format!(
            "{} is finished with these settings: kept",
            run.display()
        ));
        return Ok(Trained::Kept { adopted: false });
    }
    if !same {
        if let Some(parent) = run.parent() {
            std::fs::create_dir_all(parent)?;
        }
        // A fresh start: the old run's files go.
        for f in [
            "last.safetensors",
            "metrics.json",
            "model.safetensors",
            "curve.csv",
        ] {
            let _ = std::fs::remove_file(run.join(f));
        }
        mtdata_output::write_atomic(&stamp, wanted.as_bytes())?;
    }
    loop {
        let resume = run.join("last.safetensors").exists();
        // Where the segment starts: GD steps and wall time so far.
        let (from, before_ms) = if resume {
            let state = mtdata_learner::Checkpoint::load(&run.join("last.safetensors"))?.state;
            (state.optimizer.step, state.wall_ms)
        } else {
            (0, 0.0)
        };
        let cap = units
            .unit_steps
            .map_or(total, |u| total.min(from as usize + u as usize));
        if let Some(0) = units.budget.get() {
            return Err(Paused.into());
        }
        let (start, params) = if resume {
            super::super::report::status(format!(
                "train {}: resumed at GD step {from}, to {cap}",
                run.display()
            ));
            let overlay = TrainOverlay {
                steps: Some(cap),
                ..TrainOverlay::default()
            };
            (Start::Resume { run }, resumed_params(run, &overlay)?)
        } else {
            super::super::report::status(format!(
                "train {} ({}) on {}, to GD step {cap}",
                run.display(),
                kind.as_str(),
                s(data)
            ));
            let start = Start::Fresh {
                out: run,
                force: true,
                channels: &[],
            };
            let mut p = params.clone();
            p.steps = cap;
            (start, p)
        };
        let job = Job {
            dataset: data,
            start,
            params,
            checkpoint_every: Duration::from_secs(60),
        };
        let mut bar = Bar::new(&job.params);
        let trained = run_train(&job, &mut bar, stop.flag())?;
        bar.bar.finish_and_clear();
        let steps = trained.state.optimizer.step;
        if trained.stopped == StopReason::Interrupted {
            return Err(stop
                .interrupted(format!(
                    "interrupted by {} after {steps} GD steps of {}; run the demo again with the same arguments to resume",
                    stop.signal_name(),
                    run.display()
                ))
                .into());
        }
        let segment = match &units.units {
            // Since the last commit: a segment stopped midway counts whole.
            Some(u) => u.since_commit(split, name, &recipe, steps, trained.state.wall_ms),
            None => {
                let wall_ms = trained.state.wall_ms - before_ms;
                Segment {
                    from_step: from,
                    to_step: steps,
                    wall_s: wall_ms / 1e3,
                    ms_per_step: wall_ms / steps.saturating_sub(from).max(1) as f64,
                    machine: super::units::machine(),
                }
            }
        };
        super::super::report::status(format!(
            "trained {} in {:.1} s: GD steps {} to {steps}, stopped by {}",
            run.display(),
            segment.wall_s,
            segment.from_step,
            trained.stopped.as_str()
        ));
        if let Some(left) = units.budget.get() {
            units.budget.set(Some(left.saturating_sub(1)));
        }
        if at_end(run, total) {
            return Ok(Trained::Now(segment));
        }
        if let Some(u) = units
            .units
            .as_ref()
            .filter(|u| u.may_write(split, name, &recipe))
        {
            u.commit_partial(split, name, &recipe, run, segment)?;
            super::super::report::status(format!(
                "{split}/{name}: GD step {steps} committed to {}",
                u.dir.display()
            ));
        }
    }
}

/// Root mean of the per-sequence RMSEs squared: the RMSE over all elements
/// when sequences are equally long.
fn pooled(seqs: &Value, key: &str) -> f64 {
    let v = seqs
        .as_array()
        .map(|a| a.iter().filter_map(|s| s[key].as_f64()));
    mtdata_run::ops::eval::root_mean_square(v.into_iter().flatten())
}

/// Steadiness of a batch curve (the paper's Case 2 claim): how often the
/// loss rose from one curve row to the next (a row every 10 batch steps),
/// and the spread (standard deviation) of log10 loss over the last half of
/// training.
fn convergence(run: &Path) -> anyhow::Result<Value> {
    let rows = super::super::demo_claims::curve(run)?;
    let loss: Vec<f64> = rows.iter().map(|r| r.loss).collect();
    let at: Vec<usize> = rows.iter().map(|r| r.iterations).collect();
    let rises = loss.windows(2).filter(|w| w[1] > w[0]).count();
    let half = &loss[loss.len() / 2..];
    let logs: Vec<f64> = half.iter().map(|l| l.log10()).collect();
    let steps: Vec<f64> = at[at.len() / 2..].iter().map(|&s| s as f64).collect();
    let mean = logs.iter().sum::<f64>() / logs.len().max(1) as f64;
    let sd =
        (logs.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / logs.len().max(1) as f64).sqrt();
    // Steps until the loss is within 10% (in log terms) of its lowest.
    let low = loss.iter().copied().fold(f64::INFINITY, f64::min);
    let near = loss.iter().position(|&l| l <= low * 1.1);
    Ok(json!({
        "curve_rows": loss.len(),
        "loss_rises": rises,
        "loss_rise_fraction": rises as f64 / loss.len().saturating_sub(1).max(1) as f64,
        "log10_loss_sd_last_half": sd,
        "log10_loss_spread_around_line_last_half": spread_around_line(&steps, &logs),
        "lowest_loss": low,
        "steps_to_within_10pct_of_lowest": near.and_then(|n| at.get(n)),
    }))
}

/// Standard deviation of `ys` around their least-squares line over
/// `xs`: how much a curve wobbles once its trend is taken out.
fn spread_around_line(xs: &[f64], ys: &[f64]) -> f64 {
    let n = xs.len().min(ys.len());
    if n < 3 {
        return f64::NAN;
    }
    let (mx, my) = (
        xs[..n].iter().sum::<f64>() / n as f64,
        ys[..n].iter().sum::<f64>() / n as f64,
    );
    let sxy: f64 = (0..n).map(|i| (xs[i] - mx) * (ys[i] - my)).sum();
    let sxx: f64 = (0..n).map(|i| (xs[i] - mx).powi(2)).sum();
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    let ss: f64 = (0..n)
        .map(|i| (ys[i] - my - slope * (xs[i] - mx)).powi(2))
        .sum();
    (ss / n as f64).sqrt()
}

/// The Case 1 measures of the dynamics (`demo_claims::dynamics`), on the
/// held-out demonstrations run at the trained alpha.
fn dynamics(run: &Run, data: &mtdata_learner::TrainData) -> anyhow::Result<Value> {
    let acts = mtdata_learner::activity(&run.model, data, run.model.alpha)?;
    Ok(super::super::demo_claims::dynamics(&acts))
}

/// Runs one study; its JSON has the keys of results.json.
pub fn run(st: &Study, plan: &Plan, stop: &Stop, units: &UnitPlan) -> anyhow::Result<Value> {
    super::super::report::status(format!(
        "== study {}: {} training, {} held-out demonstrations",
        st.name, st.sizes.0, st.sizes.1
    ));
    let mut models = serde_json::Map::new();
    let mut baseline = serde_json::Map::new();
    let rec_dir = st.dir.join("recognition");
    std::fs::create_dir_all(&rec_dir)?;
    let candidates = if st.unseen.is_some() {
        CandidateSet::Grid
    } else {
        CandidateSet::Train
    };
    // Accuracy, for seen and unseen commands apart in the commands split.
    let score = |rec: &Value| match &st.unseen {
        Some(u) => super::unseen::accuracy(rec, u),
        None => accuracy(rec),
    };
    let baselines: &[Method] = if st.unseen.is_some() {
        &[Method::RawNearest, Method::RawPerSlot]
    } else {
        &[Method::RawNearest]
    };
    for &kind in &plan.models {
        let name = kind.as_str();
        let run_dir = st.dir.join("runs").join(name);
        let trained = train(
            kind, &st.train, &run_dir, &rec_dir, st.name, plan, stop, units,
        )?;
        let adopted = matches!(trained, Trained::Kept { adopted: true });
        let analysis = std::time::Instant::now();
        // A finished unit's reports are the committed ones; the rest are made.
        let recognise = |run: &Run, data: &Data, method: Method, observed: f64, keep: &Path| {
            if adopted && keep.exists() {
                read_json(keep)
            } else {
                recognise(run, data, (method, candidates), observed, keep)
            }
        };
        let mut made: Vec<(String, PathBuf)> = Vec::new();
        let metrics = read_json(&run_dir.join("metrics.json"))?;
        let run = Run::open(&run_dir, Weights::Best)?;
        let heldout = Data::read(&st.heldout)?;
        let evaluation = run.evaluate(&heldout.dataset, &heldout.path)?;
        let eval = evaluation.to_json(&run);
        let dynamics = dynamics(&run, &evaluation.data)?;
        let mut recognition = serde_json::Map::new();
        for method in METHODS {
            let keep = rec_dir.join(format!("{name}-{}.json", method.as_str()));
            let rec = recognise(&run, &heldout, method, OBSERVED, &keep)?;
            recognition.insert(method.as_str().to_owned(), score(&rec));
            made.push((format!("{name}-{}.json", method.as_str()), keep));
        }
        for &method in baselines {
            let key = method.as_str().replace('-', "_");
            if baseline.contains_key(&key) {
                continue;
            }
            let file = format!("{}.json", method.as_str());
            let keep = rec_dir.join(&file);
            let rec = recognise(&run, &heldout, method, OBSERVED, &keep)?;
            baseline.insert(key, score(&rec));
            made.push((file, keep));
        }
        let mut m = json!({
            "train_rmse": pooled(&metrics["best"]["sequences"], "rmse"),
            "train_rmse_data": pooled(&metrics["best"]["sequences"], "rmse_data"),
            "heldout_rmse": pooled(&eval["sequences"], "rmse"),
            "heldout_rmse_open_loop": pooled(&eval["sequences"], "rmse_open_loop"),
            "ms_per_step": metrics["ms_per_gd_step"],
            "gd_steps": metrics["gd_steps"],
            "wall_s": metrics["wall_ms"].as_f64().map(|ms| ms / 1e3),
            "stopped": metrics["stopped"],
            "convergence": convergence(&run_dir)?,
            "dynamics": dynamics,
            "recognition": recognition,
        });
        if let Some(train_set) = &st.train_recognition {
            let keep = rec_dir.join(format!("{name}-train-candidates.json"));
            let rec = recognise(&run, &Data::read(train_set)?, METHODS[0], 1.0, &keep)?;
            made.push((format!("{name}-train-candidates.json"), keep));
            m["recognition_train_observed_fully"] = json!({ METHODS[0].as_str(): accuracy(&rec) });
        }
        if st.plots {
            plots(
                &run_dir,
                &st.dir.join("plots").join(name),
                &metrics,
                &rec_dir.join(format!("{name}-candidates.json")),
            )?;
        }
        if let Some(u) = &st.unseen {
            let figures = st.plots.then(|| st.dir.join("plots").join(name));
            let candidates = read_json(&rec_dir.join(format!("{name}-candidates.json")))?;
            let on = super::unseen::Trained {
                run: &run,
                train: &st.train,
                candidates: &candidates,
                figures: figures.as_deref(),
            };
            m["generation"] = super::unseen::generate_and_draw(&on, u, &mut baseline)?;
        }
        let recipe = recipe(st.name, plan, kind);
        if let Some(u) = units
            .units
            .as_ref()
            .filter(|u| u.may_write(st.name, name, &recipe))
        {
            let segment = match &trained {
                Trained::Now(segment) => Some(segment.clone()),
                // Committed already: written once, never again.
                Trained::Kept { .. } if u.is_done(st.name, name, &recipe) => None,
                // Finished before it was committed (trained before units
                // were kept, or stopped between its end and its commit).
                Trained::Kept { .. } => Some(u.since_commit(
                    st.name,
                    name,
                    &recipe,
                    metrics["gd_steps"].as_u64().unwrap_or(0),
                    metrics["wall_ms"].as_f64().unwrap_or(0.0),
                )),
            };
            if let Some(segment) = segment {
                let figures = st.plots.then(|| st.dir.join("plots").join(name));
                let done = Finished {
                    run: &run_dir,
                    recognitions: &made,
                    plots: figures.as_deref(),
                    segment,
                    analysis_s: matches!(trained, Trained::Now(_))
                        .then(|| analysis.elapsed().as_secs_f64()),
                };
                u.commit_done(st.name, name, &recipe, done)?;
                super::super::report::status(format!(
                    "{}/{name}: finished and committed to {}",
                    st.name,
                    u.dir.display()
                ));
            }
        }
        models.insert(name.to_owned(), m);
    }
    Ok(json!({
        "sequences": { "train": st.sizes.0, "heldout": st.sizes.1 },
        "baseline": baseline,
        "models": models,
    }))
}

/// The run's figures, for the paper's 50th sequence (with fewer, the last
/// one), and the confusion matrices of its default recognition, as `mtdata
/// plot RUN --sequence ID --recognition FILE` draws them.
fn plots(run: &Path, dir: &Path, metrics: &Value, recognition: &Path) -> anyhow::Result<()> {
    use mtdata_plot::confusion::{self, Confusion};
    use mtdata_plot::run::{PlotInput, plot_run};
    let ids: Vec<String> = metrics["best"]["sequences"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|s| s["sequence"].as_str().map(str::to_owned))
                .collect()
        })
        .unwrap_or_default();
    let pick = ids.get(49).or(ids.last()).cloned().unwrap_or_default();
    let confusions = Confusion::read(recognition)?;
    let source = mtdata_run::analysis::source::RunSource::load(run)?;
    let data = source.map(|s| Data::read(&s.dataset)).transpose()?;
    let model = mtdata_learner::Model::load(&run.join("model.safetensors"))?;
    let title = model.network.spec().kind.as_str().to_uppercase();
    let input = PlotInput {
        run,
        dataset: data.as_ref().map(|d| (&d.dataset, d.path.as_path())),
        sequence: Some(&pick),
        title: &title,
        weights: Weights::Best,
    };
    let tmp = mtdata_output::AtomicDir::create(dir)?;
    plot_run(&input, tmp.path())?;
    confusion::plot(&confusions, &title, tmp.path())?;
    tmp.commit()?;
    super::super::report::status(format!("plots of {} -> {}", run.display(), dir.display()));
    Ok(())
}
