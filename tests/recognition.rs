#![allow(clippy::unwrap_used)]
//! Recognition recovers the command of held-out demonstrations, through the
//! real binary: `synth icub` (3 verbs x 3 objects x 2 locations, 3 repeats),
//! `ingest`, `train` (a small MTRNN) and `recognize` with its default
//! method, from the first half of each held-out demonstration. And it
//! fails when the commands are shuffled across the training sequences, so
//! the accuracy comes from what the model learned about each command, not
//! from the method.

use std::fmt::Write as _;
use std::path::Path;

use crate::common::{mtdata, ok};

/// Thresholds measured over seeds (see the README's recognition section):
/// chance is 1/3 for verbs and nouns, 1/9 for commands.
const VERB_MIN: f64 = 0.8;
const NOUN_MIN: f64 = 0.7;
/// With shuffled training commands the answers are at chance.
const SHUFFLED_MAX: f64 = 0.6;

const TRAIN: [&str; 17] = [
    "--model",
    "mtrnn",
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
    "--clip",
    "1",
    "--steps",
    "1500",
    // One thread: the test harness runs another test beside this one, and
    // the batch schedule's results do not depend on the thread count. With
    // two, the workers' meetings wait on the other test for the core (38 s
    // against 29 s beside a busy core; 22 s against 25 s alone).
    "--threads=1",
];

fn sessions(d: &Path, repeat: &str) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d.join("demos"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir() && p.to_string_lossy().ends_with(repeat))
        .map(|p| p.display().to_string())
        .collect();
    v.sort();
    v
}

fn accuracy(d: &Path, run: &str) -> (f64, f64, f64) {
    let out = ok(mtdata(&["recognize", run, "heldout.parquet", "--json"], d));
    let json: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(json["method"], "candidates");
    assert_eq!(json["commands_judged"], 18);
    let f = |k: &str| json[k].as_f64().unwrap();
    (f("accuracy"), f("verb_accuracy"), f("noun_accuracy"))
}

#[test]
fn held_out_commands_are_recognised_and_shuffled_ones_are_not() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(mtdata(
        &[
            "synth",
            "icub",
            "-o",
            "demos",
            "--verbs",
            "lift,push,point",
            "--objects",
            "ball,cup,car",
            "--locations",
            "2",
            "--repeats",
            "3",
            "--seed",
            "3",
        ],
        d,
    ));
    let mut train_sessions = sessions(d, "-r0");
    train_sessions.extend(sessions(d, "-r1"));
    train_sessions.sort();
    let ingest = |inputs: &[String], out: &str, extra: &[&str]| {
        let mut args: Vec<&str> = vec!["ingest"];
        args.extend(inputs.iter().map(String::as_str));
        args.extend(["-o", out]);
        args.extend_from_slice(extra);
        ok(mtdata(&args, d));
    };
    ingest(&train_sessions, "train.parquet", &[]);
    ingest(&sessions(d, "-r2"), "heldout.parquet", &[]);
    // The same sessions with their commands permuted (a fixed pseudo-random
    // permutation), given by a manifest.
    let commands: Vec<String> = train_sessions
        .iter()
        .map(|s| {
            std::fs::read_to_string(Path::new(s).join("command.txt"))
                .unwrap()
                .trim()
                .to_owned()
        })
        .collect();
    let mut order: Vec<usize> = (0..commands.len()).collect();
    order.sort_by_key(|&i| (i as u64 * 2_654_435_761) % 97);
    let mut manifest = String::from("input,command\n");
    for (s, &j) in train_sessions.iter().zip(&order) {
        let _ = writeln!(manifest, "{s},{}", commands[j]);
    }
    std::fs::write(d.join("shuffled.csv"), manifest).unwrap();
    ingest(
        &train_sessions,
        "shuffled.parquet",
        &["--manifest", "shuffled.csv"],
    );

    let mut args = vec!["train", "train.parquet", "-o", "run"];
    args.extend_from_slice(&TRAIN);
    ok(mtdata(&args, d));
    let (command, verb, noun) = accuracy(d, "run");
    println!("held out: command {command:.3}, verb {verb:.3}, noun {noun:.3}");
    assert!(
        verb >= VERB_MIN && noun >= NOUN_MIN,
        "verb {verb}, noun {noun}"
    );

    let mut args = vec!["train", "shuffled.parquet", "-o", "shuffled"];
    args.extend_from_slice(&TRAIN);
    ok(mtdata(&args, d));
    let (command, verb, noun) = accuracy(d, "shuffled");
    println!("shuffled: command {command:.3}, verb {verb:.3}, noun {noun:.3}");
    assert!(
        verb <= SHUFFLED_MAX && noun <= SHUFFLED_MAX,
        "verb {verb}, noun {noun}"
    );
}
