//! End to end on the real iCub-simulator recording in shared/fixtures: the
//! `mtdata` binary ingests it, and independent Python checkers (numpy.interp,
//! pyarrow, polars, pandas) verify the values and the schema.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::common::{mtdata_os as mtdata, show};

const FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/fixtures/yarp/icubsim-csl-bgm-testss021"
);

fn fixture() -> PathBuf {
    let path = PathBuf::from(FIXTURE);
    assert!(
        path.join("head/head/data.log").is_file(),
        "the fixture is missing: {}",
        path.display()
    );
    path
}

/// Ingests the fixture into `dir/x.parquet`, asserting success and 2 sequences.
fn ingest(dir: &Path) -> PathBuf {
    let out = dir.join("x.parquet");
    let fixture = fixture();
    let output = mtdata(&[
        "ingest".as_ref(),
        fixture.as_os_str(),
        "--command".as_ref(),
        "grasp the ball".as_ref(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert!(
        output.status.success(),
        "mtdata ingest failed\n{}",
        show(&output)
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.contains(": 2 sequences,"),
        "stdout does not report 2 sequences\n{}",
        show(&output)
    );
    assert!(out.is_file(), "no dataset written at {}", out.display());
    out
}

fn run_python(script: &str, args: &[&std::ffi::OsStr]) -> Output {
    crate::common::python_command()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg(script)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {} {script}: {e}", crate::common::python()))
}

#[test]
fn ingest_matches_numpy_interp() {
    let dir = tempfile::tempdir().unwrap();
    let out = ingest(dir.path());
    let fixture = fixture();
    let output = run_python(
        "tests/py/check_interp.py",
        &[out.as_os_str(), fixture.as_os_str()],
    );
    assert!(
        output.status.success(),
        "check_interp.py failed\n{}",
        show(&output)
    );
    println!("{}", String::from_utf8_lossy(&output.stdout));
}

#[test]
fn ingest_schema_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let out = ingest(dir.path());
    let output = run_python("tests/py/check_schema.py", &[out.as_os_str()]);
    assert!(
        output.status.success(),
        "check_schema.py failed\n{}",
        show(&output)
    );
    println!("{}", String::from_utf8_lossy(&output.stdout));
}

/// The checker can fail: one joint value nudged by 1e-6 degrees in a copy
/// (all else, metadata included, kept), and the failure names that column.
#[test]
fn check_interp_rejects_one_altered_value() {
    let dir = tempfile::tempdir().unwrap();
    let out = ingest(dir.path());
    let altered = dir.path().join("altered.parquet");
    let alter = r#"
import sys
import pyarrow as pa
import pyarrow.parquet as pq
src, dst = sys.argv[1], sys.argv[2]
# Keep the mtdata.* footer metadata (pyarrow does not carry it over by itself).
meta = {k: v for k, v in pq.ParquetFile(src).metadata.metadata.items() if k != b"ARROW:schema"}
t = pq.read_table(src).replace_schema_metadata(meta)
name = "left_arm.l_elbow"
i = t.schema.get_field_index(name)
v = t.column(name).to_pylist()
v[t.num_rows // 3] += 1e-6
t = t.set_column(i, t.schema.field(i), pa.array(v, pa.float64()))
pq.write_table(t, dst)
"#;
    let output = crate::common::python_command()
        .arg("-c")
        .arg(alter)
        .arg(&out)
        .arg(&altered)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "altering the copy failed\n{}",
        show(&output)
    );
    let fixture = fixture();
    let output = run_python(
        "tests/py/check_interp.py",
        &[altered.as_os_str(), fixture.as_os_str()],
    );
    assert_eq!(
        output.status.code(),
        Some(1),
        "check_interp.py must fail on an altered value\n{}",
        show(&output)
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("left_arm.l_elbow"),
        "the failure should name the altered column\n{}",
        show(&output)
    );
}

#[test]
fn inspect_lists_six_streams() {
    let fixture = fixture();
    let output = mtdata(&["inspect".as_ref(), fixture.as_os_str(), "--json".as_ref()]);
    assert!(
        output.status.success(),
        "mtdata inspect failed\n{}",
        show(&output)
    );
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let streams = json["streams"].as_array().unwrap();
    let mut rows: Vec<(&str, u64, &serde_json::Value)> = streams
        .iter()
        .map(|s| {
            (
                s["port"].as_str().unwrap(),
                s["samples"].as_u64().unwrap(),
                &s["width"],
            )
        })
        .collect();
    rows.sort_by_key(|r| r.0);
    let ports: Vec<&str> = rows.iter().map(|r| r.0).collect();
    assert_eq!(
        ports,
        [
            "/icubSim/cam/left",
            "/icubSim/head/state:o",
            "/icubSim/inertial",
            "/icubSim/left_arm/state:o",
            "/icubSim/right_arm/state:o",
            "/icubSim/torso/state:o",
        ]
    );
    let samples: Vec<u64> = rows.iter().map(|r| r.1).collect();
    assert_eq!(samples, [180, 1936, 743, 1908, 1912, 1895]);
    assert!(rows[0].2.is_null(), "cam/left width: {}", rows[0].2);
    let widths: Vec<Option<u64>> = rows.iter().map(|r| r.2.as_u64()).collect();
    assert_eq!(
        widths,
        [None, Some(6), Some(12), Some(16), Some(16), Some(3)]
    );
}

/// The sync report of the real recording, per sequence: the fixture's
/// disconnect splits it in two, and each part's figures are those of the
/// samples its steps were made from (so neither part shows the 12.9 s gap),
/// with the head's counter skips as dropped packets.
#[test]
fn inspect_dataset_prints_each_sequences_sync_report() {
    let tmp = tempfile::tempdir().unwrap();
    let dataset = ingest(tmp.path());
    let shown = mtdata(&["inspect".as_ref(), dataset.as_os_str()]);
    assert!(shown.status.success(), "{}", show(&shown));
    let text = String::from_utf8_lossy(&shown.stdout);
    assert!(text.contains("sync per sequence"), "{text}");
    let json = mtdata(&["inspect".as_ref(), dataset.as_os_str(), "--json".as_ref()]);
    let json: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    let sync = json["sync"].as_array().unwrap();
    let names: Vec<&str> = sync
        .iter()
        .map(|s| s["sequence"].as_str().unwrap())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    for seq in sync {
        let streams = seq["streams"].as_array().unwrap();
        assert_eq!(streams.len(), 4, "{seq}");
        for s in streams {
            let gap = s["largest_gap_s"].as_f64().unwrap();
            assert!(
                gap < 0.5,
                "{}: a gap of {gap} s inside a sequence",
                s["port"]
            );
            assert!(s["dropped_packets"].as_u64().is_some(), "{s}");
            assert!(s["pick_max_offset_ms"].is_null(), "{s}");
            let line = text
                .lines()
                .find(|l| {
                    l.starts_with(seq["sequence"].as_str().unwrap())
                        && l.contains(s["port"].as_str().unwrap())
                })
                .unwrap_or_else(|| panic!("no row for {} in\n{text}", s["port"]));
            let rate = format!("{:.1}", s["rate_hz"].as_f64().unwrap());
            assert!(line.contains(&rate), "{line} lacks {rate}");
        }
    }
    // The whole recording's figures include the disconnect; a part's do not.
    let head: f64 = sync
        .iter()
        .map(|s| s["streams"][0]["samples"].as_u64().unwrap() as f64)
        .sum();
    assert!(head < 1936.0, "{head} head samples in the parts");
}
