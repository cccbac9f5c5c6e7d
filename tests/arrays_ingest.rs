#![allow(clippy::unwrap_used)]
//! Array datasets end to end: numpy writes a paired-folder dataset (the
//! paired-recurrent-autoencoder layout) and an eipl-style stacked split
//! (`tests/py/make_arrays_dataset.py`); `mtdata ingest` reads them with the
//! shipped layouts, one split at a time, builds the vocab from the
//! descriptions, and a model trained on the train split recognises the
//! test split.

use std::path::Path;

use mtdata_dataset::dataset::Dataset;

use crate::common::{mtdata, ok, python_command};

fn make(form: &str, dir: &Path, words: &str) {
    let out = python_command()
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/py/make_arrays_dataset.py"
        ))
        .args([form, dir.to_str().unwrap(), "--words", words])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Small MTGRU settings that learn the synthetic set in seconds.
const TRAIN: [&str; 15] = [
    "--model",
    "mtgru",
    "--fast",
    "40",
    "--slow",
    "6",
    "--optimizer",
    "adam",
    "--lr",
    "1e-3",
    "--schedule",
    "batch",
    "--steps",
    "1500",
    "-q",
];

/// The command accuracy and each slot's, in slot order, of `recognize
/// --method METHOD --json`.
fn accuracy(d: &Path, method: &str) -> (f64, Vec<(String, f64)>) {
    let out = ok(mtdata(
        &[
            "recognize",
            "run",
            "test.parquet",
            "--method",
            method,
            "--json",
        ],
        d,
    ));
    let json: serde_json::Value = serde_json::from_str(&out).unwrap();
    let slots = json["slots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            let s = s.as_str().unwrap();
            (
                s.to_owned(),
                json[format!("{s}_accuracy")].as_f64().unwrap(),
            )
        })
        .collect();
    (json["accuracy"].as_f64().unwrap(), slots)
}

/// Trains on `d/train.parquet`, recognises `d/test.parquet`, and checks
/// that `candidates` gets at least 90% on every slot (`slots`, in order)
/// and no less than the raw-motion neighbour on any.
fn trains_and_recognises_every_slot(d: &Path, set: &str, slots: &[&str]) {
    let mut args = vec!["train", "train.parquet", "-o", "run"];
    args.extend_from_slice(&TRAIN);
    ok(mtdata(&args, d));
    let (command, model) = accuracy(d, "candidates");
    let (_, raw) = accuracy(d, "raw-nearest");
    println!("{set} candidates: command {command:.3}, per slot {model:?}; raw-nearest {raw:?}");
    let names: Vec<&str> = model.iter().map(|(s, _)| s.as_str()).collect();
    assert_eq!(names, slots);
    for ((slot, a), (_, r)) in model.iter().zip(&raw) {
        assert!(*a >= 0.9, "{slot}: {a}");
        assert!(
            a >= r,
            "{slot}: {a} is below the raw-motion neighbour's {r}"
        );
    }
}

