//! Export then `mtdata import lerobot` gives back the dataset's values (to
//! float32, LeRobot's storage type) and commands, re-encoded by the vocab.
#![allow(clippy::unwrap_used)]

use std::path::Path;

use mtdata_dataset::dataset::{Dataset, Sequence};

use crate::common::{mtdata_os as mtdata, ok};

fn roundtrip(dataset: &Path, dir: &Path, extra: &[&str]) -> (String, Dataset) {
    let lr = dir.join("lr");
    let back = dir.join("back.parquet");
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "export".as_ref(),
        "lerobot".as_ref(),
        dataset.as_os_str(),
        "-o".as_ref(),
        lr.as_os_str(),
    ];
    args.extend(
        extra
            .iter()
            .map(|a: &&str| -> &std::ffi::OsStr { a.as_ref() }),
    );
    ok(mtdata(&args));
    let stdout = ok(mtdata(&[
        "import".as_ref(),
        "lerobot".as_ref(),
        lr.as_os_str(),
        "-o".as_ref(),
        back.as_os_str(),
    ]));
    (stdout, Dataset::read(&back).unwrap())
}

/// Joint values come back as float32; command values re-encoded exactly.
fn assert_f32_equal(got: &[f64], want: &[f64], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: lengths");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            *g == *w || *g == f64::from(*w as f32),
            "{what}: value {i}: {g} vs {w}"
        );
    }
}

#[test]
fn fixture_round_trip_gives_back_values_and_commands() {
    let tmp = tempfile::tempdir().unwrap();
    let x = tmp.path().join("x.parquet");
    ok(mtdata(&[
        "ingest".as_ref(),
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../shared/fixtures/yarp/icubsim-csl-bgm-testss021"
        )
        .as_ref(),
        "--command".as_ref(),
        "grasp the ball".as_ref(),
        "-o".as_ref(),
        x.as_os_str(),
    ]));
    let original = Dataset::read(&x).unwrap();
    let (stdout, back) = roundtrip(&x, tmp.path(), &[]);
    assert!(stdout.contains("the next state, dropped"), "{stdout}");
    // Same channels in the same order: command columns, then the joints.
    assert_eq!(back.channels, original.channels);
    assert_eq!(back.meta.rate_hz, Some(10.0));
    assert_eq!(back.sequences.len(), original.sequences.len());
    for (b, o) in back.sequences.iter().zip(&original.sequences) {
        assert_eq!(b.command, o.command);
        assert_eq!(b.len(), o.len());
        assert_f32_equal(&b.values, &o.values, &o.id);
        // Stamps restart at 0: LeRobot keeps time from the episode start.
        let times: Vec<f64> = b.time_s().collect();
        let want: Vec<f64> = o.time_s().collect();
        for (t, w) in times.iter().zip(&want) {
            // Stored as float32 seconds: half an ulp is 6e-8 relative.
            assert!(
                (t - w).abs() <= 1e-7 * w.max(1.0),
                "{}: time {t} vs {w}",
                o.id
            );
        }
    }
}

fn synthetic(dir: &Path) -> std::path::PathBuf {
    // Two joint groups and no command columns: command text only.
    let seq = |id: &str, command: &str, offset: f64| Sequence {
        id: id.into(),
        command: Some(command.into()),
        split: None,
        stamp_ns: (0..5).map(|k| 1_000_000_000 + k * 100_000_000).collect(),
        values: (0..5)
            .flat_map(|k| {
                let t = k as f64;
                [offset + t, 2.0 * t, -t * 0.5]
            })
            .collect(),
        frames: Vec::new(),
    };
    let dataset = Dataset {
        channels: vec!["arm.a".into(), "arm.b".into(), "hand.c".into()],
        sequences: vec![
            seq("s1", "push the car", 0.0),
            seq("s2", "open the door", 3.0),
        ],
        meta: mtdata_dataset::meta::Meta {
            rate_hz: Some(10.0),
            ..Default::default()
        },
    };
    let path = dir.join("syn.parquet");
    dataset.write(&path).unwrap();
    path
}

#[test]
fn action_groups_come_back_as_action_channels_and_unknown_tasks_are_reported() {
    let tmp = tempfile::tempdir().unwrap();
    let path = synthetic(tmp.path());
    let (stdout, back) = roundtrip(&path, tmp.path(), &["--state", "arm", "--action", "hand"]);
    assert!(stdout.contains("kept as action.* channels"), "{stdout}");
    // "open the door" is not in Table III: no command columns, commands kept as text.
    assert_eq!(back.channels, ["arm.a", "arm.b", "action.hand.c"]);
    assert_eq!(back.sequences[1].command.as_deref(), Some("open the door"));
    assert_f32_equal(
        &back.sequences[1].values[..3],
        &[3.0, 0.0, 0.0],
        "first row",
    );
}

#[test]
fn delta_actions_are_recognized_and_dropped() {
    let tmp = tempfile::tempdir().unwrap();
    let path = synthetic(tmp.path());
    let (stdout, back) = roundtrip(&path, tmp.path(), &["--action", "delta"]);
    assert!(
        stdout.contains("delta to the next state, dropped"),
        "{stdout}"
    );
    assert_eq!(back.channels, ["arm.a", "arm.b", "hand.c"]);
}
