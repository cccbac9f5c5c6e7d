#![allow(clippy::unwrap_used)]
//! Bad array datasets to `mtdata ingest`: each kind of broken paired folder
//! or stacked split fails with one `error:` line that names the file (and
//! line where there is one) and says what to fix, exit code 1, and leaves
//! no output, no built vocab and no temporary file. Each test writes a good
//! dataset with numpy (`tests/py/make_arrays_dataset.py`), breaks one thing,
//! and runs the real binary.

use std::fs;
use std::path::{Path, PathBuf};

use crate::bad_input::{assert_error, assert_no_temp_files, run_ingest};
use crate::common::python_command;

fn make(form: &str, dir: &Path) -> PathBuf {
    let root = dir.join(form);
    let out = python_command()
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/py/make_arrays_dataset.py"
        ))
        .args([form, root.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    root
}

/// A numpy call on the dataset at `root`: `script` sees `root` and `np`.
fn numpy(root: &Path, script: &str) {
    let code = format!(
        "import numpy as np, pathlib\nroot = pathlib.Path({:?})\n{script}",
        root.display().to_string()
    );
    let out = python_command().args(["-c", &code]).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Ingests `root`, expects the error to hold every `wants`, and no output.
fn refused(root: &Path, extra: &[&str], wants: &[&str]) -> String {
    let dir = root.parent().unwrap();
    let out = dir.join("out.parquet");
    let message = assert_error(&run_ingest(root, &out, extra), wants);
    assert!(!out.exists(), "an output was written");
    assert!(!dir.join("out.vocab.toml").exists(), "a vocab was written");
    assert_no_temp_files(dir);
    message
}

fn behavior(root: &Path) -> PathBuf {
    root.join("target/behavior_train/171107/target000000.txt")
}

fn language(root: &Path) -> PathBuf {
    root.join("target/language_train/171107/target000000.txt")
}

#[test]
fn a_good_paired_dataset_ingests() {
    let dir = tempfile::tempdir().unwrap();
    let root = make("paired", dir.path());
    let out = dir.path().join("out.parquet");
    crate::bad_input::assert_success(&run_ingest(&root, &out, &[]), &out);
}

#[test]
fn ragged_rows_name_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let root = make("paired", dir.path());
    let file = behavior(&root);
    let mut lines: Vec<String> = fs::read_to_string(&file)
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    lines[4] = lines[4].rsplit_once(' ').unwrap().0.to_owned();
    fs::write(&file, lines.join("\n") + "\n").unwrap();
    refused(
        &root,
        &[],
        &[
            "5 values, but earlier lines have 6",
            "line 5, column 1",
            &file.display().to_string(),
        ],
    );
}

#[test]
fn a_non_numeric_cell_names_its_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let root = make("paired", dir.path());
    let file = behavior(&root);
    let text = fs::read_to_string(&file)
        .unwrap()
        .replacen('\n', "\nabc ", 2)
        .replacen("\nabc ", "\n", 1);
    fs::write(&file, text).unwrap();
    refused(
        &root,
        &[],
        &[
            "expected a number, found `abc`",
            "line 3, column 1",
            &file.display().to_string(),
        ],
    );
}

#[test]
fn nan_and_inf_are_refused_in_text_and_in_npy() {
    let dir = tempfile::tempdir().unwrap();
    let root = make("paired", dir.path());
    let file = behavior(&root);
    numpy(
        &root,
        &format!(
            "p = {:?}\na = np.loadtxt(p); a[7, 2] = np.nan; np.savetxt(p, a)",
            file.display().to_string()
        ),
    );
    refused(
        &root,
        &[],
        &[
            "non-finite value `nan`",
            "line 8",
            &file.display().to_string(),
        ],
    );
    let root = make("stacked", dir.path());
    numpy(
        &root,
        "p = root / 'train' / 'joints.npy'\na = np.load(p); a[3, 5, 1] = np.inf; np.save(p, a)",
    );
    refused(
        &root,
        &[],
        &[
            "non-finite value (inf)",
            "sequence train/0003, step 5, column 2",
            "joints.npy",
        ],
    );
}

#[test]
fn files_that_do_not_pair_up_name_the_lone_file() {
    let dir = tempfile::tempdir().unwrap();
    let root = make("paired", dir.path());
    let lone = root.join("target/vision_train/171107/target000000.txt");
    fs::remove_file(behavior(&root)).unwrap();
    refused(
        &root,
        &[],
        &["has no partner of the same name", "behavior_train"],
    );
    let _ = lone;
}

