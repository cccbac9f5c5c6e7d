//! `mtdata export lerobot` end to end on the real iCub-simulator fixture:
//! the binary ingests and exports, and `tests/py/check_lerobot.py`
//! (pyarrow, pandas, numpy; no mtdata code) checks every file's schema
//! against LEROBOT.md, the values against the dataset and the stats against
//! numpy. A camera recording (a ROS2 MCAP with an image topic, written by
//! the rosbags writer) ingested with `--embed-images` exports its frames as
//! `observation.images.cam`, which check_lerobot.py checks byte for byte and
//! against numpy's per-channel statistics, and which imports back.
//! `tests/py/load_lerobot.py` loads both exports with the real `lerobot`
//! package in an ignored test (run with `LEROBOT_PYTHON=... -- --ignored`).
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::common::{export_lerobot, mtdata_os as mtdata, ok, show};

const FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/fixtures/yarp/icubsim-csl-bgm-testss021"
);

fn python(var: &str, script: &str, args: &[&Path]) -> Output {
    let python = crate::common::python_from(var);
    Command::new(&python)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("HF_HUB_OFFLINE", "1")
        .arg(script)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {python} {script}: {e}"))
}

/// Ingests the fixture with the command into `dir/x.parquet`.
fn ingest(dir: &Path) -> PathBuf {
    let out = dir.join("x.parquet");
    let fixture = PathBuf::from(FIXTURE);
    assert!(fixture.is_dir(), "the fixture is missing: {FIXTURE}");
    ok(mtdata(&[
        "ingest".as_ref(),
        fixture.as_os_str(),
        "--command".as_ref(),
        "grasp the ball".as_ref(),
        "-o".as_ref(),
        out.as_os_str(),
    ]));
    out
}

/// `make_bags.py --camera` in `dir`, ingested (arm joints and the raw image
/// topic, frames embedded, one command) into `dir/cam.parquet`.
fn ingest_camera(dir: &Path, extra: &[&str]) -> PathBuf {
    let out = crate::common::python_command()
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/py/make_bags.py"
        ))
        .arg(dir)
        .arg("--camera")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", show(&out));
    let layout = dir.join("cam.toml");
    std::fs::write(
        &layout,
        "name = \"arm-cam\"\nrate_hz = 10.0\nmax_gap_s = 0.5\n[[group]]\nname = \"arm\"\n\
         ros_topic = \"/arm/joint_states\"\nchannels = [\"shoulder\", \"elbow\", \"wrist\", \"gripper\"]\n\
         [[group]]\nname = \"cam\"\nkind = \"image\"\nros_topic = \"/cam/image_raw\"\ntolerance_s = 0.05\n",
    )
    .unwrap();
    let dataset = dir.join("cam.parquet");
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "ingest".as_ref(),
        dir.join("cam/rec").into_os_string().leak(),
        "--layout".as_ref(),
        layout.as_os_str(),
        "--command".as_ref(),
        "lift the ball".as_ref(),
        "-o".as_ref(),
        dataset.as_os_str(),
    ];
    args.extend(extra.iter().map(|a| std::ffi::OsStr::new(*a)));
    ok(mtdata(&args));
    dataset
}

#[test]
fn an_export_with_images_holds_the_frames_and_imports_them_back() {
    let tmp = tempfile::tempdir().unwrap();
    let dataset = ingest_camera(tmp.path(), &["--embed-images"]);
    let lr = tmp.path().join("lr");
    export(&dataset, &lr, &[]);
    let out = check(&lr, &dataset, &["--images", "cam"]);
    assert!(out.contains("observation.images.cam: [24, 32, 3]"), "{out}");
    let back = tmp.path().join("back.parquet");
    ok(mtdata(&[
        "import".as_ref(),
        "lerobot".as_ref(),
        lr.as_os_str(),
        "-o".as_ref(),
        back.as_os_str(),
    ]));
    let (src, back) = (
        mtdata_dataset::dataset::Dataset::read(&dataset).unwrap(),
        mtdata_dataset::dataset::Dataset::read(&back).unwrap(),
    );
    let (a, b) = (&src.sequences[0].frames[0], &back.sequences[0].frames[0]);
    assert_eq!(b.group, "cam");
    assert_eq!(a.image, b.image);
    assert_eq!(b.frame[0], "observation.images.cam#0");

    // Frame references alone cannot make an image feature: the error says how to fix it.
    let refs = tmp.path().join("refs");
    std::fs::create_dir(&refs).unwrap();
    let plain = ingest_camera(&refs, &[]);
    let err = crate::common::fails(export_lerobot(&plain, &refs.join("lr"), &[]));
    assert!(
        err.contains("image group `cam`") && err.contains("--embed-images"),
        "{err}"
    );
    assert!(!refs.join("lr").exists());
}

fn export(dataset: &Path, out: &Path, extra: &[&str]) -> String {
    ok(export_lerobot(dataset, out, extra))
}

