#![allow(clippy::unwrap_used)]
//! `mtdata vocab` and `mtdata ingest --vocab/--encoder`, run as the real
//! binary: the "done when" lines, refusals that leave files alone,
//! and word-embedding datasets that decode back to their commands.
//!
//! Sessions are copies of the shipped `data/samples/lift-ball` (made by the
//! project's own generator); embedding files are written at test time by
//! gensim through `tests/py/make_embeddings.py`.

use std::fs;
use std::path::{Path, PathBuf};

use mtdata_dataset::dataset::Dataset;

use crate::common::{fails, mtdata, ok, stderr};

fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for entry in fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// A copy of the shipped lift-ball session whose command is `words.txt` = `words`.
fn session_with_words(dir: &Path, words: &str) -> PathBuf {
    let session = dir.join("session");
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/samples/lift-ball");
    copy_dir(&shipped, &session);
    fs::remove_file(session.join("command.txt")).unwrap();
    fs::write(session.join("words.txt"), words).unwrap();
    session
}

fn column(dataset: &Dataset, name: &str) -> Vec<f64> {
    let i = dataset.channels.iter().position(|c| c == name).unwrap();
    let width = dataset.channels.len();
    dataset
        .sequences
        .iter()
        .flat_map(|s| s.values.chunks(width).map(|row| row[i]))
        .collect()
}

#[test]
fn encode_prints_the_table_values() {
    let dir = tempfile::tempdir().unwrap();
    assert_eq!(
        ok(mtdata(&["vocab", "encode", "Lift the ball."], dir.path())),
        "0.8 0.2\n"
    );
    // Several arguments are one command; unknown words go to stderr.
    let out = mtdata(
        &["vocab", "encode", "front", "blue", "cube", "grab"],
        dir.path(),
    );
    assert!(stderr(&out).contains("ignored words not in the vocab: front, blue"));
    assert_eq!(ok(out), "0.7 0.7\n");
}

#[test]
fn decode_prints_the_nearest_words_and_distances() {
    let dir = tempfile::tempdir().unwrap();
    let out = ok(mtdata(&["vocab", "decode", "0.71", "0.19"], dir.path()));
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "grasp ball");
    assert!(
        lines[1].contains("verb: grasp 0.0100   next: lift 0.0900, point 0.1100"),
        "{out}"
    );
    assert!(
        lines[2].contains("noun: ball 0.0100   next: hammer 0.0900, bus 0.1100"),
        "{out}"
    );
    let json = ok(mtdata(
        &["vocab", "decode", "0.71", "0.19", "--json"],
        dir.path(),
    ));
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["verbs"][0]["phrase"], "grasp");
    assert_eq!(v["metric"], "absolute");
    let err = fails(mtdata(&["vocab", "decode", "0.7"], dir.path()));
    assert!(
        err.contains("cannot decode 1 values: this encoder makes 2"),
        "{err}"
    );
}

#[test]
fn an_added_noun_is_used_by_ingest_and_unknown_words_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(mtdata(&["vocab", "init", "v.toml"], d));
    let added = ok(mtdata(
        &["vocab", "add", "noun", "box", "0.9", "--vocab", "v.toml"],
        d,
    ));
    assert_eq!(added, "v.toml: added noun \"box\" = 0.9\n");
    session_with_words(d, "front,blue,box,grasp\n");
    let args = [
        "ingest",
        "session",
        "--vocab",
        "v.toml",
        "-o",
        "out.parquet",
    ];
    let out = ok(mtdata(&args, d));
    assert!(
        out.contains("ignored words not in the vocab: front, blue"),
        "{out}"
    );
    let dataset = Dataset::read(&d.join("out.parquet")).unwrap();
    let verb = column(&dataset, "command.verb");
    let noun = column(&dataset, "command.noun");
    assert!(!verb.is_empty());
    assert!(verb.iter().all(|&v| v == 0.7), "{verb:?}");
    assert!(noun.iter().all(|&v| v == 0.9), "{noun:?}");
    assert_eq!(dataset.meta.encoder.as_deref(), Some("table"));
    // The dataset decodes back to what was recorded.
    let decoded = ok(mtdata(&["vocab", "decode", "--dataset", "out.parquet"], d));
    assert!(decoded.contains("session: grasp box"), "{decoded}");
    assert!(
        decoded.contains("matches the recorded command"),
        "{decoded}"
    );
}