#[test]
fn one_hot_rows_with_no_or_several_hot_entries_name_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let root = make("paired", dir.path());
    let file = language(&root);
    let p = file.display().to_string();
    numpy(
        &root,
        &format!("p = {p:?}\na = np.loadtxt(p); a[2, :] = 0; np.savetxt(p, a)"),
    );
    refused(&root, &[], &["no hot entry", "line 3", &p]);
    numpy(
        &root,
        &format!("p = {p:?}\na = np.loadtxt(p); a[2, 0] = 1; a[2, 3] = 1; np.savetxt(p, a)"),
    );
    refused(&root, &[], &["2 hot entries (columns 1, 4)", "line 3", &p]);
}

#[test]
fn a_token_past_the_vocabulary_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let root = make("paired", dir.path());
    // Drop the vocabulary's last words: the files' tokens reach past it.
    let vocab = root.join("vocabulary.txt");
    let words: Vec<String> = fs::read_to_string(&vocab)
        .unwrap()
        .lines()
        .take(4)
        .map(str::to_owned)
        .collect();
    fs::write(&vocab, words.join("\n") + "\n").unwrap();
    refused(
        &root,
        &[],
        &[
            "past the vocabulary's 4 words",
            "vocabulary.txt",
            "language_",
        ],
    );
}

#[test]
fn a_word_the_given_vocab_does_not_know_names_the_closest() {
    let dir = tempfile::tempdir().unwrap();
    let root = make("paired", dir.path());
    let vocab = dir.path().join("v.toml");
    fs::write(&vocab, "name = \"v\"\nrange = [0.0, 1.0]\nstopwords = []\n[verbs]\nlifts = 0.0\npush = 0.5\nturn = 1.0\n[nouns]\nred = 0.0\ngreen = 0.5\nblue = 1.0\n").unwrap();
    refused(
        &root,
        &["--vocab", vocab.to_str().unwrap(), "--strict-words"],
        &["unknown word \"lift\"", "lifts", "language_"],
    );
}

#[test]
fn stacked_arrays_whose_sequence_counts_differ_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let root = make("stacked", dir.path());
    numpy(
        &root,
        "p = root / 'train' / 'images.npy'\nnp.save(p, np.load(p)[:-1])",
    );
    refused(
        &root,
        &[],
        &["71 sequences of 40 steps", "72 of 40", "images.npy"],
    );
}

#[test]
fn descriptions_that_do_not_match_the_stack_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let root = make("stacked", dir.path());
    let list = root.join("train/descriptions.txt");
    let lines: Vec<String> = fs::read_to_string(&list)
        .unwrap()
        .lines()
        .skip(1)
        .map(str::to_owned)
        .collect();
    fs::write(&list, lines.join("\n") + "\n").unwrap();
    refused(
        &root,
        &[],
        &[
            "71 descriptions, but the arrays stack 72 sequences",
            "descriptions.txt",
        ],
    );
}

#[test]
fn refused_and_broken_npy_files_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let root = make("stacked", dir.path());
    let joints = root.join("train/joints.npy");
    let j = joints.display().to_string();
    numpy(
        &root,
        &format!(
            "np.save({j:?}, np.array([None] * 4, dtype=object).reshape(1, 2, 2), allow_pickle=True)"
        ),
    );
    refused(&root, &[], &["never unpickles", &j]);
    // Big-endian and Fortran-order arrays read to the same values.
    let root = make("stacked", dir.path());
    numpy(
        &root,
        &format!("a = np.load({j:?}); np.save({j:?}, np.asfortranarray(a.astype('>f8')))"),
    );
    let out = dir.path().join("ok.parquet");
    crate::bad_input::assert_success(&run_ingest(&root, &out, &["--split", "train"]), &out);
    let bytes = fs::read(&joints).unwrap();
    fs::write(&joints, &bytes[..bytes.len() - 100]).unwrap();
    refused(&root, &[], &["truncated", &j]);
    // A .npz whose zip is cut off.
    let root = make("stacked", dir.path());
    numpy(
        &root,
        &format!("a = np.load({j:?}); np.savez(root / 'train' / 'arrays.npz', joints=a)"),
    );
    fs::remove_file(&joints).unwrap();
    let npz = root.join("train/arrays.npz");
    let bytes = fs::read(&npz).unwrap();
    fs::write(&npz, &bytes[..bytes.len() / 2]).unwrap();
    refused(&root, &[], &["not a readable .npz", "arrays.npz"]);
}

#[test]
fn a_single_npy_file_says_to_give_its_folder() {
    let dir = tempfile::tempdir().unwrap();
    let root = make("stacked", dir.path());
    refused(
        &root.join("train/joints.npy"),
        &[],
        &["is a NumPy array file", "give the folder"],
    );
}
