#![allow(clippy::unwrap_used)]
//! `mtdata synth`, `train` and `eval` as the real binary: the run folder,
//! the `eval --json` contract, exact resume (also of run folders from before
//! last.safetensors), the best weights kept, and malformed datasets rejected
//! before training with one clear error line.
//!
//! Networks here are small (a few units, a few steps) so the debug build
//! runs them in seconds; the paper-sized runs are in the README.

use std::fs;
use std::path::Path;

use mtdata_dataset::dataset::{Dataset, Sequence};
use mtdata_learner::{Checkpoint, CurveRow, Model};

use crate::common::{fails, mtdata, ok};

const SMALL: [&str; 4] = ["--fast", "6", "--slow", "2"];

fn train(dir: &Path, extra: &[&str]) -> String {
    let mut args = vec!["train", "c1.parquet"];
    args.extend_from_slice(&SMALL);
    // Algorithm 1's sizes, for runs that use it (batch refuses them).
    if !extra.contains(&"batch") {
        if !extra.contains(&"--epochs") {
            args.extend_from_slice(&["--epochs", "2"]);
        }
        if !extra.contains(&"--max-iter") {
            args.extend_from_slice(&["--max-iter", "5"]);
        }
    }
    args.extend_from_slice(extra);
    ok(mtdata(&args, dir))
}

fn case1(dir: &Path) {
    let out = ok(mtdata(&["synth", "case1", "-o", "c1.parquet"], dir));
    assert!(out.contains("2 sequences, 200 rows"), "{out}");
}

#[test]
fn synth_writes_case1_with_the_singularity_limit() {
    let dir = tempfile::tempdir().unwrap();
    case1(dir.path());
    let dataset = Dataset::read(&dir.path().join("c1.parquet")).unwrap();
    assert_eq!(dataset.channels, ["case1.x1", "case1.x2"]);
    let seq2 = &dataset.sequences[1];
    // Step 50 is t = 0: x2 = (3/2)(1) - 0.5 = 1 exactly, not NaN.
    assert_eq!(seq2.values[50 * 2 + 1], 1.0);
    assert!(seq2.values.iter().all(|v| v.is_finite()));
}

#[test]
fn train_writes_the_run_folder_and_eval_reports_every_sequence() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    case1(d);
    let out = train(d, &["--model", "mtgru", "-o", "run"]);
    assert!(
        out.contains("trained mtgru in run: 2 sequences, 20 GD steps"),
        "{out}"
    );
    for file in [
        "model.safetensors",
        "last.safetensors",
        "config.toml",
        "curve.csv",
        "metrics.json",
        "source.json",
    ] {
        assert!(d.join("run").join(file).is_file(), "{file}");
    }
    assert!(!d.join("run/optimizer.safetensors").exists(), "retired");
    let curve = fs::read_to_string(d.join("run/curve.csv")).unwrap();
    assert!(
        curve.starts_with("epoch,sequence,iterations,loss,rmse,wall_ms\n"),
        "{curve}"
    );
    assert_eq!(curve.lines().count(), 1 + 2 * 2);
    let config = fs::read_to_string(d.join("run/config.toml")).unwrap();
    assert!(
        config.contains("model = \"mtgru\"") && config.contains("fast = 6"),
        "{config}"
    );

    let json: serde_json::Value =
        serde_json::from_str(&ok(mtdata(&["eval", "run", "c1.parquet", "--json"], d))).unwrap();
    assert_eq!(json["model"], "mtgru");
    let seqs = json["sequences"].as_array().unwrap();
    assert_eq!(seqs.len(), 2);
    assert_eq!(seqs[0]["sequence"], "seq1");
    for s in seqs {
        assert!(s["rmse"].as_f64().unwrap() > 0.0);
        assert!(s["rmse_open_loop"].as_f64().unwrap() > 0.0);
    }
    // Predictions are a dataset with the source's sequences and channels.
    ok(mtdata(
        &["eval", "run", "c1.parquet", "--predictions", "p.parquet"],
        d,
    ));
    let p = Dataset::read(&d.join("p.parquet")).unwrap();
    assert_eq!(p.channels, ["case1.x1", "case1.x2"]);
    assert_eq!(p.sequences.len(), 2);
    assert_eq!(p.sequences[0].len(), 100);
}

