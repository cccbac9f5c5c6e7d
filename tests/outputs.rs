#![allow(clippy::unwrap_used)]
//! Outputs never clobber inputs, and one overwrite policy holds for every
//! command that writes (issue 14): an output that is an input, lies inside an
//! input recording or holds an input is refused with one `error:` line and
//! nothing touched; an existing output is refused unless `--force`, which
//! replaces only what the command itself writes; new files get the umask's
//! mode; a killed ingest or export leaves no file at the output.
//!
//! The inputs are made at test time by the project's own generators
//! (`synth icub` sessions, `synth case1`, a tiny `train` run).

use std::fs;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};

use crate::common::{fails, mtdata, ok, show};

/// A folder with one synthetic yarp session, the Case 1 dataset and a run
/// trained on it for a few steps.
struct Work {
    _tmp: tempfile::TempDir,
    dir: PathBuf,
}

impl Work {
    fn new() -> Work {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().to_path_buf();
        let w = Work { _tmp: tmp, dir };
        w.ok(&[
            "synth",
            "icub",
            "-o",
            "demos",
            "--verbs",
            "lift",
            "--objects",
            "ball",
            "--locations",
            "1",
        ]);
        w.ok(&["synth", "case1", "-o", "c1.parquet"]);
        w.ok(&[
            "train",
            "c1.parquet",
            "-o",
            "run",
            "--schedule",
            "batch",
            "--steps",
            "3",
            "--fast",
            "4",
            "--slow",
            "2",
        ]);
        w
    }

    fn path(&self, rel: &str) -> PathBuf {
        self.dir.join(rel)
    }

    fn session(&self) -> PathBuf {
        self.path("demos/lift-ball-az+0.0-r0")
    }

    fn ok(&self, args: &[&str]) -> String {
        ok(mtdata(args, &self.dir))
    }

    /// Runs a command that must be refused, and checks that the message
    /// holds every `wants` and that `kept` is byte-for-byte unchanged.
    fn refused(&self, args: &[&str], wants: &[&str], kept: &str) -> String {
        let before = snapshot(&self.path(kept));
        let err = fails(mtdata(args, &self.dir));
        for want in wants {
            assert!(err.contains(want), "stderr lacks `{want}`: {err}");
        }
        assert_eq!(snapshot(&self.path(kept)), before, "{kept} changed; {err}");
        assert_no_temp_files(&self.dir);
        err
    }
}

/// Every file below `path` (or the file itself) with its bytes.
fn snapshot(path: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    if path.is_file() {
        out.push((path.to_path_buf(), fs::read(path).unwrap()));
    } else if path.is_dir() {
        let mut entries: Vec<_> = fs::read_dir(path)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for e in entries {
            out.extend(snapshot(&e));
        }
    }
    out
}

fn assert_no_temp_files(dir: &Path) {
    for e in fs::read_dir(dir).unwrap() {
        let path = e.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            !name.contains(".mtdata-"),
            "stray temporary {}",
            path.display()
        );
        if path.is_dir() {
            assert_no_temp_files(&path);
        }
    }
}

/// Failure 1 of issue 14: `ingest SESSION -o SESSION/head/head/data.log`
/// exited 0 and overwrote the recording with Parquet.
#[test]
fn ingest_refuses_to_write_into_its_own_recording() {
    let w = Work::new();
    let data_log = "demos/lift-ball-az+0.0-r0/head/head/data.log";
    let session = w.session();
    let session = session.to_str().unwrap();
    for force in [&[][..], &["--force"][..]] {
        let mut args = vec!["ingest", session, "-o", data_log];
        args.extend_from_slice(force);
        w.refused(&args, &["inside the input recording", "head/head"], "demos");
    }
    // The output may not be the session, nor a folder that holds it.
    w.refused(
        &["ingest", session, "-o", session],
        &["is also an input"],
        "demos",
    );
    let mut args = vec!["ingest", session, "-o", "d.parquet", "--lerobot", "demos"];
    w.refused(&args, &["holds the input"], "demos");
    args.push("--force");
    w.refused(&args, &["holds the input"], "demos");
    // Beside the ports, in the session folder, is fine.
    w.ok(&[
        "ingest",
        session,
        "-o",
        "demos/lift-ball-az+0.0-r0/lift.parquet",
    ]);
}

