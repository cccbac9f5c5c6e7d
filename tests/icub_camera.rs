#![allow(clippy::unwrap_used)]
//! `synth icub --camera` through the real binary: each session gets a
//! 30 Hz `cam/left` image port laid out as the yarpdatadumper lays one out
//! (`Type: Image;`, `seq stamp NNNNNNNN.ppm [rgb]` lines, one binary PPM per
//! frame), `inspect` reads it as an image port, the joint-only dataset is
//! the same as without the camera, and the object moves in the image as the
//! recorded head turns: the camera follows the gaze.

use std::path::Path;

use crate::common::{ingest_sessions, mtdata, ok};

/// A binary PPM's size and pixels.
fn ppm(path: &Path) -> (usize, usize, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap();
    let mut fields = Vec::new();
    let mut at = 0;
    while fields.len() < 4 {
        let end = at
            + bytes[at..]
                .iter()
                .position(u8::is_ascii_whitespace)
                .unwrap();
        fields.push(String::from_utf8(bytes[at..end].to_vec()).unwrap());
        at = end + 1;
    }
    assert_eq!(fields[0], "P6", "{}", path.display());
    assert_eq!(fields[3], "255");
    let (w, h) = (fields[1].parse().unwrap(), fields[2].parse().unwrap());
    assert_eq!(bytes.len() - at, w * h * 3, "{}", path.display());
    (w, h, bytes[at..].to_vec())
}

/// Mean column of the pixels that are neither wall nor table.
fn object_column(w: usize, px: &[u8]) -> Option<f64> {
    let (mut sum, mut n) = (0.0, 0.0);
    for (i, p) in px.chunks(3).enumerate() {
        if p != [205, 205, 214] && p != [150, 108, 66] {
            sum += (i % w) as f64;
            n += 1.0;
        }
    }
    (n > 20.0).then(|| sum / n)
}

/// (stamp s, values) of every line of a data.log.
fn log(path: &Path) -> Vec<(f64, Vec<String>)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            (
                f[1].parse().unwrap(),
                f[2..].iter().map(|s| (*s).to_owned()).collect(),
            )
        })
        .collect()
}

#[test]
fn the_camera_port_is_the_dumpers_and_follows_the_gaze() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let synth = |out: &str, camera: bool| {
        let mut args = vec![
            "synth",
            "icub",
            "-q",
            "-o",
            out,
            "--verbs",
            "lift",
            "--nouns",
            "ball,cup",
            "--locations",
            "2",
            "--repeats",
            "1",
        ];
        if camera {
            args.push("--camera");
        }
        ok(mtdata(&args, d));
    };
    synth("cam", true);
    synth("plain", false);
    let session = d.join("cam/lift-cup-az+35.0-r0");
    let port = session.join("cam/left");
    let info = std::fs::read_to_string(port.join("info.log")).unwrap();
    assert!(info.starts_with("Type: Image;\n"), "{info}");
    let frames = log(&port.join("data.log"));
    assert!(frames.len() > 100, "{} frames", frames.len());
    for (_, rest) in &frames {
        assert_eq!(rest.len(), 2);
        assert_eq!(rest[1], "[rgb]");
        let (w, h, _) = ppm(&port.join(&rest[0]));
        assert_eq!((w, h), (320, 240));
    }
    // About 30 Hz.
    let span = frames.last().unwrap().0 - frames[0].0;
    let rate = (frames.len() - 1) as f64 / span;
    assert!((28.0..31.0).contains(&rate), "{rate} Hz");
    let shown = ok(mtdata(&["inspect", &session.display().to_string()], d));
    let line = shown
        .lines()
        .find(|l| l.contains("/icub/cam/left"))
        .unwrap();
    assert!(line.contains("Image") && line.contains("30."), "{line}");
    // The sync figures, against the data.log itself.
    let json: serde_json::Value = serde_json::from_str(&ok(mtdata(
        &["inspect", &session.display().to_string(), "--json"],
        d,
    )))
    .unwrap();
    let cam = json["streams"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["port"] == "/icub/cam/left")
        .unwrap()
        .clone();
    let seqs: Vec<i64> = std::fs::read_to_string(port.join("data.log"))
        .unwrap()
        .lines()
        .map(|l| l.split_whitespace().next().unwrap().parse().unwrap())
        .collect();
    let dropped: i64 = seqs.windows(2).map(|w| w[1] - w[0] - 1).sum();
    assert_eq!(cam["dropped_packets"], dropped, "{cam}");
    let intervals: Vec<f64> = frames.windows(2).map(|w| (w[1].0 - w[0].0) * 1e3).collect();
    let longest = intervals.iter().copied().fold(0.0, f64::max);
    let mean = intervals.iter().sum::<f64>() / intervals.len() as f64;
    let sd = (intervals.iter().map(|i| (i - mean).powi(2)).sum::<f64>()
        / (intervals.len() - 1) as f64)
        .sqrt();
    let close = |key: &str, want: f64| {
        let got = cam[key].as_f64().unwrap();
        assert!((got - want).abs() < 1e-3, "{key}: {got}, want {want}");
    };
    close("max_interval_ms", longest);
    close("jitter_ms", sd);
    close("largest_gap_s", longest / 1e3);

    // The joints are what they are without the camera.
    let ingest = |root: &str, out: &str| {
        let names = ["lift-ball-az-35.0-r0", "lift-cup-az+35.0-r0"];
        let paths: Vec<String> = names.iter().map(|n| format!("{root}/{n}")).collect();
        ingest_sessions(d, &paths, out);
        mtdata_dataset::dataset::Dataset::read(&d.join(out)).unwrap()
    };
    let with = ingest("cam", "with.parquet");
    let without = ingest("plain", "without.parquet");
    assert_eq!(with.channels, without.channels);
    assert_eq!(with.sequences, without.sequences);

    // The object moves across the image against the recorded gaze yaw
    // (neck_yaw + eyes_version), at the camera's 320 px / 60 degrees.
    let head = log(&session.join("head/head/data.log"));
    let yaw_at = |t: f64| {
        let (_, v) = head
            .iter()
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .unwrap();
        v[2].parse::<f64>().unwrap() + v[4].parse::<f64>().unwrap()
    };
    let seen: Vec<(f64, f64)> = frames
        .iter()
        .filter_map(|(t, rest)| {
            let (w, _, px) = ppm(&port.join(&rest[0]));
            object_column(w, &px).map(|c| (*t, c))
        })
        .collect();
    assert!(seen.len() > 50, "the object is in {} frames", seen.len());
    let (first, mid) = (seen[0], seen[seen.len() / 2]);
    let turned = yaw_at(mid.0) - yaw_at(first.0);
    let moved = mid.1 - first.1;
    assert!(turned.abs() > 2.0, "the head turned {turned} degrees");
    let expected = -turned * 320.0 / 60.0;
    assert!(
        (moved - expected).abs() < 0.3 * expected.abs() + 3.0,
        "the object moved {moved} px while the gaze turned {turned} degrees (expected {expected} px)"
    );
}
