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
    for (i, a) in labels.iter().enumerate() {
        for b in &labels[i + 1..] {
            let apart_x = a.0 + 7.0 * a.2 as f64 <= b.0 || b.0 + 7.0 * b.2 as f64 <= a.0;
            let apart_y = (a.1 - b.1).abs() >= 14.0;
            assert!(apart_x || apart_y, "labels overlap: {a:?} {b:?}");
        }
    }
}