#[test]
fn a_paired_dataset_ingests_by_split_and_its_test_split_is_recognised() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    make("paired", &d.join("pd"), "2");
    ok(mtdata(
        &["ingest", "pd", "--split", "train", "-o", "train.parquet"],
        d,
    ));
    // The vocab built from every split's sentences, beside the output.
    let vocab = std::fs::read_to_string(d.join("train.vocab.toml")).unwrap();
    assert!(
        vocab.contains("\"scarlet\" = \"red\""),
        "synonyms become aliases:\n{vocab}"
    );
    ok(mtdata(
        &[
            "ingest",
            "pd",
            "--split",
            "test",
            "--vocab",
            "train.vocab.toml",
            "-o",
            "test.parquet",
        ],
        d,
    ));
    let train = Dataset::read(&d.join("train.parquet")).unwrap();
    let test = Dataset::read(&d.join("test.parquet")).unwrap();
    // 2 sessions x 3 verbs x 3 colours x 2 manners, 2 repeats to train and 1 to test.
    assert_eq!((train.sequences.len(), test.sequences.len()), (72, 36));
    assert!(
        train
            .sequences
            .iter()
            .all(|s| s.split.as_deref() == Some("train"))
    );
    assert!(
        test.sequences
            .iter()
            .all(|s| s.split.as_deref() == Some("test"))
    );
    let first = &train.sequences[0];
    assert_eq!(first.id, "train/171107/target000000");
    assert_eq!(
        first.command.as_deref(),
        Some("lift red"),
        "the canonical sentence is kept"
    );
    assert_eq!(first.len(), 40);
    // No clock in the arrays: step k is at k / 10 Hz.
    assert_eq!(first.stamp_ns[..3], [0, 100_000_000, 200_000_000]);
    let names: Vec<&str> = train.channels.iter().map(String::as_str).collect();
    assert_eq!(
        names[..4],
        ["command.verb", "command.noun", "behavior.0", "behavior.1"]
    );
    assert_eq!(
        names.len(),
        2 + 6 + 5,
        "all of behavior's and vision's columns, named by index"
    );
    let sources = train.meta.sources.as_ref().unwrap().to_string();
    assert!(
        sources.contains("behavior_train/171107/target000000.txt"),
        "the footer names each file"
    );

    trains_and_recognises_every_slot(d, "paired", &["verb", "noun"]);
}

#[test]
fn three_word_sentences_become_three_named_slots_and_each_is_recognised() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    make("paired", &d.join("pd"), "3");
    // Left unnamed, the slots are the word positions.
    ok(mtdata(&["ingest", "pd", "-o", "unnamed.parquet"], d));
    let unnamed = Dataset::read(&d.join("unnamed.parquet")).unwrap();
    assert_eq!(
        unnamed.channels[..3],
        ["command.slot1", "command.slot2", "command.slot3"]
    );
    // Named by the layout: verb, colour, manner.
    let layout = include_str!("../data/layouts/paired.toml").replace(
        "# slots = [\"verb\", \"noun\"]",
        "slots = [\"verb\", \"colour\", \"manner\"]",
    );
    std::fs::write(d.join("three.toml"), layout).unwrap();
    let ingest = |split: &str, extra: &[&str]| {
        let out = format!("{split}.parquet");
        let mut args = vec!["ingest", "pd", "--layout", "three.toml", "--split", split];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["-o", &out]);
        ok(mtdata(&args, d));
    };
    ingest("train", &[]);
    let vocab = std::fs::read_to_string(d.join("train.vocab.toml")).unwrap();
    assert!(
        vocab.contains("[slots.verb]\n")
            && vocab.contains("[slots.colour]\n")
            && vocab.contains("[slots.manner]\n")
            && vocab.contains("\"quickly\" = \"fast\""),
        "one table per slot, synonyms as aliases:\n{vocab}"
    );
    ingest("test", &["--vocab", "train.vocab.toml"]);
    let train = Dataset::read(&d.join("train.parquet")).unwrap();
    let test = Dataset::read(&d.join("test.parquet")).unwrap();
    assert_eq!((train.sequences.len(), test.sequences.len()), (72, 36));
    assert_eq!(
        train.channels[..3],
        ["command.verb", "command.colour", "command.manner"]
    );
    let first = &train.sequences[0];
    assert_eq!(first.command.as_deref(), Some("lift red slowly"));
    // Values spread over [0, 1] in each slot's sorted order: lift is the first
    // verb (lift, push, turn), red the last colour (blue, green, red) and slowly
    // the last manner (fast, slowly).
    assert_eq!(first.values[..3], [0.0, 1.0, 1.0]);
    // `vocab decode` reads the three slots back from the dataset alone.
    let decoded = ok(mtdata(&["vocab", "decode", "--dataset", "test.parquet"], d));
    assert!(
        decoded.contains("lift red slowly  (verb 0.0000, colour 0.0000, manner 0.0000) matches"),
        "{decoded}"
    );
    // The vocab CLI works slot by slot on the built vocab.
    let list = ok(mtdata(&["vocab", "list", "--vocab", "train.vocab.toml"], d));
    assert!(
        list.contains("verbs:") && list.contains("colours:") && list.contains("manners:"),
        "{list}"
    );
    ok(mtdata(
        &[
            "vocab",
            "add",
            "colour",
            "purple",
            "0.25",
            "--vocab",
            "train.vocab.toml",
        ],
        d,
    ));
    let encoded = ok(mtdata(
        &[
            "vocab",
            "encode",
            "quickly lift purple",
            "--vocab",
            "train.vocab.toml",
        ],
        d,
    ));
    assert_eq!(encoded.trim(), "0 0.25 0");
    let decoded = ok(mtdata(
        &[
            "vocab",
            "decode",
            "0.9",
            "0.8",
            "0.9",
            "--vocab",
            "train.vocab.toml",
        ],
        d,
    ));
    assert!(decoded.starts_with("turn red slowly\n"), "{decoded}");
    // A LeRobot export's task is the canonical sentence of all three slots, and
    // an import with the vocab gives the three command channels back.
    ok(crate::common::export_lerobot(
        &d.join("test.parquet"),
        &d.join("lr"),
        &[],
    ));
    ok(mtdata(
        &[
            "import",
            "lerobot",
            "lr",
            "--vocab",
            "train.vocab.toml",
            "-o",
            "back.parquet",
        ],
        d,
    ));
    let back = Dataset::read(&d.join("back.parquet")).unwrap();
    assert_eq!(
        back.channels[..3],
        ["command.verb", "command.colour", "command.manner"]
    );
    assert_eq!(
        back.sequences[0].command.as_deref(),
        Some("lift red slowly")
    );

    trains_and_recognises_every_slot(d, "paired, 3 slots", &["verb", "colour", "manner"]);
}

