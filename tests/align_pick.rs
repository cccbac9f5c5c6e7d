#![allow(clippy::unwrap_used)]
//! A layout group with `align = "nearest"` or `"previous"` is picked, not
//! interpolated, through the real binary on the shared iCub-simulator
//! recording: its inertial port joins the icub43 layout as a picked group.
//! `tests/py/check_pick.py` decides each step's sample from the raw
//! data.log itself. The linear groups are bit for bit those of a plain
//! icub43 ingest, a step without a sample within the tolerance splits the
//! recording (or, with `--on-gap error`, fails saying where), and bad
//! policies are refused.

use std::path::{Path, PathBuf};

use crate::common::{fails, mtdata, ok, synth_demos};

fn session() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/fixtures/yarp/icubsim-csl-bgm-testss021")
}

/// icub43 plus the inertial port's first 3 values as a group `imu`.
fn layout(d: &Path, file: &str, extra: &str) -> String {
    let base = ok(mtdata(&["layouts", "show", "icub43"], d));
    let text = format!(
        "{}\n[[group]]\nname = \"imu\"\nyarp_port = \"/icubSim/inertial\"\nchannels = [\"a\", \"b\", \"c\"]\n{extra}\n",
        base.replace("name = \"icub43\"", "name = \"icub43-imu\"")
    );
    std::fs::write(d.join(file), text).unwrap();
    file.to_owned()
}

fn ingest(d: &Path, layout: &str, out: &str, extra: &[&str]) -> std::process::Output {
    let session = session().display().to_string();
    let mut args = vec![
        "ingest",
        session.as_str(),
        "--command",
        "grasp the ball",
        "--layout",
        layout,
        "-o",
        out,
        "-q",
    ];
    args.extend_from_slice(extra);
    mtdata(&args, d)
}

/// Runs the checker, which must pass; returns what it printed.
fn check(log: &Path, dataset: &Path, group: &str, policy: &str, tolerance: &str) -> String {
    let out = run_check(log, dataset, group, policy, tolerance);
    assert!(
        out.status.success(),
        "check_pick.py: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn run_check(
    log: &Path,
    dataset: &Path,
    group: &str,
    policy: &str,
    tolerance: &str,
) -> std::process::Output {
    crate::common::python_command()
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/check_pick.py"))
        .arg(dataset)
        .arg(log)
        .args([group, policy, tolerance])
        .output()
        .unwrap()
}

#[test]
fn picked_groups_take_whole_samples_and_linear_ones_are_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // The same layout with the imu group linear: the same steps, so the
    // icub43 columns must come out bit for bit the same when imu is picked.
    let linear = layout(d, "linear.toml", "");
    ok(ingest(d, &linear, "linear.parquet", &[]));
    let plain = mtdata_dataset::dataset::Dataset::read(&d.join("linear.parquet")).unwrap();
    // The checker can fail: interpolated values are not whole samples.
    let inertial = session().join("inertial/inertial/data.log");
    let out = run_check(
        &inertial,
        &d.join("linear.parquet"),
        "imu",
        "nearest",
        "2.0",
    );
    assert!(!out.status.success(), "{out:?}");
    for policy in ["nearest", "previous"] {
        let file = layout(
            d,
            &format!("{policy}.toml"),
            &format!("align = \"{policy}\"\ntolerance_s = 2.0"),
        );
        let out = format!("{policy}.parquet");
        let json: serde_json::Value =
            serde_json::from_str(&ok(ingest(d, &file, &out, &["--json"]))).unwrap();
        let printed = check(
            &session().join("inertial/inertial/data.log"),
            &d.join(&out),
            "imu",
            policy,
            "2.0",
        );
        // The sync report: the largest step-to-sample distance of the picked group, and
        // each stream's figures as `inspect` gives them.
        let largest: f64 = printed
            .lines()
            .find_map(|l| l.strip_prefix("largest_offset_ns="))
            .unwrap()
            .parse()
            .unwrap();
        let streams = json["inputs"][0]["streams"].as_array().unwrap();
        let imu = streams.iter().find(|s| s["group"] == "imu").unwrap();
        let reported = imu["pick_max_offset_ms"].as_f64().unwrap();
        assert!(
            (reported * 1e6 - largest).abs() < 1.0,
            "{reported} ms, checker {largest} ns"
        );
        assert!(
            streams
                .iter()
                .filter(|s| s["group"] != "imu")
                .all(|s| s["pick_max_offset_ms"].is_null())
        );
        let shown: serde_json::Value = serde_json::from_str(&ok(mtdata(
            &["inspect", &session().display().to_string(), "--json"],
            d,
        )))
        .unwrap();
        let inertial = shown["streams"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["port"] == "/icubSim/inertial")
            .unwrap();
        for key in [
            "rate_hz",
            "jitter_ms",
            "max_interval_ms",
            "largest_gap_s",
            "dropped_packets",
        ] {
            assert_eq!(imu["sync"][key], inertial[key], "{key}");
        }
        let picked = mtdata_dataset::dataset::Dataset::read(&d.join(&out)).unwrap();
        assert_eq!(picked.sequences.len(), plain.sequences.len());
        let width = picked.channels.len();
        let joints = width - 3;
        let mut differ = 0;
        for (p, q) in plain.sequences.iter().zip(&picked.sequences) {
            assert_eq!(p.stamp_ns, q.stamp_ns);
            for k in 0..p.len() {
                let (a, b) = (
                    &p.values[k * width..(k + 1) * width],
                    &q.values[k * width..(k + 1) * width],
                );
                assert!(
                    a[..joints]
                        .iter()
                        .zip(&b[..joints])
                        .all(|(x, y)| x.to_bits() == y.to_bits()),
                    "{policy}: step {k} of {}",
                    p.id
                );
                differ += usize::from(a[joints..] != b[joints..]);
            }
        }
        // And picking is not interpolating: the imu columns differ.
        assert!(differ > 10, "{policy}: only {differ} steps differ");
    }
}

