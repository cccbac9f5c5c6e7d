//! `mtdata demo --case2`: the paper's Case 2 study on synthetic iCub
//! demonstrations, run as the same subcommands a user would type (synth icub,
//! ingest, train, eval, recognize, plot), so the demo exercises exactly the
//! tested paths and every intermediate file is there to inspect.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, bail};
use mtdata_learner::{ModelKind, Preset};

/// What one budget runs.
struct Plan {
    verbs: &'static str,
    objects: &'static str,
    locations: &'static str,
    repeats: &'static str,
    train: Vec<&'static str>,
}

fn plan(quick: bool) -> Plan {
    if quick {
        // 3 x 3 commands at 2 locations, 2 demonstrations each: one to train, one held out.
        Plan {
            verbs: "lift,push,point",
            objects: "ball,cup,car",
            locations: "2",
            repeats: "2",
            train: vec![
                "--fast",
                "40",
                "--slow",
                "6",
                "--optimizer",
                "adam",
                "--lr",
                "1e-3",
                "--schedule",
                "batch",
                "--steps",
                "600",
                "--clip",
                "1",
            ],
        }
    } else {
        // The paper's 9 x 9 commands at 6 locations; Table IV sizes (F 450, S 8), trained
        // with Adam on the batch schedule so it finishes in minutes rather than days.
        Plan {
            verbs: "all",
            objects: "all",
            locations: "6",
            repeats: "2",
            train: vec![
                "--preset",
                "case2",
                "--optimizer",
                "adam",
                "--lr",
                "1e-3",
                "--schedule",
                "batch",
                "--steps",
                "300",
                "--clip",
                "1",
            ],
        }
    }
}

fn mtdata(args: &[&str], quiet: bool) -> anyhow::Result<String> {
    let exe = std::env::current_exe().context("cannot find the mtdata executable")?;
    eprintln!("$ mtdata {}", args.join(" "));
    let out = Command::new(exe)
        .args(args)
        .output()
        .with_context(|| format!("cannot run mtdata {}", args.join(" ")))?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        bail!("mtdata {} failed: {}", args.join(" "), stderr.trim());
    }
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    if !quiet {
        print!("{stdout}");
    }
    Ok(stdout)
}

fn sessions(dir: &Path, repeat: &str) -> anyhow::Result<Vec<String>> {
    let mut found: Vec<String> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot list {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir() && p.to_string_lossy().ends_with(&format!("-r{repeat}")))
        .map(|p| p.display().to_string())
        .collect();
    found.sort();
    Ok(found)
}

/// Runs the study into `out`; `quick` is the CI budget, `steps` overrides its training steps.
pub fn run(quick: bool, steps: Option<usize>, out: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let p = plan(quick);
    let steps = steps.map(|n| n.to_string());
    let mut train_flags: Vec<&str> = p.train.clone();
    if let (Some(n), Some(i)) = (&steps, train_flags.iter().position(|f| *f == "--steps")) {
        train_flags[i + 1] = n;
    }
    let s = |x: &Path| x.display().to_string();
    let demos = out.join("demos");
    mtdata(
        &[
            "synth",
            "icub",
            "-o",
            &s(&demos),
            "--verbs",
            p.verbs,
            "--objects",
            p.objects,
            "--locations",
            p.locations,
            "--repeats",
            p.repeats,
            "--force",
        ],
        false,
    )?;
    let (train, test) = (out.join("train.parquet"), out.join("heldout.parquet"));
    for (path, repeat) in [(&train, "0"), (&test, "1")] {
        let mut args = vec!["ingest".to_owned()];
        args.extend(sessions(&demos, repeat)?);
        args.extend(["-o".to_owned(), s(path)]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        mtdata(&args, true)?;
    }
    let mut table = String::new();
    let _ = writeln!(
        table,
        "Case 2 (Table V style) on SYNTHETIC iCub demonstrations, budget {}",
        if quick { "quick" } else { "paper" }
    );
    let _ = writeln!(
        table,
        "| model | train RMSE | held-out RMSE (slow state 0) | held-out recognition: command / verb / noun (chance 1/81, 1/9, 1/9) | ms per batch step | paper's error | paper's ms per GD step |"
    );
    let _ = writeln!(table, "|---|---|---|---|---|---|---|");
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let model = kind.as_str();
        let (paper_err, paper_ms) = Preset::Case2.paper_result(kind);
        let run = out.join("runs").join(model);
        let mut args = vec!["train", "--model", model, "--force", "-o"];
        let run_s = s(&run);
        let train_s = s(&train);
        args.push(&run_s);
        args.extend(train_flags.iter().copied());
        args.insert(1, &train_s);
        mtdata(&args, false)?;
        let metrics: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(run.join("metrics.json")).context("reading metrics.json")?,
        )?;
        let mean = |key: &str, v: &serde_json::Value| -> f64 {
            let seqs = v["sequences"].as_array().cloned().unwrap_or_default();
            let sq: f64 = seqs
                .iter()
                .filter_map(|s| s[key].as_f64())
                .map(|x| x * x)
                .sum();
            (sq / seqs.len().max(1) as f64).sqrt()
        };
        let test_s = s(&test);
        let eval: serde_json::Value =
            serde_json::from_str(&mtdata(&["eval", &run_s, &test_s, "--json"], true)?)?;
        let rec: serde_json::Value = serde_json::from_str(&mtdata(
            &["recognize", &run_s, &test_s, "--observed", "0.5", "--json"],
            true,
        )?)?;
        let pct = |k: &str| 100.0 * rec[k].as_f64().unwrap_or(f64::NAN);
        let _ = writeln!(
            table,
            "| {} | {:.4} | {:.4} | {:.1}% / {:.1}% / {:.1}% of {} | {:.2} | {paper_err} | {paper_ms} |",
            model.to_uppercase(),
            mean("rmse", &metrics["best"]),
            mean("rmse", &eval),
            pct("accuracy"),
            pct("verb_accuracy"),
            pct("noun_accuracy"),
            rec["commands_judged"],
            metrics["ms_per_gd_step"].as_f64().unwrap_or(f64::NAN),
        );
        // The paper shows its 50th sequence; with fewer, the last one.
        let ids: Vec<String> = metrics["best"]["sequences"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|s| s["sequence"].as_str().map(str::to_owned))
                    .collect()
            })
            .unwrap_or_default();
        let pick = ids.get(49).or(ids.last()).cloned().unwrap_or_default();
        let plots: PathBuf = out.join("plots").join(model);
        mtdata(
            &["plot", &run_s, "--sequence", &pick, "-o", &s(&plots)],
            true,
        )?;
    }
    let _ = writeln!(
        table,
        "\nRMSE is per element in model units. The data are synthetic (`mtdata synth icub`), not\n\
         the paper's recordings, and the paper does not define its error measure, so the error\n\
         columns are not comparable. A batch step runs every training sequence once."
    );
    std::fs::write(out.join("table.md"), &table).context("writing table.md")?;
    println!("\n{table}");
    Ok(())
}
