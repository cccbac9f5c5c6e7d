#![allow(clippy::unwrap_used)]
//! Camera frames through `mtdata ingest` (the real binary) on sessions that
//! `synth icub --camera` writes as the yarpdatadumper does: with the shipped
//! `icub43-cam` layout each step gets the nearest frame's stamp and file,
//! which `tests/py/check_frames.py` decides again from the raw data.log; with
//! `align = "previous"` the latest frame at or before; with
//! `--embed-images` the frame's pixels, compared with the PPM. The joint
//! columns are bit for bit those of `icub43`. Bad frames (missing, not an
//! image, a name outside the port folder, a port that is not a camera) fail
//! naming the frame and writing nothing, or under `--lenient` are skipped
//! and counted.
//!
//! On ROS recordings written by the rosbags writers (`make_bags.py
//! --camera`: a ROS2 MCAP folder and a ROS1 bag), a `sensor_msgs/Image` and
//! a `sensor_msgs/CompressedImage` topic give the same nearest frames
//! through the native MCAP reader and the rosbags bridge, checked again by
//! `check_frames.py` with the rosbags reader.

use std::path::Path;

use mtdata_dataset::dataset::Dataset;

use crate::common::{fails, mtdata, ok};

const SESSIONS: [&str; 2] = ["s/lift-ball-az+0.0-r0", "s/lift-cup-az+0.0-r0"];

/// `synth icub` of lift ball and lift cup with the camera, into `out`.
fn synth_to(d: &Path, out: &str, format: &str) {
    ok(mtdata(
        &[
            "synth",
            "icub",
            "-q",
            "-o",
            out,
            "--format",
            format,
            "--verbs",
            "lift",
            "--nouns",
            "ball,cup",
            "--locations",
            "1",
            "--repeats",
            "1",
            "--camera",
        ],
        d,
    ));
}

/// The yarp sessions `SESSIONS`.
fn synth(d: &Path) {
    synth_to(d, "s", "yarp");
}

fn ingest(d: &Path, out: &str, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["ingest", "-o", out];
    args.extend_from_slice(&SESSIONS);
    args.extend_from_slice(extra);
    mtdata(&args, d)
}

/// `check_frames.py DATASET cam POLICY TOLERANCE KIND SOURCE WHERE [SEQUENCE]`
/// (see the script), paths relative to `d`.
#[allow(clippy::too_many_arguments)]
fn run_frames_check(
    d: &Path,
    dataset: &str,
    policy: &str,
    tolerance: &str,
    kind: &str,
    source: &Path,
    place: &str,
    sequence: Option<&str>,
) -> std::process::Output {
    crate::common::python_command()
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/check_frames.py"))
        .arg(d.join(dataset))
        .args(["cam", policy, tolerance, kind])
        .arg(d.join(source))
        .arg(place)
        .args(sequence)
        .output()
        .unwrap()
}

/// check_frames.py on a bag's topic, which must pass for `nearest` and fail
/// for `previous`; returns what it printed.
fn check_ros(d: &Path, dataset: &str, policy: &str, bag: &str, topic: &str) -> String {
    let out = run_frames_check(
        d,
        dataset,
        policy,
        "0.05",
        "ros",
        Path::new(bag),
        topic,
        None,
    );
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success() == (policy == "nearest"),
        "check_frames.py {dataset} {policy} {topic}: {text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    text
}

const ROS_LAYOUT: &str = "name = \"arm-cam\"\nrate_hz = 10.0\nmax_gap_s = 0.5\n\
    [[group]]\nname = \"arm\"\nros_topic = \"/arm/joint_states\"\n\
    channels = [\"shoulder\", \"elbow\", \"wrist\", \"gripper\"]\n\
    [[group]]\nname = \"cam\"\nkind = \"image\"\nros_topic = \"TOPIC\"\ntolerance_s = 0.05\n";

