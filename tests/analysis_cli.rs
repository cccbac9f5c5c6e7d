#![allow(clippy::unwrap_used)]
//! `mtdata demo`, `plot`, `activity`, `generate` and `recognize` as the real
//! binary. Networks are small so the debug build runs them in seconds.
//! PNGs are read back by `tests/py/png_stats.py` (Pillow), an independent
//! reader.

use std::fs;
use std::path::Path;

use mtdata_dataset::dataset::{Dataset, Sequence};

use crate::common::{mtdata, ok};

/// Width, height and pixel variance of a PNG, by the Python reader.
fn png_stats(path: &Path) -> (u32, u32, f64) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/png_stats.py");
    let out = crate::common::python_command()
        .arg(script)
        .arg(path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let v: Vec<&str> = text.split_whitespace().collect();
    (
        v[0].parse().unwrap(),
        v[1].parse().unwrap(),
        v[2].parse().unwrap(),
    )
}

/// Every chart as a PNG of the expected size that is not blank, and an SVG
/// of the same size with its title as text.
fn check_plots(dir: &Path, expect_dataset_charts: bool) {
    let mut charts = vec![("curve", (900, 600)), ("slow_states", (900, 700))];
    if expect_dataset_charts {
        charts.push(("activity", (1000, 760)));
        charts.push(("slow_trajectories", (900, 700)));
        charts.push(("predictions", (1100, 360)));
    }
    for (name, (w, h)) in charts {
        let png = dir.join(format!("{name}.png"));
        let (pw, ph, var) = png_stats(&png);
        assert_eq!((pw, ph), (w, h), "{}", png.display());
        // A blank (all white) image has variance 0; axes, text and lines give hundreds.
        assert!(var > 50.0, "{} looks blank: variance {var}", png.display());
        let svg = fs::read_to_string(dir.join(format!("{name}.svg"))).unwrap();
        assert!(svg.starts_with("<svg"), "{name}.svg");
        assert!(
            svg.contains(&format!("width=\"{w}\"")) && svg.contains(&format!("height=\"{h}\""))
        );
        assert!(svg.contains("<text"), "{name}.svg has no text");
        assert!(svg.trim_end().ends_with("</svg>"));
    }
}

#[test]
fn demo_quick_writes_the_table_runs_and_every_plot() {
    let dir = tempfile::tempdir().unwrap();
    let out = ok(mtdata(
        &["demo", "--budget", "quick", "-o", "out"],
        dir.path(),
    ));
    assert!(
        out.contains("| MTRNN |") && out.contains("| MTGRU |"),
        "{out}"
    );
    assert!(out.contains("1.6353") && out.contains("226.26"), "{out}");
    let d = dir.path().join("out");
    assert!(
        fs::read_to_string(d.join("table.md"))
            .unwrap()
            .contains("not comparable")
    );
    for kind in ["mtrnn", "mtgru"] {
        let run = d.join("runs").join(kind);
        for f in [
            "model.safetensors",
            "curve.csv",
            "metrics.json",
            "config.toml",
            "source.json",
        ] {
            assert!(run.join(f).exists(), "{kind}/{f}");
        }
        check_plots(&d.join("plots").join(kind), true);
    }
    // The demo's runs know their dataset: plot and generate need no --dataset.
    let run = d.join("runs/mtgru");
    let run = run.to_str().unwrap();
    ok(mtdata(&["plot", run, "-o", "again"], dir.path()));
    check_plots(&dir.path().join("again"), true);
    ok(mtdata(
        &[
            "generate",
            run,
            "--sequence",
            "seq2",
            "--steps",
            "120",
            "-o",
            "g.parquet",
        ],
        dir.path(),
    ));
    let g = Dataset::read(&dir.path().join("g.parquet")).unwrap();
    assert_eq!(g.sequences[0].len(), 120);
}

const SMALL: [&str; 10] = [
    "--fast",
    "8",
    "--slow",
    "3",
    "--optimizer",
    "adam",
    "--lr",
    "0.01",
    "--schedule",
    "batch",
];

fn small_run(dir: &Path, dataset: &str) {
    let mut args = vec!["train", dataset, "-o", "run", "--steps", "150"];
    args.extend_from_slice(&SMALL);
    ok(mtdata(&args, dir));
}

