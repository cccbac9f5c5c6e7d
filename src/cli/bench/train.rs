//! `mtdata bench train`: milliseconds per GD step of the learner at the
//! paper's sizes, optionally beside the same model in JAX, in the same run.

use std::io::Write;
use std::process::Command;

use anyhow::{Context, bail};
use mtdata_learner::Team;
use mtdata_learner::bench::{BenchResult, BenchSpec};

use crate::cli::model_args::{ModelArg, PresetArg};

const LEARNER_JAX_PY: &str = include_str!("../../../bench/learner_jax.py");

#[derive(Debug, clap::Args)]
pub struct BenchTrainArgs {
    /// Network sizes and data width: case1 (D 2, F 100, S 5) or case2
    /// (D 43, F 450, S 8); T = 100 steps per sequence, synthetic data in
    /// [-0.9, 0.9].
    #[arg(long, value_enum, default_value = "case1")]
    case: PresetArg,
    /// mtrnn or mtgru.
    #[arg(long, value_enum, default_value = "mtrnn")]
    model: ModelArg,
    /// Timed GD steps (after a warm-up of a tenth of them, 3 to 20).
    #[arg(long, value_name = "N")]
    steps: Option<usize>,
    /// Threads [default: all cores]. With one sequence, Case 2 (F = 450)
    /// splits its fast layer's rows over them (Case 1 stays on one thread);
    /// with several sequences, the batch schedule packs them as the columns
    /// of blocks (each block's products are matrix products) and spreads the
    /// blocks over the threads. The split is printed.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Sequences per GD step: 1 is the paper's "Time per GD"; more times one
    /// batch step over that many sequences (the paper's Case 2 trains on
    /// 486). The default step count shrinks as the work per step grows, to
    /// a few seconds in all.
    #[arg(long, default_value_t = 1, value_name = "N")]
    sequences: usize,
    /// Also time the same model in JAX (bench/learner_jax.py, jit + lax.scan,
    /// and vmap over the sequences of a batch; needs `pip install jax`) in
    /// this run.
    #[arg(long)]
    compare: bool,
    /// Python interpreter for --compare.
    #[arg(long, default_value = "python3", value_name = "PATH")]
    python: String,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Default timed steps: one to three seconds per case in a release build,
/// enough for a stable median on a shared machine; a batch of `sequences`
/// takes as many fewer steps (at least 3), so Case 2's 486 sequences time
/// 3 steps of about a second or two.
pub fn default_steps(case: PresetArg, model: ModelArg, sequences: usize) -> usize {
    let one = match (case, model) {
        (PresetArg::Case1, ModelArg::Mtrnn) => 5000,
        (PresetArg::Case1, ModelArg::Mtgru) => 2000,
        (PresetArg::Case2, ModelArg::Mtrnn) => 400,
        (PresetArg::Case2, ModelArg::Mtgru) => 150,
    };
    (one / sequences.max(1)).max(3)
}

/// Seconds of the FMA-peak measurement per run.
const PEAK_S: f64 = 0.5;

/// Times one case; prints a progress line on stderr unless `quiet`.
pub fn time_case(
    case: PresetArg,
    model: ModelArg,
    steps: usize,
    threads: usize,
    sequences: usize,
) -> anyhow::Result<BenchResult> {
    if steps == 0 || threads == 0 || sequences == 0 {
        bail!("--steps, --threads and --sequences must be at least 1");
    }
    let mut spec = BenchSpec::paper(case.preset(), model.kind(), steps);
    spec.threads = threads;
    spec.sequences = sequences;
    if sequences > 1 {
        // A batch step is long: one warm-up step is enough.
        spec.warmup = (steps / 10).clamp(1, 20);
    }
    let total = spec.warmup + spec.steps;
    let bar = indicatif::ProgressBar::new(total as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "{prefix} [{bar:30}] {pos}/{len} GD steps ({elapsed})",
        )
        .context("progress bar template")?
        .progress_chars("=> "),
    );
    bar.set_prefix(format!("{} {}", case.as_str(), model.kind().as_str()));
    let result = mtdata_learner::bench::run(&spec, |done| bar.set_position(done as u64))
        .context("running the benchmark")?;
    bar.finish_and_clear();
    Ok(result)
}

