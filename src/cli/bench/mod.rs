//! `mtdata bench`: throughput benchmarks, measured beside the tools a user
//! would pick instead, in the same run. Not a test: it prints figures.

use std::io::Write;
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, bail};
use mtdata_ingest::yarp::{ParseOptions, parse_data_log, read_data_log};

mod all;
mod arrays;
mod camera;
mod ros;
mod train;

/// Benchmarks. Figures are medians over repeated runs; these machines are
/// noisy, so compare ratios measured in one run.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    which: BenchWhich,
}

#[derive(Debug, clap::Subcommand)]
enum BenchWhich {
    /// Parse a generated yarpdatadumper data.log (16-joint arm port) and
    /// print MB/s, single-threaded; with --compare also time pandas.read_csv
    /// and polars.read_csv (Python) on the same file. With --arrays, read a
    /// folder of per-sequence numeric text files instead (numpy.savetxt's
    /// format, about 100 kB each), beside numpy.loadtxt and polars.read_csv
    /// called once per file.
    Parse(ParseArgs),
    /// Read a generated MCAP of 16-joint JointState messages natively, through
    /// the rosbags bridge, and with plain Python rosbags; print messages/s.
    Ros(ros::RosArgs),
    /// Time GD steps (forward, full BPTT backward, update) of MTRNN or MTGRU
    /// at Case 1 or Case 2 sizes; print median/min/max ms per step, the
    /// settings and the peak RSS; with --compare also the same model in JAX.
    Train(train::BenchTrainArgs),
    /// Ingest synthetic sessions with a 30 Hz 320x240 camera (icub43-cam), with and without
    /// --embed-images, and print MB/s of raw frames; with --compare also the same
    /// nearest-frame pick in pandas and numpy.
    Camera(camera::CameraArgs),
    /// Run the four learner cases, the parser and the ROS readers, and print
    /// one table (with --compare, beside JAX, pandas/polars and rosbags).
    All(all::AllArgs),
}

#[derive(Debug, clap::Args)]
struct ParseArgs {
    /// Size of the generated data.log, or with --arrays of all the text
    /// files together, MB (10^6 bytes).
    #[arg(long, default_value_t = 64, value_name = "MB")]
    size_mb: usize,
    /// Read per-sequence numeric text files (an array dataset, 100 rows of
    /// 40 values each) instead of a data.log; --compare times numpy.loadtxt
    /// and polars.read_csv on the same files.
    #[arg(long)]
    arrays: bool,
    /// Timed runs (after one warm-up); the median is reported.
    #[arg(long, default_value_t = 5, value_name = "N")]
    repeats: usize,
    /// Also time pandas and polars read_csv via `python3` (needs them installed).
    #[arg(long)]
    compare: bool,
    /// Python interpreter for --compare.
    #[arg(long, default_value = "python3", value_name = "PATH")]
    python: String,
    /// Keep the generated file (with --arrays: folder) here instead of a temporary folder.
    #[arg(long, value_name = "FILE")]
    keep: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

const READ_CSV_PY: &str = include_str!("../../../bench/read_csv.py");

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    match args.which {
        BenchWhich::Parse(a) => parse(a),
        BenchWhich::Ros(a) => ros::run(a),
        BenchWhich::Camera(a) => camera::run(a),
        BenchWhich::Train(a) => train::run(a),
        BenchWhich::All(a) => all::run(a),
    }
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs.get(xs.len() / 2).copied().unwrap_or(f64::NAN)
}