#[test]
fn ros_image_topics_give_the_nearest_frames_on_both_readers() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = crate::common::python_command()
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/make_bags.py"))
        .arg(d)
        .arg("--camera")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for (file, topic) in [
        ("raw.toml", "/cam/image_raw"),
        ("png.toml", "/cam/compressed"),
    ] {
        std::fs::write(d.join(file), ROS_LAYOUT.replace("TOPIC", topic)).unwrap();
    }
    let run = |input: &str, layout: &str, out: &str, extra: &[&str]| {
        let mut args = vec!["ingest", input, "--layout", layout, "-o", out, "-q"];
        args.extend_from_slice(extra);
        mtdata(&args, d)
    };
    // Raw images: native MCAP, the rosbags bridge on the same file, and a ROS1 bag.
    ok(run(
        "cam/rec",
        "raw.toml",
        "native.parquet",
        &["--embed-images"],
    ));
    ok(run(
        "cam/rec",
        "raw.toml",
        "bridge.parquet",
        &["--embed-images", "--reader", "python"],
    ));
    ok(run(
        "cambag/rec.bag",
        "raw.toml",
        "ros1.parquet",
        &["--embed-images"],
    ));
    for dataset in ["native.parquet", "bridge.parquet"] {
        let text = check_ros(d, dataset, "nearest", "cam/rec", "/cam/image_raw");
        assert!(text.contains("embedded images equal"), "{text}");
        check_ros(d, dataset, "previous", "cam/rec", "/cam/image_raw");
    }
    check_ros(
        d,
        "ros1.parquet",
        "nearest",
        "cambag/rec.bag",
        "/cam/image_raw",
    );
    let native = Dataset::read(&d.join("native.parquet")).unwrap();
    let bridge = Dataset::read(&d.join("bridge.parquet")).unwrap();
    assert_eq!(native.sequences, bridge.sequences);
    let track = &native.sequences[0].frames[0];
    assert!(
        track.frame[0].starts_with("/cam/image_raw#"),
        "{:?}",
        track.frame
    );
    // Without --embed-images: the references only, the same frames.
    ok(run("cam/rec", "raw.toml", "refs.parquet", &[]));
    let refs = Dataset::read(&d.join("refs.parquet")).unwrap();
    let plain = &refs.sequences[0].frames[0];
    assert_eq!(
        (&plain.frame, &plain.stamp_ns),
        (&track.frame, &track.stamp_ns)
    );
    assert!(plain.image.is_none());

    // CompressedImage: the recorded PNG bytes are kept as they are.
    ok(run(
        "cam/rec",
        "png.toml",
        "png.parquet",
        &["--embed-images"],
    ));
    ok(run(
        "cam/rec",
        "png.toml",
        "png-bridge.parquet",
        &["--embed-images", "--reader", "python"],
    ));
    for dataset in ["png.parquet", "png-bridge.parquet"] {
        check_ros(d, dataset, "nearest", "cam/rec", "/cam/compressed");
    }

    // An image group on a topic of another type, on both readers.
    std::fs::write(
        d.join("bad.toml"),
        ROS_LAYOUT.replace("TOPIC", "/arm/joint_states"),
    )
    .unwrap();
    for reader in ["native", "python"] {
        let err = fails(run(
            "cam/rec",
            "bad.toml",
            "bad.parquet",
            &["--reader", reader],
        ));
        assert!(
            err.contains("/arm/joint_states")
                && err.contains("sensor_msgs")
                && err.contains("Image"),
            "{reader}: {err}"
        );
    }
    assert!(!d.join("bad.parquet").exists());
}

/// Runs check_frames.py on one session's rows.
fn run_check(
    d: &Path,
    dataset: &str,
    policy: &str,
    tolerance: &str,
    session: &str,
) -> std::process::Output {
    let port = Path::new(session).join("cam/left");
    let id = Path::new(session).file_name().unwrap().to_str().unwrap();
    run_frames_check(
        d,
        dataset,
        policy,
        tolerance,
        "yarp",
        &port,
        "cam/left",
        Some(id),
    )
}

