//! Bad input to `mtdata export lerobot` and `mtdata import lerobot`: one
//! `error:` line that says what to fix, exit 1, and nothing left behind
//! (no target, no temporary folder, an existing target untouched).
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use mtdata_dataset::dataset::{Dataset, Sequence};

use crate::common::{export_lerobot, mtdata_os};

fn dataset(dir: &Path, channels: &[&str], value: impl Fn(usize, usize) -> f64) -> PathBuf {
    let seq = |id: &str| Sequence {
        id: id.into(),
        command: Some("lift the ball".into()),
        split: None,
        stamp_ns: (0..4).map(|k| k * 100_000_000).collect(),
        values: (0..4)
            .flat_map(|k| (0..channels.len()).map(move |c| (k, c)))
            .map(|(k, c)| value(k, c))
            .collect(),
        frames: Vec::new(),
    };
    let data = Dataset {
        channels: channels.iter().map(|c| (*c).to_owned()).collect(),
        sequences: vec![seq("a"), seq("b")],
        meta: mtdata_dataset::meta::Meta {
            rate_hz: Some(10.0),
            command_columns: Some(vec!["command.verb".into(), "command.noun".into()]),
            ..Default::default()
        },
    };
    let path = dir.join("d.parquet");
    data.write(&path).unwrap();
    path
}

/// Asserts failure (exit 1) with one `error:` line and nothing on stdout;
/// returns the line.
fn fails(out: std::process::Output) -> String {
    assert!(out.stdout.is_empty(), "{}", crate::common::show(&out));
    crate::common::fails(out)
}

fn export_fails(dataset: &Path, out: &Path, extra: &[&str]) -> String {
    fails(export_lerobot(dataset, out, extra))
}

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn no_joint_channels() {
    let tmp = tempfile::tempdir().unwrap();
    let d = dataset(tmp.path(), &["command.verb", "command.noun"], |_, _| 0.5);
    let err = export_fails(&d, &tmp.path().join("lr"), &[]);
    assert!(err.contains("no channels for observation.state"), "{err}");
    assert!(err.contains("command.verb, command.noun"), "{err}");
    assert!(err.trim_end().ends_with("d.parquet"), "{err}");
    assert_eq!(entries(tmp.path()), ["d.parquet"]);
}

#[test]
fn nan_names_sequence_step_and_channel() {
    let tmp = tempfile::tempdir().unwrap();
    let nan_at = |k, c| if (k, c) == (2, 1) { f64::NAN } else { 1.0 };
    let d = dataset(tmp.path(), &["arm.a", "arm.b"], nan_at);
    let err = export_fails(&d, &tmp.path().join("lr"), &[]);
    assert!(err.contains("sequence `a` step 2: `arm.b` is NaN"), "{err}");
    assert_eq!(entries(tmp.path()), ["d.parquet"]);
}

#[test]
fn an_existing_target_is_refused_and_untouched() {
    let tmp = tempfile::tempdir().unwrap();
    let d = dataset(tmp.path(), &["arm.a"], |k, _| k as f64);
    let lr = tmp.path().join("lr");
    std::fs::create_dir(&lr).unwrap();
    std::fs::write(lr.join("mine.txt"), "keep me").unwrap();
    let err = export_fails(&d, &lr, &[]);
    assert!(
        err.contains("already exists; replace it with --force"),
        "{err}"
    );
    // --force replaces only a LeRobot folder, never this one.
    let err = export_fails(&d, &lr, &["--force"]);
    assert!(
        err.contains("holds `mine.txt` that this command did not write"),
        "{err}"
    );
    assert_eq!(entries(&lr), ["mine.txt"]);
    assert_eq!(entries(tmp.path()), ["d.parquet", "lr"]);
}

#[test]
fn unknown_group_and_wrong_fps_say_what_to_fix() {
    let tmp = tempfile::tempdir().unwrap();
    let d = dataset(tmp.path(), &["arm.a", "hand.b"], |k, _| k as f64);
    let lr = tmp.path().join("lr");
    let err = export_fails(&d, &lr, &["--state", "leg"]);
    assert!(
        err.contains("--state: the dataset has no group `leg` (groups: arm, hand)"),
        "{err}"
    );
    let err = export_fails(&d, &lr, &["--fps", "30"]);
    assert!(err.contains("step 1 is 0.1 s after the previous"), "{err}");
    assert_eq!(entries(tmp.path()), ["d.parquet"]);
}

#[test]
fn import_of_a_folder_that_is_not_lerobot() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("back.parquet");
    let err = fails(mtdata_os(&[
        "import".as_ref(),
        "lerobot".as_ref(),
        tmp.path().as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]));
    assert!(err.contains("meta/info.json"), "{err}");
    assert!(!out.exists());
}
