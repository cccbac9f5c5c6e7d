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

/// `demo` stops on a signal as `train` does (issue 33): SIGTERM mid-training
/// saves the run in progress, says how to resume, and exits 143.
#[test]
fn sigterm_stops_the_demo_after_saving() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = DEMO.to_vec();
    args[5] = "100000";
    let child = Command::new(env!("CARGO_BIN_EXE_mtdata"))
        .args(&args)
        .current_dir(dir.path())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The first run folder appears once its training starts.
    let run = dir.path().join("out/case2/runs/mtrnn");
    let start = std::time::Instant::now();
    while !run.join("config.toml").exists() {
        assert!(start.elapsed().as_secs() < 120, "no {}", run.display());
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(500));
    let sent = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(143), "{stderr}");
    assert!(
        stderr.contains("interrupted by SIGTERM after")
            && stderr.contains("run the demo again with the same arguments to resume"),
        "{stderr}"
    );
    assert!(run.join("last.safetensors").is_file());
}