/// check_frames.py on one session's rows, which must pass; returns the
/// largest step-to-frame distance it found, ns.
fn check(d: &Path, dataset: &str, policy: &str, tolerance: &str, session: &str) -> u64 {
    let out = run_check(d, dataset, policy, tolerance, session);
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "check_frames.py: {text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    text.lines()
        .find_map(|l| l.strip_prefix("largest_offset_ns="))
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn each_step_gets_the_nearest_frame_and_the_joints_are_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    synth(d);
    let json = ok(ingest(
        d,
        "cam.parquet",
        &["--layout", "icub43-cam", "--json"],
    ));
    let json: serde_json::Value = serde_json::from_str(&json).unwrap();
    let cam = Dataset::read(&d.join("cam.parquet")).unwrap();
    for (k, session) in SESSIONS.iter().enumerate() {
        let largest = check(d, "cam.parquet", "nearest", "0.05", session);
        // The summary's figure is the one the checker finds.
        let stream = json["inputs"][k]["streams"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["group"] == "cam")
            .unwrap();
        let reported = stream["pick_max_offset_ms"].as_f64().unwrap();
        assert!((reported - largest as f64 / 1e6).abs() < 1e-9, "{stream}");
        assert_eq!(stream["frames"]["shape"]["width"], 320, "{stream}");
        assert_eq!(stream["frames"]["shape"]["height"], 240, "{stream}");
        assert_eq!(stream["frames"]["shape"]["channels"], 3, "{stream}");
    }
    // The joint columns are those of icub43, bit for bit, on the same steps.
    ok(ingest(d, "joints.parquet", &["--layout", "icub43", "-q"]));
    let joints = Dataset::read(&d.join("joints.parquet")).unwrap();
    assert_eq!(cam.channels, joints.channels);
    for (c, j) in cam.sequences.iter().zip(&joints.sequences) {
        assert_eq!(c.stamp_ns, j.stamp_ns);
        assert_eq!(c.values, j.values);
        assert!(j.frames.is_empty());
        assert_eq!(c.frames.len(), 1);
    }
    // The checker can fail: a tolerance below the offsets found.
    let out = run_check(d, "cam.parquet", "nearest", "0.0001", SESSIONS[0]);
    assert!(!out.status.success());

    // align = "previous": the latest frame at or before each step. At 7 Hz
    // the steps fall at every phase of the 30 Hz frames, so the previous
    // frame is often not the nearest one, and the checker tells them apart.
    let layout = ok(mtdata(&["layouts", "show", "icub43-cam"], d))
        .replace("align = \"nearest\"", "align = \"previous\"");
    assert!(layout.contains("align = \"previous\""));
    std::fs::write(d.join("previous.toml"), layout).unwrap();
    ok(ingest(
        d,
        "prev.parquet",
        &["--layout", "previous.toml", "--rate-hz", "7", "-q"],
    ));
    ok(ingest(
        d,
        "near7.parquet",
        &["--layout", "icub43-cam", "--rate-hz", "7", "-q"],
    ));
    for session in SESSIONS {
        check(d, "prev.parquet", "previous", "0.05", session);
        check(d, "near7.parquet", "nearest", "0.05", session);
        let out = run_check(d, "near7.parquet", "previous", "0.05", session);
        assert!(
            !out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stdout)
        );
        let out = run_check(d, "prev.parquet", "nearest", "0.05", session);
        assert!(
            !out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stdout)
        );
    }

    // `inspect DATASET` prints each sequence's sync report, as the summary has it.
    let shown = ok(mtdata(&["inspect", "cam.parquet"], d));
    assert!(shown.contains("sync per sequence"), "{shown}");
    let row = shown
        .lines()
        .find(|l| l.starts_with("lift-ball-az+0.0-r0") && l.contains("/icub/cam/left"))
        .unwrap();
    let stream = &json["inputs"][0]["sequences"][0]["streams"][4];
    assert_eq!(stream["group"], "cam", "{stream}");
    let pick = stream["pick_max_offset_ms"].as_f64().unwrap();
    assert!(row.trim_end().ends_with(&format!("{pick:.2}")), "{row}");
    let info: serde_json::Value =
        serde_json::from_str(&ok(mtdata(&["inspect", "cam.parquet", "--json"], d))).unwrap();
    assert_eq!(info["sync"][0]["streams"][4], *stream, "{}", info["sync"]);

    // The CSV form (the goldens') carries the frame columns too.
    let mut csv = Vec::new();
    cam.write_csv(&mut csv).unwrap();
    let csv = String::from_utf8(csv).unwrap();
    let (header, first) = (csv.lines().next().unwrap(), csv.lines().nth(1).unwrap());
    assert!(header.ends_with(",cam.stamp_ns,cam.frame"), "{header}");
    assert!(first.ends_with(".ppm"), "{first}");
}

