#![allow(clippy::unwrap_used)]
//! `mtdata synth icub`: the synthetic demonstrations read back through the
//! real `inspect` and `ingest`, and the motion depends on the command as the
//! generator promises (simple statistics over a generated set).

use std::fs;
use std::path::Path;

use mtdata::dataset::Dataset;
use mtdata_vocab::Vocab;

mod common;
use common::{mtdata, ok};

/// 3 verbs x 2 objects x 3 locations, ingested into `d.parquet`.
fn generated(dir: &Path) -> Dataset {
    let args = [
        "synth",
        "icub",
        "-o",
        "demos",
        "--verbs",
        "lift,reach,push",
        "--objects",
        "ball,cup",
        "--locations",
        "3",
        "--seed",
        "5",
    ];
    let out = ok(mtdata(&args, dir));
    assert!(out.contains("18 synthetic demonstrations"), "{out}");
    let mut sessions: Vec<String> = fs::read_dir(dir.join("demos"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .map(|p| p.display().to_string())
        .collect();
    sessions.sort();
    let mut args = vec!["ingest".to_owned()];
    args.extend(sessions);
    args.extend(["-o".to_owned(), "d.parquet".to_owned()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    ok(mtdata(&args, dir));
    Dataset::read(&dir.join("d.parquet")).unwrap()
}

/// Values of one channel of one sequence.
fn channel(d: &Dataset, seq: &str, name: &str) -> Vec<f64> {
    let c = d.channels.iter().position(|x| x == name).unwrap();
    let s = d.sequences.iter().find(|s| s.id == seq).unwrap();
    s.values
        .chunks(d.channels.len())
        .map(|row| row[c])
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn sessions_look_like_the_icub_dumper_to_inspect() {
    let dir = tempfile::tempdir().unwrap();
    generated(dir.path());
    let json = ok(mtdata(
        &["inspect", "demos/lift-ball-loc0-r0", "--json"],
        dir.path(),
    ));
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let streams = v["streams"].as_array().unwrap();
    let find = |port: &str| streams.iter().find(|s| s["port"] == port).unwrap();
    for (port, width, rate) in [
        ("/icub/head/state:o", 6, 100.0),
        ("/icub/torso/state:o", 3, 50.0),
        ("/icub/left_arm/state:o", 16, 100.0),
        ("/icub/right_arm/state:o", 16, 100.0),
    ] {
        let s = find(port);
        assert_eq!(s["width"], width, "{port}");
        let measured = s["rate_hz"].as_f64().unwrap();
        assert!((measured - rate).abs() < 2.0, "{port}: {measured} Hz");
    }
    let command =
        fs::read_to_string(dir.path().join("demos/lift-ball-loc0-r0/command.txt")).unwrap();
    assert_eq!(Vocab::table3().encode(&command).unwrap().verb, "lift");
}

#[test]
fn ingest_gives_one_sequence_per_demonstration_with_its_command() {
    let dir = tempfile::tempdir().unwrap();
    let d = generated(dir.path());
    assert_eq!(d.sequences.len(), 18);
    assert_eq!(d.channels.len(), 43);
    let vocab = Vocab::table3();
    for s in &d.sequences {
        let (verb, rest) = s.id.split_once('-').unwrap();
        let noun = rest.split('-').next().unwrap();
        let verb_value = vocab.lookup(verb).unwrap().1.value;
        let noun_value = vocab.lookup(noun).unwrap().1.value;
        assert!(
            channel(&d, &s.id, "command.verb")
                .iter()
                .all(|&v| v == verb_value),
            "{}",
            s.id
        );
        assert!(
            channel(&d, &s.id, "command.noun")
                .iter()
                .all(|&v| v == noun_value),
            "{}",
            s.id
        );
        assert!(s.len() >= 30, "{}: {} steps", s.id, s.len());
    }
}

#[test]
fn the_head_follows_the_location_and_the_verb_shapes_the_arm() {
    let dir = tempfile::tempdir().unwrap();
    let d = generated(dir.path());
    // Neck yaw: object on the robot's left (loc0) < centre (loc1) < right (loc2).
    for verb in ["lift", "reach", "push"] {
        let yaw: Vec<f64> = (0..3)
            .map(|l| {
                mean(&channel(
                    &d,
                    &format!("{verb}-ball-loc{l}-r0"),
                    "head.neck_yaw",
                ))
            })
            .collect();
        assert!(
            yaw[0] < -5.0 && yaw[2] > 5.0 && yaw[0] < yaw[1] && yaw[1] < yaw[2],
            "{verb}: {yaw:?}"
        );
    }
    // Right half: the right arm acts and the left rests (it barely moves).
    let spread = |v: &[f64]| {
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    let right = channel(&d, "reach-ball-loc2-r0", "right_arm.r_shoulder_pitch");
    let left = channel(&d, "reach-ball-loc2-r0", "left_arm.l_shoulder_pitch");
    assert!(
        spread(&right) > 10.0 && spread(&left) < 1.0,
        "{} {}",
        spread(&right),
        spread(&left)
    );
    // Lift raises the arm higher than reach (more negative shoulder pitch)
    // and closes the hand; push extends the elbow further than reach.
    let min = |seq: &str, ch: &str| {
        channel(&d, seq, ch)
            .iter()
            .cloned()
            .fold(f64::MAX, f64::min)
    };
    let max = |seq: &str, ch: &str| {
        channel(&d, seq, ch)
            .iter()
            .cloned()
            .fold(f64::MIN, f64::max)
    };
    let index = fs::read_to_string(dir.path().join("demos/demos.csv")).unwrap();
    let acting = |session: &str| {
        let line = index
            .lines()
            .find(|l| l.starts_with(&format!("{session},")))
            .unwrap();
        if line.split(',').nth(6) == Some("right") {
            "right_arm.r_"
        } else {
            "left_arm.l_"
        }
    };
    // Each session's acting arm is the one on the object's side, which at
    // the centre depends on the placement.
    let joint = |seq: &str, j: &str| format!("{}{j}", acting(seq));
    for loc in 0..3 {
        let (lift, reach, push) = (
            format!("lift-cup-loc{loc}-r0"),
            format!("reach-cup-loc{loc}-r0"),
            format!("push-cup-loc{loc}-r0"),
        );
        let (p_lift, p_reach) = (
            min(&lift, &joint(&lift, "shoulder_pitch")),
            min(&reach, &joint(&reach, "shoulder_pitch")),
        );
        assert!(
            p_lift < p_reach - 15.0,
            "loc {loc}: shoulder pitch {p_lift} vs {p_reach}"
        );
        let (f_lift, f_reach) = (
            max(&lift, &joint(&lift, "hand_finger")),
            max(&reach, &joint(&reach, "hand_finger")),
        );
        assert!(
            f_lift > f_reach + 10.0,
            "loc {loc}: hand {f_lift} vs {f_reach}"
        );
        let (e_push, e_reach) = (
            min(&push, &joint(&push, "elbow")),
            min(&reach, &joint(&reach, "elbow")),
        );
        assert!(
            e_push < e_reach - 10.0,
            "loc {loc}: elbow {e_push} vs {e_reach}"
        );
    }
}

#[test]
fn a_seed_gives_the_same_bytes_and_another_seed_other_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let run = |out: &str, seed: &str| {
        ok(mtdata(
            &[
                "synth",
                "icub",
                "-o",
                out,
                "--verbs",
                "grasp",
                "--objects",
                "car",
                "--locations",
                "1",
                "--seed",
                seed,
            ],
            d,
        ));
        fs::read(
            d.join(out)
                .join("grasp-car-loc0-r0/right_arm/right_arm/data.log"),
        )
        .unwrap()
    };
    assert_eq!(run("a", "1"), run("b", "1"));
    assert_ne!(run("a2", "1"), run("c", "2"));
}

#[test]
fn bad_requests_are_clear_errors_that_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = mtdata(&["synth", "icub", "-o", "x", "--verbs", "fly"], d);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("\"fly\" is not a verb of the vocabulary; the verbs are: slide left"),
        "{err}"
    );
    assert!(!d.join("x").exists());
    // An existing folder with something in it is refused without --force
    // (an empty one counts as absent), and nothing is left behind.
    fs::create_dir(d.join("y")).unwrap();
    fs::write(d.join("y/notes.txt"), "mine").unwrap();
    let out = mtdata(
        &[
            "synth",
            "icub",
            "-o",
            "y",
            "--verbs",
            "lift",
            "--objects",
            "cup",
        ],
        d,
    );
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("already exists; replace it with --force"),
        "{err}"
    );
    assert_eq!(
        fs::read_dir(d).unwrap().count(),
        1,
        "something was left behind"
    );
    assert_eq!(fs::read_dir(d.join("y")).unwrap().count(), 1);
}

#[test]
fn ros_outputs_ingest_to_the_yarp_dataset() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let synth = |out: &str, format: &str| {
        let args = [
            "synth",
            "icub",
            "-o",
            out,
            "--verbs",
            "lift,point",
            "--objects",
            "cup",
            "--locations",
            "2",
            "--seed",
            "9",
            "--format",
            format,
        ];
        ok(mtdata(&args, d));
    };
    synth("y", "yarp");
    synth("r", "ros2-mcap");
    synth("b", "ros1");
    let layout = concat!(env!("CARGO_MANIFEST_DIR"), "/data/layouts/icub43-ros.toml");
    let mut sessions: Vec<String> = fs::read_dir(d.join("y"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .map(|p| p.display().to_string())
        .collect();
    sessions.sort();
    let bags: Vec<String> = sessions
        .iter()
        .map(|s| s.replace("/y/", "/r/") + ".mcap")
        .collect();
    let ingest = |inputs: &[String], extra: &[&str], out: &str| {
        let mut args: Vec<&str> = vec!["ingest"];
        args.extend(inputs.iter().map(String::as_str));
        args.extend_from_slice(extra);
        args.extend_from_slice(&["-o", out]);
        ok(mtdata(&args, d));
        Dataset::read(&d.join(out)).unwrap()
    };
    let yarp = ingest(&sessions, &[], "y.parquet");
    let native = ingest(&bags, &["--layout", layout], "native.parquet");
    // rosbags (a reader nobody here wrote) decodes the same file: the CDR is right.
    let python = ingest(
        &bags,
        &["--layout", layout, "--reader", "python"],
        "python.parquet",
    );
    assert_eq!(yarp.channels, native.channels);
    assert_eq!(yarp.sequences.len(), 4);
    for ((y, n), p) in yarp
        .sequences
        .iter()
        .zip(&native.sequences)
        .zip(&python.sequences)
    {
        assert_eq!(y.id, n.id);
        assert_eq!(y.stamp_ns, n.stamp_ns, "{}", y.id);
        assert_eq!(n.values, p.values, "{}", y.id);
        // yarp text keeps 6 decimals of a degree; MCAP keeps the f64.
        let worst = y
            .values
            .iter()
            .zip(&n.values)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-5, "{}: {worst}", y.id);
    }
}
