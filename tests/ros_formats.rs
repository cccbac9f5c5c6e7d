#![allow(clippy::unwrap_used)]
//! ROS ingest end to end: one recording written by the rosbags writers
//! (`tests/py/make_bags.py`) as a ROS1 .bag, a ROS2 sqlite3 folder, a single
//! .db3, a ROS2 mcap folder and plain .mcap files (uncompressed, zstd, and an
//! lz4 copy made here with the mcap crate) must give identical datasets, and
//! the native MCAP reader must equal the rosbags bridge value for value.
//! Then the real bags in ../shared/fixtures/ros are inspected and ingested.

use std::path::{Path, PathBuf};

use mtdata_dataset::dataset::Dataset;
use mtdata_ingest::ros::{self, BagRequest, ReaderChoice};

use crate::common::{mtdata_os as mtdata, show};

const LAYOUT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/layouts/ros-example.toml");
const FIXTURE_LAYOUT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/layouts/ros-fixture.toml");
const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/fixtures/ros");

/// Writes the test recording in every format into a temporary folder.
fn bags() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/make_bags.py");
    let out = crate::common::python_command()
        .arg(script)
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "make_bags.py failed (install the test requirements: python3 -m pip install -r tests/requirements.txt):\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

fn ingest(input: &Path, out: &Path, extra: &[&str]) -> Dataset {
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "ingest".as_ref(),
        input.as_os_str(),
        "--layout".as_ref(),
        LAYOUT.as_ref(),
        "-o".as_ref(),
        out.as_os_str(),
        // The tests write each reader's output to the same path in turn.
        "--force".as_ref(),
    ];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    let output = mtdata(&args);
    assert!(
        output.status.success(),
        "ingest of {} failed\n{}",
        input.display(),
        show(&output)
    );
    Dataset::read(out).unwrap()
}

/// Re-chunks an MCAP file with lz4 compression (a plain MCAP, not a bag folder).
fn lz4_copy(from: &Path, to: &Path) {
    let bytes = std::fs::read(from).unwrap();
    let file = std::io::BufWriter::new(std::fs::File::create(to).unwrap());
    let mut writer = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Lz4))
        .chunk_size(Some(4096))
        .create(file)
        .unwrap();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        // write() adds the message's channel and schema on first sight.
        writer.write(&message.unwrap()).unwrap();
    }
    writer.finish().unwrap();
}

/// Everything but `mtdata.sources` (paths and reader names differ by design).
fn comparable(
    d: &Dataset,
) -> (
    Vec<String>,
    Vec<mtdata_dataset::dataset::Sequence>,
    mtdata_dataset::meta::Meta,
) {
    let meta = mtdata_dataset::meta::Meta {
        sources: None,
        ..d.meta.clone()
    };
    (d.channels.clone(), d.sequences.clone(), meta)
}

#[test]
fn every_format_gives_the_same_dataset() {
    let dir = bags();
    let root = dir.path();
    let lz4 = root.join("lz4");
    std::fs::create_dir_all(&lz4).unwrap();
    lz4_copy(&root.join("mcap/rec/rec.mcap"), &lz4.join("rec.mcap"));
    let inputs: Vec<(PathBuf, &[&str])> = vec![
        (root.join("bag/rec.bag"), &[]),
        (root.join("db3/rec"), &[]),
        (root.join("db3/rec/rec.db3"), &[]),
        (root.join("mcap/rec"), &[]),
        (root.join("mcap/rec/rec.mcap"), &[]),
        (root.join("mcap/rec/rec.mcap"), &["--reader", "python"]),
        (root.join("mcap/rec"), &["--reader", "native"]),
        (root.join("zstd/rec/rec.mcap"), &[]),
        (lz4.join("rec.mcap"), &[]),
    ];
    let first = ingest(&inputs[0].0, &root.join("0.parquet"), inputs[0].1);
    // By hand: 20 Hz from the latest first header stamp (head, t0 + 2 ms) to the
    // earliest last one (head, t0 + 5 ms + 59 * 33.33 ms - 3 ms): 40 steps.
    assert_eq!(first.sequences.len(), 1);
    let seq = &first.sequences[0];
    assert_eq!(seq.id, "rec");
    assert_eq!(seq.len(), 40);
    assert_eq!(seq.command.as_deref(), Some("lift the ball"));
    assert_eq!(
        first.channels[2..],
        [
            "arm.shoulder",
            "arm.elbow",
            "arm.wrist",
            "head.yaw",
            "head.pitch"
        ]
    );
    // Step 0 lands on no arm sample; the verb/noun are Table III's lift and ball.
    assert_eq!(&seq.values[..2], &[0.8, 0.2]);
    for (k, (input, extra)) in inputs.iter().enumerate().skip(1) {
        let other = ingest(input, &root.join(format!("{k}.parquet")), extra);
        assert!(
            comparable(&other) == comparable(&first),
            "{} {extra:?} differs from the ROS1 bag",
            input.display()
        );
    }
}

