#![allow(clippy::unwrap_used)]
//! Every ROS recording in ../shared/fixtures/ros (made by ros2 bag, rosbag2's
//! tests, rosbags-rs and rosbag.js, none by mtdata): the messages per topic
//! that `mtdata inspect --json` reports, with each reader, must equal what
//! the storage holds, counted here without mtdata by `tests/py/count_ros.py`
//! (sqlite3 for .db3, the `mcap` package for .mcap, rosbags for ROS1 .bag).
//! Then the ways a bag folder can be given wrongly.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::common::{fails, mtdata_os as mtdata, show};

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/fixtures/ros");
const LAYOUT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/layouts/ros-example.toml");

fn fixture(rel: &str) -> PathBuf {
    let path = Path::new(FIXTURES).join(rel);
    assert!(path.exists(), "fixture missing: {}", path.display());
    path
}

/// Messages per topic in the storage, counted by tests/py/count_ros.py.
fn storage_counts(path: &Path) -> BTreeMap<String, u64> {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/count_ros.py");
    let out = crate::common::python_command()
        .arg(script)
        .arg(path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "count_ros.py {} failed (install the test requirements: python3 -m pip install -r tests/requirements.txt):\n{}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The rows of `mtdata inspect PATH --json --reader READER`: (topic, count).
/// `inspect_once`, remembered per (fixture, reader): two tests read every
/// fixture with every reader, and each call through the rosbags bridge
/// starts Python, so they share the runs instead of doing them twice.
fn inspect_rows(path: &Path, reader: &str) -> Vec<(String, u64)> {
    type Seen = std::collections::HashMap<(std::path::PathBuf, String), Vec<(String, u64)>>;
    static SEEN: std::sync::Mutex<Option<Seen>> = std::sync::Mutex::new(None);
    // Held while inspecting, so the other test waits for the rows rather
    // than inspecting the same fixture beside it.
    let mut seen = SEEN.lock().unwrap_or_else(|e| e.into_inner());
    seen.get_or_insert_with(Seen::new)
        .entry((path.to_path_buf(), reader.to_owned()))
        .or_insert_with(|| inspect_once(path, reader))
        .clone()
}

fn inspect_once(path: &Path, reader: &str) -> Vec<(String, u64)> {
    let output = mtdata(&[
        "inspect".as_ref(),
        path.as_os_str(),
        "--json".as_ref(),
        "--reader".as_ref(),
        reader.as_ref(),
    ]);
    assert!(
        output.status.success(),
        "inspect {} --reader {reader}\n{}",
        path.display(),
        show(&output)
    );
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    json["topics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            (
                t["topic"].as_str().unwrap().to_string(),
                t["count"].as_u64().unwrap(),
            )
        })
        .collect()
}

