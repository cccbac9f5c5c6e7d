//! `mtdata bench all`: the four learner cases, then the yarp parser and the
//! ROS readers, each in its own child process (so each peak RSS is its own),
//! printed as one table.

use std::io::Write;
use std::process::Command;

use anyhow::{Context, bail};

use super::train::{default_steps, time_jax};
use crate::cli::model_args::{ModelArg, PresetArg};

#[derive(Debug, clap::Args)]
pub struct AllArgs {
    /// Also time JAX (learner), pandas/polars read_csv (parser) and plain
    /// rosbags (ROS) in this run; needs them installed (bench/requirements.txt).
    #[arg(long)]
    compare: bool,
    /// Python interpreter for the comparisons and the ROS bag writer.
    #[arg(long, default_value = "python3", value_name = "PATH")]
    python: String,
    /// Shorter runs (a fifth of the default steps, smaller files) for a
    /// quick look; the README's figures use the defaults.
    #[arg(long)]
    quick: bool,
    /// Also time each learner case on this many threads (Case 2 splits the
    /// fast layer by rows; Case 1 stays on one) [default: the number of
    /// cores].
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Print one JSON object holding every benchmark's own JSON.
    #[arg(long)]
    json: bool,
}

/// The targets: 3x faster than its JAX figures, ms.
fn target_ms(case: PresetArg, model: ModelArg) -> f64 {
    match (case, model) {
        (PresetArg::Case1, ModelArg::Mtrnn) => 0.19,
        (PresetArg::Case1, ModelArg::Mtgru) => 1.0,
        (PresetArg::Case2, ModelArg::Mtrnn) => 2.0,
        (PresetArg::Case2, ModelArg::Mtgru) => 12.5,
    }
}

/// `mtdata bench <args> --json` in a child process.
fn child(args: &[&str]) -> anyhow::Result<serde_json::Value> {
    let exe = std::env::current_exe().context("finding the mtdata executable")?;
    let out = Command::new(&exe)
        .arg("bench")
        .args(args)
        .arg("--json")
        .stderr(std::process::Stdio::inherit())
        .output()
        .with_context(|| format!("running {} bench {}", exe.display(), args.join(" ")))?;
    if !out.status.success() {
        bail!("`mtdata bench {}` failed", args.join(" "));
    }
    serde_json::from_slice(&out.stdout)
        .with_context(|| format!("reading the JSON of `mtdata bench {}`", args.join(" ")))
}

pub fn run(args: AllArgs) -> anyhow::Result<()> {
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let mut learner = Vec::new();
    for case in [PresetArg::Case1, PresetArg::Case2] {
        for model in [ModelArg::Mtrnn, ModelArg::Mtgru] {
            let steps = (default_steps(case, model, 1) / if args.quick { 5 } else { 1 }).max(5);
            let steps_s = steps.to_string();
            let timed = |threads: usize| {
                child(&[
                    "train",
                    "--case",
                    case.as_str(),
                    "--model",
                    model.kind().as_str(),
                    "--steps",
                    &steps_s,
                    "--threads",
                    &threads.to_string(),
                ])
            };
            let mut ours = timed(1)?;
            if threads > 1 {
                ours["on_threads"] = timed(threads)?;
            }
            if args.compare {
                eprintln!("JAX {} {} ...", case.as_str(), model.kind().as_str());
                ours["jax"] = match time_jax(&args.python, case, model, (steps.min(100), 1)) {
                    Ok(j) => j,
                    Err(e) => serde_json::json!({ "error": format!("{e:#}") }),
                };
            }
            learner.push((case, model, ours));
        }
    }
    let (mb, msgs) = if args.quick {
        ("16", "50000")
    } else {
        ("64", "200000")
    };
    let mut parse_args = vec!["parse", "--size-mb", mb];
    // The ROS bench always times plain rosbags too: its writer makes the file.
    let ros_args = ["ros", "--messages", msgs, "--python", &args.python];
    if args.compare {
        parse_args.extend(["--compare", "--python", &args.python]);
    }
    let parse =
        child(&parse_args).unwrap_or_else(|e| serde_json::json!({ "error": format!("{e:#}") }));
    let ros = child(&ros_args).unwrap_or_else(|e| serde_json::json!({ "error": format!("{e:#}") }));
    let mut out = std::io::stdout().lock();
    if args.json {
        let rows: Vec<_> = learner.iter().map(|(_, _, j)| j.clone()).collect();
        writeln!(
            out,
            "{}",
            serde_json::json!({ "learner": rows, "parse": parse, "ros": ros })
        )?;
        return Ok(());
    }
    writeln!(
        out,
        "learner, ms per GD step (one sequence of T = 100; median, min-max):"
    )?;
    let n_col = format!("{threads} threads");
    writeln!(
        out,
        "{:<12} {:>22} {:>22} {:>9} {:>8} {:>11} {:>13}",
        "case", "mtdata 1 thread", n_col, "JAX", "JAX/best", "paper (GPU)", "target"
    )?;
    let cell = |m: &serde_json::Value| match m["median"].as_f64() {
        Some(med) => format!(
            "{med:.3} ({:.2}-{:.2})",
            m["min"].as_f64().unwrap_or(f64::NAN),
            m["max"].as_f64().unwrap_or(f64::NAN)
        ),
        None => "-".into(),
    };
    for (case, model, j) in &learner {
        let one = j["ms_per_step"]["median"].as_f64().unwrap_or(f64::NAN);
        let multi = j["on_threads"]["ms_per_step"]["median"].as_f64();
        let best = multi.map_or(one, |m| m.min(one));
        let jax = j["jax"]["ms_per_step"]["median"].as_f64();
        let target = target_ms(*case, *model);
        writeln!(
            out,
            "{:<12} {:>22} {:>22} {:>9} {:>8} {:>11.2} {:>6.2} {}",
            format!("{} {}", case.as_str(), model.kind().as_str()),
            cell(&j["ms_per_step"]),
            cell(&j["on_threads"]["ms_per_step"]),
            jax.map_or("-".into(), |v| format!("{v:.3}")),
            jax.map_or("-".into(), |v| format!("{:.2}x", v / best)),
            case.preset().paper_result(model.kind()).1,
            target,
            if best <= target { "met" } else { "NOT met" },
        )?;
    }
    writeln!(out)?;
    match parse["mtdata"]["mb_per_s"].as_f64() {
        Some(v) => {
            write!(out, "yarp data.log parse: {v:.0} MB/s")?;
            for name in ["pandas", "polars"] {
                if let Some(s) = parse["python"][name]["median_s"].as_f64() {
                    let ours = parse["mtdata"]["median_s"].as_f64().unwrap_or(f64::NAN);
                    write!(out, "; {name}.read_csv {:.2}x slower", s / ours)?;
                }
            }
            writeln!(out)?;
        }
        None => writeln!(
            out,
            "yarp data.log parse: not measured ({})",
            parse["error"]
        )?,
    }
    match ros["native"]["messages_per_s"].as_f64() {
        Some(v) => {
            write!(out, "ROS MCAP read: native {v:.0} msg/s")?;
            if let Some(p) = ros["rosbags"]["messages_per_s"].as_f64() {
                write!(out, "; plain rosbags {p:.0} msg/s ({:.1}x slower)", v / p)?;
            }
            writeln!(out)?;
        }
        None => writeln!(out, "ROS MCAP read: not measured ({})", ros["error"])?,
    }
    Ok(())
}