/// icub43 with its torso group picked by `extra` (align, tolerance_s).
fn torso_layout(d: &Path, file: &str, extra: &str) -> String {
    let base = ok(mtdata(&["layouts", "show", "icub43"], d));
    let text = base.replace(
        "name = \"torso\"\n",
        &format!("name = \"torso\"\n{extra}\n"),
    );
    assert_ne!(text, base);
    std::fs::write(d.join(file), text).unwrap();
    file.to_owned()
}

#[test]
fn a_step_without_a_sample_near_it_is_a_gap() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Synthetic torso samples come about every 20 ms: at 7 Hz (a step every
    // 142.9 ms) some steps have no sample within 4 ms.
    let sessions = synth_demos(d, "lift", "ball", 1, 1);
    let file = torso_layout(d, "tight.toml", "align = \"nearest\"\ntolerance_s = 0.004");
    let run = |out: &str, extra: &[&str]| {
        let mut args = vec![
            "ingest",
            sessions[0].as_str(),
            "--layout",
            file.as_str(),
            "--rate-hz",
            "7",
            "-o",
            out,
            "-q",
        ];
        args.extend_from_slice(extra);
        mtdata(&args, d)
    };
    let err = fails(run("x.parquet", &["--on-gap", "error"]));
    assert!(
        err.contains("has no sample within 0.004000 s of step ")
            && err.contains(" s into the aligned recording (unix time "),
        "{err}"
    );
    assert!(
        err.contains("s away") && err.contains("--on-gap split"),
        "{err}"
    );
    assert!(!d.join("x.parquet").exists());
    // Split: the dataset keeps only steps with a sample within 4 ms.
    ok(run("x.parquet", &[]));
    let torso = std::fs::read_dir(d.join(&sessions[0]))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.to_string_lossy().contains("torso"))
        .unwrap();
    let log = std::fs::read_dir(&torso)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.join("data.log").exists())
        .map_or(torso.join("data.log"), |p| p.join("data.log"));
    check(&log, &d.join("x.parquet"), "torso", "nearest", "0.004");
    let split = mtdata_dataset::dataset::Dataset::read(&d.join("x.parquet")).unwrap();
    assert!(split.sequences.len() > 1, "{}", split.sequences.len());
}

#[test]
fn policies_that_make_no_sense_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (extra, want) in [
        (
            "tolerance_s = 0.1",
            "tolerance_s applies to align = \"nearest\" or \"previous\" only",
        ),
        (
            "align = \"nearest\"\ntolerance_s = -1.0",
            "tolerance_s must be a number of seconds >= 0",
        ),
        ("align = \"cubic\"", "unknown variant `cubic`"),
    ] {
        let file = layout(d, "bad.toml", extra);
        let err = fails(ingest(d, &file, "x.parquet", &[]));
        assert!(err.contains(want) && err.contains("bad.toml"), "{err}");
    }
}