#[test]
fn resume_continues_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    case1(d);
    let adam = ["--optimizer", "adam", "--lr", "1e-3"];
    train(d, &[&adam[..], &["--epochs", "4", "-o", "whole"]].concat());
    train(d, &[&adam[..], &["--epochs", "2", "-o", "part"]].concat());
    ok(mtdata(
        &["train", "c1.parquet", "--resume", "part", "--epochs", "4"],
        d,
    ));
    let eval = |run: &str| ok(mtdata(&["eval", run, "c1.parquet", "--json"], d));
    assert_eq!(eval("whole"), eval("part"));
    let rows = |run: &str| {
        fs::read_to_string(d.join(run).join("curve.csv"))
            .unwrap()
            .lines()
            .count()
    };
    assert_eq!(rows("whole"), rows("part"));
}

#[test]
fn an_existing_run_is_not_overwritten_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    case1(d);
    train(d, &["-o", "run"]);
    let before = fs::read(d.join("run/model.safetensors")).unwrap();
    let err = fails(mtdata(&["train", "c1.parquet", "-o", "run"], d));
    assert!(
        err.contains("already holds a run; continue it with --resume run"),
        "{err}"
    );
    assert_eq!(fs::read(d.join("run/model.safetensors")).unwrap(), before);
    // --force on input that fails leaves the old run whole.
    let files = [
        "model.safetensors",
        "last.safetensors",
        "curve.csv",
        "metrics.json",
    ];
    let old: Vec<Vec<u8>> = files
        .iter()
        .map(|f| fs::read(d.join("run").join(f)).unwrap())
        .collect();
    let err = fails(mtdata(
        &[
            "train",
            "c1.parquet",
            "--channels",
            "nope",
            "--force",
            "-o",
            "run",
        ],
        d,
    ));
    assert!(err.contains("no channel or group `nope`"), "{err}");
    for (f, bytes) in files.iter().zip(&old) {
        assert_eq!(&fs::read(d.join("run").join(f)).unwrap(), bytes, "{f}");
    }
    train(d, &["-o", "run", "--force", "--seed", "7"]);
    assert_ne!(fs::read(d.join("run/model.safetensors")).unwrap(), before);
}

#[test]
fn bad_settings_fail_before_any_data_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // No dataset exists: the settings error must come first.
    let err = fails(mtdata(
        &["train", "missing.parquet", "--alpha", "1.5", "-o", "r"],
        d,
    ));
    assert!(err.contains("--alpha 1.5"), "{err}");
    fs::write(d.join("bad.toml"), "fast = 8\nlearning_rate = 0.1\n").unwrap();
    let err = fails(mtdata(
        &[
            "train",
            "missing.parquet",
            "--config",
            "bad.toml",
            "-o",
            "r",
        ],
        d,
    ));
    assert!(err.contains("learning_rate"), "{err}");
    assert!(err.contains("bad.toml"), "{err}");
    assert!(!d.join("r").exists());
}

fn write_dataset(dir: &Path, name: &str, sequences: Vec<Sequence>) {
    let dataset = Dataset {
        channels: vec!["a.x".to_owned(), "a.y".to_owned()],
        sequences,
        meta: Default::default(),
    };
    dataset.write(&dir.join(name)).unwrap();
}

fn seq(id: &str, values: Vec<f64>) -> Sequence {
    let steps = values.len() / 2;
    Sequence {
        id: id.to_owned(),
        command: None,
        split: None,
        stamp_ns: (0..steps as i64).map(|k| k * 100_000_000).collect(),
        values,
        frames: Vec::new(),
    }
}

