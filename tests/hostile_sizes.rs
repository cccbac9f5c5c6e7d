#![allow(clippy::unwrap_used)]
//! Declared lengths larger than the bytes that remain, in real files made by
//! other people's tools and then corrupted at test time: each must be a
//! one-line error naming the file, exit code 1, even when memory is limited
//! as under a container limit (`ulimit -v`), never an abort, a hang or a
//! Python `MemoryError`. Unit tests in the crates cover the parsers' own
//! checks (CDR counts, safetensors headers, word2vec headers).

use std::path::{Path, PathBuf};
use std::process::Output;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/fixtures/ros");
const LAYOUT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/layouts/ros-example.toml");

/// Virtual memory for the limited runs, KiB: plenty for mtdata (and its
/// embedded Python), far below the 4 GB a flipped high length byte asks for.
const LIMIT_KIB: u64 = 2_000_000;

/// Runs `mtdata ARGS` with its address space limited to [`LIMIT_KIB`].
fn mtdata_limited(args: &[&Path]) -> Output {
    let mut script = format!("ulimit -v {LIMIT_KIB} && exec \"$0\"");
    for i in 0..args.len() {
        script.push_str(&format!(" \"${}\"", i + 1));
    }
    std::process::Command::new("sh")
        .arg("-c")
        .arg(script)
        .arg(env!("CARGO_BIN_EXE_mtdata"))
        .args(args)
        .output()
        .unwrap()
}

/// Asserts exit 1 with one `error:` line containing every needle.
fn fails_cleanly(output: &Output, needles: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(output.status.code(), Some(1), "stderr: {stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "want one error line, got:\n{stderr}");
    assert!(lines[0].starts_with("error: "), "{stderr}");
    crate::common::assert_short(lines[0]);
    for n in needles {
        assert!(lines[0].contains(n), "`{n}` missing from: {stderr}");
    }
    for bad in ["memory allocation", "MemoryError", "panicked", "Traceback"] {
        assert!(!stderr.contains(bad), "{stderr}");
    }
    stderr
}

/// (offset, opcode, length) of each top-level MCAP record after the magic.
fn mcap_records(bytes: &[u8]) -> Vec<(usize, u8, u64)> {
    let mut out = Vec::new();
    let mut at = 8;
    while at + 9 <= bytes.len() {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap());
        out.push((at, bytes[at], len));
        at += 9 + len as usize;
    }
    out
}

/// A copy of the rosbag2 talker MCAP in a temporary folder.
fn talker() -> (tempfile::TempDir, PathBuf, Vec<u8>) {
    let dir = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(Path::new(FIXTURES).join("rosbag2/mcap_talker/talker.mcap")).unwrap();
    let path = dir.path().join("talker.mcap");
    std::fs::write(&path, &bytes).unwrap();
    (dir, path, bytes)
}

fn ingest_args(input: &Path, out: &Path) -> Vec<PathBuf> {
    [
        "ingest".as_ref(),
        input,
        "--layout".as_ref(),
        LAYOUT.as_ref(),
        "-o".as_ref(),
        out,
    ]
    .iter()
    .map(|p| p.to_path_buf())
    .collect()
}

fn run_limited(args: &[PathBuf]) -> Output {
    let refs: Vec<&Path> = args.iter().map(PathBuf::as_path).collect();
    mtdata_limited(&refs)
}

#[test]
fn a_flipped_channel_topic_length_is_an_error_under_a_memory_limit() {
    // Failure #6 of issue 14: the high byte of the first Channel record's
    // topic length flipped made the `mcap` crate reserve 4 GB (exit 134
    // under a memory limit, "memory allocation of 4278190087 bytes failed").
    let (dir, good, mut bytes) = talker();
    let output = mtdata_limited(&["inspect".as_ref(), &good]);
    assert!(
        output.status.success(),
        "the limit is too tight for the good file: {output:?}"
    );

    let (at, _, _) = *mcap_records(&bytes)
        .iter()
        .find(|(_, op, _)| *op == 0x04)
        .unwrap();
    let topic_len = at + 9 + 4; // opcode, length, id u16, schema_id u16
    bytes[topic_len + 3] ^= 0xff;
    let bad = dir.path().join("bad.mcap");
    std::fs::write(&bad, &bytes).unwrap();

    let output = mtdata_limited(&["inspect".as_ref(), &bad]);
    fails_cleanly(&output, &["Channel record", "`topic`", "bad.mcap"]);

    let out = dir.path().join("out.parquet");
    let output = run_limited(&ingest_args(&bad, &out));
    fails_cleanly(&output, &["Channel record", "`topic`", "bad.mcap"]);
    assert!(!out.exists());
}