fn check(dir: &Path, dataset: &Path, extra: &[&str]) -> String {
    let mut args = vec![dir, dataset];
    args.extend(extra.iter().map(Path::new));
    let output = python("PYTHON", "tests/py/check_lerobot.py", &args);
    assert!(
        output.status.success(),
        "check_lerobot.py\n{}",
        show(&output)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

#[test]
fn fixture_export_matches_the_format_values_and_numpy_stats() {
    let tmp = tempfile::tempdir().unwrap();
    let dataset = ingest(tmp.path());
    let lr = tmp.path().join("lr");
    let stdout = export(&dataset, &lr, &["--robot-type", "icub"]);
    assert!(stdout.contains("2 episodes"), "{stdout}");
    assert!(stdout.contains("\"grasp the ball\""), "{stdout}");
    for file in [
        "meta/info.json",
        "meta/stats.json",
        "meta/tasks.parquet",
        "meta/episodes/chunk-000/file-000.parquet",
        "data/chunk-000/file-000.parquet",
    ] {
        assert!(lr.join(file).is_file(), "no {file}");
    }
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(lr.join("meta/info.json")).unwrap()).unwrap();
    assert_eq!(info["robot_type"], "icub");
    assert_eq!(info["fps"], 10, "icub43 runs at 10 Hz");
    assert_eq!(info["features"]["observation.state"]["shape"][0], 41);
    let report = check(&lr, &dataset, &[]);
    assert!(report.contains("ok: 2 episodes"), "{report}");
    // Nothing but the export is left beside it (no temporary folders).
    let mut names: Vec<String> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["lr", "x.parquet"]);
}

#[test]
fn small_limits_split_data_into_files_and_chunks_like_the_reference() {
    let tmp = tempfile::tempdir().unwrap();
    let dataset = ingest(tmp.path());
    let lr = tmp.path().join("lr");
    // Any episode exceeds 0.001 MB, so each gets its own file; with one
    // file per chunk, episode 1 goes to chunk-001/file-000.
    let stdout = export(
        &dataset,
        &lr,
        &[
            "--data-files-size-mb",
            "0.001",
            "--chunks-size",
            "1",
            "--action",
            "delta",
        ],
    );
    assert!(stdout.contains("2 data file(s)"), "{stdout}");
    assert!(lr.join("data/chunk-000/file-000.parquet").is_file());
    assert!(lr.join("data/chunk-001/file-000.parquet").is_file());
    let report = check(&lr, &dataset, &["--action", "delta"]);
    assert!(report.contains("2 data file(s)"), "{report}");
}

#[test]
fn force_replaces_an_earlier_export() {
    let tmp = tempfile::tempdir().unwrap();
    let dataset = ingest(tmp.path());
    let lr = tmp.path().join("lr");
    export(&dataset, &lr, &["--data-files-size-mb", "0.001"]);
    assert!(lr.join("data/chunk-000/file-001.parquet").is_file());
    export(&dataset, &lr, &["--force"]);
    assert!(!lr.join("data/chunk-000/file-001.parquet").exists());
    check(&lr, &dataset, &[]);
}

/// The "done when": the real `lerobot` package loads the export.
/// Ignored by default, so `cargo test` reports it as ignored rather than
/// passed: installing lerobot (torch, CUDA) took 17 minutes and 8 GB here,
/// which does not fit CI. Run it with
/// `LEROBOT_PYTHON=/path/to/python cargo test --test tests lerobot_export:: -- --ignored`.
#[test]
#[ignore = "needs the lerobot package: set LEROBOT_PYTHON and pass --ignored"]
fn the_lerobot_package_loads_the_export() {
    assert!(
        std::env::var("LEROBOT_PYTHON").is_ok(),
        "set LEROBOT_PYTHON to a Python with `pip install lerobot==0.4.4`"
    );
    let tmp = tempfile::tempdir().unwrap();
    let dataset = ingest(tmp.path());
    let lr = tmp.path().join("lr");
    export(&dataset, &lr, &[]);
    let output = python(
        "LEROBOT_PYTHON",
        "tests/py/load_lerobot.py",
        &[&lr, &dataset],
    );
    assert!(
        output.status.success(),
        "load_lerobot.py\n{}",
        show(&output)
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("ok: "), "{stdout}");
    println!("{stdout}");

    // With images: each frame's tensor has the feature's shape and the source pixels.
    let dataset = ingest_camera(tmp.path(), &["--embed-images"]);
    let lr = tmp.path().join("lr-cam");
    export(&dataset, &lr, &[]);
    let output = python(
        "LEROBOT_PYTHON",
        "tests/py/load_lerobot.py",
        &[
            &lr,
            &dataset,
            Path::new("--episodes"),
            Path::new("1"),
            Path::new("--task"),
            Path::new("lift the ball"),
            Path::new("--images"),
            Path::new("cam"),
        ],
    );
    assert!(
        output.status.success(),
        "load_lerobot.py\n{}",
        show(&output)
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.contains("observation.images.cam is a (24, 32, 3) image equal"),
        "{stdout}"
    );
    println!("{stdout}");
}