/// Each fixture with the readers that must read it. `auto` reads MCAP
/// (files and bag folders) natively and the rest with rosbags.
const CASES: &[(&str, &[&str])] = &[
    ("rosbag2/mcap_talker", &["auto", "native", "python"]),
    ("rosbag2/mcap_talker/talker.mcap", &["auto", "python"]),
    ("rosbag2/sqlite3_talker", &["auto"]),
    ("rosbag2/sqlite3_talker/talker.db3", &["auto"]),
    ("rosbag2/mcap_convert_a", &["auto", "native", "python"]),
    (
        "rosbag2/mcap_convert_a/rewriter_a_0.mcap",
        &["auto", "python"],
    ),
    ("rosbag2/mcap_convert_b", &["auto", "native", "python"]),
    (
        "rosbag2/mcap_convert_b/rewriter_b_0.mcap",
        &["auto", "python"],
    ),
    ("rosbag2/sqlite3_convert_b", &["auto"]),
    ("rosbag2/sqlite3_convert_b/rewriter_b_0.db3", &["auto"]),
    ("rosbag2/mcap_cdr_test", &["auto", "native", "python"]),
    ("rosbag2/mcap_cdr_test/cdr_test_0.mcap", &["auto", "python"]),
    ("rosbag2/sqlite3_cdr_test", &["auto"]),
    ("rosbag2/sqlite3_cdr_test/cdr_test_0.db3", &["auto"]),
    // rosbags cannot parse the srv schemas of these (see service_schemas_read_natively).
    (
        "rosbag2/mcap_bag_with_topics_and_service_events",
        &["auto", "native"],
    ),
    (
        "rosbag2/mcap_bag_with_topics_and_service_events/bag_with_topics_and_service_events.mcap",
        &["auto"],
    ),
    ("rosbag2/only_services.mcap", &["auto"]),
    (
        "rosbag2/mcap_multiple_files_no_metadata/multiple_files_0.mcap",
        &["auto", "python"],
    ),
    (
        "rosbag2/mcap_multiple_files_no_metadata/multiple_files_1.mcap",
        &["auto", "python"],
    ),
    (
        "rosbag2/mcap_multiple_files_no_metadata/multiple_files_2.mcap",
        &["auto", "python"],
    ),
    ("rosbags-rs/test_bag_mcap", &["auto", "native", "python"]),
    (
        "rosbags-rs/test_bag_mcap/test_bag_mcap.mcap",
        &["auto", "python"],
    ),
    ("rosbags-rs/test_bag_sqlite3", &["auto"]),
    (
        "rosbags-rs/test_bag_sqlite3/test_bag_sqlite3.db3",
        &["auto"],
    ),
    ("rosbag.js/example.bag", &["auto"]),
    ("rosbag.js/example-lz4.bag", &["auto"]),
    ("rosbag.js/example-bz2.bag", &["auto"]),
    ("rosbag.js/no-messages.bag", &["auto"]),
];

