//! Golden-file tests: the sample sessions in `data/samples/` are made by
//! `mtdata_synth::samples` (never typed by hand), converted by the real binary,
//! and compared with the committed `data/samples/<name>.golden.csv`.
//!
//! Regenerate samples and goldens after an intended change with
//! `UPDATE_GOLDEN=1 cargo test --test tests golden::`, then review `git diff data/samples`.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

use mtdata_dataset::dataset::Dataset;

const SESSIONS: [&str; 2] = ["lift-ball", "push-car-reconnect"];

fn samples_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/samples")
}

fn updating() -> bool {
    std::env::var_os("UPDATE_GOLDEN").is_some_and(|v| v == "1")
}

/// Every file below `dir`, relative, sorted.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = walk(dir)
        .into_iter()
        .map(|p| p.strip_prefix(dir).unwrap().to_path_buf())
        .collect();
    out.sort();
    out
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(walk(&path))
        } else {
            out.push(path)
        }
    }
    out
}

#[test]
fn samples_are_what_the_generator_makes() {
    let tmp = tempfile::tempdir().unwrap();
    mtdata_synth::samples::write_sample_sessions(tmp.path()).unwrap();
    for name in SESSIONS {
        let (made, shipped) = (tmp.path().join(name), samples_dir().join(name));
        if updating() {
            let _ = std::fs::remove_dir_all(&shipped);
            mtdata_synth::samples::write_sample_sessions(&samples_dir()).unwrap();
        }
        assert_eq!(
            files(&made),
            files(&shipped),
            "{name}: file list differs; run UPDATE_GOLDEN=1 cargo test --test tests golden::"
        );
        for rel in files(&made) {
            assert!(
                std::fs::read(made.join(&rel)).unwrap()
                    == std::fs::read(shipped.join(&rel)).unwrap(),
                "{name}/{} differs from the generator's output; run UPDATE_GOLDEN=1 cargo test --test tests golden::",
                rel.display()
            );
        }
    }
}

fn ingest_to_csv(session: &Path) -> String {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out.parquet");
    let status = Command::new(env!("CARGO_BIN_EXE_mtdata"))
        .arg("ingest")
        .arg(session)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "ingest failed: {}",
        String::from_utf8_lossy(&status.stderr)
    );
    let dataset = Dataset::read(&out).unwrap();
    let mut csv = Vec::new();
    dataset.write_csv(&mut csv).unwrap();
    String::from_utf8(csv).unwrap()
}

#[test]
fn sample_sessions_convert_to_their_goldens() {
    for name in SESSIONS {
        let csv = ingest_to_csv(&samples_dir().join(name));
        let golden = samples_dir().join(format!("{name}.golden.csv"));
        if updating() {
            std::fs::write(&golden, &csv).unwrap();
        }
        let want = std::fs::read_to_string(&golden).unwrap();
        assert!(
            csv == want,
            "{name}: converted dataset differs from {}; if intended, run UPDATE_GOLDEN=1 cargo test --test tests golden:: and review the diff",
            golden.display()
        );
    }
}

#[test]
fn goldens_show_the_sample_features() {
    // lift-ball: one sequence, command from command.txt; push-car: split at the disconnect.
    let lift = ingest_to_csv(&samples_dir().join("lift-ball"));
    let push = ingest_to_csv(&samples_dir().join("push-car-reconnect"));
    assert!(
        lift.lines()
            .skip(1)
            .all(|l| l.starts_with("lift-ball,") && l.contains(",Lift the ball.,0.8,0.2,"))
    );
    assert!(push.lines().any(|l| l.starts_with("push-car-reconnect#1,")));
    assert!(push.lines().any(|l| l.starts_with("push-car-reconnect#2,")));
    assert!(
        push.lines()
            .skip(1)
            .all(|l| l.contains(",push,red,car,0.4,0.5,")
                || l.contains(",\"push,red,car\",0.4,0.5,"))
    );
}
