#![allow(clippy::unwrap_used)]
//! The CLI keeps the habits of cargo and ripgrep, through the real binary:
//! flags that do not apply are refused, `--help` shows effective defaults
//! and fits the terminal, the shipped layouts are built in (and `ingest`
//! picks one for `synth icub` bags), RUN then an optional DATASET, several
//! inputs to `inspect`, `--json` where a command reports, global `-q`/`-v`,
//! negative numbers, completions and man pages, colour on a terminal only,
//! a mean row in `eval`, JSON numbers without float noise, and plurals.

use std::path::Path;
use std::process::Command;

use crate::common::{fails, ingest_sessions, mtdata, ok, stderr, stdout, synth_demos};

/// Every subcommand path, `["ingest"]`, `["vocab", "add"]`, ...
fn subcommands() -> Vec<Vec<String>> {
    let top = ok(mtdata(&["--help"], Path::new(".")));
    let mut all = Vec::new();
    let names = |help: &str| -> Vec<String> {
        let Some(start) = help.find("Commands:") else {
            return Vec::new();
        };
        help[start..]
            .lines()
            .skip(1)
            .take_while(|l| l.starts_with("  "))
            .filter(|l| !l.starts_with("   "))
            .filter_map(|l| l.split_whitespace().next())
            .filter(|n| *n != "help")
            .map(str::to_owned)
            .collect()
    };
    for name in names(&top) {
        let help = ok(mtdata(&[&name, "--help"], Path::new(".")));
        all.push(vec![name.clone()]);
        for sub in names(&help) {
            all.push(vec![name.clone(), sub]);
        }
    }
    all
}

fn help_of(path: &[String]) -> String {
    let mut args: Vec<&str> = path.iter().map(String::as_str).collect();
    args.push("--help");
    ok(mtdata(&args, Path::new(".")))
}

#[test]
fn help_cites_only_what_a_user_has_and_examples_do_not_wrap() {
    let all = subcommands();
    assert!(all.len() > 15, "{all:?}");
    for path in &all {
        let help = help_of(path);
        for file in ["MODEL.md", "FORMATS.md", "STYLE.md", "../shared"] {
            assert!(!help.contains(file), "{path:?} cites {file}:\n{help}");
        }
        // An example command either fits on its line or continues with `\`;
        // a line after it that starts with a flag is a command clap wrapped.
        let lines: Vec<&str> = help.lines().collect();
        for pair in lines.windows(2) {
            let (line, next) = (pair[0].trim(), pair[1].trim());
            if line.starts_with("mtdata ") && !line.ends_with('\\') {
                assert!(
                    !next.starts_with('-') && !next.starts_with('>'),
                    "{path:?}: an example wraps:\n{line}\n{next}"
                );
            }
        }
    }
}

#[test]
fn train_help_gives_the_presets_defaults_and_ingest_the_rate() {
    let help = ok(mtdata(&["train", "--help"], Path::new(".")));
    for (flag, default) in [
        ("--lr", "[default: 1e-4, from the preset]"),
        ("--fast", "[default: 100 from preset case1, 450 from case2]"),
        ("--epochs", "[default: 30, from the preset]"),
        ("--alpha", "[default: 0.9, from the preset]"),
        ("--schedule", "[default: algorithm1, from the preset]"),
    ] {
        let at = help
            .find(&format!("{flag} <"))
            .unwrap_or_else(|| panic!("{flag}"));
        let next = help[at..].find("\n  -").unwrap_or(help.len() - at);
        let text = help[at..at + next]
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        assert!(text.contains(default), "{flag}: {}", &help[at..at + next]);
    }
    let help = ok(mtdata(&["ingest", "--help"], Path::new(".")));
    let help = help.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(help.contains("10 for icub43 and icub43-ros"), "{help}");
    assert!(help.contains("icub43-ros for ROS recordings"), "{help}");
}

#[test]
fn flags_the_schedule_does_not_use_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(mtdata(&["synth", "case1", "-o", "c1.parquet"], d));
    // --steps under algorithm1 (the preset's schedule) used to be ignored.
    let err = fails(mtdata(
        &["train", "c1.parquet", "--steps", "100", "-o", "run"],
        d,
    ));
    assert!(
        err.contains("--steps") && err.contains("--schedule batch"),
        "{err}"
    );
    assert!(!d.join("run").exists());
    let err = fails(mtdata(
        &[
            "train",
            "c1.parquet",
            "--schedule",
            "batch",
            "--epochs",
            "3",
            "-o",
            "run",
        ],
        d,
    ));
    assert!(
        err.contains("--epochs") && err.contains("algorithm1"),
        "{err}"
    );
    // A negative number is a value, refused with a reason.
    let err = fails(mtdata(
        &["train", "c1.parquet", "--lr", "-1", "-o", "run"],
        d,
    ));
    assert!(err.contains("--lr") && err.contains("-1"), "{err}");
    assert!(!err.contains("unexpected argument"), "{err}");
}

