#![allow(clippy::unwrap_used)]
//! `mtdata demo --case2 --budget quick` end to end through the real binary:
//! synthetic iCub sessions, ingest, both models trained, held-out evaluation
//! and recognition by every method beside the raw-motion baseline, the
//! held-out-location study, results.json, the Table V-style table and the
//! plots. Training is cut to 20 steps (`--steps`) and the commands to 2 x 2
//! (a third of the recognition work of 3 x 3): this test checks the
//! pipeline; tests/recognition.rs checks the accuracy, and the README's
//! figures come from the full quick budget in release.

use std::process::Command;

/// The demo as both runs call it.
const DEMO: [&str; 12] = [
    "demo",
    "--case2",
    "--budget",
    "quick",
    "--steps",
    "20",
    "--verbs",
    "lift,push",
    "--objects",
    "ball,cup",
    "-o",
    "out",
];

#[test]
fn the_quick_case2_demo_leaves_the_table_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_mtdata"))
        .args(DEMO)
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let case2 = dir.path().join("out/case2");
    let table = std::fs::read_to_string(case2.join("table.md")).unwrap();
    assert!(table.contains("SYNTHETIC"), "{table}");
    for model in ["MTRNN", "MTGRU"] {
        assert!(table.contains(&format!("| {model} |")), "{table}");
    }
    // results.json has the shape the issue asks for, with fractions in [0, 1].
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(case2.join("results.json")).unwrap())
            .unwrap();
    let fraction = |v: &serde_json::Value| {
        for k in ["command", "verb", "noun"] {
            let x = v[k].as_f64().unwrap_or(-1.0);
            assert!((0.0..=1.0).contains(&x), "{k} = {v}");
        }
    };
    for study in [&r, &r["heldout_location"]] {
        fraction(&study["baseline"]["raw_nearest"]);
        for model in ["mtrnn", "mtgru"] {
            let m = &study["models"][model];
            for k in ["train_rmse", "heldout_rmse", "ms_per_step"] {
                assert!(m[k].as_f64().unwrap() > 0.0, "{model} {k}: {m}");
            }
            for method in ["candidates", "nearest", "output"] {
                fraction(&m["recognition"][method]);
            }
        }
    }
    // 2 x 2 commands x 3 locations: 3 repeats train, the 4th is held out;
    // the location study holds out the middle location (its 3 training repeats).
    assert_eq!(r["sequences"]["train"], 36);
    assert_eq!(r["sequences"]["heldout"], 12);
    assert_eq!(r["heldout_location"]["location"], 1);
    assert_eq!(r["heldout_location"]["sequences"]["train"], 24);
    assert_eq!(r["heldout_location"]["sequences"]["heldout"], 12);
    fraction(&r["models"]["mtrnn"]["recognition_train_observed_fully"]["candidates"]);
    for model in ["mtrnn", "mtgru"] {
        for plot in [
            "curve",
            "predictions",
            "activity",
            "slow_trajectories",
            "slow_states",
        ] {
            let png = case2.join("plots").join(model).join(format!("{plot}.png"));
            assert!(
                std::fs::metadata(&png).unwrap().len() > 10_000,
                "{}",
                png.display()
            );
        }
    }
    // Held-out sessions are the second repeat of each command and location.
    let heldout = mtdata_dataset::dataset::Dataset::read(&case2.join("heldout.parquet")).unwrap();
    assert_eq!(heldout.sequences.len(), 12);
    assert!(heldout.sequences.iter().all(|s| s.id.ends_with("-r3")));
    // Run again: the finished runs are kept, not retrained.
    let again = Command::new(env!("CARGO_BIN_EXE_mtdata"))
        .args(DEMO)
        .current_dir(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(again.status.success(), "{err}");
    assert!(
        err.contains("is finished with these settings: kept"),
        "{err}"
    );
}

/// Runs `mtdata ARGS` in `dir` and sends it SIGTERM `after_ms` after the
/// MTRNN's run folder (`out/case2/runs/mtrnn`) appears, once its training
/// has started; returns what it printed.
fn sigterm_during_mtrnn(
    dir: &std::path::Path,
    args: &[&str],
    after_ms: u64,
) -> std::process::Output {
    let child = Command::new(env!("CARGO_BIN_EXE_mtdata"))
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let run = dir.join("out/case2/runs/mtrnn");
    let start = std::time::Instant::now();
    while !run.join("config.toml").exists() {
        assert!(start.elapsed().as_secs() < 120, "no {}", run.display());
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(after_ms));
    let sent = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    child.wait_with_output().unwrap()
}

