#![allow(clippy::unwrap_used)]
//! The committed Case 2 study (`docs/case2/paper`) as a new machine sees
//! it: `demo --case2 --budget paper` with no local runs regenerates the
//! synthetic demonstrations, adopts every committed unit, trains and
//! recognises nothing, and prints the table; `mtdata eval` of each
//! committed model on its regenerated training set reproduces the
//! best-weights RMSE in its `metrics.json` to [`TOLERANCE`].

use std::path::{Path, PathBuf};

use crate::common::{mtdata, ok, ok_both};

/// How closely `mtdata eval` must reproduce a committed unit's per-sequence
/// RMSE, relative. The units were trained on an AVX2 machine, where eval
/// matched to 1e-6; faer's GEMM picks AVX-512 kernels where the CPU has
/// them, and those sum f32 products in another order: on such a machine
/// the largest difference over the four units was 1.7e-6. 1e-5 still tells
/// any change to the model or the data apart.
const TOLERANCE: f64 = 1e-5;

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
        let mut worst = (0.0f64, serde_json::Value::Null);
        for (b, n) in best.iter().zip(now) {
            assert_eq!(b["sequence"], n["sequence"]);
            let (rb, rn) = (b["rmse"].as_f64().unwrap(), n["rmse"].as_f64().unwrap());
            let rel = (rb - rn).abs() / rb.abs();
            if rel > worst.0 {
                worst = (rel, n["sequence"].clone());
            }
        }
        println!(
            "{split}/{model}: largest relative RMSE difference {:.2e} ({})",
            worst.0, worst.1
        );
        assert!(
            worst.0 <= TOLERANCE,
            "{split}/{model} {}: eval differs from metrics.json by {:.2e} relative",
            worst.1,
            worst.0
        );
    }
}
