#![allow(clippy::unwrap_used)]
//! The second look as a new user (issue 33): each friction found, as a test
//! that failed before the fix. Paths of the wrong kind, recognition that says
//! what it judged, synthetic names, short output, outputs named for what
//! they are, vocab arguments, and messages that stay short.

use std::path::Path;

use crate::common::{fails, ingest_sessions, mtdata, ok, synth_demos};

/// A small world: 8 sessions (lift, push x ball, cup x 2 repeats, one
/// location) in `demos/`, their dataset, a short run trained on it, and a
/// LeRobot copy.
fn world(d: &Path) {
    let sessions = synth_demos(d, "lift,push", "ball,cup", 1, 2);
    ingest_sessions(d, &sessions, "demos.parquet");
    ok(mtdata(
        &[
            "train",
            "demos.parquet",
            "--schedule",
            "batch",
            "--steps",
            "20",
            "--fast",
            "12",
            "--slow",
            "3",
            "-o",
            "run",
        ],
        d,
    ));
    ok(mtdata(
        &["export", "lerobot", "demos.parquet", "-o", "lerobot"],
        d,
    ));
}

/// The session folders in `dir`, sorted.
fn sessions_in(dir: &Path) -> Vec<String> {
    let mut found: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .map(|p| p.display().to_string())
        .collect();
    found.sort();
    found
}

/// Before: "parquet: File out of specification: underlying IO error: Is a
/// directory", "no port folders found", "cannot access
/// demos.parquet/source.json: Not a directory", "no command for this
/// input". Now every command says what the path is and what to give.
#[test]
fn paths_of_the_wrong_kind_say_what_they_are_and_what_to_give() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    world(d);
    let session = sessions_in(&d.join("demos"))[0].clone();
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["train", &session, "-o", "r2"],
            vec![
                "is a yarp session",
                "DATASET wants a dataset file",
                "mtdata ingest",
            ],
        ),
        (
            vec!["train", "run", "-o", "r3"],
            vec![
                "run is a run folder",
                "DATASET wants",
                "training data",
                "demos.parquet",
            ],
        ),
        (
            vec!["train", "demos", "-o", "r4"],
            vec!["demos is a folder of 8 yarp sessions", "demos/*/"],
        ),
        (
            vec!["export", "lerobot", "run", "-o", "lr"],
            vec!["run is a run folder", "DATASET wants"],
        ),
        (
            vec!["train", "lerobot", "-o", "r5"],
            vec!["is a LeRobot dataset", "mtdata import lerobot"],
        ),
        (
            vec!["ingest", "demos.parquet", "-o", "x.parquet"],
            vec!["demos.parquet is a dataset file", "already ingested"],
        ),
        (
            vec!["ingest", "demos", "-o", "y.parquet"],
            vec![
                "demos is a folder of 8 yarp sessions",
                "pass each session",
                "demos/*/",
            ],
        ),
        (
            vec![
                "ingest",
                "demos",
                "-o",
                "y.parquet",
                "--command",
                "lift ball",
            ],
            vec!["demos is a folder of 8 yarp sessions", "demos/*/"],
        ),
        (
            vec!["ingest", "run", "-o", "y.parquet"],
            vec!["run is a run folder", "INPUT wants a recording"],
        ),
        (
            vec!["inspect", "run"],
            vec!["run is a run folder", "mtdata eval run"],
        ),
        (
            vec!["recognize", "demos.parquet"],
            vec![
                "demos.parquet is a dataset file",
                "RUN wants a run folder",
                "mtdata train demos.parquet",
            ],
        ),
        (
            vec!["eval", "demos.parquet"],
            vec!["demos.parquet is a dataset file", "RUN wants a run folder"],
        ),
        (
            vec!["plot", "demos", "-o", "p"],
            vec![
                "demos is a folder of 8 yarp sessions",
                "RUN wants a run folder",
            ],
        ),
    ];
    for (args, wanted) in cases {
        let err = fails(mtdata(&args, d));
        for w in wanted {
            assert!(err.contains(w), "{args:?}: {w:?} not in {err}");
        }
        assert!(!err.contains("os error"), "{args:?}: {err}");
    }
    for made in ["r2", "r3", "r4", "r5", "lr", "x.parquet", "y.parquet", "p"] {
        assert!(!d.join(made).exists(), "{made} was written");
    }
}