/// `demo` stops on a signal as `train` does (issue 33): SIGTERM mid-training
/// saves the run in progress, says how to resume, and exits 143.
#[test]
fn sigterm_stops_the_demo_after_saving() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = DEMO.to_vec();
    args[5] = "100000";
    let run = dir.path().join("out/case2/runs/mtrnn");
    let out = sigterm_during_mtrnn(dir.path(), &args, 500);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(143), "{stderr}");
    assert!(
        stderr.contains("interrupted by SIGTERM after")
            && stderr.contains("run the demo again with the same arguments to resume"),
        "{stderr}"
    );
    assert!(run.join("last.safetensors").is_file());
}

/// A segment stopped by a signal midway and resumed is one segment in
/// `unit.json`, its time counted once: the unit's segments add up to the
/// run's whole training time, from GD step 0.
#[test]
fn an_interrupted_segment_is_counted_whole() {
    let dir = tempfile::tempdir().unwrap();
    let mut args: Vec<&str> = DEMO[..DEMO.len() - 2].to_vec();
    args[5] = "3000";
    args.extend(["--locations", "1", "--units", "units", "-o", "out"]);
    let out = sigterm_during_mtrnn(dir.path(), &args, 300);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("interrupted by SIGTERM after") && stderr.contains("runs/mtrnn;"),
        "the signal did not stop the MTRNN's training midway:\n{stderr}"
    );
    demo_in(dir.path(), &args);
    let unit = dir.path().join("units/heldout/mtrnn");
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(unit.join("unit.json")).unwrap()).unwrap();
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(unit.join("metrics.json")).unwrap()).unwrap();
    let segments = record["segments"].as_array().unwrap();
    assert_eq!(segments.len(), 1, "{record}");
    assert_eq!(segments[0]["from_step"], 0, "{record}");
    assert_eq!(segments[0]["to_step"], metrics["gd_steps"], "{record}");
    let wall_s = metrics["wall_ms"].as_f64().unwrap() / 1e3;
    let counted = segments[0]["wall_s"].as_f64().unwrap();
    assert!(
        (counted - wall_s).abs() < 1e-6,
        "segments {counted} s, training {wall_s} s"
    );
    assert!(record["analysis_s"].as_f64().unwrap() > 0.0, "{record}");
}

/// `demo --case2 ARGS` in `dir`; asserts success and returns (stdout, stderr).
fn demo_in(dir: &std::path::Path, args: &[&str]) -> (String, String) {
    crate::common::ok_both(crate::common::mtdata(args, dir))
}