/// Failure 8: `ingest demos/one -o d.parquet` silently replaced a dataset.
#[test]
fn ingest_refuses_an_existing_dataset_unless_forced() {
    let w = Work::new();
    let session = w.session();
    let session = session.to_str().unwrap();
    let err = w.refused(
        &["ingest", session, "-o", "c1.parquet"],
        &["already exists", "--force", "c1.parquet"],
        "c1.parquet",
    );
    assert!(!err.contains("os error"), "{err}");
    w.ok(&["ingest", session, "-o", "c1.parquet", "--force"]);
    let inspected = w.ok(&["inspect", "c1.parquet"]);
    assert!(inspected.contains("lift-ball-az+0.0-r0"), "{inspected}");
    // --force replaces only a file of the kind the command writes.
    fs::write(w.path("notes.parquet"), "my notes").unwrap();
    w.refused(
        &["ingest", session, "-o", "notes.parquet", "--force"],
        &["did not write", "notes.parquet"],
        "notes.parquet",
    );
}

#[test]
fn synth_refuses_existing_outputs_and_never_replaces_other_files() {
    let w = Work::new();
    w.refused(
        &["synth", "case1", "-o", "c1.parquet"],
        &["--force"],
        "c1.parquet",
    );
    w.ok(&["synth", "case1", "-o", "c1.parquet", "--force"]);
    fs::create_dir(w.path("mine")).unwrap();
    fs::write(w.path("mine/thesis.tex"), "years of work").unwrap();
    let icub = [
        "synth",
        "icub",
        "--verbs",
        "lift",
        "--objects",
        "ball",
        "--locations",
        "1",
        "-o",
        "mine",
    ];
    w.refused(&icub, &["--force"], "mine");
    let mut forced = icub.to_vec();
    forced.push("--force");
    w.refused(&forced, &["`thesis.tex`", "never replaced"], "mine");
    // An earlier synth output is replaced whole.
    let mut again = vec![
        "synth",
        "icub",
        "--verbs",
        "push",
        "--objects",
        "ball",
        "--locations",
        "1",
        "-o",
        "demos",
        "--force",
    ];
    w.ok(&again);
    assert!(w.path("demos/push-ball-az+0.0-r0/command.txt").is_file());
    assert!(!w.path("demos/lift-ball-az+0.0-r0").exists());
    again.pop();
    w.refused(&again, &["--force"], "demos");
}

#[test]
fn eval_activity_generate_refuse_to_overwrite_their_dataset() {
    let w = Work::new();
    w.refused(
        &["eval", "run", "c1.parquet", "--predictions", "c1.parquet"],
        &["is also an input"],
        "c1.parquet",
    );
    w.refused(
        &[
            "activity",
            "run",
            "c1.parquet",
            "-o",
            "c1.parquet",
            "--force",
        ],
        &["is also an input"],
        "c1.parquet",
    );
    // generate's dataset comes from the run's source.json.
    w.refused(
        &[
            "generate",
            "run",
            "--sequence",
            "seq1",
            "-o",
            "c1.parquet",
            "--force",
        ],
        &["is also an input"],
        "c1.parquet",
    );
    // The same paths as new files work, and again only with --force.
    for args in [
        vec!["eval", "run", "c1.parquet", "--predictions", "p.parquet"],
        vec!["activity", "run", "c1.parquet", "-o", "a.parquet"],
        vec!["generate", "run", "--sequence", "seq1", "-o", "g.parquet"],
    ] {
        w.ok(&args);
        let out = args[args.len() - 1];
        w.refused(&args, &["already exists", "--force"], out);
        let mut forced = args.clone();
        forced.push("--force");
        w.ok(&forced);
    }
}

#[test]
fn plot_refuses_its_run_and_folders_of_other_files() {
    let w = Work::new();
    w.refused(
        &["plot", "run", "-o", "run", "--force"],
        &["is also an input"],
        "run",
    );
    w.ok(&["plot", "run", "-o", "plots"]);
    assert!(w.path("plots/curve.png").is_file());
    w.refused(&["plot", "run", "-o", "plots"], &["--force"], "plots");
    w.ok(&["plot", "run", "-o", "plots", "--force"]);
    fs::write(w.path("plots/notes.txt"), "mine").unwrap();
    w.refused(
        &["plot", "run", "-o", "plots", "--force"],
        &["`notes.txt`"],
        "plots",
    );
}

