#![allow(clippy::unwrap_used)]
//! `mtdata plot` draws figures a reader can read, checked on the SVGs the
//! binary writes for a 16-sequence run: groups of more than 8 lines are
//! split into panels that each have a legend, integer axes have integer
//! ticks, no tick reads `-0`, the log axis is labelled down to the data,
//! Cs trajectories are coloured by command with a legend of commands, and
//! point labels never overlap. The glyph baseline (`.` not raised) is a unit
//! test in `plot/src/lib.rs`, where the font is drawn.

use std::path::Path;

use crate::common::{ingest_sessions, mtdata, ok, synth_demos};

/// The text of every `<text>` element of an SVG.
fn texts(svg: &Path) -> Vec<(f64, f64, String)> {
    let body = std::fs::read_to_string(svg).unwrap();
    body.split("<text ")
        .skip(1)
        .map(|t| {
            let attr = |name: &str| -> f64 {
                let at = t.find(&format!(" {name}=\"")).map(|i| i + name.len() + 3);
                at.and_then(|i| t[i..].split('"').next()?.parse().ok())
                    .unwrap_or(f64::NAN)
            };
            let x = t
                .strip_prefix("x=\"")
                .and_then(|r| r.split('"').next()?.parse().ok())
                .unwrap_or(f64::NAN);
            let content = t[t.find('>').unwrap() + 1..t.find("</text>").unwrap()].trim();
            (x, attr("y"), content.to_owned())
        })
        .collect()
}

/// The points of every `<polyline>` of an SVG with more than 2 points (the
/// data lines; axes, ticks, grid lines and legend samples have 2).
fn data_lines(svg: &Path) -> Vec<Vec<(f64, f64)>> {
    let body = std::fs::read_to_string(svg).unwrap();
    body.split("<polyline ")
        .skip(1)
        .filter_map(|t| {
            let at = t.find(" points=\"")? + 9;
            let pts: Vec<(f64, f64)> = t[at..]
                .split('"')
                .next()?
                .split_whitespace()
                .filter_map(|p| {
                    let (x, y) = p.split_once(',')?;
                    Some((x.parse().ok()?, y.parse().ok()?))
                })
                .collect();
            (pts.len() > 2).then_some(pts)
        })
        .collect()
}

/// The centres of the markers of an SVG: circles, and triangles' centroids.
fn markers(svg: &Path) -> Vec<(f64, f64)> {
    let body = std::fs::read_to_string(svg).unwrap();
    let num = |t: &str, name: &str| -> Option<f64> {
        let at = t.find(&format!(" {name}=\""))? + name.len() + 3;
        t[at..].split('"').next()?.parse().ok()
    };
    let mut out: Vec<(f64, f64)> = body
        .split("<circle")
        .skip(1)
        .filter_map(|t| Some((num(t, "cx")?, num(t, "cy")?)))
        .collect();
    for t in body.split("<polygon").skip(1) {
        let Some(at) = t.find(" points=\"") else {
            continue;
        };
        let pts: Vec<(f64, f64)> = t[at + 9..]
            .split('"')
            .next()
            .unwrap_or("")
            .split_whitespace()
            .filter_map(|p| {
                let (x, y) = p.split_once(',')?;
                Some((x.parse().ok()?, y.parse().ok()?))
            })
            .collect();
        if pts.len() == 3 {
            let n = pts.len() as f64;
            out.push((
                pts.iter().map(|p| p.0).sum::<f64>() / n,
                pts.iter().map(|p| p.1).sum::<f64>() / n,
            ));
        }
    }
    out
}