#[test]
fn activity_generate_and_plot_on_a_trained_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(mtdata(&["synth", "case1", "-o", "c1.parquet"], d));
    small_run(d, "c1.parquet");

    let out = ok(mtdata(
        &[
            "activity",
            "run",
            "c1.parquet",
            "--components",
            "2",
            "-o",
            "act.parquet",
        ],
        d,
    ));
    assert!(out.contains("2 sequences"), "{out}");
    let act = Dataset::read(&d.join("act.parquet")).unwrap();
    let want: Vec<String> = (0..8)
        .map(|i| format!("fast.{i}"))
        .chain((0..3).map(|i| format!("slow.{i}")))
        .chain((0..2).map(|i| format!("fast_pc.{i}")))
        .chain((0..2).map(|i| format!("slow_pc.{i}")))
        .collect();
    assert_eq!(act.channels, want);
    assert_eq!(act.sequences[1].len(), 100);
    // Row 0 is the initial state: Cf is 0 there.
    assert!(act.sequences[0].values[..8].iter().all(|v| *v == 0.0));
    let meta = act.meta.activity.clone().unwrap();
    let ratios = meta["slow_pca"]["explained_variance_ratio"]
        .as_array()
        .unwrap();
    let sum: f64 = ratios.iter().map(|r| r.as_f64().unwrap()).sum();
    assert!(
        ratios.len() == 2 && sum > 0.0 && sum <= 1.0 + 1e-12,
        "{ratios:?}"
    );

    // Generation at alpha 0 over the recording is eval's open-loop prediction.
    ok(mtdata(
        &[
            "generate",
            "run",
            "--sequence",
            "seq1",
            "--alpha",
            "0",
            "--dataset",
            "c1.parquet",
            "-o",
            "g0.parquet",
        ],
        d,
    ));
    let g0 = Dataset::read(&d.join("g0.parquet")).unwrap();
    let c1 = Dataset::read(&d.join("c1.parquet")).unwrap();
    assert_eq!(g0.sequences[0].values[..2], c1.sequences[0].values[..2]);
    assert_eq!(g0.sequences[0].len(), 100);
    // train records the dataset in source.json, so generate finds it alone.
    ok(mtdata(
        &["generate", "run", "--sequence", "seq1", "-o", "g1.parquet"],
        d,
    ));
    // Without --dataset and without source.json, the error says what to give.
    std::fs::remove_file(d.join("run/source.json")).unwrap();
    let err = mtdata(
        &["generate", "run", "--sequence", "seq1", "-o", "x.parquet"],
        d,
    );
    assert_eq!(err.status.code(), Some(1));
    let err = String::from_utf8_lossy(&err.stderr);
    assert!(err.contains("give DATASET after RUN"), "{err}");

    ok(mtdata(
        &[
            "plot",
            "run",
            "--dataset",
            "c1.parquet",
            "--sequence",
            "seq2",
            "-o",
            "plots",
        ],
        d,
    ));
    check_plots(&d.join("plots"), true);
    ok(mtdata(&["plot", "run", "-o", "bare"], d));
    check_plots(&d.join("bare"), false);
}

/// A report in the shape `recognize --json` gives (`method`; per sequence
/// `recorded_verb`, `recorded_noun`, `decoded_verb`, `decoded_noun`, each a
/// string or null), written here until a real one is available: 3 verbs x
/// 3 nouns, one miss of each and one undecoded noun; one sequence has no
/// recorded command and does not count.
fn recognition_report() -> serde_json::Value {
    let verbs = ["lift", "push", "point"];
    let nouns = ["ball", "cup", "car"];
    let mut sequences = Vec::new();
    for (i, v) in verbs.iter().enumerate() {
        for (j, n) in nouns.iter().enumerate() {
            let decoded_verb = if (i, j) == (0, 1) { "push" } else { v };
            let decoded_noun = match (i, j) {
                (1, 2) => serde_json::json!("ball"),
                (2, 0) => serde_json::Value::Null,
                _ => serde_json::json!(n),
            };
            sequences.push(serde_json::json!({
                "sequence": format!("{v}-{n}"),
                "recorded_verb": v,
                "recorded_noun": n,
                "decoded_verb": decoded_verb,
                "decoded_noun": decoded_noun,
            }));
        }
    }
    sequences.push(serde_json::json!({
        "sequence": "unlabelled",
        "recorded_verb": null,
        "recorded_noun": null,
        "decoded_verb": "lift",
        "decoded_noun": "ball",
    }));
    serde_json::json!({"method": "candidates", "sequences": sequences})
}