#[test]
fn malformed_datasets_are_clear_errors_before_training() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_dataset(
        d,
        "nan.parquet",
        vec![seq("s", vec![0.1, 0.2, f64::NAN, 0.3, 0.2, 0.1])],
    );
    let err = fails(mtdata(&["train", "nan.parquet", "-o", "r"], d));
    assert!(
        err.contains("s") && err.contains("a.x") && err.contains("step 1"),
        "{err}"
    );
    write_dataset(d, "short.parquet", vec![seq("one", vec![0.1, 0.2])]);
    let err = fails(mtdata(&["train", "short.parquet", "-o", "r"], d));
    assert!(err.contains("one") && err.contains("1 step"), "{err}");
    write_dataset(d, "ok.parquet", vec![seq("s", vec![0.1, 0.2, 0.3, 0.4])]);
    let err = fails(mtdata(
        &["train", "ok.parquet", "--channels", "head", "-o", "r"],
        d,
    ));
    assert!(
        err.contains("no channel or group `head`; the dataset has a.x, a.y"),
        "{err}"
    );
    fs::write(d.join("junk.parquet"), b"not parquet").unwrap();
    let err = fails(mtdata(&["train", "junk.parquet", "-o", "r"], d));
    assert!(err.contains("junk.parquet"), "{err}");
    // A footer value that does not parse as its field names the key and file.
    let bad_footer = Dataset {
        channels: vec!["a.x".to_owned(), "a.y".to_owned()],
        sequences: vec![seq("s", vec![0.1, 0.2, 0.3, 0.4])],
        meta: mtdata_dataset::meta::Meta {
            other: [("mtdata.rate_hz".to_owned(), "fast".to_owned())].into(),
            ..Default::default()
        },
    };
    bad_footer.write(&d.join("footer.parquet")).unwrap();
    let err = fails(mtdata(&["train", "footer.parquet", "-o", "r"], d));
    assert!(
        err.contains("mtdata.rate_hz") && err.contains("\"fast\" is not a number"),
        "{err}"
    );
    assert!(err.contains("footer.parquet"), "{err}");
    assert!(!d.join("r").join("model.safetensors").exists());
    // A model's channels must be in the dataset it is evaluated on.
    case1(d);
    train(d, &["-o", "run"]);
    let err = fails(mtdata(&["eval", "run", "ok.parquet"], d));
    assert!(err.contains("lacks: case1.x1, case1.x2"), "{err}");
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn curve(run: &Path) -> Vec<CurveRow> {
    csv::Reader::from_path(run.join("curve.csv"))
        .unwrap()
        .deserialize()
        .map(Result::unwrap)
        .collect()
}

/// Mean of the per-sequence RMSE squared of `eval --json` (the training
/// loss of the weights eval used, at the trained alpha).
fn eval_loss(d: &Path, run: &str, extra: &[&str]) -> f64 {
    let mut args = vec!["eval", run, "c1.parquet", "--json"];
    args.extend_from_slice(extra);
    let json: serde_json::Value = serde_json::from_str(&ok(mtdata(&args, d))).unwrap();
    let seqs = json["sequences"].as_array().unwrap();
    seqs.iter()
        .map(|s| s["rmse"].as_f64().unwrap().powi(2))
        .sum::<f64>()
        / seqs.len() as f64
}

/// The issue's failure 3: Adam at a high rate spikes late in a batch run, and
/// the run kept the last, worse weights. Here (lr 0.03, 150 steps, the curve
/// logged every step) the lowest loss is at step 44 (0.222) and the last
/// about 0.38. The model eval uses must be as good as the best weights the
/// run saw; `--last` still gives the last ones.
#[test]
fn a_run_keeps_its_best_weights() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    case1(d);
    fs::write(d.join("log.toml"), "log_every = 1\n").unwrap();
    let args = [
        "train",
        "c1.parquet",
        "--model",
        "mtrnn",
        "--optimizer",
        "adam",
        "--lr",
        "0.03",
        "--schedule",
        "batch",
        "--steps",
        "150",
        "--fast",
        "10",
        "--slow",
        "2",
        "--seed",
        "1",
        "--config",
        "log.toml",
        "-o",
        "run",
    ];
    ok(mtdata(&args, d));
    let rows = curve(&d.join("run"));
    assert_eq!(rows.len(), 150);
    let lowest = rows.iter().map(|r| r.loss).fold(f64::INFINITY, f64::min);
    let used = eval_loss(d, "run", &[]);
    println!("lowest curve loss {lowest}, eval's {used}");
    assert!(
        used <= lowest * (1.0 + 1e-5),
        "eval's model has loss {used}, but the run reached {lowest}"
    );
    let last = eval_loss(d, "run", &["--last"]);
    assert!(
        last > 1.5 * used,
        "the setting must end worse: {last} vs {used}"
    );
    let metrics: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(d.join("run/metrics.json")).unwrap()).unwrap();
    let best = &metrics["best"];
    assert_eq!(best["loss"].as_f64().unwrap(), lowest);
    // Row k holds step k's forward loss: the weights after k - 1 updates.
    let at = rows.iter().position(|r| r.loss == lowest).unwrap() as u64;
    assert_eq!(best["gd_step"].as_u64().unwrap(), at);
    assert_eq!(metrics["last"]["gd_step"].as_u64().unwrap(), 150);
    assert!((metrics["last"]["loss"].as_f64().unwrap() - last).abs() < 1e-6 * last);
    for which in ["best", "last"] {
        let seqs = metrics[which]["sequences"].as_array().unwrap();
        assert_eq!(seqs.len(), 2, "{which}");
        assert!(seqs.iter().all(|s| s["rmse"].as_f64().unwrap() > 0.0));
    }
    // Every command that uses a run takes --last.
    let generated = |extra: &[&str]| {
        let mut a = vec![
            "generate",
            "run",
            "--sequence",
            "seq1",
            "--steps",
            "20",
            "-o",
            "g.parquet",
        ];
        a.extend_from_slice(extra);
        ok(mtdata(&a, d));
        let g = Dataset::read(&d.join("g.parquet")).unwrap();
        fs::remove_file(d.join("g.parquet")).unwrap();
        g.sequences[0].values.clone()
    };
    assert_ne!(generated(&[]), generated(&["--last"]));
    for args in [
        &[
            "recognize",
            "run",
            "c1.parquet",
            "--iterations",
            "2",
            "--last",
        ][..],
        &["activity", "run", "c1.parquet", "-o", "a.parquet", "--last"],
        &["plot", "run", "-o", "plots", "--last"],
    ] {
        ok(mtdata(args, d));
    }
}