#[test]
fn an_mcap_record_longer_than_the_file_is_an_error_before_reading_it() {
    // A top-level record declaring 60 MiB in a 13 kB file: the reader's
    // buffer used to grow to the declared size before end of file.
    let (dir, _, mut bytes) = talker();
    let (at, _, _) = *mcap_records(&bytes)
        .iter()
        .find(|(_, op, _)| *op == 0x03)
        .unwrap();
    bytes[at + 1..at + 9].copy_from_slice(&(60u64 << 20).to_le_bytes());
    let bad = dir.path().join("long.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    let output = mtdata_limited(&["inspect".as_ref(), &bad]);
    fails_cleanly(
        &output,
        &[
            "more bytes for the record it is in, but the file has only",
            "long.mcap",
        ],
    );
}

#[test]
fn a_record_longer_than_its_chunk_is_an_error() {
    // The rosbags writer's MCAP: uncompressed chunks without CRCs. The first
    // message's length set past its chunk made the mcap crate's reader
    // subtract past zero: a panic in debug builds, and in release a wrapped
    // size that read the records after the chunk as if inside it.
    let (dir, _) = ros1_bag();
    let mut bytes = std::fs::read(dir.path().join("mcap/rec/rec.mcap")).unwrap();
    let (chunk, _, _) = *mcap_records(&bytes)
        .iter()
        .find(|(_, op, _)| *op == 0x06)
        .unwrap();
    let body = chunk + 9;
    let compression_len = u32::from_le_bytes(bytes[body + 28..body + 32].try_into().unwrap());
    let records = body + 32 + compression_len as usize + 8;
    let inner = mcap_records(&[&[0u8; 8][..], &bytes[records..]].concat());
    let (message, _, _) = *inner.iter().find(|(_, op, _)| *op == 0x05).unwrap();
    let len_at = records + message - 8 + 1;
    bytes[len_at + 3] = 0x01;
    let bad = dir.path().join("inner.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    let output = mtdata_limited(&["inspect".as_ref(), &bad]);
    fails_cleanly(&output, &["inside a chunk", "opcode 0x05", "inner.mcap"]);
}

/// A ROS1 bag written by the rosbags writer (`tests/py/make_bags.py`).
fn ros1_bag() -> (tempfile::TempDir, Vec<u8>) {
    let dir = tempfile::tempdir().unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/make_bags.py");
    let out = crate::common::python_command()
        .arg(script)
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "make_bags.py failed (install tests/requirements.txt):\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(dir.path().join("bag/rec.bag")).unwrap();
    (dir, bytes)
}

/// (offset, header length, data length) of each ROS1 bag record.
fn bag_records(bytes: &[u8]) -> Vec<(usize, usize, usize)> {
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap()) as usize;
    let mut out = Vec::new();
    let mut at = 13;
    while at < bytes.len() {
        let header = u32_at(at);
        let data = u32_at(at + 4 + header);
        out.push((at, header, data));
        at += 8 + header + data;
    }
    out
}

#[test]
fn corrupt_ros1_bag_record_lengths_are_errors_not_memory_errors() {
    // Found with rosbags 0.10: each of these lengths set to ~4 GB gave
    // "rosbags cannot read it (MemoryError: )" under a memory limit, and
    // "Header could not be read" or a bare AssertionError without one.
    let (dir, bytes) = ros1_bag();
    let records = bag_records(&bytes);
    assert!(records.len() >= 4, "{records:?}");
    let (chunk, chunk_header, _) = records[1];
    let cases = [
        ("bag-header-length", records[0].0),
        ("chunk-data-length", chunk + 4 + chunk_header),
        ("chunk-header-length", chunk),
        ("index-data-length", records[2].0 + 4 + records[2].1),
    ];
    for (name, length_at) in cases {
        let mut bad = bytes.clone();
        bad[length_at..length_at + 4].copy_from_slice(&0xffff_fff0u32.to_le_bytes());
        let path = dir.path().join(format!("{name}.bag"));
        std::fs::write(&path, &bad).unwrap();
        let output = mtdata_limited(&["inspect".as_ref(), &path]);
        fails_cleanly(
            &output,
            &[
                "4294967280-byte",
                "the file has only",
                &format!("{name}.bag"),
            ],
        );
        let out = dir.path().join("out.parquet");
        let output = run_limited(&ingest_args(&path, &out));
        fails_cleanly(&output, &["4294967280-byte", &format!("{name}.bag")]);
        assert!(!out.exists());
    }
}

#[test]
fn log_times_past_i64_do_not_overflow_inspect() {
    // Found by the mcap fuzz target: log times 2^63 - 1 and 2^63 (as i64,
    // the most and the least) overflowed the interval in rate_hz, a panic.
    // The file is written by the `mcap` Python package's writer.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("late.mcap");
    let script = r#"
import sys
from mcap.writer import Writer
with open(sys.argv[1], 'wb') as f:
    w = Writer(f)
    w.start()
    s = w.register_schema(name='std_msgs/msg/String', encoding='ros2msg', data=b'string data\n')
    c = w.register_channel(topic='/command', message_encoding='cdr', schema_id=s)
    msg = b'\x00\x01\x00\x00' + (5).to_bytes(4, 'little') + b'lift\x00'
    for t in (2**63 - 1, 2**63):
        w.add_message(channel_id=c, log_time=t, publish_time=t, data=msg)
    w.finish()
"#;
    let out = crate::common::python_command()
        .args(["-c", script])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let output = mtdata_limited(&["inspect".as_ref(), &path]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(output.status.success(), "{stderr}");
}