/// A Ray output (a folder of Parquet parts) is a dataset: train reads it.
#[test]
fn a_folder_of_dataset_files_trains_like_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(mtdata(&["synth", "case1", "-o", "c1.parquet"], d));
    std::fs::create_dir(d.join("parts")).unwrap();
    std::fs::copy(d.join("c1.parquet"), d.join("parts/part-0.parquet")).unwrap();
    ok(mtdata(
        &[
            "train",
            "parts",
            "--epochs",
            "1",
            "--max-iter",
            "2",
            "-o",
            "run",
        ],
        d,
    ));
    assert!(d.join("run/model.safetensors").exists());
}

fn json_of(out: std::process::Output) -> serde_json::Value {
    serde_json::from_str(&ok(out)).unwrap()
}

/// Before: recognition scored the training set, commands the run never saw
/// (0/8), and data from elsewhere (observed RMSE 8.4 against 0.1) as if
/// they were held-out demonstrations, and said nothing.
#[test]
fn recognition_says_what_it_judged() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    world(d);
    // The training set itself.
    let out = mtdata(&["recognize", "run", "--observed", "0.5"], d);
    let err = crate::common::stderr(&out);
    assert!(
        err.contains(
            "8 of 8 were in the run's training data (the same values): this scores the training set"
        ),
        "{err}"
    );
    let j = json_of(mtdata(&["recognize", "run", "--json"], d));
    assert_eq!(j["judged"]["trained"], 8, "{j}");
    assert_eq!(j["judged"]["trained_by"], "content");
    assert_eq!(j["sequences"][0]["trained_sequence"], true);

    // A training session under another name is still training data: the
    // decision is by content.
    let first = std::path::PathBuf::from(&sessions_in(&d.join("demos"))[0]);
    let copy = d.join("renamed");
    std::fs::create_dir(&copy).unwrap();
    let status = std::process::Command::new("cp")
        .args(["-r"])
        .arg(&first)
        .arg(copy.join("other-name"))
        .status()
        .unwrap();
    assert!(status.success());
    ok(mtdata(
        &["ingest", "renamed/other-name", "-o", "renamed.parquet"],
        d,
    ));
    let j = json_of(mtdata(
        &["recognize", "run", "renamed.parquet", "--json"],
        d,
    ));
    assert_eq!(j["sequences"][0]["sequence"], "other-name");
    assert_eq!(j["sequences"][0]["trained_sequence"], true, "{j}");

    // Commands the run never saw, in an edited vocab: not judgeable, and
    // the vocab differs.
    ok(mtdata(&["vocab", "init", "v.toml"], d));
    ok(mtdata(
        &["vocab", "add", "verb", "wave", "0.95", "--vocab", "v.toml"],
        d,
    ));
    ok(mtdata(
        &[
            "vocab",
            "add",
            "noun",
            "container",
            "0.95",
            "--vocab",
            "v.toml",
        ],
        d,
    ));
    ok(mtdata(
        &[
            "synth",
            "icub",
            "-o",
            "wv",
            "--verbs",
            "wave",
            "--nouns",
            "container,ball",
            "--locations",
            "1",
            "--repeats",
            "1",
            "--vocab",
            "v.toml",
        ],
        d,
    ));
    let mut args = vec!["ingest".to_owned()];
    args.extend(sessions_in(&d.join("wv")));
    args.extend(["--vocab", "v.toml", "-o", "wv.parquet"].map(String::from));
    ok(mtdata(
        &args.iter().map(String::as_str).collect::<Vec<_>>(),
        d,
    ));
    let out = mtdata(&["recognize", "run", "wv.parquet"], d);
    let (text, err) = (crate::common::stdout(&out), crate::common::stderr(&out));
    assert!(out.status.success(), "{err}");
    assert!(
        text.contains("not judgeable: recorded wave container is no candidate"),
        "{text}"
    );
    assert!(
        err.contains("2 sequences not judgeable: the recorded commands wave ball (1), wave container (1) are not among the candidates (the training set's 4 commands)"),
        "{err}"
    );
    assert!(
        err.contains("the dataset's vocab differs from the run's: words only in the dataset's vocab: wave, container"),
        "{err}"
    );
    assert!(!err.contains("training data (the same values)"), "{err}");
    let j = json_of(mtdata(&["recognize", "run", "wv.parquet", "--json"], d));
    assert_eq!(j["judged"]["not_judgeable"], 2, "{j}");
    assert_eq!(j["commands_judged"], 0);
    assert_eq!(j["accuracy"], serde_json::Value::Null);
    assert_eq!(j["sequences"][0]["judgeable"], false);

    // Data far from the training distribution: the same motion, 100 times
    // larger (another robot's units).
    let mut far = mtdata_dataset::dataset::Dataset::read(&d.join("demos.parquet")).unwrap();
    for s in &mut far.sequences {
        for v in &mut s.values {
            *v *= 100.0;
        }
    }
    far.write(&d.join("far.parquet")).unwrap();
    let out = mtdata(
        &["recognize", "run", "far.parquet", "--method", "nearest"],
        d,
    );
    let err = crate::common::stderr(&out);
    assert!(
        err.contains("8 sequences are far from the training data: observed RMSE over 10x the run's training RMSE"),
        "{err}"
    );
    assert!(crate::common::stdout(&out).contains("FAR from the training data"));
}

