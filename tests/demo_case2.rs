#![allow(clippy::unwrap_used)]
//! `mtdata demo --case2 --budget quick` end to end through the real binary:
//! synthetic iCub sessions, ingest, both models trained, held-out evaluation
//! and recognition, the Table V-style table and the plots. Training is cut
//! to 20 steps (`--steps`), since a debug build trains about 50x slower;
//! the README's figures come from the full quick budget in release.

use std::process::Command;

#[test]
fn the_quick_case2_demo_leaves_the_table_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_mtdata"))
        .args([
            "demo", "--case2", "--budget", "quick", "--steps", "20", "-o", "out",
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let case2 = dir.path().join("out/case2");
    let table = std::fs::read_to_string(case2.join("table.md")).unwrap();
    for model in ["MTRNN", "MTGRU"] {
        let row = table
            .lines()
            .find(|l| l.starts_with(&format!("| {model} |")))
            .unwrap();
        // Recognition of the 18 held-out demonstrations is reported, as percentages.
        assert!(row.contains("% of 18"), "{row}");
    }
    assert!(table.contains("SYNTHETIC"), "{table}");
    for model in ["mtrnn", "mtgru"] {
        for plot in [
            "curve",
            "predictions",
            "activity",
            "slow_trajectories",
            "slow_states",
        ] {
            let png = case2.join("plots").join(model).join(format!("{plot}.png"));
            assert!(
                std::fs::metadata(&png).unwrap().len() > 10_000,
                "{}",
                png.display()
            );
        }
    }
    // Held-out sessions are the second repeat of each command and location.
    let heldout = mtdata::dataset::Dataset::read(&case2.join("heldout.parquet")).unwrap();
    assert_eq!(heldout.sequences.len(), 18);
    assert!(heldout.sequences.iter().all(|s| s.id.ends_with("-r1")));
}
