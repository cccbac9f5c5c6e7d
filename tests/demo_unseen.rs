#![allow(clippy::unwrap_used)]
//! `demo --case2 --split commands` (issue 35) through the real binary, on
//! a 3 x 3 grid with one pair per verb never trained: the split leaves
//! every verb and noun trained, the raw-motion neighbour (which can only
//! answer a trained command) scores 0 on the unseen pairs, and the report
//! has every key of seen and unseen recognition and of generation.
//! Training is cut to 20 steps: this checks the study, not its accuracy
//! (the README's figures come from the full runs in release).

use serde_json::Value;

use crate::common::{fails, mtdata, ok};

/// A 3 x 3 set at one location, two repeats, 20 GD steps: the demo's
/// arguments without the split and the output.
const SMALL: [&str; 10] = [
    "demo",
    "--case2",
    "--budget",
    "quick",
    "--steps",
    "20",
    "--locations",
    "1",
    "--repeats",
    "2",
];

#[test]
fn the_commands_split_holds_out_pairs_that_memory_cannot_name() {
    let dir = tempfile::tempdir().unwrap();
    let args: Vec<&str> = SMALL
        .iter()
        .copied()
        .chain(["--split", "commands", "-o", "out"])
        .collect();
    ok(mtdata(&args, dir.path()));
    let case2 = dir.path().join("out/case2");
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(case2.join("results.json")).unwrap())
            .unwrap();
    let c = &r["heldout_commands"];
    // lift, push, point x ball, cup, car: verb i holds out noun i + 1 (mod 3).
    let unseen: Vec<&str> = c["unseen"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(unseen, ["lift cup", "push car", "point ball"]);
    // Every verb and every noun keeps trained pairs: the training set's
    // commands are the six others.
    let train =
        std::fs::read_to_string(case2.join("heldout_commands/recognition/mtrnn-candidates.json"))
            .unwrap();
    let rec: Value = serde_json::from_str(&train).unwrap();
    assert!(
        rec["judged"]["candidates"]
            .as_str()
            .unwrap()
            .contains("9 pairs"),
        "{}",
        rec["judged"]
    );
    assert_eq!(
        c["sequences"]["train"], 6,
        "one demonstration per trained pair"
    );
    let trained: Vec<String> = ["lift", "push", "point"]
        .iter()
        .flat_map(|v| ["ball", "cup", "car"].map(|n| format!("{v} {n}")))
        .filter(|p| !unseen.contains(&p.as_str()))
        .collect();
    for word in ["lift", "push", "point", "ball", "cup", "car"] {
        assert!(
            trained
                .iter()
                .filter(|p| p.split(' ').any(|w| w == word))
                .count()
                >= 2,
            "{word} keeps two trained pairs: {trained:?}"
        );
    }
    // The held-out pairs really are absent from the training data: they
    // are what `nearest` (which answers training commands) cannot answer.
    let nearest: Value = serde_json::from_str(
        &std::fs::read_to_string(case2.join("heldout_commands/recognition/mtrnn-nearest.json"))
            .unwrap(),
    )
    .unwrap();
    let mut unanswerable: Vec<&str> = nearest["judged"]["unanswerable"]
        .as_array()
        .unwrap()
        .iter()
        .map(|u| u[0].as_str().unwrap())
        .collect();
    unanswerable.sort_unstable();
    let mut expected = unseen.clone();
    expected.sort_unstable();
    assert_eq!(unanswerable, expected);
    // One held-out repeat of all nine pairs: six seen, three unseen.
    assert_eq!(c["sequences"]["heldout"], 9);
    let seen_unseen = |acc: &Value, n: (u64, u64)| {
        for slot in ["command", "verb", "noun"] {
            for k in ["seen", "unseen"] {
                let x = acc[slot][k].as_f64().unwrap();
                assert!((0.0..=1.0).contains(&x), "{slot} {k}: {acc}");
            }
        }
        assert_eq!(acc["judged"]["seen"], n.0, "{acc}");
        assert_eq!(acc["judged"]["unseen"], n.1, "{acc}");
    };
    let raw = &c["baseline"]["raw_nearest"];
    seen_unseen(raw, (6, 3));
    assert_eq!(
        raw["command"]["unseen"], 0.0,
        "memory cannot name an unseen pair"
    );
    seen_unseen(&c["baseline"]["raw_per_slot"], (6, 3));
    for model in ["mtrnn", "mtgru"] {
        let m = &c["models"][model];
        for method in ["candidates", "nearest", "output"] {
            seen_unseen(&m["recognition"][method], (6, 3));
        }
        // `nearest` answers a training sequence's command: 0 on unseen pairs.
        assert_eq!(m["recognition"]["nearest"]["command"]["unseen"], 0.0);
        for key in ["network_from_zero", "network_from_mean_state"] {
            assert!(m["generation"][key]["all"].as_f64().unwrap() > 0.0, "{m}");
            for group in ["head", "torso", "left_arm", "right_arm"] {
                assert!(
                    m["generation"][key]["groups"][group].as_f64().is_some(),
                    "{group}: {}",
                    m["generation"]
                );
            }
        }
        assert_eq!(m["generation"]["demonstrations"], 3);
        let plots = case2.join("heldout_commands/plots").join(model);
        assert!(plots.join("slow-states-seen-unseen.png").is_file());
        assert!(plots.join("generated-lift-cup-az_0.0-r0.png").is_file());
    }
    for key in ["mean_verb", "additive"] {
        assert!(c["baseline"]["generation"][key]["all"].as_f64().unwrap() > 0.0);
    }
    let table = std::fs::read_to_string(case2.join("table.md")).unwrap();
    assert!(table.contains("Held-out commands"), "{table}");
    assert!(table.contains("raw per slot"), "{table}");
}

#[test]
fn a_split_that_would_leave_a_word_untrained_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let base: Vec<&str> = SMALL.iter().copied().chain(["-o", "out"]).collect();
    let with = |extra: &[&str]| -> Vec<String> {
        base.iter().chain(extra).map(|s| (*s).to_owned()).collect()
    };
    let run = |extra: &[&str]| {
        let args = with(extra);
        fails(mtdata(
            &args.iter().map(String::as_str).collect::<Vec<_>>(),
            dir.path(),
        ))
    };
    // Every pair of "lift": the verb would keep nothing to learn from.
    let err = run(&[
        "--split",
        "commands",
        "--heldout-commands",
        "lift ball,lift cup,lift car",
    ]);
    assert!(
        err.contains("\"lift\"") && err.contains("too few trained pairs"),
        "{err}"
    );
    let err = run(&["--split", "commands", "--heldout-commands", "lift hammer"]);
    assert!(err.contains("not a pair of the set"), "{err}");
    let err = run(&["--split", "objects"]);
    assert!(err.contains("repeats, locations, commands"), "{err}");
    let err = run(&["--heldout-commands", "lift ball"]);
    assert!(err.contains("add commands to --split"), "{err}");
    let err = run(&["--split", "commands", "--verbs", "lift,push"]);
    assert!(err.contains("at least 3 verbs"), "{err}");
    // Nothing was written for the refused runs.
    assert!(!dir.path().join("out/case2/results.json").exists());
}