/// Before: `--locations 1` and `--locations 2` both wrote
/// `lift-ball-loc0-r0`, at +1.5° and at -33.5°. Now a session's name is its
/// location's nominal azimuth, and demos.csv has it: one name, one place.
#[test]
fn synthetic_names_say_where() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut names = Vec::new();
    for n in ["1", "2"] {
        let out = format!("l{n}");
        ok(mtdata(
            &[
                "synth",
                "icub",
                "-q",
                "-o",
                &out,
                "--verbs",
                "lift",
                "--nouns",
                "ball",
                "--locations",
                n,
                "--repeats",
                "1",
            ],
            d,
        ));
        let csv = std::fs::read_to_string(d.join(&out).join("demos.csv")).unwrap();
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        for row in csv.lines().skip(1) {
            let f: Vec<&str> = row.split(',').collect();
            let (name, nominal, actual): (&str, f64, f64) = (
                f[col("session")],
                f[col("location_deg")].parse().unwrap(),
                f[col("azimuth_deg")].parse().unwrap(),
            );
            assert!(d.join(&out).join(name).is_dir(), "{name}");
            assert!(name.contains(&format!("-az{nominal:+.1}-")), "{row}");
            assert!((nominal - actual).abs() <= 3.0, "{row}");
            names.push(name.to_owned());
        }
    }
    assert_eq!(
        names,
        [
            "lift-ball-az+0.0-r0",
            "lift-ball-az-35.0-r0",
            "lift-ball-az+35.0-r0"
        ]
    );
}