/// A run folder from before last.safetensors (model.safetensors with the
/// last weights, optimizer.safetensors with the state) still resumes, to the
/// same last weights as an uninterrupted run; its optimizer.safetensors is
/// then retired.
#[test]
fn an_old_run_folder_still_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    case1(d);
    let adam = ["--optimizer", "adam", "--lr", "1e-3", "--schedule", "batch"];
    train(d, &[&adam[..], &["--steps", "30", "-o", "whole"]].concat());
    train(d, &[&adam[..], &["--steps", "20", "-o", "old"]].concat());
    // Make it an old run folder: what train wrote before last.safetensors.
    let old = d.join("old");
    let ck = Checkpoint::load(&old.join("last.safetensors")).unwrap();
    ck.model.save(&old.join("model.safetensors")).unwrap();
    ck.state.save(&old.join("optimizer.safetensors")).unwrap();
    fs::remove_file(old.join("last.safetensors")).unwrap();
    // --last of an old folder is its model.safetensors.
    assert_eq!(eval_loss(d, "old", &["--last"]), eval_loss(d, "old", &[]));
    let out = mtdata(
        &["train", "c1.parquet", "--resume", "old", "--steps", "30"],
        d,
    );
    assert!(
        crate::common::stderr(&out).contains("from before last.safetensors"),
        "{}",
        crate::common::show(&out)
    );
    ok(out);
    assert!(!old.join("optimizer.safetensors").exists());
    let (a, b) = (
        Checkpoint::load(&d.join("whole/last.safetensors")).unwrap(),
        Checkpoint::load(&old.join("last.safetensors")).unwrap(),
    );
    assert_eq!(
        bits(a.model.network.params()),
        bits(b.model.network.params())
    );
    assert_eq!(bits(&a.state.optimizer.m), bits(&b.state.optimizer.m));
    assert_eq!(a.state.position, b.state.position);
    assert_eq!(curve(&d.join("whole")).len(), curve(&old).len());
    // Its best is tracked from the resume on, so it is a model the run reached.
    let best = Model::load(&old.join("model.safetensors")).unwrap();
    assert_eq!(
        bits(best.network.params()),
        bits(&b.state.best.as_ref().unwrap().params)
    );
}

#[test]
fn resume_without_a_checkpoint_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    case1(d);
    fs::create_dir(d.join("empty")).unwrap();
    let err = fails(mtdata(&["train", "c1.parquet", "--resume", "empty"], d));
    assert!(err.contains("config.toml"), "{err}");
    train(d, &["-o", "run"]);
    fs::remove_file(d.join("run/last.safetensors")).unwrap();
    let err = fails(mtdata(&["train", "c1.parquet", "--resume", "run"], d));
    assert!(
        err.contains("no checkpoint (last.safetensors) to resume") && err.contains("--force"),
        "{err}"
    );
    let err = fails(mtdata(
        &["train", "c1.parquet", "--checkpoint-every", "0", "-o", "r"],
        d,
    ));
    assert!(err.contains("--checkpoint-every 0"), "{err}");
}