#[test]
fn plot_draws_the_confusion_matrices_of_a_recognition() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(mtdata(&["synth", "case1", "-o", "c1.parquet"], d));
    let mut args = vec!["train", "c1.parquet", "-o", "run", "--steps", "20"];
    args.extend_from_slice(&SMALL);
    ok(mtdata(&args, d));
    fs::write(d.join("rec.json"), recognition_report().to_string()).unwrap();
    let out = ok(mtdata(
        &["plot", "run", "--recognition", "rec.json", "-o", "plots"],
        d,
    ));
    assert!(out.contains("confusion.png"), "{out}");
    check_plots(&d.join("plots"), true);
    let png = d.join("plots/confusion.png");
    let (w, h, var) = png_stats(&png);
    assert_eq!((w, h), (1600, 800));
    assert!(var > 50.0, "{} looks blank: variance {var}", png.display());
    let svg = fs::read_to_string(d.join("plots/confusion.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    // 8 of 9 verbs and 7 of 9 nouns; the unlabelled sequence is not counted.
    for text in [
        "MTRNN, candidates: verb 89% (8/9), noun 78% (7/9)",
        "verbs: 89% (8/9)",
        "decoded noun",
        "recorded verb",
        "(none)",
        "point",
    ] {
        assert!(svg.contains(text), "confusion.svg lacks {text:?}");
    }
    // Without --recognition there is no confusion figure.
    ok(mtdata(&["plot", "run", "-o", "plain"], d));
    assert!(!d.join("plain/confusion.png").exists());

    // A missing or malformed report is one error line naming the file,
    // before anything is drawn.
    let mut bad = recognition_report();
    bad["sequences"][4]["decoded_noun"] = serde_json::json!(7);
    fs::write(d.join("bad.json"), bad.to_string()).unwrap();
    fs::write(d.join("cut.json"), "{\"method\": \"nearest\", \"seq").unwrap();
    for (file, want) in [
        ("missing.json", "cannot read it"),
        (
            "bad.json",
            "sequences[4].decoded_noun is 7, expected a string or null",
        ),
        ("cut.json", "not JSON"),
    ] {
        let err = crate::common::fails(mtdata(
            &["plot", "run", "--recognition", file, "-o", "never"],
            d,
        ));
        assert!(
            err.contains("recognition report") && err.contains(want),
            "{err}"
        );
        assert!(err.trim_end().ends_with(file), "{err}");
        assert!(!d.join("never").exists());
    }
    let help = ok(mtdata(&["plot", "--help"], d));
    assert!(
        help.contains("confusion") && help.contains("--recognition <FILE>"),
        "{help}"
    );
}

/// A command-labelled dataset: 2 verbs x 2 nouns x 3 repeats, 40 steps,
/// channels command.verb, command.noun (Table III values) and 3 motion
/// channels whose shape depends on the command (the verb sets the
/// frequency, the noun the amplitude), with the metadata `mtdata ingest`
/// writes. Repeat 2 of each command is held out.
fn commands_dataset(dir: &Path) {
    let vocab = mtdata_vocab::Vocab::table3();
    let toml =
        fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("data/vocab/table3.toml"))
            .unwrap();
    let record = r#"{"kind":"table","source":"table3","dims_per_word":1,"verbs":[],"nouns":[]}"#;
    let channels: Vec<String> = ["command.verb", "command.noun", "arm.a", "arm.b", "arm.c"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut train = Vec::new();
    let mut test = Vec::new();
    for (vi, verb) in ["lift", "push"].iter().enumerate() {
        for (ni, noun) in ["ball", "car"].iter().enumerate() {
            for rep in 0..3 {
                let text = format!("{verb} the {noun}");
                let e = vocab.encode(&text).unwrap();
                let phase = 0.15 * rep as f64;
                let mut values = Vec::new();
                for k in 0..40 {
                    let t = k as f64 / 40.0 * std::f64::consts::TAU;
                    let w = 1.0 + vi as f64;
                    let a = 0.3 + 0.4 * ni as f64;
                    values.extend([
                        e.values()[0],
                        e.values()[1],
                        a * (w * t + phase).sin(),
                        a * (w * t + phase).cos(),
                        0.5 * (vi as f64 - 0.5) + 0.3 * (ni as f64 - 0.5) * (t / 2.0).sin(),
                    ]);
                }
                let seq = Sequence {
                    id: format!("{verb}-{noun}-r{rep}"),
                    command: Some(text),
                    split: None,
                    stamp_ns: (0..40).map(|k| k * 100_000_000).collect(),
                    values,
                    frames: Vec::new(),
                };
                if rep == 2 {
                    test.push(seq)
                } else {
                    train.push(seq)
                }
            }
        }
    }
    let meta = mtdata_dataset::meta::Meta {
        vocab: Some(toml),
        encoder_record: Some(serde_json::from_str(record).unwrap()),
        command_columns: Some(vec!["command.verb".into(), "command.noun".into()]),
        ..Default::default()
    };
    for (name, sequences) in [("train.parquet", train), ("test.parquet", test)] {
        Dataset {
            channels: channels.clone(),
            sequences,
            meta: meta.clone(),
        }
        .write(&dir.join(name))
        .unwrap();
    }
}

#[test]
fn recognize_reports_command_accuracy_on_a_held_out_split() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    commands_dataset(d);
    let mut args = vec!["train", "train.parquet", "-o", "run"];
    args.extend_from_slice(&SMALL);
    args.extend_from_slice(&["--steps", "300"]);
    ok(mtdata(&args, d));
    let out = ok(mtdata(
        &[
            "recognize",
            "run",
            "test.parquet",
            "--json",
            "--iterations",
            "100",
            "--method",
            "output",
        ],
        d,
    ));
    let json: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        json["hidden_channels"],
        serde_json::json!(["command.verb", "command.noun"])
    );
    assert_eq!(json["commands_judged"], 4);
    let acc = json["accuracy"].as_f64().unwrap();
    // Chance is 1/4 (2 verbs x 2 nouns); the motion tells them apart.
    assert!((0.5..=1.0).contains(&acc), "accuracy {acc}");
    for s in json["sequences"].as_array().unwrap() {
        assert!(!s["trained_sequence"].as_bool().unwrap());
        assert!(s["decoded"].as_str().unwrap().contains(' '));
        assert!(
            s["rmse_observed"].as_f64().unwrap()
                <= s["zero_state_rmse_observed"].as_f64().unwrap() + 1e-9
        );
    }
    println!("held-out command accuracy {acc}: {out}");
    // Every method answers every judged sequence, from the same run; with
    // --candidates vocab, candidates chooses among all 81 commands of Table III.
    let vocab = ok(mtdata(
        &[
            "recognize",
            "run",
            "test.parquet",
            "--json",
            "--iterations",
            "20",
            "--candidates",
            "vocab",
        ],
        d,
    ));
    let vocab: serde_json::Value = serde_json::from_str(&vocab).unwrap();
    assert_eq!(vocab["commands_judged"], 4);
    assert!(vocab["accuracy"].as_f64().unwrap() >= 0.5, "{vocab}");
    for method in ["candidates", "nearest", "raw-nearest"] {
        let out = ok(mtdata(
            &[
                "recognize",
                "run",
                "test.parquet",
                "--json",
                "--iterations",
                "40",
                "--method",
                method,
            ],
            d,
        ));
        let json: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(json["method"], method);
        assert_eq!(json["commands_judged"], 4);
        for s in json["sequences"].as_array().unwrap() {
            assert!(
                s["decoded_verb"].is_string() && s["recorded_noun"].is_string(),
                "{s}"
            );
        }
        let acc = json["accuracy"].as_f64().unwrap();
        assert!((0.5..=1.0).contains(&acc), "{method}: accuracy {acc}");
    }
    let text = ok(mtdata(
        &["recognize", "run", "test.parquet", "--iterations", "50"],
        d,
    ));
    assert!(
        text.contains("command accuracy") && text.contains("hidden"),
        "{text}"
    );
}