#[test]
fn every_figure_is_readable() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let demos = synth_demos(d, "lift,push", "ball,cup", 2, 2);
    ingest_sessions(d, &demos, "d.parquet");
    ok(mtdata(
        &[
            "train",
            "d.parquet",
            "--preset",
            "case2",
            "--fast",
            "20",
            "--slow",
            "4",
            "--optimizer",
            "adam",
            "--lr",
            "3e-3",
            "--schedule",
            "batch",
            "--steps",
            "150",
            "-q",
            "-o",
            "run",
        ],
        d,
    ));
    let report = ok(mtdata(&["recognize", "run", "--json", "-q"], d));
    std::fs::write(d.join("rec.json"), report).unwrap();
    ok(mtdata(
        &[
            "plot",
            "run",
            "-q",
            "-o",
            "plots",
            "--recognition",
            "rec.json",
        ],
        d,
    ));
    let plots = d.join("plots");
    // The confusion says what was judged: the observed fraction, and that
    // this is the training data.
    let confusion = texts(&plots.join("confusion.svg"));
    assert!(
        confusion
            .iter()
            .any(|(_, _, t)| t
                == "first 50% of each sequence observed; the TRAINING data, not held out"),
        "{confusion:?}"
    );
    let all: Vec<String> = [
        "curve",
        "predictions",
        "activity",
        "slow_trajectories",
        "slow_states",
    ]
    .iter()
    .flat_map(|f| texts(&plots.join(format!("{f}.svg"))))
    .map(|(_, _, t)| t)
    .collect();
    for t in &all {
        let number = t.parse::<f64>();
        assert!(
            !(number.is_ok_and(|v| v == 0.0) && t.starts_with('-')),
            "a `{t}` tick"
        );
    }

    // Predictions: 16-joint arms become two panels of 8, each with a legend.
    let predictions = texts(&plots.join("predictions.svg"));
    let has = |list: &[(f64, f64, String)], s: &str| list.iter().any(|(_, _, t)| t == s);
    for part in [
        "left_arm, channels 1-8 of 16",
        "left_arm, channels 9-16 of 16",
    ] {
        assert!(has(&predictions, part), "no panel `{part}`");
    }
    for joint in [
        "left_arm.l_shoulder_pitch",
        "left_arm.l_pinky",
        "right_arm.r_pinky",
    ] {
        assert!(has(&predictions, joint), "no legend entry {joint}");
    }
    // No legend covers a data line: each legend (the sample line, 22 px,
    // and the label, about 7 px a character and 12 high) lies where no
    // data line passes, checked on every point and segment midpoint.
    let lines = data_lines(&plots.join("predictions.svg"));
    assert!(lines.len() >= 41, "{} data lines", lines.len());
    let legend_boxes: Vec<(f64, f64, f64, f64, String)> = predictions
        .iter()
        .filter(|(_, _, t)| t.contains('.') && t.parse::<f64>().is_err() && !t.contains(' '))
        .map(|(x, y, t)| {
            (
                x - 24.0,
                y - 2.0,
                x + 7.0 * t.len() as f64,
                y + 12.0,
                t.clone(),
            )
        })
        .collect();
    assert!(
        legend_boxes.len() >= 43,
        "{} legend entries",
        legend_boxes.len()
    );
    for line in &lines {
        let mids = line
            .windows(2)
            .map(|w| ((w[0].0 + w[1].0) / 2.0, (w[0].1 + w[1].1) / 2.0));
        for (x, y) in line.iter().copied().chain(mids) {
            for b in &legend_boxes {
                assert!(
                    !(b.0 <= x && x <= b.2 && b.1 <= y && y <= b.3),
                    "the legend entry `{}` covers a data line at ({x}, {y})",
                    b.4
                );
            }
        }
    }
    // Joint angles are in degrees, which the layout says.
    assert!(has(&predictions, "degrees"), "no `degrees` axis");
    assert!(
        predictions
            .iter()
            .any(|(_, _, t)| t.contains("vs recorded (thick, light)"))
    );

    // Steps are integers: 0, 5, 10, ... and never 5.0.
    assert!(has(&predictions, "10") && !has(&predictions, "10.0"));

    // The curve: GD steps as integers, the log axis labelled near its bottom.
    let curve = texts(&plots.join("curve.svg"));
    let integer_ticks = |list: &[(f64, f64, String)]| {
        list.iter()
            .filter(|(_, _, t)| t.ends_with(".0") && t.parse::<f64>().is_ok())
            .count()
    };
    assert!(
        has(&curve, "100") && integer_ticks(&curve) == 0,
        "{curve:?}"
    );
    let csv = std::fs::read_to_string(d.join("run/curve.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "loss").unwrap();
    let lowest = csv
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(col)?.parse::<f64>().ok())
        .fold(f64::INFINITY, f64::min);
    let lowest_label = curve
        .iter()
        .filter(|(_, _, t)| t.contains("e-"))
        .filter_map(|(_, _, t)| t.parse::<f64>().ok())
        .fold(f64::INFINITY, f64::min);
    assert!(
        lowest_label <= lowest * 2.5,
        "lowest y label {lowest_label}, lowest loss {lowest}"
    );
    assert!(has(
        &curve,
        "MTRNN: training loss (mean over the batch of sequences)"
    ));

    // Cs trajectories: a colour and a legend entry per command.
    let trajectories = texts(&plots.join("slow_trajectories.svg"));
    for command in ["lift ball", "lift cup", "push ball", "push cup"] {
        assert!(has(&trajectories, command), "no legend entry {command}");
    }
    assert!(!has(&trajectories, "lift-ball-az-35.0-r0"));

    // Slow states: sequence labels do not overlap (7 px a character, 14 px high).
    let labels: Vec<(f64, f64, usize)> = texts(&plots.join("slow_states.svg"))
        .into_iter()
        .filter(|(_, _, t)| t.contains("-az"))
        .map(|(x, y, t)| (x, y, t.len()))
        .collect();
    assert!(labels.len() >= 4, "{labels:?}");
    // ... and cover no marker: no marker's centre within a label's box.
    for (x, y) in markers(&plots.join("slow_states.svg")) {
        for l in &labels {
            let inside = l.0 - 3.0 <= x
                && x <= l.0 + 7.0 * l.2 as f64 + 3.0
                && l.1 - 3.0 <= y
                && y <= l.1 + 15.0;
            assert!(!inside, "a label at {l:?} covers the marker at ({x}, {y})");
        }
    }
    for (i, a) in labels.iter().enumerate() {
        for b in &labels[i + 1..] {
            let apart_x = a.0 + 7.0 * a.2 as f64 <= b.0 || b.0 + 7.0 * b.2 as f64 <= a.0;
            let apart_y = (a.1 - b.1).abs() >= 14.0;
            assert!(apart_x || apart_y, "labels overlap: {a:?} {b:?}");
        }
    }
}