#[test]
fn the_synthetic_ros_cameras_are_the_yarp_camera() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    synth(d);
    synth_to(d, "m", "ros2-mcap");
    synth_to(d, "b", "ros1");
    ok(ingest(
        d,
        "yarp.parquet",
        &["--layout", "icub43-cam", "--embed-images", "-q"],
    ));
    let mcaps = ["m/lift-ball-az+0.0-r0.mcap", "m/lift-cup-az+0.0-r0.mcap"];
    let bags = ["b/lift-ball-az+0.0-r0.bag", "b/lift-cup-az+0.0-r0.bag"];
    for (files, reader, out) in [
        (mcaps, "native", "native.parquet"),
        (mcaps, "python", "bridge.parquet"),
        (bags, "python", "ros1.parquet"),
    ] {
        let mut args = vec!["ingest", "-q", "-o", out, "--layout", "icub43-ros-cam"];
        args.extend(files);
        args.extend(["--embed-images", "--reader", reader]);
        ok(mtdata(&args, d));
    }
    let yarp = Dataset::read(&d.join("yarp.parquet")).unwrap();
    for out in ["native.parquet", "bridge.parquet", "ros1.parquet"] {
        let ros = Dataset::read(&d.join(out)).unwrap();
        assert_eq!(ros.sequences.len(), yarp.sequences.len());
        for (r, y) in ros.sequences.iter().zip(&yarp.sequences) {
            assert_eq!(r.stamp_ns, y.stamp_ns, "{out}");
            let (rt, yt) = (&r.frames[0], &y.frames[0]);
            // The same frames (stamps), the same pixels (one PNG encoder, one bytes).
            assert_eq!(rt.stamp_ns, yt.stamp_ns, "{out}");
            assert_eq!(rt.image, yt.image, "{out}");
            assert!(rt.frame[0].starts_with("/icub/cam/left/image_raw#"));
        }
    }
    for (mcap, session) in mcaps.iter().zip(SESSIONS) {
        let id = Path::new(session).file_name().unwrap().to_str().unwrap();
        let out = run_frames_check(
            d,
            "native.parquet",
            "nearest",
            "0.05",
            "ros",
            Path::new(mcap),
            "/icub/cam/left/image_raw",
            Some(id),
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stdout)
        );
    }
}

/// `Type: Image:png;` and `Image:jpg;` ports, as the dumper writes with
/// those flags: the frames are checked from their headers, and embedded as
/// the recorded bytes, never re-encoded.
#[test]
fn png_and_jpeg_ports_keep_their_recorded_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    synth(d);
    let session = d.join(SESSIONS[0]);
    for (ext, format) in [
        ("png", image::ImageFormat::Png),
        ("jpg", image::ImageFormat::Jpeg),
    ] {
        // A copy of the session whose camera frames are PNG or JPEG files.
        let copy = d.join(format!("as-{ext}"));
        for entry in walkdir(&session) {
            let rel = entry.strip_prefix(&session).unwrap();
            let to = copy.join(rel);
            std::fs::create_dir_all(to.parent().unwrap()).unwrap();
            match entry.extension().and_then(|e| e.to_str()) {
                Some("ppm") => {
                    let img = image::open(&entry).unwrap();
                    img.save_with_format(to.with_extension(ext), format)
                        .unwrap();
                }
                _ => {
                    std::fs::copy(&entry, &to).unwrap();
                }
            }
        }
        let port = copy.join("cam/left");
        let log = std::fs::read_to_string(port.join("data.log")).unwrap();
        std::fs::write(
            port.join("data.log"),
            log.replace(".ppm", &format!(".{ext}")),
        )
        .unwrap();
        let info = std::fs::read_to_string(port.join("info.log")).unwrap();
        std::fs::write(
            port.join("info.log"),
            info.replace("Type: Image;", &format!("Type: Image:{ext};")),
        )
        .unwrap();
        let out = format!("{ext}.parquet");
        let copy_arg = copy.display().to_string();
        ok(mtdata(
            &[
                "ingest",
                &copy_arg,
                "--layout",
                "icub43-cam",
                "--embed-images",
                "-q",
                "-o",
                &out,
            ],
            d,
        ));
        let data = Dataset::read(&d.join(&out)).unwrap();
        let track = &data.sequences[0].frames[0];
        for (frame, bytes) in track.frame.iter().zip(track.image.as_ref().unwrap()) {
            assert!(frame.ends_with(ext), "{frame}");
            assert_eq!(&std::fs::read(copy.join(frame)).unwrap(), bytes, "{frame}");
        }
        let inspect = ok(mtdata(&["inspect", &copy_arg], d));
        assert!(inspect.contains(&format!("Image:{ext}")), "{inspect}");
    }
}