/// Before: 75 lines of per-sequence RMSE for 36 sequences, "1 sequences",
/// "invalid setting observed / lr / prior=50 / 0.05 / 1", Parquet written
/// under y.csv, and a run folder that said "continue it with --resume"
/// when there was nothing to resume.
#[test]
fn short_output_and_messages_that_say_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    world(d);
    let train = |extra: &[&str], out: &str| {
        let mut args = vec![
            "train",
            "demos.parquet",
            "--schedule",
            "batch",
            "--steps",
            "3",
            "--fast",
            "8",
            "--slow",
            "2",
            "-o",
            out,
        ];
        args.extend_from_slice(extra);
        mtdata(&args, d)
    };
    let out = ok(train(&[], "short"));
    assert!(out.lines().count() <= 4, "{out}");
    assert!(!out.contains("lift-ball"), "{out}");
    assert!(out.contains(": 8 sequences, 3 GD steps"), "{out}");
    let out = ok(train(&["-v"], "long"));
    assert!(
        out.lines().filter(|l| l.contains("lift-ball")).count() == 4,
        "{out}"
    );

    // One sequence is "1 sequence".
    let first = std::path::PathBuf::from(&sessions_in(&d.join("demos"))[0]);
    ok(mtdata(
        &["ingest", first.to_str().unwrap(), "-o", "one.parquet"],
        d,
    ));
    let out = ok(mtdata(
        &[
            "train",
            "one.parquet",
            "--epochs",
            "1",
            "--max-iter",
            "2",
            "-o",
            "one",
        ],
        d,
    ));
    assert!(out.contains(": 1 sequence, "), "{out}");
    let out = ok(mtdata(&["inspect", "one.parquet"], d));
    assert!(out.contains(", 1 sequence, "), "{out}");
    let out = ok(mtdata(
        &["export", "lerobot", "one.parquet", "-o", "one-lr"],
        d,
    ));
    assert!(out.contains(": 1 episode, "), "{out}");

    // A percentage for a fraction.
    let err = fails(mtdata(&["recognize", "run", "--observed", "50"], d));
    assert!(
        err.contains("invalid --observed 50: must be a fraction in (0, 1], e.g. 0.5"),
        "{err}"
    );

    // Parquet under another name is refused, with how to get CSV.
    for name in ["y.csv", "y"] {
        let err = fails(mtdata(&["ingest", first.to_str().unwrap(), "-o", name], d));
        assert!(err.contains("must end in .parquet"), "{err}");
        assert!(err.contains("write_csv") && err.contains("DuckDB"), "{err}");
        assert!(!d.join(name).exists());
    }

    // A run stopped before its first checkpoint: config.toml and
    // source.json only. Neither message sends the user in a circle.
    std::fs::create_dir(d.join("early")).unwrap();
    for f in ["config.toml", "source.json"] {
        std::fs::copy(d.join("run").join(f), d.join("early").join(f)).unwrap();
    }
    let err = fails(train(&[], "early"));
    assert!(
        err.contains("stopped before its first checkpoint, so there is nothing to resume")
            && err.contains("--force"),
        "{err}"
    );
    assert!(!err.contains("--resume"), "{err}");
    let err = fails(mtdata(&["train", "demos.parquet", "--resume", "early"], d));
    assert!(err.contains("--force"), "{err}");
    ok(train(&["--force"], "early"));
}