/// Runs bench/learner_jax.py for one case; the error says what is missing.
pub fn time_jax(
    python: &str,
    case: PresetArg,
    model: ModelArg,
    (steps, sequences): (usize, usize),
) -> anyhow::Result<serde_json::Value> {
    let warmup = if sequences > 1 { 2 } else { 10 };
    let output = Command::new(python)
        .arg("-c")
        .arg(LEARNER_JAX_PY)
        .args(["--case", case.as_str(), "--model", model.kind().as_str()])
        .args(["--steps", &steps.to_string()])
        .args(["--sequences", &sequences.to_string()])
        .args(["--warmup", &warmup.to_string()])
        .output()
        .with_context(|| format!("running {python} for the JAX comparison"))?;
    if !output.status.success() {
        let err = String::from_utf8_lossy(&output.stderr);
        let last = err.trim().lines().last().unwrap_or("").to_string();
        bail!("{python} bench/learner_jax.py failed ({last}); `pip install jax` installs JAX");
    }
    serde_json::from_slice(&output.stdout).context("reading the JAX timings")
}

/// Peak resident set size of this process so far, MB (Linux; None elsewhere).
pub fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// The JSON object `--json` prints.
pub fn to_json(
    r: &BenchResult,
    case: PresetArg,
    jax: Option<&serde_json::Value>,
    peak_g: Option<f64>,
) -> serde_json::Value {
    let (d, f, s) = r.sizes;
    let jax_ms = jax.and_then(|j| j["ms_per_step"]["median"].as_f64());
    serde_json::json!({
        "case": case.as_str(),
        "model": r.spec.model.as_str(),
        "threads": r.spec.threads,
        "split": r.split.to_string(),
        "sequences": r.spec.sequences,
        "steps": r.spec.steps,
        "warmup": r.spec.warmup,
        "seq_len": r.spec.seq_len,
        "sizes": { "input": d, "fast": f, "slow": s },
        "params": r.params,
        "ms_per_step": { "median": r.median(), "min": r.min(), "max": r.max() },
        "ms_per_sequence": r.median() / r.spec.sequences as f64,
        "multiply_adds_per_step": r.multiply_adds(),
        "g_multiply_adds_per_s": r.gmacs(),
        "fma_peak_g_per_s": peak_g,
        "share_of_fma_peak": peak_g.map(|p| r.gmacs() / p),
        "jax_over_mtdata": jax_ms.map(|j| j / r.median()),
        "peak_rss_mb": peak_rss_mb(),
        "jax": jax,
    })
}

pub fn run(args: BenchTrainArgs) -> anyhow::Result<()> {
    let steps = args
        .steps
        .unwrap_or_else(|| default_steps(args.case, args.model, args.sequences));
    let threads = args.threads.unwrap_or_else(Team::all_cores);
    // The peak first, on as many threads as the learner uses, in this run.
    let peak = mtdata_learner::peak::fma_peak_g(threads, PEAK_S);
    let r = time_case(args.case, args.model, steps, threads, args.sequences)?;
    let jax = if args.compare {
        Some(time_jax(
            &args.python,
            args.case,
            args.model,
            (steps.min(100), args.sequences),
        )?)
    } else {
        None
    };
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(out, "{}", to_json(&r, args.case, jax.as_ref(), Some(peak)))?;
        return Ok(());
    }
    let (d, f, s) = r.sizes;
    writeln!(
        out,
        "{} {}: D {d}, F {f}, S {s}, T {}, {} parameters; {} sequence(s) per GD step on {} thread(s) ({}), SGD",
        args.case.as_str(),
        r.spec.model.as_str(),
        r.spec.seq_len,
        r.params,
        r.spec.sequences,
        r.spec.threads,
        r.split
    )?;
    writeln!(
        out,
        "mtdata  ms per GD step: median {:.3}  min {:.3}  max {:.3}  ({} timed after {} warm-up)",
        r.median(),
        r.min(),
        r.max(),
        r.spec.steps,
        r.spec.warmup
    )?;
    if r.spec.sequences > 1 {
        writeln!(
            out,
            "        ms per sequence: {:.3}",
            r.median() / r.spec.sequences as f64
        )?;
    }
    writeln!(
        out,
        "        {:.1} G multiply-adds per s ({:.2} G per step): {:.0}% of this machine's FMA peak, {peak:.1} G/s on {threads} thread(s), measured in this run",
        r.gmacs(),
        r.multiply_adds() / 1e9,
        100.0 * r.gmacs() / peak,
    )?;
    if let Some(j) = &jax {
        let m = &j["ms_per_step"];
        let med = m["median"].as_f64().unwrap_or(f64::NAN);
        writeln!(
            out,
            "JAX     ms per GD step: median {med:.3}  min {:.3}  max {:.3}  ({}; {} sequence(s))",
            m["min"].as_f64().unwrap_or(f64::NAN),
            m["max"].as_f64().unwrap_or(f64::NAN),
            j["tool"].as_str().unwrap_or("JAX"),
            r.spec.sequences,
        )?;
        writeln!(out, "JAX / mtdata: {:.2}x", med / r.median())?;
    }
    if let Some(mb) = peak_rss_mb() {
        writeln!(out, "peak RSS {mb:.1} MB")?;
    }
    Ok(())
}
