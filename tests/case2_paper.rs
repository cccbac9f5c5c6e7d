#![allow(clippy::unwrap_used)]
//! The committed Case 2 study (`docs/case2/paper`) as a new machine sees
//! it: `demo --case2 --budget paper` with no local runs regenerates the
//! synthetic demonstrations, adopts every committed unit, trains and
//! recognises nothing, and prints the table; `mtdata eval` of each
//! committed model on its regenerated training set reproduces the
//! best-weights RMSE in its `metrics.json` to 1e-6 relative.

use std::path::{Path, PathBuf};

use crate::common::{mtdata, ok, ok_both};

const UNITS: [(&str, &str); 4] = [
    ("heldout", "mtrnn"),
    ("heldout", "mtgru"),
    ("heldout_location", "mtrnn"),
    ("heldout_location", "mtgru"),
];

fn committed() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/case2/paper")
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        let dest = to.join(path.file_name().unwrap());
        if path.is_dir() {
            copy_tree(&path, &dest);
        } else {
            std::fs::copy(&path, &dest).unwrap();
        }
    }
}

#[test]
fn the_committed_paper_study_is_adopted_and_its_models_reproduce_their_metrics() {
    for (split, model) in UNITS {
        let record = committed().join(split).join(model).join("unit.json");
        let text = std::fs::read_to_string(&record).unwrap();
        assert!(
            text.contains("\"status\": \"done\""),
            "{split}/{model} is not finished: {text}"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A copy, so that nothing this run does can touch the committed units.
    copy_tree(&committed(), &d.join("units"));
    let (stdout, stderr) = ok_both(mtdata(
        &[
            "demo", "--case2", "--budget", "paper", "--units", "units", "-o", "out",
        ],
        d,
    ));
    for (split, model) in UNITS {
        assert!(
            stderr.contains(&format!(
                "{split}/{model}: finished in units: adopted, nothing to train"
            )),
            "{split}/{model} was not adopted:\n{stderr}"
        );
    }
    for trained in ["resumed at GD step", "to GD step", "recognize "] {
        assert!(
            !stderr.contains(trained),
            "a new machine trained or recognised ({trained}):\n{stderr}"
        );
    }
    assert!(
        stdout.contains("| MTRNN |") && stdout.contains("The paper's Case 2 claims"),
        "{stdout}"
    );

    for (split, model) in UNITS {
        let unit = committed().join(split).join(model);
        let data = match split {
            "heldout" => d.join("out/case2/train.parquet"),
            _ => d.join("out/case2/heldout_location/train.parquet"),
        };
        let json = ok(mtdata(
            &[
                "eval",
                unit.to_str().unwrap(),
                data.to_str().unwrap(),
                "--json",
            ],
            d,
        ));
        let eval: serde_json::Value = serde_json::from_str(&json).unwrap();
        let metrics: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(unit.join("metrics.json")).unwrap())
                .unwrap();
        let best = metrics["best"]["sequences"].as_array().unwrap();
        let now = eval["sequences"].as_array().unwrap();
        assert_eq!(best.len(), now.len(), "{split}/{model}");
        for (b, n) in best.iter().zip(now) {
            assert_eq!(b["sequence"], n["sequence"]);
            let id = n["sequence"].clone();
            let (b, n) = (b["rmse"].as_f64().unwrap(), n["rmse"].as_f64().unwrap());
            assert!(
                (b - n).abs() <= 1e-6 * b.abs(),
                "{split}/{model} {id}: metrics.json {b}, eval {n}"
            );
        }
    }
}
