//! `mtdata bench ros`: messages/s reading a generated MCAP of JointState
//! messages three ways in one run: mtdata's native reader, mtdata's rosbags
//! bridge (pyo3), and plain Python rosbags (AnyReader + deserialize + numpy).

use super::median;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use mtdata_ingest::ros::{self, BagRequest, ReaderChoice, StampSource};

const MAKE_BAGS_PY: &str = include_str!("../../../tests/py/make_bags.py");
const ROSBAGS_PY: &str = include_str!("../../../bench/ros_rosbags.py");
const TOPIC: &str = "/arm/joint_states";

/// Read a generated MCAP (rosbags' writer, 16-joint sensor_msgs/JointState at
/// 1 kHz) with the native reader, the rosbags bridge and plain Python rosbags;
/// print messages/s (medians) and the ratios to plain rosbags.
#[derive(Debug, clap::Args)]
pub struct RosArgs {
    /// JointState messages in the generated file.
    #[arg(long, default_value_t = 200_000, value_name = "N")]
    messages: usize,
    /// Joints per message.
    #[arg(long, default_value_t = 16, value_name = "J")]
    joints: usize,
    /// Timed runs per reader (after one warm-up); the median is reported.
    #[arg(long, default_value_t = 5, value_name = "N")]
    repeats: usize,
    /// Python interpreter that writes the file and runs plain rosbags.
    #[arg(long, default_value = "python3", value_name = "PATH")]
    python: String,
    /// Use (or keep) the generated bag folder here instead of a temporary one.
    #[arg(long, value_name = "DIR")]
    keep: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

fn python(args: &RosArgs, script: &str, rest: &[&std::ffi::OsStr]) -> anyhow::Result<String> {
    super::python_script(&args.python, script, rest)
}

/// Times one reader: read the topic and select every joint by name, as ingest does.
fn time_reader(
    path: &Path,
    choice: ReaderChoice,
    names: &[String],
    repeats: usize,
) -> anyhow::Result<(Vec<f64>, usize)> {
    let request = BagRequest {
        joint_topics: vec![TOPIC.to_string()],
        string_topics: Vec::new(),
        image_topics: Vec::new(),
    };
    let mut runs = Vec::with_capacity(repeats);
    let mut messages = 0;
    for k in 0..=repeats {
        let start = Instant::now();
        let data = ros::read(path, &request, choice)?;
        let batch = data.joints.first().context("no joint topic read")?;
        let stream = batch.select(names, StampSource::Header, path)?;
        let seconds = start.elapsed().as_secs_f64();
        messages = stream.len();
        if k > 0 {
            runs.push(seconds);
        }
    }
    Ok((runs, messages))
}

pub fn run(args: RosArgs) -> anyhow::Result<()> {
    if args.repeats == 0 || args.messages == 0 || args.joints == 0 {
        bail!("--repeats, --messages and --joints must be at least 1");
    }
    let tmp = tempfile::tempdir().context("creating a temporary folder")?;
    let dir = args
        .keep
        .clone()
        .unwrap_or_else(|| tmp.path().to_path_buf());
    let file = dir.join("mcap/rec/rec.mcap");
    if !file.is_file() {
        let messages = args.messages.to_string();
        let joints = args.joints.to_string();
        python(
            &args,
            MAKE_BAGS_PY,
            &[
                dir.as_os_str(),
                "--messages".as_ref(),
                messages.as_ref(),
                "--joints".as_ref(),
                joints.as_ref(),
            ],
        )?;
    }
    let names: Vec<String> = (0..args.joints).map(|j| format!("joint_{j}")).collect();
    let (native_runs, n_native) = time_reader(&file, ReaderChoice::Native, &names, args.repeats)?;
    let (pyo3_runs, n_pyo3) = time_reader(&file, ReaderChoice::Python, &names, args.repeats)?;
    let repeats = args.repeats.to_string();
    let plain: serde_json::Value = serde_json::from_str(&python(
        &args,
        ROSBAGS_PY,
        &[file.as_os_str(), TOPIC.as_ref(), repeats.as_ref()],
    )?)
    .context("reading the Python timings")?;
    let n_plain = plain["messages"].as_u64().unwrap_or(0) as usize;
    if n_native != n_pyo3 || n_native != n_plain {
        bail!(
            "the readers disagree on the message count: native {n_native}, pyo3 {n_pyo3}, rosbags {n_plain}"
        );
    }
    let plain_s = plain["median_s"]
        .as_f64()
        .context("no median in the Python timings")?;
    let (native_s, pyo3_s) = (median(native_runs.clone()), median(pyo3_runs.clone()));
    let rate = |s: f64| n_native as f64 / s;
    let mb = std::fs::metadata(&file)
        .map(|m| m.len() as f64 / 1e6)
        .unwrap_or(0.0);
    let mut out = std::io::stdout().lock();
    if args.json {
        let json = serde_json::json!({
            "file": file, "file_mb": mb, "messages": n_native, "joints": args.joints, "repeats": args.repeats,
            "native": { "runs_s": native_runs, "median_s": native_s, "messages_per_s": rate(native_s) },
            "pyo3": { "runs_s": pyo3_runs, "median_s": pyo3_s, "messages_per_s": rate(pyo3_s) },
            "rosbags": { "runs_s": plain["runs_s"], "median_s": plain_s, "messages_per_s": rate(plain_s), "version": plain["version"] },
        });
        writeln!(out, "{json}")?;
        return Ok(());
    }
    writeln!(
        out,
        "{n_native} JointState messages of {} joints, {mb:.1} MB MCAP (rosbags writer, uncompressed chunks); median of {} runs",
        args.joints, args.repeats
    )?;
    writeln!(
        out,
        "{:<44} {:>10} {:>14} {:>12}",
        "reader", "median_s", "messages/s", "vs rosbags"
    )?;
    let version = plain["version"].as_str().unwrap_or("?");
    for (label, s) in [
        ("mtdata native MCAP (1 thread)".to_string(), native_s),
        ("mtdata rosbags bridge (pyo3)".to_string(), pyo3_s),
        (
            format!("plain rosbags {version} (AnyReader + numpy)"),
            plain_s,
        ),
    ] {
        writeln!(
            out,
            "{label:<44} {s:>10.4} {:>14.0} {:>11.2}x",
            rate(s),
            plain_s / s
        )?;
    }
    Ok(())
}
