//! One study of `demo --case2`: train both models on a training set (or
//! resume them), evaluate them on a held-out set, recognise its commands by
//! every method beside the raw-motion baseline, and summarise convergence.

use std::path::{Path, PathBuf};

use anyhow::Context;
use mtdata_learner::ModelKind;
use serde_json::{Value, json};

use super::mtdata;
use super::plan::Plan;

/// Fraction of each held-out demonstration observed by recognition.
pub const OBSERVED: f64 = 0.5;

/// Methods that use the model, the default first.
const METHODS: [&str; 3] = ["candidates", "nearest", "output"];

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

/// `recognize RUN DATA --method M --json`, kept as a file for plots.
fn recognise(
    run: &Path,
    data: &Path,
    method: &str,
    observed: f64,
    keep: &Path,
) -> anyhow::Result<Value> {
    let out = mtdata(
        &[
            "recognize",
            &s(run),
            &s(data),
            "--method",
            method,
            "--observed",
            &observed.to_string(),
            "--json",
        ],
        true,
    )?;
    mtdata_output::write_atomic(keep, out.as_bytes())?;
    Ok(serde_json::from_str(&out)?)
}

/// Trains `kind` into `run`, resuming an unfinished run trained with the
/// same flags and keeping a finished one.
fn train(kind: ModelKind, data: &Path, run: &Path, flags: &[String]) -> anyhow::Result<()> {
    let stamp = run.with_extension("flags");
    let wanted = format!("{} {}", s(data), flags.join(" "));
    let same = std::fs::read_to_string(&stamp).is_ok_and(|t| t == wanted);
    let metrics = run.join("metrics.json");
    if same && read_json(&metrics).is_ok_and(|m| m["finished"] == true) {
        eprintln!("{} is finished with these settings: kept", run.display());
        return Ok(());
    }
    if same && run.join("last.safetensors").exists() {
        return mtdata(&["train", &s(data), "--resume", &s(run)], false).map(drop);
    }
    if let Some(parent) = run.parent() {
        std::fs::create_dir_all(parent)?;
    }
    mtdata_output::write_atomic(&stamp, wanted.as_bytes())?;
    let (data_s, run_s) = (s(data), s(run));
    let mut args = vec![
        "train",
        &data_s,
        "--model",
        kind.as_str(),
        "-o",
        &run_s,
        "--force",
    ];
    args.extend(flags.iter().map(String::as_str));
    mtdata(&args, false).map(drop)
}

/// Root mean of the per-sequence RMSEs squared: the RMSE over all elements
/// when sequences are equally long.
fn pooled(seqs: &Value, key: &str) -> f64 {
    let v: Vec<f64> = seqs
        .as_array()
        .map(|a| a.iter().filter_map(|s| s[key].as_f64()).collect())
        .unwrap_or_default();
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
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
        "lowest_loss": low,
        "steps_to_within_10pct_of_lowest": near.and_then(|n| at.get(n)),
    }))
}

/// Runs one study; its JSON has the keys of results.json.
pub fn run(st: &Study, plan: &Plan) -> anyhow::Result<Value> {
    eprintln!(
        "== study {}: {} training, {} held-out demonstrations",
        st.name, st.sizes.0, st.sizes.1
    );
    let mut models = serde_json::Map::new();
    let mut baseline = Value::Null;
    let rec_dir = st.dir.join("recognition");
    std::fs::create_dir_all(&rec_dir)?;
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let name = kind.as_str();
        let run = st.dir.join("runs").join(name);
        train(kind, &st.train, &run, &plan.train)?;
        let metrics = read_json(&run.join("metrics.json"))?;
        let eval: Value = serde_json::from_str(&mtdata(
            &["eval", &s(&run), &s(&st.heldout), "--json"],
            true,
        )?)?;
        let mut recognition = serde_json::Map::new();
        for method in METHODS {
            let keep = rec_dir.join(format!("{name}-{method}.json"));
            let rec = recognise(&run, &st.heldout, method, OBSERVED, &keep)?;
            recognition.insert(method.to_owned(), accuracy(&rec));
        }
        if baseline.is_null() {
            let keep = rec_dir.join("raw-nearest.json");
            baseline = accuracy(&recognise(
                &run,
                &st.heldout,
                "raw-nearest",
                OBSERVED,
                &keep,
            )?);
        }
        let mut m = json!({
            "train_rmse": pooled(&metrics["best"]["sequences"], "rmse"),
            "heldout_rmse": pooled(&eval["sequences"], "rmse"),
            "heldout_rmse_open_loop": pooled(&eval["sequences"], "rmse_open_loop"),
            "ms_per_step": metrics["ms_per_gd_step"],
            "gd_steps": metrics["gd_steps"],
            "wall_s": metrics["wall_ms"].as_f64().map(|ms| ms / 1e3),
            "stopped": metrics["stopped"],
            "convergence": convergence(&run)?,
            "recognition": recognition,
        });
        if let Some(train_set) = &st.train_recognition {
            let keep = rec_dir.join(format!("{name}-train-candidates.json"));
            let rec = recognise(&run, train_set, METHODS[0], 1.0, &keep)?;
            m["recognition_train_observed_fully"] = json!({ METHODS[0]: accuracy(&rec) });
        }
        if st.plots {
            plots(
                &run,
                &st.dir.join("plots").join(name),
                &metrics,
                &rec_dir.join(format!("{name}-candidates.json")),
            )?;
        }
        models.insert(name.to_owned(), m);
    }
    Ok(json!({
        "sequences": { "train": st.sizes.0, "heldout": st.sizes.1 },
        "baseline": { "raw_nearest": baseline },
        "models": models,
    }))
}

/// The run's figures, for the paper's 50th sequence (with fewer, the last
/// one), and the confusion matrices of its default recognition.
fn plots(run: &Path, dir: &Path, metrics: &Value, recognition: &Path) -> anyhow::Result<()> {
    let ids: Vec<String> = metrics["best"]["sequences"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|s| s["sequence"].as_str().map(str::to_owned))
                .collect()
        })
        .unwrap_or_default();
    let pick = ids.get(49).or(ids.last()).cloned().unwrap_or_default();
    mtdata(
        &[
            "plot",
            &s(run),
            "--sequence",
            &pick,
            "--recognition",
            &s(recognition),
            "-o",
            &s(dir),
            "--force",
        ],
        true,
    )
    .map(drop)
}