/// The study as units that finish (issue 34), on a small budget: 2 x 2
/// commands at one location, 20 GD steps per model in units of 10.
/// - `--max-units 1` trains one segment and commits its checkpoint once;
///   `--status` says what is done and what is left;
/// - the next run, without the local runs (another machine), continues
///   from the committed checkpoint, finishes every unit, commits it and
///   drops the partial checkpoint, and the segmented weights are the
///   unsegmented run's bits;
/// - with the local run folders removed, the demo trains and recognises
///   nothing, and prints the same results from the committed units;
/// - `mtdata eval` of a committed model on the regenerated data
///   reproduces its metrics.json;
/// - a unit of another recipe is not reused, and `--status` says why.
#[test]
fn committed_units_are_adopted_not_retrained() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // The demo's small set (without its -o), at one location.
    let base: Vec<&str> = DEMO[..DEMO.len() - 2]
        .iter()
        .copied()
        .chain(["--locations", "1"])
        .collect();
    let with = |extra: &[&str]| -> Vec<String> {
        base.iter().chain(extra).map(|s| (*s).to_owned()).collect()
    };
    let run = |extra: &[&str]| {
        let args = with(extra);
        demo_in(d, &args.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let units = d.join("units");
    let record = |model: &str| -> serde_json::Value {
        let path = units.join("heldout").join(model).join("unit.json");
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    };
    let unit_args = ["--units", "units", "--unit-steps", "10", "-o", "out"];

    let (stdout, _) = run(&[&unit_args[..], &["--max-units", "1"]].concat());
    assert_eq!(record("mtrnn")["status"], "partial");
    assert_eq!(record("mtrnn")["gd_steps"], 10);
    assert!(
        units
            .join("heldout/mtrnn/checkpoint-10.safetensors")
            .is_file()
    );
    assert!(!units.join("heldout/mtgru").exists());
    assert!(
        stdout.contains("heldout/mtrnn: partial: 10 of at most 20 GD steps"),
        "{stdout}"
    );
    let (status, _) = run(&["--status", "--units", "units"]);
    assert!(
        status.contains("heldout/mtgru: to do: at most 20 GD steps"),
        "{status}"
    );

    // Another machine continues the committed segment: no local run.
    std::fs::remove_dir_all(d.join("out")).unwrap();
    let (_, stderr) = run(&unit_args);
    assert!(
        stderr.contains("continues from the committed GD step 10"),
        "{stderr}"
    );
    for model in ["mtrnn", "mtgru"] {
        let r = record(model);
        assert_eq!(r["status"], "done", "{r}");
        assert_eq!(r["gd_steps"], 20);
        let u = units.join("heldout").join(model);
        for f in [
            "config.toml",
            "curve.csv",
            "metrics.json",
            "model.safetensors",
        ] {
            assert!(u.join(f).is_file(), "{model}/{f}");
        }
        assert!(
            u.join(format!("recognition/{model}-candidates.json"))
                .is_file()
        );
        for png in ["confusion.png", "curve.png", "predictions.png"] {
            assert!(u.join("plots").join(png).is_file(), "{model}/plots/{png}");
        }
        let partials = std::fs::read_dir(&u)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .starts_with("checkpoint-")
            })
            .count();
        assert_eq!(partials, 0, "{model}: a partial checkpoint was left");
    }
    assert_eq!(record("mtrnn")["segments"].as_array().unwrap().len(), 2);
    let results = |out: &str| -> serde_json::Value {
        let path = d.join(out).join("case2/results.json");
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        r["models"].clone()
    };
    let first = results("out");

    // One segment of 20 steps gives the same weights, bit for bit.
    run(&["--units", "units2", "--unit-steps", "20", "-o", "whole"]);
    for model in ["mtrnn", "mtgru"] {
        let a = mtdata_learner::Model::load(
            &units.join("heldout").join(model).join("model.safetensors"),
        )
        .unwrap();
        let b = mtdata_learner::Model::load(
            &d.join("units2/heldout")
                .join(model)
                .join("model.safetensors"),
        )
        .unwrap();
        let bits = |m: &mtdata_learner::Model| -> Vec<u32> {
            m.network.params().iter().map(|x| x.to_bits()).collect()
        };
        assert_eq!(
            bits(&a),
            bits(&b),
            "{model}: segmented and whole runs differ"
        );
    }

    // A new machine: no local runs. Nothing is trained or recognised.
    std::fs::remove_dir_all(d.join("out")).unwrap();
    let (_, stderr) = run(&unit_args);
    assert!(
        stderr.contains("heldout/mtrnn: finished in units: adopted, nothing to train"),
        "{stderr}"
    );
    assert!(
        stderr.contains("heldout/mtgru: finished in units: adopted, nothing to train"),
        "{stderr}"
    );
    assert!(!stderr.contains("train out/"), "{stderr}");
    assert!(!stderr.contains("recognize "), "{stderr}");
    let again = results("out");
    for model in ["mtrnn", "mtgru"] {
        assert_eq!(
            first[model]["recognition"], again[model]["recognition"],
            "{model}"
        );
        assert_eq!(
            first[model]["train_rmse"], again[model]["train_rmse"],
            "{model}"
        );
        assert_eq!(
            first[model]["gd_steps"], again[model]["gd_steps"],
            "{model}"
        );
    }

    // The committed model reproduces its metrics on the regenerated data.
    let unit = units.join("heldout/mtgru");
    let out = Command::new(env!("CARGO_BIN_EXE_mtdata"))
        .arg("eval")
        .arg(&unit)
        .arg(d.join("out/case2/train.parquet"))
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let eval: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(unit.join("metrics.json")).unwrap()).unwrap();
    let best = metrics["best"]["sequences"].as_array().unwrap();
    let got = eval["sequences"].as_array().unwrap();
    assert_eq!(best.len(), got.len());
    for (m, e) in best.iter().zip(got) {
        assert_eq!(m["sequence"], e["sequence"]);
        let (a, b) = (m["rmse"].as_f64().unwrap(), e["rmse"].as_f64().unwrap());
        assert!(
            (a - b).abs() <= 1e-6 * a.abs(),
            "{}: {a} vs {b}",
            m["sequence"]
        );
    }

    // Another recipe is not reused.
    let (status, _) = run(&["--status", "--units", "units", "--fast", "8"]);
    assert!(
        status.contains("heldout/mtrnn: committed but not reused (other training settings (config.toml)): to do again"),
        "{status}"
    );
    // ... and a study of another recipe never overwrites it.
    let before = std::fs::read(units.join("heldout/mtrnn/model.safetensors")).unwrap();
    let (_, stderr) = run(&["--units", "units", "--fast", "8", "-o", "other"]);
    assert!(
        stderr.contains("is not reused (other training settings"),
        "{stderr}"
    );
    assert_eq!(record("mtrnn")["status"], "done");
    assert_eq!(
        std::fs::read(units.join("heldout/mtrnn/model.safetensors")).unwrap(),
        before
    );
}