#[test]
fn ingest_reads_synth_bags_without_a_layout_and_layouts_are_built_in() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(mtdata(
        &[
            "synth",
            "icub",
            "-o",
            "bags",
            "--format",
            "ros2-mcap",
            "--verbs",
            "lift",
            "--nouns",
            "ball,cup",
            "--locations",
            "1",
            "--repeats",
            "1",
        ],
        d,
    ));
    let bags: Vec<String> = ["lift-ball-az+0.0-r0.mcap", "lift-cup-az+0.0-r0.mcap"]
        .iter()
        .map(|b| format!("bags/{b}"))
        .collect();
    let mut args = vec!["ingest"];
    args.extend(bags.iter().map(String::as_str));
    args.extend(["-o", "x.parquet"]);
    ok(mtdata(&args, d));
    let shown = ok(mtdata(&["inspect", "x.parquet"], d));
    assert!(shown.contains("layout icub43-ros"), "{shown}");

    // The shipped layouts are listed, and each prints as a layout file.
    let list = ok(mtdata(&["layouts"], d));
    let names = [
        "icub43",
        "icub43-cam",
        "icub43-ros",
        "icub43-ros-cam",
        "paired",
        "stacked",
        "ros-example",
        "ros-fixture",
    ];
    for name in names {
        assert!(list.contains(name), "{list}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&ok(mtdata(&["layouts", "--json"], d))).unwrap();
    assert_eq!(json.as_array().unwrap().len(), names.len());
    let text = ok(mtdata(&["layouts", "show", "icub43-ros"], d));
    std::fs::write(d.join("mine.toml"), text).unwrap();
    args.truncate(args.len() - 2);
    args.extend(["-o", "y.parquet", "--layout", "mine.toml"]);
    ok(mtdata(&args, d));
    let err = fails(mtdata(&["layouts", "show", "nao"], d));
    assert!(err.contains("icub43-ros"), "{err}");

    // A recording the picked layout does not fit says which layout to give.
    synth_demos(d, "lift", "ball", 1, 1);
    let err = fails(mtdata(
        &[
            "ingest",
            "demos/lift-ball-az+0.0-r0",
            &bags[0],
            "-o",
            "z.parquet",
        ],
        d,
    ));
    assert!(
        err.contains("mix 1 ROS recordings and 1 yarp sessions") && err.contains("--layout"),
        "{err}"
    );
    let fixture = "../shared/fixtures/ros/rosbags-rs/test_bag_mcap";
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    if repo.join(fixture).exists() {
        let err = fails(mtdata(
            &[
                "ingest",
                &repo.join(fixture).display().to_string(),
                "-o",
                "z.parquet",
            ],
            d,
        ));
        assert!(
            err.contains("no --layout was given, so the shipped `icub43-ros` was used"),
            "{err}"
        );
    }
}

#[test]
fn run_then_an_optional_dataset_and_json_where_a_command_reports() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(mtdata(&["synth", "case1", "-o", "c1.parquet"], d));
    let trained = ok(mtdata(
        &[
            "train",
            "c1.parquet",
            "--schedule",
            "batch",
            "--steps",
            "5",
            "--fast",
            "8",
            "--slow",
            "2",
            "--json",
            "-o",
            "run",
        ],
        d,
    ));
    let json: serde_json::Value = serde_json::from_str(&trained).unwrap();
    assert_eq!(json["steps"], 5);
    assert_eq!(json["sequences"], 2);
    assert!(json["metrics"]["best"].is_object(), "{json}");

    // Without DATASET, the run's training dataset (source.json) is used.
    let with = ok(mtdata(&["eval", "run", "c1.parquet", "--json"], d));
    let without = ok(mtdata(&["eval", "run", "--json"], d));
    assert_eq!(with, without);
    let table = ok(mtdata(&["eval", "run"], d));
    assert!(table.contains("mean of 2"), "{table}");
    let json: serde_json::Value = serde_json::from_str(&with).unwrap();
    assert!(json["mean_rmse_data"].as_f64().unwrap() > 0.0, "{json}");
    ok(mtdata(&["recognize", "run", "--json"], d));
    let json: serde_json::Value = serde_json::from_str(&ok(mtdata(
        &["activity", "run", "-o", "act.parquet", "--json"],
        d,
    )))
    .unwrap();
    assert_eq!(json["fast_units"], 8, "{json}");

    // generate and plot take DATASET after RUN too (and still --dataset).
    let seq = "seq1";
    let generated = ok(mtdata(
        &[
            "generate",
            "run",
            "c1.parquet",
            "--sequence",
            seq,
            "--json",
            "-o",
            "g.parquet",
        ],
        d,
    ));
    let json: serde_json::Value = serde_json::from_str(&generated).unwrap();
    assert_eq!(json["output"], "g.parquet");
    let plotted = ok(mtdata(
        &[
            "plot",
            "run",
            "--dataset",
            "c1.parquet",
            "--json",
            "-o",
            "plots",
        ],
        d,
    ));
    let json: serde_json::Value = serde_json::from_str(&plotted).unwrap();
    assert!(json["files"].as_array().unwrap().len() >= 8, "{json}");
    ok(mtdata(
        &["plot", "run", "c1.parquet", "-o", "plots", "--force"],
        d,
    ));
}