/// Before: with a virtual environment active, doctor's fix used the pip of
/// the Python the venv was made from (pyenv's), not the venv's own.
#[test]
fn doctor_fixes_rosbags_in_the_active_virtual_environment() {
    let dir = tempfile::tempdir().unwrap();
    let venv = dir.path().join("venv");
    let made = std::process::Command::new(crate::common::python())
        .args(["-m", "venv", "--without-pip"])
        .arg(&venv)
        .status()
        .unwrap();
    assert!(made.success());
    let path = format!(
        "{}:{}",
        venv.join("bin").display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_mtdata"))
        .args(["doctor", "--json"])
        .env("PATH", path)
        .env("VIRTUAL_ENV", &venv)
        .output()
        .unwrap();
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // The embedded Python may be another version than the venv's, whose
    // packages it cannot load: then the fix makes a venv of its own.
    let embedded = json["version"].as_str().unwrap_or("").to_owned();
    let venv_version = std::fs::read_dir(venv.join("lib"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .next()
        .unwrap();
    let fix = json["fix"].as_str().unwrap_or("");
    if json["rosbags_usable"] == true {
        println!("rosbags is usable outside the venv here; no fix to check");
        return;
    }
    if venv_version
        .trim_start_matches("python")
        .split('.')
        .take(2)
        .eq(embedded.split('.').take(2))
    {
        assert_eq!(
            fix,
            format!(
                "{} -m pip install rosbags",
                venv.join("bin/python").display()
            ),
            "{json}"
        );
    } else {
        assert!(fix.contains("-m venv"), "{json}");
    }
}

/// Before: a ROS 2 bag of 94 topics, given without --layout, gave one
/// 6,000-character line, the hint to give --layout at its very end.
#[test]
fn a_bag_without_a_layout_says_so_first_and_briefly() {
    let dir = tempfile::tempdir().unwrap();
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/fixtures/ros/rosbags-rs");
    for bag in ["test_bag_mcap", "test_bag_sqlite3"] {
        let err = fails(crate::common::mtdata_os(&[
            "ingest".as_ref(),
            fixtures.join(bag).as_os_str(),
            "-o".as_ref(),
            dir.path().join("ros.parquet").as_os_str(),
        ]));
        assert!(err.starts_with("error: no --layout was given"), "{err}");
        assert!(
            err.contains("it has 94 topics (2 of type sensor_msgs/JointState, listed first): /test/sensor_msgs/joint_state,"),
            "{err}"
        );
        assert!(err.contains(" and 84 more"), "{err}");
        assert!(
            err.chars().count() <= 1000,
            "{} characters: {err}",
            err.len()
        );
    }
}

/// Before: `vocab add noun box 0.9` worked but `vocab set noun box 0.95`
/// said "unexpected argument"; sessions made with `synth --vocab` and
/// ingested without it said `unknown word "container" (closest: none)`.
#[test]
fn vocab_edits_take_a_kind_and_ingest_suggests_the_vocab() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(mtdata(&["vocab", "init", "v.toml"], d));
    let v = ["--vocab", "v.toml"];
    let edit = |args: &[&str]| ok(mtdata(&[&["vocab"], args, &v[..]].concat(), d));
    edit(&["add", "noun", "box", "0.9"]);
    assert!(edit(&["set", "noun", "box", "0.95"]).contains("set noun \"box\" from 0.9 to 0.95"));
    assert!(edit(&["set", "box", "0.96"]).contains("from 0.95 to 0.96"));
    assert!(
        edit(&["rename", "noun", "box", "crate"]).contains("renamed noun \"box\" to \"crate\"")
    );
    assert!(edit(&["alias", "noun", "carton", "crate"]).contains("alias \"carton\""));
    assert!(edit(&["remove", "noun", "carton"]).contains("removed alias \"carton\""));
    let err = fails(mtdata(
        &[&["vocab", "set", "verb", "crate", "0.5"], &v[..]].concat(),
        d,
    ));
    assert!(
        err.contains("\"crate\" is a noun (= crate) in v.toml, not a verb"),
        "{err}"
    );

    edit(&["add", "verb", "wave", "0.95"]);
    ok(mtdata(
        &[
            "synth",
            "icub",
            "-q",
            "-o",
            "wv",
            "--verbs",
            "wave",
            "--nouns",
            "crate",
            "--locations",
            "1",
            "--repeats",
            "1",
            "--vocab",
            "v.toml",
        ],
        d,
    ));
    assert!(d.join("wv/vocab.toml").is_file());
    let session = "wv/wave-crate-az+0.0-r0";
    let err = fails(mtdata(&["ingest", session, "-o", "w.parquet"], d));
    assert!(
        err.contains(
            "these sessions were made with the vocabulary wv/vocab.toml: give --vocab wv/vocab.toml"
        ),
        "{err}"
    );
    ok(mtdata(
        &[
            "ingest",
            session,
            "--vocab",
            "wv/vocab.toml",
            "-o",
            "w.parquet",
        ],
        d,
    ));
    std::fs::remove_file(d.join("wv/vocab.toml")).unwrap();
    let err = fails(mtdata(&["ingest", session, "-o", "w2.parquet"], d));
    assert!(
        err.contains("no --vocab was given, so Table III was used: if the recording uses another vocabulary, give --vocab"),
        "{err}"
    );
}

/// `import` refuses a Parquet output under another name, as `ingest` does.
#[test]
fn import_refuses_a_non_parquet_output_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    world(d);
    let err = fails(mtdata(
        &["import", "lerobot", "lerobot", "-o", "back.csv"],
        d,
    ));
    assert!(err.contains("must end in .parquet"), "{err}");
    assert!(!d.join("back.csv").exists());
    ok(mtdata(
        &["import", "lerobot", "lerobot", "-o", "back.parquet"],
        d,
    ));
}