/// Each way recognition cannot be done as asked is one clear error.
#[test]
fn recognize_refuses_what_it_cannot_do() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(mtdata(&["synth", "case1", "-o", "c1.parquet"], d));
    small_run(d, "c1.parquet");
    // Case 1 has no command channels: only the slow state can be fitted.
    let out = ok(mtdata(
        &["recognize", "run", "c1.parquet", "--iterations", "3"],
        d,
    ));
    assert!(out.contains("only the slow state is fitted"), "{out}");
    for method in ["candidates", "nearest", "raw-nearest"] {
        let err = crate::common::fails(mtdata(
            &["recognize", "run", "c1.parquet", "--method", method],
            d,
        ));
        assert!(
            err.contains("no command channels") && err.contains("--method output"),
            "{err}"
        );
    }
    for (flag, says) in [
        ("--prior=-1", "invalid --prior -1: must be a number >= 0"),
        (
            "--observed=0",
            "invalid --observed 0: must be a fraction in (0, 1]",
        ),
        ("--lr=0", "invalid --lr 0: must be a number > 0"),
    ] {
        let err = crate::common::fails(mtdata(
            &["recognize", "run", "c1.parquet", flag, "--iterations", "3"],
            d,
        ));
        assert!(err.contains(says), "{flag}: {err}");
    }
    // A run whose training dataset is gone cannot name its training commands.
    commands_dataset(d);
    let mut args = vec!["train", "train.parquet", "-o", "cmd"];
    args.extend_from_slice(&SMALL);
    ok(mtdata(&args, d));
    crate::common::move_file(&d.join("train.parquet"), &d.join("moved.parquet"));
    let err = crate::common::fails(mtdata(
        &["recognize", "cmd", "test.parquet", "--method", "nearest"],
        d,
    ));
    assert!(
        err.contains("cannot read the run's training dataset"),
        "{err}"
    );
}