#[test]
fn inspect_takes_several_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let json: serde_json::Value = serde_json::from_str(&ok(mtdata(
        &[
            "synth",
            "icub",
            "-o",
            "other",
            "--verbs",
            "lift",
            "--nouns",
            "cup",
            "--locations",
            "1",
            "--repeats",
            "1",
            "--json",
        ],
        d,
    )))
    .unwrap();
    assert_eq!(json["demonstrations"], 1, "{json}");
    synth_demos(d, "lift", "ball,cup", 1, 1);
    let a = "demos/lift-ball-az+0.0-r0";
    let b = "demos/lift-cup-az+0.0-r0";
    let both = ok(mtdata(&["inspect", a, b], d));
    assert!(both.contains(&format!("==> {a} <==")), "{both}");
    assert!(both.contains(&format!("==> {b} <==")), "{both}");
    let one = ok(mtdata(&["inspect", a], d));
    assert!(!one.contains("==>"), "{one}");
    let json: serde_json::Value =
        serde_json::from_str(&ok(mtdata(&["inspect", a, b, "--json"], d))).unwrap();
    assert_eq!(json.as_array().unwrap().len(), 2);
}

#[test]
fn quiet_and_verbose_are_global_and_words_are_plural_only_when_many() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    synth_demos(d, "lift", "ball,cup", 1, 1);
    let a = "demos/lift-ball-az+0.0-r0";
    let b = "demos/lift-cup-az+0.0-r0";
    // The default: a line per input and the result.
    let normal = ok(mtdata(&["ingest", a, b, "-o", "x.parquet"], d));
    assert_eq!(normal.lines().count(), 3, "{normal}");
    assert!(normal.contains(": 1 sequence, "), "{normal}");
    assert!(!normal.contains("1 sequences"), "{normal}");
    // -v: every stream and sequence.
    let verbose = ok(mtdata(
        &["-v", "ingest", a, b, "-o", "x.parquet", "--force"],
        d,
    ));
    assert!(verbose.contains("  stream left_arm <- "), "{verbose}");
    assert!(
        verbose.contains("  sequence lift-ball-az+0.0-r0: "),
        "{verbose}"
    );
    // -q, after the subcommand too: nothing but errors and warnings.
    let out = mtdata(&["ingest", a, "-o", "x.parquet", "--force", "-q"], d);
    assert!(out.status.success());
    assert_eq!(stdout(&out), "");
    assert_eq!(stderr(&out), "");
    let err = stderr(&mtdata(&["-q", "-v", "inspect", a], d));
    assert!(err.contains("cannot be used with"), "{err}");
    // JSON numbers carry no float noise: 4.1 s is 4.1.
    let json = ok(mtdata(
        &["ingest", a, "-o", "x.parquet", "--force", "--json"],
        d,
    ));
    for noise in ["00000000", "99999999"] {
        assert!(!json.contains(noise), "{json}");
    }
}

#[test]
fn completions_and_man_pages() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let bash = ok(mtdata(&["completions", "bash"], d));
    assert!(
        bash.contains("_mtdata()") && bash.contains("complete -F"),
        "{bash}"
    );
    assert!(bash.contains("layouts") && bash.contains("--rate-hz"));
    for shell in ["zsh", "fish", "powershell"] {
        assert!(ok(mtdata(&["completions", shell], d)).contains("mtdata"));
    }
    // The bash script loads in bash and completes a subcommand.
    std::fs::write(d.join("mtdata.bash"), &bash).unwrap();
    let script = "source ./mtdata.bash; COMP_WORDS=(mtdata lay); COMP_CWORD=1; _mtdata mtdata lay mtdata; echo \"${COMPREPLY[@]}\"";
    let out = Command::new("bash")
        .args(["-c", script])
        .current_dir(d)
        .output()
        .unwrap();
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        "layouts",
        "{out:?}"
    );

    ok(mtdata(&["manpages", "-o", "man"], d));
    for page in [
        "mtdata.1",
        "mtdata-ingest.1",
        "mtdata-vocab-add.1",
        "mtdata-layouts.1",
    ] {
        let text = std::fs::read_to_string(d.join("man").join(page))
            .unwrap_or_else(|e| panic!("{page}: {e}"));
        assert!(text.starts_with(".ie") || text.contains(".TH"), "{page}");
    }
}