#[test]
fn every_count_matches_the_storage() {
    let mut wrong = Vec::new();
    for (rel, readers) in CASES {
        let path = fixture(rel);
        let want = storage_counts(&path);
        for reader in *readers {
            let mut got: BTreeMap<String, u64> = BTreeMap::new();
            for (topic, count) in inspect_rows(&path, reader) {
                *got.entry(topic).or_default() += count;
            }
            if got != want {
                wrong.push(format!(
                    "{rel} --reader {reader}: mtdata {got:?}, storage {want:?}"
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn one_row_per_topic() {
    // example.bag has three /rosout connections and two /tf ones (fixture README).
    for (rel, readers) in CASES {
        let path = fixture(rel);
        for reader in *readers {
            let rows = inspect_rows(&path, reader);
            let mut topics: Vec<&str> = rows.iter().map(|(t, _)| t.as_str()).collect();
            topics.dedup();
            assert_eq!(
                topics.len(),
                rows.len(),
                "{rel} --reader {reader}: {rows:?}"
            );
        }
    }
    let rows = inspect_rows(&fixture("rosbag.js/example.bag"), "auto");
    let rosout: Vec<_> = rows.iter().filter(|(t, _)| t == "/rosout").collect();
    assert_eq!(rosout, [&("/rosout".to_string(), 10)]);
    // The text table too.
    let output = mtdata(&[
        "inspect".as_ref(),
        fixture("rosbag.js/example.bag").as_os_str(),
    ]);
    let text = String::from_utf8_lossy(&output.stdout).into_owned();
    assert_eq!(
        text.lines().filter(|l| l.starts_with("/rosout ")).count(),
        1,
        "{text}"
    );
}

#[test]
fn durations_are_first_to_last_log_time() {
    // The talker's metadata.yaml: starting at 1585866235112411371 ns, 4531096768 ns long
    // (its messages span that); every topic's duration lies within it and none is negative.
    for reader in ["auto", "native", "python"] {
        let output = mtdata(&[
            "inspect".as_ref(),
            fixture("rosbag2/mcap_talker").as_os_str(),
            "--json".as_ref(),
            "--reader".as_ref(),
            reader.as_ref(),
        ]);
        assert!(output.status.success(), "{}", show(&output));
        let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
        for t in json["topics"].as_array().unwrap() {
            let d = t["duration_s"].as_f64().unwrap();
            assert!((0.0..=4.531096768).contains(&d), "{reader}: {t}");
        }
    }
}

#[test]
fn service_schemas_read_natively() {
    // rosbags cannot parse the srv schemas of the service-event topics; the native
    // reader reads only the schemas it decodes, so the bag folder reads by default.
    let folder = fixture("rosbag2/mcap_bag_with_topics_and_service_events");
    let rows = inspect_rows(&folder, "auto");
    assert!(
        rows.contains(&("/test_service1/_service_event".to_string(), 4)),
        "{rows:?}"
    );
    // Asked for, rosbags still cannot: one short line that points at the native reader.
    let err = fails(mtdata(&[
        "inspect".as_ref(),
        folder.as_os_str(),
        "--reader".as_ref(),
        "python".as_ref(),
    ]));
    assert!(err.contains("--reader native") && err.len() < 500, "{err}");
}

#[test]
fn bag_folder_without_metadata_says_so() {
    let folder = fixture("rosbag2/mcap_multiple_files_no_metadata");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.parquet");
    for args in [
        vec!["inspect".as_ref(), folder.as_os_str()],
        vec![
            "ingest".as_ref(),
            folder.as_os_str(),
            "--layout".as_ref(),
            LAYOUT.as_ref(),
            "-o".as_ref(),
            out.as_os_str(),
        ],
    ] {
        let err = fails(mtdata(&args));
        for needle in [
            "no metadata.yaml",
            "multiple_files_0.mcap",
            "ros2 bag reindex",
            "mcap_multiple_files_no_metadata",
        ] {
            assert!(err.contains(needle), "`{needle}` missing: {err}");
        }
        assert!(!err.contains("port folders"), "{err}");
        assert!(!out.exists());
    }
}

#[test]
fn metadata_yaml_path_reads_its_folder() {
    for (folder, readers) in [
        ("rosbag2/mcap_talker", &["auto", "python"][..]),
        ("rosbag2/sqlite3_talker", &["auto"][..]),
    ] {
        let folder = fixture(folder);
        for reader in readers {
            assert_eq!(
                inspect_rows(&folder.join("metadata.yaml"), reader),
                inspect_rows(&folder, reader),
                "{}",
                folder.display()
            );
        }
    }
}

#[test]
fn split_bag_reads_every_file() {
    // The three files of rosbag2's reindex test, in a temporary folder with the
    // metadata.yaml that `ros2 bag reindex` would write (counts from count_ros.py).
    let from = fixture("rosbag2/mcap_multiple_files_no_metadata");
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("split");
    std::fs::create_dir(&folder).unwrap();
    let mut files = String::new();
    for k in 0..3 {
        let name = format!("multiple_files_{k}.mcap");
        std::fs::copy(from.join(&name), folder.join(&name)).unwrap();
        files.push_str(&format!("  - {name}\n"));
    }
    let want = storage_counts(&folder);
    assert_eq!(want.get("/chatter"), Some(&3177));
    let meta = format!(
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n  message_count: 3177\n  \
         duration:\n    nanoseconds: 6352112906\n  starting_time:\n    nanoseconds_since_epoch: 1616653333034080451\n  \
         relative_file_paths:\n{files}  \
         topics_with_message_count:\n    - topic_metadata:\n        name: /chatter\n        type: std_msgs/msg/String\n        \
         serialization_format: cdr\n        offered_qos_profiles: ''\n      message_count: 3177\n  compression_format: ''\n  compression_mode: ''\n"
    );
    std::fs::write(folder.join("metadata.yaml"), meta).unwrap();
    for reader in ["auto", "native", "python"] {
        assert_eq!(
            inspect_rows(&folder, reader),
            [("/chatter".to_string(), 3177)],
            "{reader}"
        );
    }
}