#[test]
fn a_stacked_split_ingests_with_its_image_stack() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    make("stacked", &d.join("sd"), "2");
    ok(mtdata(
        &[
            "ingest",
            "sd",
            "--split",
            "train",
            "--embed-images",
            "-o",
            "train.parquet",
        ],
        d,
    ));
    ok(mtdata(
        &[
            "ingest",
            "sd",
            "--split",
            "test",
            "--vocab",
            "train.vocab.toml",
            "-o",
            "test.parquet",
        ],
        d,
    ));
    let train = Dataset::read(&d.join("train.parquet")).unwrap();
    assert_eq!(train.sequences.len(), 72);
    let first = &train.sequences[0];
    assert_eq!(
        (first.id.as_str(), first.command.as_deref()),
        ("train/0000", Some("lift red"))
    );
    let track = &first.frames[0];
    assert_eq!(
        (track.group.as_str(), track.frame[3].as_str()),
        ("camera", "images.npy#0,3")
    );
    // The embedded frame is the stack's own pixels: the red background.
    let png = &track.image.as_ref().unwrap()[0];
    let pixel = image::load_from_memory(png)
        .unwrap()
        .to_rgb8()
        .get_pixel(0, 0)
        .0;
    assert_eq!(pixel, [229, 25, 25]);
    // The shipped layout gives the learner each frame's mean colour (features = 1).
    let names: Vec<&str> = train.channels.iter().map(String::as_str).collect();
    assert_eq!(
        names[names.len() - 3..],
        ["camera.r", "camera.g", "camera.b"]
    );
    let width = train.channels.len();
    let red = &first.values[width - 3..width];
    // A red background with the hand's square in it: red leads the mean.
    assert!(red[0] > red[1] + 0.3 && red[0] > red[2] + 0.3, "{red:?}");
    // The colour is only in the images: the features carry it.
    trains_and_recognises_every_slot(d, "stacked", &["verb", "noun"]);
}