#[test]
fn edits_need_a_file_and_the_embedded_table_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let err = fails(mtdata(&["vocab", "add", "noun", "box", "0.9"], dir.path()));
    assert!(err.contains("cannot be edited"), "{err}");
    assert!(err.contains("mtdata vocab init my-vocab.toml"), "{err}");
}

#[test]
fn a_refused_edit_leaves_the_file_byte_identical() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(mtdata(&["vocab", "init", "v.toml"], d));
    let before = fs::read(d.join("v.toml")).unwrap();
    for args in [
        &["vocab", "add", "noun", "box", "0.7", "--vocab", "v.toml"][..],
        &["vocab", "add", "verb", "grab", "0.9", "--vocab", "v.toml"],
        &["vocab", "set", "lift", "-0.5", "--vocab", "v.toml"],
        &["vocab", "alias", "grip", "lift", "--vocab", "v.toml"],
        &["vocab", "rename", "lift", "grasp", "--vocab", "v.toml"],
        &["vocab", "remove", "jump", "--vocab", "v.toml"],
    ] {
        let err = fails(mtdata(args, d));
        assert!(err.contains("v.toml: cannot "), "{err}");
        assert_eq!(fs::read(d.join("v.toml")).unwrap(), before, "{args:?}");
    }
    assert_eq!(
        fs::read_dir(d).unwrap().count(),
        1,
        "a temporary file was left"
    );
    let err = fails(mtdata(&["vocab", "init", "v.toml"], d));
    assert!(err.contains("already exists; pass --force"), "{err}");
}

#[test]
fn every_edit_command_round_trips_through_list() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(mtdata(&["vocab", "init", "v.toml"], d));
    let v = ["--vocab", "v.toml"];
    let run = |args: &[&str]| ok(mtdata(&[args, &v[..]].concat(), d));
    run(&["vocab", "add", "verb", "slide up", "0.9"]);
    run(&["vocab", "set", "slide up", "0.95"]);
    run(&["vocab", "alias", "push up", "slide up"]);
    run(&["vocab", "rename", "slide up", "lift high"]);
    run(&["vocab", "remove", "grab"]);
    let list: serde_json::Value = serde_json::from_str(&run(&["vocab", "list", "--json"])).unwrap();
    let verbs = list["verbs"].as_array().unwrap();
    let last = verbs.last().unwrap();
    assert_eq!(last["phrase"], "lift high");
    assert_eq!(last["value"], 0.95);
    assert_eq!(last["aliases"], serde_json::json!(["push up"]));
    let grasp = verbs.iter().find(|e| e["phrase"] == "grasp").unwrap();
    assert_eq!(grasp["aliases"], serde_json::json!(["grip", "take"]));
    assert_eq!(run(&["vocab", "encode", "push up the cup"]), "0.95 0.6\n");
    let check = run(&["vocab", "check"]);
    assert_eq!(
        check,
        "v.toml: ok, 10 verbs, 9 nouns, 14 aliases, 10 stopwords\n"
    );
}

#[test]
fn check_reports_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text = "name = \"t\"\n[verbs]\nlift = 0.8\ngrasp = 0.8\n[nouns]\nball = 0.2\n";
    fs::write(d.join("bad.toml"), text).unwrap();
    let err = fails(mtdata(&["vocab", "check", "--vocab", "bad.toml"], d));
    assert!(err.contains("bad.toml:4:"), "{err}");
    assert!(err.contains("the same as verb \"lift\""), "{err}");
}