fn parse(args: ParseArgs) -> anyhow::Result<()> {
    if args.repeats == 0 || args.size_mb == 0 {
        bail!("--repeats and --size-mb must be at least 1");
    }
    if args.arrays {
        return arrays::run(&args);
    }
    let tmp = tempfile::tempdir().context("creating a temporary folder")?;
    let path = args
        .keep
        .clone()
        .unwrap_or_else(|| tmp.path().join("data.log"));
    let bytes = mtdata_synth::samples::synth_arm_log(args.size_mb * 1_000_000);
    std::fs::write(&path, &bytes).with_context(|| format!("writing {}", path.display()))?;
    let bytes_len = bytes.len();
    let mb = bytes_len as f64 / 1e6;
    drop(bytes);
    let mut runs = Vec::with_capacity(args.repeats);
    let mut parse_runs = Vec::with_capacity(args.repeats);
    let mut samples = 0;
    let options = ParseOptions::default();
    for k in 0..=args.repeats {
        // What `mtdata ingest` does: stream the file through the parser.
        let start = Instant::now();
        let file =
            std::fs::File::open(&path).with_context(|| format!("opening {}", path.display()))?;
        let log = read_data_log(file, bytes_len, false, &options)?;
        let seconds = start.elapsed().as_secs_f64();
        samples = log.len();
        drop(log);
        // The parser alone, on the file already in memory.
        let data = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        let parse_start = Instant::now();
        let log = parse_data_log(&data, false, &options)?;
        let parse_s = parse_start.elapsed().as_secs_f64();
        drop(log);
        if k > 0 {
            runs.push(seconds);
            parse_runs.push(parse_s);
        }
    }
    let ours_s = median(runs.clone());
    let parse_s = median(parse_runs);
    let compare = if args.compare {
        Some(run_python(&args, &path)?)
    } else {
        None
    };
    let mut out = std::io::stdout().lock();
    let mbps = |s: f64| mb / s;
    if args.json {
        let json = serde_json::json!({
            "file_mb": mb, "samples": samples, "repeats": args.repeats,
            "mtdata": { "median_s": ours_s, "runs_s": runs, "mb_per_s": mbps(ours_s), "parse_only_median_s": parse_s, "threads": 1 },
            "python": compare,
        });
        writeln!(out, "{json}")?;
        return Ok(());
    }
    writeln!(
        out,
        "data.log: {mb:.1} MB, {samples} samples of 16 joints; median of {} runs (streamed from the file, as ingest reads it)",
        args.repeats
    )?;
    table_head(&mut out, mb, ours_s)?;
    writeln!(
        out,
        "{:<34} {:>10.4} {:>9.0}",
        "  of which parsing (file in memory)",
        parse_s,
        mbps(parse_s)
    )?;
    if let Some(py) = &compare {
        for (name, label) in [
            ("pandas", "pandas.read_csv (C engine)"),
            ("polars", "polars.read_csv"),
        ] {
            python_row(&mut out, label, &py[name], mb, ours_s)?;
        }
    }
    Ok(())
}

/// A comparison table's head (its column names) and mtdata's row, for `mb`
/// MB read in a median of `ours_s` seconds.
fn table_head(out: &mut impl Write, mb: f64, ours_s: f64) -> std::io::Result<()> {
    writeln!(
        out,
        "{:<34} {:>10} {:>9} {:>12}",
        "reader", "median_s", "MB/s", "vs mtdata"
    )?;
    writeln!(
        out,
        "{:<34} {:>10.4} {:>9.0} {:>12}",
        "mtdata (1 thread)",
        ours_s,
        mb / ours_s,
        "1.00x"
    )
}

/// A Python reader's row from its timings `entry` (as the bench scripts
/// print them): version, threads, median, MB/s and its time over mtdata's,
/// or why it was not measured. Returns whether it was.
fn python_row(
    out: &mut impl Write,
    label: &str,
    entry: &serde_json::Value,
    mb: f64,
    ours_s: f64,
) -> std::io::Result<bool> {
    let Some(s) = entry["median_s"].as_f64() else {
        writeln!(out, "{label:<34} not measured: {}", entry["error"])?;
        return Ok(false);
    };
    let threads = entry["threads"]
        .as_u64()
        .map_or(String::new(), |t| format!(", {t} threads"));
    let version = entry["version"].as_str().unwrap_or("?");
    let label = format!("{label} {version}{threads}");
    writeln!(
        out,
        "{label:<34} {s:>10.4} {:>9.0} {:>11.2}x",
        mb / s,
        s / ours_s
    )?;
    Ok(true)
}

fn run_python(args: &ParseArgs, path: &std::path::Path) -> anyhow::Result<serde_json::Value> {
    let repeats = args.repeats.to_string();
    let out = python_script(
        &args.python,
        READ_CSV_PY,
        &[path.as_os_str(), repeats.as_ref()],
    )?;
    serde_json::from_str(&out).context("reading the Python timings")
}

/// Runs Python source `script` with `python -c`, then `args`; its stdout.
/// A failure says what to install.
fn python_script(python: &str, script: &str, args: &[&std::ffi::OsStr]) -> anyhow::Result<String> {
    let output = Command::new(python)
        .arg("-c")
        .arg(script)
        .args(args)
        .output()
        .with_context(|| format!("running {python}"))?;
    if !output.status.success() {
        bail!(
            "{python} failed (python3 -m pip install -r tests/requirements.txt?): {}",
            String::from_utf8_lossy(&output.stderr).trim()
        );
    }
    Ok(String::from_utf8_lossy(&output.stdout).into_owned())
}
