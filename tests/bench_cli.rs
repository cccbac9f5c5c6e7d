//! `mtdata bench train` and `bench camera`: the figures they print are benchmarks, not tests;
//! this checks that the commands run the real work (training, ingest) at the sizes
//! they name and report them, and that bad settings are refused.

#![allow(clippy::unwrap_used)]

use crate::common::{fails, mtdata, ok};

#[test]
fn bench_train_reports_the_settings_and_timings_as_json() {
    let dir = tempfile::tempdir().unwrap();
    for (case, model, params) in [
        // Case 1 MTRNN: 100x2 + 100x100 + 100x5 + 100 + 5x100 + 5x5 + 5
        // + 2x100 + 2 + 1x5 (slow_init).
        ("case1", "mtrnn", 11_537),
        ("case2", "mtgru", 708_117),
    ] {
        let out = ok(mtdata(
            &[
                "bench",
                "train",
                "--case",
                case,
                "--model",
                model,
                "--steps",
                "2",
                "--threads",
                "2",
                "--json",
            ],
            dir.path(),
        ));
        let j: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        assert_eq!(j["case"], case);
        assert_eq!(j["model"], model);
        assert_eq!(j["threads"], 2);
        assert_eq!(j["steps"], 2);
        assert_eq!(j["params"], params);
        assert_eq!(j["seq_len"], 100);
        let ms = &j["ms_per_step"];
        let (min, med, max) = (
            ms["min"].as_f64().unwrap(),
            ms["median"].as_f64().unwrap(),
            ms["max"].as_f64().unwrap(),
        );
        assert!(0.0 < min && min <= med && med <= max, "{ms}");
        assert!(j["peak_rss_mb"].as_f64().unwrap() > 1.0);
    }
}

#[test]
fn bench_train_refuses_zero_steps_or_threads() {
    let dir = tempfile::tempdir().unwrap();
    for flag in ["--steps", "--threads", "--sequences"] {
        let err = fails(mtdata(&["bench", "train", flag, "0"], dir.path()));
        assert!(err.contains("must be at least 1"), "{flag}: {err}");
    }
    // clap's own usage error (exit code 2) lists the cases.
    let out = mtdata(&["bench", "train", "--case", "case3"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    let err = crate::common::stderr(&out);
    assert!(err.contains("case1") && err.contains("case2"), "{err}");
}

/// `bench camera` on one small session: both modes report the frames they
/// ingested and their bytes, and the figures add up.
#[test]
fn bench_camera_reports_frames_and_throughput_as_json() {
    let dir = tempfile::tempdir().unwrap();
    let out = ok(mtdata(
        &[
            "bench",
            "camera",
            "--sessions",
            "1",
            "--repeats",
            "1",
            "--json",
        ],
        dir.path(),
    ));
    let json: serde_json::Value = serde_json::from_str(&out).unwrap();
    let modes = json["mtdata"].as_array().unwrap();
    assert_eq!(modes.len(), 2, "{json}");
    for (mode, embed) in modes.iter().zip([false, true]) {
        assert_eq!(mode["embed_images"], embed);
        // One 4-second session at 30 Hz, 320x240x3 PPM frames (230 kB each).
        let frames = mode["frames"].as_u64().unwrap();
        assert!((100..200).contains(&frames), "{mode}");
        let mb = mode["raw_mb"].as_f64().unwrap();
        assert!((mb / frames as f64 - 0.230415).abs() < 1e-3, "{mode}");
        let rate = mode["mb_per_s"].as_f64().unwrap();
        let median = mode["median_s"].as_f64().unwrap();
        assert!((rate * median - mb).abs() < 1e-6 * mb, "{mode}");
    }
    let err = fails(mtdata(&["bench", "camera", "--sessions", "0"], dir.path()));
    assert!(err.contains("--sessions"), "{err}");
}

#[test]
fn bench_parse_arrays_reads_files_numpy_reads_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("arrays");
    let folder_arg = folder.to_str().unwrap();
    let out = ok(mtdata(
        &[
            "bench",
            "parse",
            "--arrays",
            "--size-mb",
            "1",
            "--repeats",
            "1",
            "--json",
            "--keep",
            folder_arg,
        ],
        dir.path(),
    ));
    let json: serde_json::Value = serde_json::from_str(&out).unwrap();
    // About 100 kB a file: 100 rows of 40 values in %.18e.
    let files = json["files"].as_u64().unwrap();
    assert!((9..=12).contains(&files), "{json}");
    assert_eq!(json["values"].as_u64().unwrap(), files * 100 * 40, "{json}");
    // The generated files are numpy.savetxt's format: numpy reads them to the
    // same values, and writing those back gives the same bytes.
    let script = "import numpy, sys, io\n\
        p = sys.argv[1]\n\
        a = numpy.loadtxt(p)\n\
        b = io.BytesIO(); numpy.savetxt(b, a)\n\
        assert a.shape == (100, 40), a.shape\n\
        assert b.getvalue() == open(p, 'rb').read(), 'not savetxt bytes'\n";
    let first = folder.join("target000000.txt");
    let out = crate::common::python_command()
        .args(["-c", script])
        .arg(&first)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