/// Every file under `dir`, in no particular order.
fn walkdir(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                todo.push(path);
            } else {
                out.push(path);
            }
        }
    }
    out
}

#[test]
fn embedded_frames_hold_the_recorded_pixels() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    synth(d);
    let out = ok(ingest(
        d,
        "embed.parquet",
        &["--layout", "icub43-cam", "--embed-images"],
    ));
    assert!(out.contains("51 columns"), "{out}");
    for session in SESSIONS {
        check(d, "embed.parquet", "nearest", "0.05", session);
    }
    let data = Dataset::read(&d.join("embed.parquet")).unwrap();
    let track = &data.sequences[0].frames[0];
    let png = &track.image.as_ref().unwrap()[0];
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn bad_frames_say_which_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    synth(d);
    let port = d.join(SESSIONS[0]).join("cam/left");
    let log_path = port.join("data.log");
    let log = std::fs::read_to_string(&log_path).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    let name = |k: usize| lines[k].split_whitespace().nth(2).unwrap().to_owned();
    let run = |out: &str, extra: &[&str]| {
        let mut args = vec!["--layout", "icub43-cam"];
        args.extend_from_slice(extra);
        ingest(d, out, &args)
    };

    // A missing frame: an error naming it, nothing written; --lenient skips and counts it.
    let missing = port.join(name(5));
    let saved = std::fs::read(&missing).unwrap();
    std::fs::remove_file(&missing).unwrap();
    let err = fails(run("a.parquet", &[]));
    assert!(
        err.contains(&format!("{}/cam/left/{}", SESSIONS[0], name(5)))
            && err.contains("line 6")
            && err.contains("cannot read it")
            && err.contains("--lenient"),
        "{err}"
    );
    assert!(!d.join("a.parquet").exists());
    let json = ok(run("a.parquet", &["--lenient", "--json"]));
    let json: serde_json::Value = serde_json::from_str(&json).unwrap();
    let cam = &json["inputs"][0]["streams"][4];
    assert_eq!(cam["group"], "cam");
    assert_eq!(
        cam["frames"]["skipped"].as_array().unwrap().len(),
        1,
        "{cam}"
    );
    assert_eq!(cam["samples"], lines.len() - 1);
    let text = ok(run("b.parquet", &["--lenient"]));
    assert!(text.contains("1 frame skipped"), "{text}");
    std::fs::write(&missing, &saved).unwrap();

    // A frame that is not an image.
    let broken = port.join(name(7));
    std::fs::write(&broken, b"P6\n320 240\n255\nshort").unwrap();
    let err = fails(run("c.parquet", &["--embed-images"]));
    assert!(
        err.contains(&format!("{}/cam/left/{}", SESSIONS[0], name(7)))
            && err.contains("does not decode"),
        "{err}"
    );
    // Cut off mid-write: found from the header and the file size, without --embed-images.
    let mut cut = saved.clone();
    cut.truncate(saved.len() / 2);
    std::fs::write(&broken, &cut).unwrap();
    let err = fails(run("c.parquet", &[]));
    assert!(
        err.contains(&format!("{}/cam/left/{}", SESSIONS[0], name(7)))
            && err.contains("cut off")
            && err.contains("line 8"),
        "{err}"
    );
    std::fs::write(&broken, b"not an image at all").unwrap();
    let err = fails(run("c.parquet", &[]));
    assert!(err.contains("does not decode"), "{err}");
    assert!(!d.join("c.parquet").exists());
    std::fs::write(&broken, &saved).unwrap();

    // A frame name that leaves the port folder is refused, even with --lenient.
    let escaped = log.replacen(&name(3), "../../../../etc/passwd", 1);
    std::fs::write(&log_path, escaped).unwrap();
    for extra in [&[][..], &["--lenient"][..]] {
        let err = fails(run("e.parquet", extra));
        assert!(
            err.contains("leaves its port folder")
                && err.contains("line 4")
                && err.contains("data.log"),
            "{err}"
        );
    }
    assert!(!d.join("e.parquet").exists());
    std::fs::write(&log_path, &log).unwrap();

    // The shared iCub-simulator recording ships its camera's data.log without
    // the frames: a real recording whose frames are all missing.
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/fixtures/yarp/icubsim-csl-bgm-testss021");
    let fixture = fixture.display().to_string();
    for extra in [&[][..], &["--lenient"][..]] {
        let mut args = vec!["ingest", fixture.as_str(), "--command", "grasp the ball"];
        args.extend(["--layout", "icub43-cam", "-o", "h.parquet"]);
        args.extend(extra);
        let err = fails(mtdata(&args, d));
        let want = if extra.is_empty() {
            "cam/left/00000000.ppm (".to_owned()
        } else {
            "all 180 frames were skipped (the first, cam/left/00000000.ppm".to_owned()
        };
        assert!(
            err.contains(&want) && err.contains("cam/left/data.log"),
            "{err}"
        );
    }
    assert!(!d.join("h.parquet").exists());

    // An image group on a port that is not a camera.
    let layout = ok(mtdata(&["layouts", "show", "icub43-cam"], d))
        .replace("/icub*/cam/left*", "/icub*/torso/state*");
    std::fs::write(d.join("torso.toml"), layout).unwrap();
    let err = fails(ingest(d, "f.parquet", &["--layout", "torso.toml"]));
    assert!(
        err.contains("image group `cam`") && err.contains("not an image"),
        "{err}"
    );
    // And the layout refuses channels on an image group, and interpolation.
    let layout = ok(mtdata(&["layouts", "show", "icub43-cam"], d));
    for (from, to, want) in [
        (
            "align = \"nearest\"",
            "align = \"linear\"",
            "never interpolated",
        ),
        (
            "kind = \"image\"",
            "kind = \"image\"\nchannels = [\"r\"]",
            "takes no channels",
        ),
    ] {
        std::fs::write(d.join("bad.toml"), layout.replace(from, to)).unwrap();
        let err = fails(ingest(d, "g.parquet", &["--layout", "bad.toml"]));
        assert!(err.contains(want) && err.contains("bad.toml"), "{err}");
    }
}

