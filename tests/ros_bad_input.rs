#![allow(clippy::unwrap_used)]
//! Bad ROS input to `mtdata ingest`: each kind must fail with exit code 1 and
//! one `error: ...` line on stderr naming the file (and the topic where there
//! is one), never a Python traceback or a panic, and leave no output file.
//! The bags are written by the rosbags writers (`tests/py/make_bags.py`), then
//! one thing is broken.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const LAYOUT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/layouts/ros-example.toml");
const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/fixtures/ros");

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

/// Runs ingest of `input` with `layout` and extra args; returns the output and the output path.
fn ingest(dir: &Path, input: &Path, layout: &Path, extra: &[&str]) -> (Output, PathBuf) {
    let out = dir.join("out").join("x.parquet");
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_mtdata"))
        .arg("ingest")
        .arg(input)
        .arg("--layout")
        .arg(layout)
        .arg("-o")
        .arg(&out)
        .args(extra)
        .output()
        .unwrap();
    (output, out)
}

/// Asserts a clean failure whose one stderr line contains every `needle`.
fn fails_cleanly(output: &Output, out: &Path, needles: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(output.status.code(), Some(1), "stderr: {stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "want one error line, got:\n{stderr}");
    assert!(lines[0].starts_with("error: "), "{stderr}");
    crate::common::assert_short(lines[0]);
    for n in needles {
        assert!(lines[0].contains(n), "`{n}` missing from: {stderr}");
    }
    for bad in ["Traceback", "panicked", "\n  File "] {
        assert!(!stderr.contains(bad), "{stderr}");
    }
    let leftovers: Vec<_> = std::fs::read_dir(out.parent().unwrap()).unwrap().collect();
    assert!(
        leftovers.is_empty(),
        "files left in the output folder: {leftovers:?}"
    );
    stderr
}

fn layout_with(dir: &Path, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(LAYOUT).unwrap();
    assert!(text.contains(from));
    let path = dir.join("layout.toml");
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    path
}

fn cut(from: &Path, to: &Path, keep: f64) {
    let bytes = std::fs::read(from).unwrap();
    std::fs::write(to, &bytes[..(bytes.len() as f64 * keep) as usize]).unwrap();
}

#[test]
fn truncated_mcap_native_and_python() {
    let dir = bags();
    let cut_path = dir.path().join("cut.mcap");
    cut(&dir.path().join("mcap/rec/rec.mcap"), &cut_path, 0.6);
    let layout = PathBuf::from(LAYOUT);
    for reader in ["native", "python"] {
        let (output, out) = ingest(dir.path(), &cut_path, &layout, &["--reader", reader]);
        fails_cleanly(&output, &out, &["cut.mcap"]);
    }
}

#[test]
fn truncated_ros1_bag() {
    let dir = bags();
    let cut_path = dir.path().join("cut.bag");
    cut(&dir.path().join("bag/rec.bag"), &cut_path, 0.5);
    let (output, out) = ingest(dir.path(), &cut_path, Path::new(LAYOUT), &[]);
    fails_cleanly(&output, &out, &["cut.bag"]);
}

#[test]
fn corrupt_mcap_chunk_fails_its_crc() {
    let dir = bags();
    let path = dir.path().join("bad.mcap");
    let mut bytes = std::fs::read(dir.path().join("mcap/rec/rec.mcap")).unwrap();
    // Flip bytes well inside the data section (inside a chunk's records).
    let at = bytes.len() / 3;
    for b in &mut bytes[at..at + 16] {
        *b ^= 0x5a;
    }
    std::fs::write(&path, bytes).unwrap();
    let (output, out) = ingest(dir.path(), &path, Path::new(LAYOUT), &[]);
    fails_cleanly(&output, &out, &["bad.mcap"]);
}

#[test]
fn unknown_message_type_on_a_used_topic() {
    let dir = bags();
    let layout = layout_with(
        dir.path(),
        "ros_topic = \"/arm/joint_states\"",
        "ros_topic = \"/command\"",
    );
    for (input, reader) in [
        ("mcap/rec/rec.mcap", "native"),
        ("bag/rec.bag", "auto"),
        ("db3/rec", "auto"),
    ] {
        let (output, out) = ingest(
            dir.path(),
            &dir.path().join(input),
            &layout,
            &["--reader", reader],
        );
        fails_cleanly(
            &output,
            &out,
            &["topic /command", "std_msgs/msg/String", "sensor_msgs"],
        );
    }
    // A real ROS1 bag: turtlesim poses are not joint states.
    let layout = layout_with(
        dir.path(),
        "ros_topic = \"/arm/joint_states\"",
        "ros_topic = \"/turtle1/pose\"",
    );
    let bag = PathBuf::from(FIXTURES).join("rosbag.js/example-lz4.bag");
    let (output, out) = ingest(dir.path(), &bag, &layout, &[]);
    fails_cleanly(
        &output,
        &out,
        &[
            "topic /turtle1/pose",
            "turtlesim/msg/Pose",
            "example-lz4.bag",
        ],
    );
}

#[test]
fn topic_without_messages() {
    let dir = bags();
    let layout = layout_with(
        dir.path(),
        "ros_topic = \"/head/joint_states\"",
        "ros_topic = \"/idle/joint_states\"",
    );
    for (input, reader) in [
        ("mcap/rec/rec.mcap", "native"),
        ("mcap/rec/rec.mcap", "python"),
        ("bag/rec.bag", "auto"),
    ] {
        let (output, out) = ingest(
            dir.path(),
            &dir.path().join(input),
            &layout,
            &["--reader", reader],
        );
        fails_cleanly(&output, &out, &["topic /idle/joint_states", "no messages"]);
    }
}

#[test]
fn missing_topic_lists_the_topics() {
    let dir = bags();
    let layout = layout_with(
        dir.path(),
        "ros_topic = \"/head/joint_states\"",
        "ros_topic = \"/neck/joint_states\"",
    );
    for reader in ["native", "python"] {
        let (output, out) = ingest(
            dir.path(),
            &dir.path().join("mcap/rec/rec.mcap"),
            &layout,
            &["--reader", reader],
        );
        fails_cleanly(
            &output,
            &out,
            &[
                "topic /neck/joint_states",
                "no such topic",
                "/head/joint_states (sensor_msgs/msg/JointState)",
            ],
        );
    }
}

#[test]
fn missing_joint_lists_the_names() {
    let dir = bags();
    let layout = layout_with(
        dir.path(),
        "ros_joints = [\"pan\", \"tilt\"]",
        "ros_joints = [\"pan\", \"roll\"]",
    );
    for input in ["mcap/rec/rec.mcap", "db3/rec/rec.db3"] {
        let (output, out) = ingest(dir.path(), &dir.path().join(input), &layout, &[]);
        fails_cleanly(
            &output,
            &out,
            &["joint `roll`", "(pan, tilt)", "ros_joints"],
        );
    }
}

#[test]
fn metadata_yaml_disagrees_with_storage() {
    let dir = bags();
    let folder = dir.path().join("db3/rec");
    let meta = folder.join("metadata.yaml");
    let text = std::fs::read_to_string(&meta).unwrap();
    std::fs::write(
        &meta,
        text.replace("storage_identifier: sqlite3", "storage_identifier: mcap"),
    )
    .unwrap();
    let (output, out) = ingest(dir.path(), &folder, Path::new(LAYOUT), &[]);
    fails_cleanly(
        &output,
        &out,
        &[
            "metadata.yaml says storage_identifier mcap",
            "rec.db3",
            "db3/rec",
        ],
    );
    // A storage file metadata.yaml lists but the folder lacks.
    std::fs::write(&meta, text.replace("- rec.db3", "- other.db3")).unwrap();
    let (output, out) = ingest(dir.path(), &folder, Path::new(LAYOUT), &[]);
    fails_cleanly(&output, &out, &["other.db3", "db3/rec"]);
}

#[test]
fn empty_and_message_less_bags() {
    let dir = bags();
    let base = PathBuf::from(FIXTURES).join("rosbag.js");
    let (output, out) = ingest(
        dir.path(),
        &base.join("empty-file.bag"),
        Path::new(LAYOUT),
        &[],
    );
    fails_cleanly(&output, &out, &["empty", "empty-file.bag"]);
    let (output, out) = ingest(
        dir.path(),
        &base.join("no-messages.bag"),
        Path::new(LAYOUT),
        &[],
    );
    fails_cleanly(
        &output,
        &out,
        &["no such topic", "no topics", "no-messages.bag"],
    );
}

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

#[test]
fn storage_count_differs_from_metadata_yaml() {
    // metadata.yaml counts 90 arm messages; the storage holds 100.
    let dir = bags();
    for (folder, reader) in [
        ("db3/rec", "auto"),
        ("mcap/rec", "auto"),
        ("mcap/rec", "native"),
        ("mcap/rec", "python"),
    ] {
        let folder = dir.path().join(folder);
        let meta = folder.join("metadata.yaml");
        let text = std::fs::read_to_string(&meta).unwrap();
        let arm = "- message_count: 100\n    topic_metadata:\n      name: /arm/joint_states";
        assert!(text.contains(arm), "{text}");
        std::fs::write(&meta, text.replace(arm, &arm.replace("100", "90"))).unwrap();
        let (output, out) = ingest(
            dir.path(),
            &folder,
            Path::new(LAYOUT),
            &["--reader", reader],
        );
        fails_cleanly(
            &output,
            &out,
            &["topic /arm/joint_states", "100", "90", "metadata.yaml"],
        );
        let output = Command::new(env!("CARGO_BIN_EXE_mtdata"))
            .arg("inspect")
            .arg(&folder)
            .args(["--reader", reader])
            .output()
            .unwrap();
        fails_cleanly(
            &output,
            &out,
            &["topic /arm/joint_states", "100", "90", "metadata.yaml"],
        );
        std::fs::write(&meta, text).unwrap();
    }
}

#[test]
fn backwards_header_stamps_need_lenient() {
    // Arm message 20 carries message 18's header stamp: an error naming the
    // message, unless --lenient, which sorts (messages 19 and 20 move) and drops
    // the repeated stamp.
    let dir = bags();
    let back = dir.path().join("back.mcap");
    rewrite_mcap(
        &dir.path().join("mcap/rec/rec.mcap"),
        &back,
        &["--backwards", "/arm/joint_states:20"],
    );
    for reader in ["native", "python"] {
        let (output, out) = ingest(dir.path(), &back, Path::new(LAYOUT), &["--reader", reader]);
        fails_cleanly(
            &output,
            &out,
            &[
                "topic /arm/joint_states",
                "header stamps",
                "message 20",
                "--lenient",
            ],
        );
        let (output, out) = ingest(
            dir.path(),
            &back,
            Path::new(LAYOUT),
            &["--reader", reader, "--lenient"],
        );
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        let text = String::from_utf8_lossy(&output.stdout);
        assert!(
            text.contains("2 reordered; 1 sample dropped for a repeated stamp (the last is kept)"),
            "{text}"
        );
        std::fs::remove_file(out).unwrap();
    }
}

#[test]
fn mcap_errors_name_the_byte_where_reading_failed() {
    // The third top-level record gets a declared length of 2^50 bytes: the error
    // names the byte after its length field, not the file's length.
    let dir = bags();
    let mut bytes = std::fs::read(dir.path().join("mcap/rec/rec.mcap")).unwrap();
    let mut at = 8usize; // after the magic
    for _ in 0..2 {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap());
        at += 9 + len as usize;
    }
    bytes[at + 1..at + 9].copy_from_slice(&(1u64 << 50).to_le_bytes());
    let path = dir.path().join("long.mcap");
    std::fs::write(&path, &bytes).unwrap();
    let want = format!("byte {}", at + 9);
    let (output, out) = ingest(dir.path(), &path, Path::new(LAYOUT), &[]);
    fails_cleanly(&output, &out, &[&want, "long.mcap"]);
    let output = Command::new(env!("CARGO_BIN_EXE_mtdata"))
        .arg("inspect")
        .arg(&path)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains(&want), "{stderr}");
    assert!(
        !stderr.contains(&format!("byte {}", bytes.len())),
        "{stderr}"
    );
}

#[test]
fn message_errors_name_the_chunk_end() {
    // Arm message 5 cut to 12 bytes, in a file of one chunk: the error names the byte
    // where that chunk ends (found here by walking the top-level records), not the file's end.
    let dir = bags();
    let path = dir.path().join("short.mcap");
    rewrite_mcap(
        &dir.path().join("mcap/rec/rec.mcap"),
        &path,
        &["--truncate", "/arm/joint_states:5"],
    );
    let bytes = std::fs::read(&path).unwrap();
    let mut at = 8usize;
    let chunk_end = loop {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if bytes[at] == 0x06 {
            break at + 9 + len;
        }
        at += 9 + len;
    };
    assert!(chunk_end < bytes.len());
    let want = format!("before byte {chunk_end})");
    let (output, out) = ingest(
        dir.path(),
        &path,
        Path::new(LAYOUT),
        &["--reader", "native"],
    );
    fails_cleanly(
        &output,
        &out,
        &["topic /arm/joint_states", "message 5", &want],
    );
}