/// `--until-plateau N` ends the batch schedule when the best loss stalls,
/// before `--steps`, and says so in metrics.json, config.toml (so that
/// `--resume` keeps it), curve.csv's last row and stderr's last line.
#[test]
fn until_plateau_stops_before_steps_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    case1(d);
    let batch = [
        "--schedule",
        "batch",
        "--optimizer",
        "adam",
        "--lr",
        "0.01",
        "--steps",
        "3000",
    ];
    let args = [
        &["train", "c1.parquet"][..],
        &SMALL,
        &batch,
        &["--until-plateau", "20", "-o", "run"],
    ]
    .concat();
    let out = mtdata(&args, d);
    let stderr = crate::common::stderr(&out);
    assert!(out.status.success(), "{}", crate::common::show(&out));
    let metrics: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(d.join("run/metrics.json")).unwrap()).unwrap();
    let stopped = &metrics["stopped"];
    assert_eq!(stopped["reason"], "plateau", "{metrics}");
    let step = stopped["step"].as_u64().unwrap();
    assert!(step > 20 && step < 3000, "{step}");
    assert_eq!(metrics["gd_steps"], step);
    assert_eq!(metrics["finished"], true);
    assert_eq!(
        stderr.lines().last().unwrap(),
        format!("stopped at step {step}: best loss fell < 1% in the last 20 steps"),
        "{stderr}"
    );
    let config = fs::read_to_string(d.join("run/config.toml")).unwrap();
    assert!(config.contains("until_plateau = 20"), "{config}");
    assert_eq!(
        curve(&d.join("run")).last().unwrap().iterations as u64,
        step
    );
    // Resumed, a run that stopped at its plateau stops again at once.
    let out = ok(mtdata(&["train", "c1.parquet", "--resume", "run"], d));
    assert!(out.contains(&format!("{step} GD steps")), "{out}");

    // Without the flag the cap stops it, and metrics.json says that too.
    let args = [
        &["train", "c1.parquet"][..],
        &SMALL,
        &batch[..6],
        &["--steps", "30", "-o", "capped"],
    ]
    .concat();
    let out = mtdata(&args, d);
    assert!(out.status.success(), "{}", crate::common::show(&out));
    assert!(
        crate::common::stderr(&out).ends_with("stopped at step 30: reached --steps 30\n"),
        "{}",
        crate::common::show(&out)
    );
    let metrics: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(d.join("capped/metrics.json")).unwrap()).unwrap();
    assert_eq!(
        metrics["stopped"],
        serde_json::json!({"reason": "steps", "step": 30})
    );
    let config = fs::read_to_string(d.join("capped/config.toml")).unwrap();
    assert!(!config.contains("until_plateau"), "{config}");
}

#[test]
fn a_bad_until_plateau_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let batch = ["--schedule", "batch", "-o", "r"];
    let err = fails(mtdata(
        &[
            &["train", "missing.parquet", "--until-plateau", "0"][..],
            &batch,
        ]
        .concat(),
        d,
    ));
    assert!(
        err.contains("--until-plateau 0: must be an integer >= 1"),
        "{err}"
    );
    // The preset's schedule is algorithm1, which has its own stopping rule.
    let err = fails(mtdata(
        &[
            "train",
            "missing.parquet",
            "--until-plateau",
            "50",
            "-o",
            "r",
        ],
        d,
    ));
    assert!(
        err.contains("--until-plateau 50") && err.contains("schedule = \"batch\" only"),
        "{err}"
    );
    let out = mtdata(
        &[
            &["train", "missing.parquet", "--until-plateau", "many"][..],
            &batch,
        ]
        .concat(),
        d,
    );
    assert_eq!(out.status.code(), Some(2), "clap's usage error");
    assert!(crate::common::stderr(&out).contains("--until-plateau"));
    assert!(!d.join("r").exists());
    let help = ok(mtdata(&["train", "--help"], d));
    assert!(
        help.contains("--until-plateau <N>") && help.contains("\"stopped\""),
        "{help}"
    );
}