#[test]
fn camera_features_are_the_frames_cell_means_as_pillow_reads_them() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    synth(d);
    // icub43-cam with a 2 x 2 grid of mean colours per frame.
    let layout = include_str!("../data/layouts/icub43-cam.toml")
        .replace("kind = \"image\"", "kind = \"image\"\nfeatures = 2");
    std::fs::write(d.join("cam2.toml"), layout).unwrap();
    ok(ingest(
        d,
        "f.parquet",
        &["--layout", "cam2.toml", "--embed-images"],
    ));
    let data = Dataset::read(&d.join("f.parquet")).unwrap();
    let at = data.channels.iter().position(|c| c == "cam.r_0_0").unwrap();
    assert_eq!(data.channels[at..at + 12].last().unwrap(), "cam.b_1_1");
    let seq = &data.sequences[0];
    let png = &seq.frames[0].image.as_ref().unwrap()[0];
    std::fs::write(d.join("f0.png"), png).unwrap();
    // Pillow's own cell means of the same frame (rows i*h//2 .. (i+1)*h//2).
    let script = "import sys, numpy as np\nfrom PIL import Image\n\
        a = np.asarray(Image.open(sys.argv[1]).convert('RGB'), dtype=np.float64)\n\
        h, w = a.shape[:2]\n\
        out = []\n\
        for i in range(2):\n\
        \x20   for j in range(2):\n\
        \x20       c = a[i*h//2:(i+1)*h//2, j*w//2:(j+1)*w//2]\n\
        \x20       out += list(c.reshape(-1, 3).mean(axis=0) / 255)\n\
        print(' '.join(repr(float(x)) for x in out))\n";
    let out = crate::common::python_command()
        .args(["-c", script])
        .arg(d.join("f0.png"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let want: Vec<f64> = String::from_utf8_lossy(&out.stdout)
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let got = &seq.values[at..at + 12];
    for (g, w) in got.iter().zip(&want) {
        assert!((g - w).abs() < 1e-9, "{got:?} != {want:?}");
    }
    assert!(
        want.iter().any(|v| *v > 0.05),
        "a black frame tests nothing: {want:?}"
    );
}