#[test]
fn native_mcap_equals_rosbags_value_for_value() {
    let dir = bags();
    let request = BagRequest {
        joint_topics: vec!["/arm/joint_states".into(), "/head/joint_states".into()],
        string_topics: vec!["/command".into()],
        image_topics: Vec::new(),
    };
    // In this process, as in mtdata's: the rosbags bridge reads for ingest.
    mtdata_bridge::install();
    for file in ["mcap/rec/rec.mcap", "zstd/rec/rec.mcap"] {
        let path = dir.path().join(file);
        let mut native = ros::read(&path, &request, ReaderChoice::Native).unwrap();
        let mut python = ros::read(&path, &request, ReaderChoice::Python).unwrap();
        assert!(native.reader.starts_with("native"), "{}", native.reader);
        assert!(python.reader.starts_with("rosbags"), "{}", python.reader);
        assert_eq!(native.joints[0].len(), 100);
        assert_eq!(native.joints[1].len(), 60);
        assert_eq!(native.strings[0].texts, ["lift the ball", "push the car"]);
        native.reader.clear();
        python.reader.clear();
        assert_eq!(native, python, "{file}");
    }
}

#[test]
fn command_nearest_the_start_and_log_stamps() {
    let dir = bags();
    let layout = std::fs::read_to_string(LAYOUT)
        .unwrap()
        .replace("ros_pick = \"first\"", "ros_pick = \"nearest\"");
    let layout_path = dir.path().join("nearest.toml");
    std::fs::write(&layout_path, layout).unwrap();
    let input = dir.path().join("mcap/rec/rec.mcap");
    let out = dir.path().join("n.parquet");
    // The sequence starts at t0 + 5 ms: "lift the ball" (t0 - 1 ms) is nearer
    // than "push the car" (t0 + 1.5 s).
    let output = mtdata(&[
        "ingest".as_ref(),
        input.as_os_str(),
        "--layout".as_ref(),
        layout_path.as_os_str(),
        "--stamp".as_ref(),
        "log".as_ref(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert!(output.status.success(), "{}", show(&output));
    let d = Dataset::read(&out).unwrap();
    assert_eq!(d.sequences[0].command.as_deref(), Some("lift the ball"));
    // Log stamps are 3 ms after the header stamps: the first step is the head's first log time.
    assert_eq!(d.sequences[0].stamp_ns[0], 1_700_000_000_005_000_000);
}

#[test]
fn shared_fixtures_inspect_and_ingest() {
    let base = PathBuf::from(FIXTURES);
    assert!(
        base.join("rosbags-rs/test_bag_mcap").is_dir(),
        "fixtures missing: {}",
        base.display()
    );
    for (input, reader) in [
        ("rosbags-rs/test_bag_mcap/test_bag_mcap.mcap", "native"),
        ("rosbags-rs/test_bag_mcap/test_bag_mcap.mcap", "python"),
        ("rosbags-rs/test_bag_mcap", "auto"),
        ("rosbags-rs/test_bag_sqlite3", "auto"),
        ("rosbags-rs/test_bag_sqlite3/test_bag_sqlite3.db3", "auto"),
    ] {
        let path = base.join(input);
        let output = mtdata(&[
            "inspect".as_ref(),
            path.as_os_str(),
            "--reader".as_ref(),
            reader.as_ref(),
        ]);
        assert!(output.status.success(), "{}", show(&output));
        let text = String::from_utf8_lossy(&output.stdout);
        let line = text
            .lines()
            .find(|l| l.starts_with("/test/sensor_msgs/joint_state "))
            .unwrap();
        assert!(
            line.contains("sensor_msgs/msg/JointState") && line.contains("joint1, joint2, joint3"),
            "{line}"
        );
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("f.parquet");
        let output = mtdata(&[
            "ingest".as_ref(),
            path.as_os_str(),
            "--layout".as_ref(),
            FIXTURE_LAYOUT.as_ref(),
            "--reader".as_ref(),
            reader.as_ref(),
            "-o".as_ref(),
            out.as_os_str(),
        ]);
        assert!(output.status.success(), "{}", show(&output));
        let d = Dataset::read(&out).unwrap();
        // Both messages hold joint1..3 = 0.1, 0.2, 0.3: every step interpolates to that.
        let seq = &d.sequences[0];
        assert_eq!(seq.len(), 3, "58 ms of header stamps at 50 Hz");
        for row in seq.values.chunks(3) {
            assert_eq!(row, [0.1, 0.2, 0.3]);
        }
    }
    let lz4 = base.join("rosbag.js/example-lz4.bag");
    for bag in [&lz4, &base.join("rosbag.js/example-bz2.bag")] {
        let output = mtdata(&["inspect".as_ref(), bag.as_os_str()]);
        assert!(output.status.success(), "{}", show(&output));
        let text = String::from_utf8_lossy(&output.stdout);
        assert!(
            text.contains("/turtle1/pose")
                && text.contains("turtlesim/msg/Pose")
                && text.contains("1344"),
            "{text}"
        );
    }
    let output = mtdata(&[
        "inspect".as_ref(),
        base.join("rosbag.js/no-messages.bag").as_os_str(),
    ]);
    assert!(output.status.success(), "{}", show(&output));
    assert!(String::from_utf8_lossy(&output.stdout).contains("(no topics)"));
}

#[test]
fn doctor_reports_rosbags_usable() {
    let output = mtdata(&["doctor".as_ref()]);
    assert!(output.status.success(), "{}", show(&output));
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(text.contains("embedded Python: 3."), "{text}");
    assert!(
        text.lines()
            .any(|l| l.starts_with("rosbags: ") && l.ends_with(": usable")),
        "{text}"
    );
    let output = mtdata(&["doctor".as_ref(), "--json".as_ref()]);
    assert!(output.status.success(), "{}", show(&output));
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(json["rosbags_usable"], true, "{json}");
    assert!(
        json["version"].as_str().unwrap().starts_with("3."),
        "{json}"
    );
    assert!(json["fix"].is_null(), "{json}");
}

/// Runs tests/py/rewrite_mcap.py FROM TO ARGS (the `mcap` package's writer).
fn rewrite_mcap(from: &Path, to: &Path, args: &[&str]) {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/rewrite_mcap.py");
    let out = crate::common::python_command()
        .arg(script)
        .arg(from)
        .arg(to)
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "rewrite_mcap.py failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `mtdata inspect PATH --json --reader READER`: topic -> (count, duration_s).
fn inspect_json(path: &Path, reader: &str) -> Vec<(String, u64, f64)> {
    let output = mtdata(&[
        "inspect".as_ref(),
        path.as_os_str(),
        "--json".as_ref(),
        "--reader".as_ref(),
        reader.as_ref(),
    ]);
    assert!(output.status.success(), "{}", show(&output));
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    json["topics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            (
                t["topic"].as_str().unwrap().to_string(),
                t["count"].as_u64().unwrap(),
                t["duration_s"].as_f64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn messages_out_of_log_time_order_are_read_in_order() {
    // The same recording written in blocks of 7 messages, each block backwards,
    // in 1 KiB chunks: the MCAP spec allows it, and the readers must sort by log time.
    let dir = bags();
    let ordered = dir.path().join("mcap/rec/rec.mcap");
    // Named rec.mcap as well: the sequence id is the file's stem.
    std::fs::create_dir_all(dir.path().join("unordered")).unwrap();
    let unordered = dir.path().join("unordered/rec.mcap");
    rewrite_mcap(&ordered, &unordered, &["--reverse-blocks", "7"]);
    let want = inspect_json(&ordered, "native");
    for reader in ["native", "python"] {
        let got = inspect_json(&unordered, reader);
        assert_eq!(got.len(), want.len(), "{reader}: {got:?}");
        for (g, w) in got.iter().zip(&want) {
            assert_eq!((&g.0, g.1), (&w.0, w.1), "{reader}");
            assert!((g.2 - w.2).abs() < 1e-9, "{reader}: {g:?} vs {w:?}");
        }
    }
    let first = ingest(&ordered, &dir.path().join("o.parquet"), &[]);
    for extra in [&["--reader", "native"][..], &["--reader", "python"][..]] {
        let other = ingest(&unordered, &dir.path().join("u.parquet"), extra);
        assert!(comparable(&other) == comparable(&first), "{extra:?}");
    }
}

#[test]
fn qos_text_that_differs_from_the_storage_loses_nothing() {
    // As in ros2 bag's own talker bags: metadata.yaml's offered_qos_profiles is
    // not the text the storage holds. Topics pair by name and type.
    let dir = bags();
    let qos = concat!(
        r#""- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n"#,
        r#"    sec: 0\n    nsec: 0\n  lifespan:\n    sec: 0\n    nsec: 0\n  liveliness: 1\n"#,
        r#"  liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n"#,
        r#"  avoid_ros_namespace_conventions: false""#
    );
    for folder in ["db3/rec", "mcap/rec"] {
        let meta = dir.path().join(folder).join("metadata.yaml");
        let text = std::fs::read_to_string(&meta).unwrap();
        assert!(text.contains("offered_qos_profiles: []"), "{text}");
        std::fs::write(
            &meta,
            text.replace(
                "offered_qos_profiles: []",
                &format!("offered_qos_profiles: {qos}"),
            ),
        )
        .unwrap();
    }
    let first = ingest(
        &dir.path().join("bag/rec.bag"),
        &dir.path().join("b.parquet"),
        &[],
    );
    for (folder, reader) in [
        ("db3/rec", "auto"),
        ("mcap/rec", "auto"),
        ("mcap/rec", "native"),
        ("mcap/rec", "python"),
    ] {
        let path = dir.path().join(folder);
        let counts: Vec<(String, u64)> = inspect_json(&path, reader)
            .into_iter()
            .map(|(t, c, _)| (t, c))
            .collect();
        assert!(
            counts.contains(&("/arm/joint_states".to_string(), 100)),
            "{folder} {reader}: {counts:?}"
        );
        let other = ingest(&path, &dir.path().join("q.parquet"), &["--reader", reader]);
        assert!(
            comparable(&other) == comparable(&first),
            "{folder} {reader}"
        );
    }
}

#[test]
fn equal_header_stamps_keep_the_last_and_are_counted() {
    // Four arm messages published twice with the same header stamp (the copy's
    // positions + 0.5): no error, the copy is kept, and 4 drops are reported.
    let dir = bags();
    let dup = dir.path().join("dup.mcap");
    rewrite_mcap(
        &dir.path().join("mcap/rec/rec.mcap"),
        &dup,
        &["--duplicate", "/arm/joint_states:10,30,50,70"],
    );
    for reader in ["native", "python"] {
        let out = dir.path().join(format!("{reader}.parquet"));
        let output = mtdata(&[
            "ingest".as_ref(),
            dup.as_os_str(),
            "--layout".as_ref(),
            LAYOUT.as_ref(),
            "--reader".as_ref(),
            reader.as_ref(),
            "-o".as_ref(),
            out.as_os_str(),
        ]);
        assert!(output.status.success(), "{}", show(&output));
        let text = String::from_utf8_lossy(&output.stdout);
        assert!(
            text.contains("stream arm <- /arm/joint_states: 100 samples")
                && text.contains("4 samples dropped for repeated stamps"),
            "{text}"
        );
        let d = Dataset::read(&out).unwrap();
        let sources = d.meta.sources.clone().unwrap();
        let arm = &sources[0]["streams"][0];
        assert_eq!(arm["port"], "/arm/joint_states");
        assert_eq!(arm["duplicates_dropped"], 4, "{arm}");
    }
    // The kept one is the last: message 10's stamp carries the copy's positions.
    let request = BagRequest {
        joint_topics: vec!["/arm/joint_states".into()],
        string_topics: vec![],
        image_topics: Vec::new(),
    };
    let wanted: Vec<String> = vec!["wrist".into()];
    let original = ros::read(
        &dir.path().join("mcap/rec/rec.mcap"),
        &request,
        ReaderChoice::Native,
    )
    .unwrap();
    let doubled = ros::read(&dup, &request, ReaderChoice::Native).unwrap();
    assert_eq!(doubled.joints[0].len(), 104);
    let path = dup.as_path();
    let a = original.joints[0]
        .select_counted(&wanted, Default::default(), false, path)
        .unwrap();
    let b = doubled.joints[0]
        .select_counted(&wanted, Default::default(), false, path)
        .unwrap();
    assert_eq!(b.duplicates_dropped, 4);
    assert_eq!(a.stream.stamp_ns, b.stream.stamp_ns);
    for k in [10, 30, 50, 70] {
        assert!(
            (b.stream.values[k] - a.stream.values[k] - 0.5).abs() < 1e-12,
            "{k}"
        );
    }
    assert_eq!(a.stream.values[11], b.stream.values[11]);
}