#[test]
fn errors_are_coloured_on_a_terminal_only() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Piped: plain text.
    let err = fails(mtdata(&["inspect", "missing"], d));
    assert!(!err.contains('\x1b'), "{err:?}");
    // Forced colour (what a terminal gets): a coloured `error:`.
    let run = |vars: &[(&str, &str)]| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_mtdata"));
        c.args(["inspect", "missing"]).current_dir(d);
        for (k, v) in vars {
            c.env(k, v);
        }
        String::from_utf8_lossy(&c.output().unwrap().stderr).into_owned()
    };
    let coloured = run(&[("CLICOLOR_FORCE", "1")]);
    assert!(coloured.starts_with("\x1b["), "{coloured:?}");
    assert!(coloured.contains("error:"), "{coloured:?}");
    // NO_COLOR wins.
    let plain = run(&[("CLICOLOR_FORCE", "1"), ("NO_COLOR", "1")]);
    assert!(plain.starts_with("error: "), "{plain:?}");
}

#[test]
fn lerobot_tasks_are_commands_and_an_import_keeps_ids_and_layout() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 2 x 2 commands, 2 repeats: 8 demonstrations worded in several ways.
    let demos = synth_demos(d, "lift,push", "ball,cup", 1, 2);
    ingest_sessions(d, &demos, "x.parquet");
    let transcripts: std::collections::BTreeSet<String> = std::fs::read_dir(d.join("demos"))
        .unwrap()
        .filter_map(|e| std::fs::read_to_string(e.unwrap().path().join("command.txt")).ok())
        .map(|t| t.trim().to_owned())
        .collect();
    assert!(transcripts.len() > 4, "{transcripts:?}");

    let export = |extra: &[&str], out: &str| -> serde_json::Value {
        let mut args = vec!["export", "lerobot", "x.parquet", "-o", out, "--json"];
        args.extend_from_slice(extra);
        serde_json::from_str(&ok(mtdata(&args, d))).unwrap()
    };
    let json = export(&[], "lr");
    let tasks: Vec<&str> = json["tasks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap())
        .collect();
    let mut sorted = tasks.clone();
    sorted.sort_unstable();
    assert_eq!(
        sorted,
        [
            "lift the ball",
            "lift the cup",
            "push the ball",
            "push the cup"
        ]
    );
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("lr/meta/info.json")).unwrap())
            .unwrap();
    assert_eq!(info["robot_type"], "icub");
    assert_eq!(info["mtdata"]["layout"], "icub43");
    // --task transcript keeps one task per wording.
    let json = export(&["--task", "transcript"], "lr2");
    assert_eq!(json["tasks"].as_array().unwrap().len(), transcripts.len());

    // The import gives back the sequence ids, the transcripts and the layout name.
    let json: serde_json::Value = serde_json::from_str(&ok(mtdata(
        &["import", "lerobot", "lr", "-o", "back.parquet", "--json"],
        d,
    )))
    .unwrap();
    assert_eq!(json["tasks"].as_array().unwrap().len(), 4, "{json}");
    assert_eq!(json["sequences"], 8, "{json}");
    let back = mtdata_dataset::dataset::Dataset::read(&d.join("back.parquet")).unwrap();
    let original = mtdata_dataset::dataset::Dataset::read(&d.join("x.parquet")).unwrap();
    let ids = |ds: &mtdata_dataset::dataset::Dataset| -> Vec<(String, Option<String>)> {
        ds.sequences
            .iter()
            .map(|s| (s.id.clone(), s.command.clone()))
            .collect()
    };
    assert_eq!(ids(&back), ids(&original));
    let shown = ok(mtdata(&["inspect", "back.parquet"], d));
    assert!(shown.contains("layout icub43"), "{shown}");
}

#[test]
fn a_write_error_names_the_output_not_its_temporary_file() {
    // Nobody, root included, may create a file in /sys.
    let dir = tempfile::tempdir().unwrap();
    let err = fails(mtdata(
        &["synth", "case1", "-o", "/sys/c1.parquet"],
        dir.path(),
    ));
    assert!(err.contains("cannot create /sys/c1.parquet:"), "{err}");
    assert!(!err.contains("tmp"), "{err}");
}