/// Runs the gensim script into `dir` and returns the vectors it wrote.
fn make_embeddings(dir: &Path) -> serde_json::Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/make_embeddings.py");
    let out = crate::common::python_command()
        .arg(script)
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "tests/py/make_embeddings.py failed (is gensim installed? `python3 -m pip install -r tests/requirements.txt`): {}",
        stderr(&out)
    );
    let json = fs::read_to_string(dir.join("vectors.json")).unwrap();
    serde_json::from_str(&json).unwrap()
}

#[test]
fn a_word2vec_dataset_has_wide_command_columns_that_decode_back() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let vectors = make_embeddings(d);
    let dim = vectors["lift"].as_array().unwrap().len();
    // The shipped session says "Lift the ball."
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/samples/lift-ball");
    copy_dir(&shipped, &d.join("session"));
    for (encoder, output) in [
        ("word2vec:w2v.bin", "bin.parquet"),
        ("word2vec:w2v.txt", "txt.parquet"),
        ("glove:glove.txt", "glove.parquet"),
    ] {
        let args = ["ingest", "session", "--encoder", encoder, "-o", output];
        ok(mtdata(&args, d));
        let dataset = Dataset::read(&d.join(output)).unwrap();
        let command: Vec<&String> = dataset
            .channels
            .iter()
            .filter(|c| c.starts_with("command."))
            .collect();
        assert_eq!(command.len(), 2 * dim, "{encoder}");
        assert_eq!(command[0], "command.verb.0");
        assert_eq!(command[2 * dim - 1], &format!("command.noun.{}", dim - 1));
        assert_eq!(dataset.channels.len(), 41 + 2 * dim);
        for (word, part) in [("lift", "verb"), ("ball", "noun")] {
            for i in 0..dim {
                let expected = vectors[word][i].as_f64().unwrap();
                let got = column(&dataset, &format!("command.{part}.{i}"));
                // f32 in the file; the text formats round to what gensim printed.
                assert!(
                    got.iter().all(|v| (v - expected).abs() <= 1e-6),
                    "{encoder} {word}.{i}"
                );
            }
        }
        let decoded = ok(mtdata(&["vocab", "decode", "--dataset", output], d));
        assert!(decoded.contains("session: lift ball"), "{decoded}");
        assert!(
            decoded.contains("matches the recorded command"),
            "{decoded}"
        );
    }
    // Encoding on the command line gives the same vector; decoding it gives the words.
    let encoded = ok(mtdata(
        &[
            "vocab",
            "encode",
            "raise the balls",
            "--encoder",
            "word2vec:w2v.bin",
        ],
        d,
    ));
    let values: Vec<&str> = encoded.split_whitespace().collect();
    assert_eq!(values.len(), 2 * dim);
    let mut args = vec!["vocab", "decode", "--encoder", "word2vec:w2v.bin"];
    args.extend(values);
    let decoded = ok(mtdata(&args, d));
    assert_eq!(decoded.lines().next(), Some("lift ball"));
}

#[test]
fn a_vocab_word_missing_from_the_embeddings_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    make_embeddings(d);
    ok(mtdata(&["vocab", "init", "v.toml"], d));
    ok(mtdata(
        &[
            "vocab", "add", "noun", "zeppelin", "0.9", "--vocab", "v.toml",
        ],
        d,
    ));
    let args = [
        "vocab",
        "encode",
        "lift the ball",
        "--vocab",
        "v.toml",
        "--encoder",
        "glove:glove.txt",
    ];
    let err = fails(mtdata(&args, d));
    assert!(
        err.contains("glove.txt: no vector for \"zeppelin\""),
        "{err}"
    );
    let err = fails(mtdata(
        &[
            "vocab",
            "encode",
            "lift the ball",
            "--encoder",
            "fasttext:x",
        ],
        d,
    ));
    assert!(err.contains("unknown encoder \"fasttext:x\""), "{err}");
}