#[test]
fn export_and_import_refuse_to_clobber_their_inputs() {
    let w = Work::new();
    let session = w.session();
    w.ok(&["ingest", session.to_str().unwrap(), "-o", "lift.parquet"]);
    fs::create_dir(w.path("data")).unwrap();
    crate::common::move_file(&w.path("lift.parquet"), &w.path("data/lift.parquet"));
    w.refused(
        &[
            "export",
            "lerobot",
            "data/lift.parquet",
            "-o",
            "data",
            "--force",
        ],
        &["holds the input"],
        "data",
    );
    w.ok(&["export", "lerobot", "data/lift.parquet", "-o", "lr"]);
    w.refused(
        &["export", "lerobot", "data/lift.parquet", "-o", "lr"],
        &["--force"],
        "lr",
    );
    w.ok(&[
        "export",
        "lerobot",
        "data/lift.parquet",
        "-o",
        "lr",
        "--force",
    ]);
    // import may not write into the LeRobot folder it reads.
    let file = fs::read_dir(w.path("lr/data/chunk-000"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let rel = file
        .strip_prefix(&w.dir)
        .unwrap()
        .to_str()
        .unwrap()
        .to_owned();
    w.refused(
        &["import", "lerobot", "lr", "-o", &rel, "--force"],
        &["inside the input recording"],
        "lr",
    );
    w.ok(&["import", "lerobot", "lr", "-o", "back.parquet"]);
    w.refused(
        &["import", "lerobot", "lr", "-o", "back.parquet"],
        &["--force"],
        "back.parquet",
    );
}

/// Failure 9: outputs were created 0600 under a 0022 umask.
#[test]
fn outputs_get_the_umask_mode() {
    let w = Work::new();
    let session = w.session();
    let script = format!(
        "umask 022 && exec '{}' ingest '{}' -o shared.parquet --lerobot shared-lr",
        env!("CARGO_BIN_EXE_mtdata"),
        session.display()
    );
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg(&script)
        .current_dir(&w.dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", show(&out));
    for rel in ["shared.parquet", "shared-lr", "shared-lr/meta/info.json"] {
        let mode = fs::metadata(w.path(rel)).unwrap().permissions().mode() & 0o777;
        let want = if w.path(rel).is_dir() { 0o755 } else { 0o644 };
        assert_eq!(mode, want, "{rel} has mode {mode:o}");
    }
}

/// A killed ingest or export leaves no file at the output, and the next run
/// cleans up after it.
#[test]
fn a_killed_ingest_or_export_leaves_no_output() {
    let w = Work::new();
    // Enough sessions that a debug-build ingest takes a while.
    w.ok(&[
        "synth",
        "icub",
        "-o",
        "many",
        "--verbs",
        "lift,push",
        "--objects",
        "ball,cup",
        "--locations",
        "3",
        "--force",
    ]);
    let sessions: Vec<String> = fs::read_dir(w.path("many"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let mut ingest: Vec<&str> = vec!["ingest", "-o", "big.parquet", "--lerobot", "big-lr"];
    ingest.extend(sessions.iter().map(String::as_str));
    let mut killed = 0;
    for delay_ms in [20, 60, 120, 200, 300, 450, 700] {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_mtdata"))
            .args(&ingest)
            .current_dir(&w.dir)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        let _ = child.kill();
        let status = child.wait().unwrap();
        if status.success() {
            // Finished before the kill: clean up and go on.
            fs::remove_file(w.path("big.parquet")).unwrap();
            fs::remove_dir_all(w.path("big-lr")).unwrap();
            continue;
        }
        killed += 1;
        // The two outputs are published by two renames at the very end, the
        // dataset first: before them nothing is at either output, and a kill
        // between them leaves a complete dataset.
        if w.path("big.parquet").exists() {
            w.ok(&["inspect", "big.parquet"]);
            fs::remove_file(w.path("big.parquet")).unwrap();
            if w.path("big-lr").exists() {
                fs::remove_dir_all(w.path("big-lr")).unwrap();
            }
        } else {
            assert!(
                !w.path("big-lr").exists(),
                "a kill after {delay_ms} ms left big-lr without big.parquet"
            );
        }
    }
    assert!(
        killed > 0,
        "every ingest finished before its kill; make the input larger"
    );
    w.ok(&ingest);
    assert_no_temp_files(&w.dir);
}

/// train: the run folder may not be the dataset, nor a folder that holds it;
/// a file given as the run folder says so (it said "File exists (os error
/// 17)" with --force).
#[test]
fn train_refuses_run_folders_that_clobber_its_inputs() {
    let w = Work::new();
    let train = |out: &'static str| {
        vec![
            "train",
            "c1.parquet",
            "-o",
            out,
            "--schedule",
            "batch",
            "--steps",
            "2",
            "--force",
        ]
    };
    w.refused(&train("c1.parquet"), &["is also an input"], "c1.parquet");
    w.refused(&train("."), &["holds the input"], "c1.parquet");
    fs::write(w.path("notes.txt"), "mine").unwrap();
    let err = w.refused(
        &train("notes.txt"),
        &["should be a folder but is a file"],
        "notes.txt",
    );
    assert!(!err.contains("os error"), "{err}");
}
