//! `mtdata bench camera`: ingest of synthetic iCub sessions with a 30 Hz
//! 320x240 camera (`synth icub --camera`) through the `icub43-cam` layout,
//! with and without `--embed-images`, in MB/s of raw frames; with
//! `--compare`, beside the same nearest-frame pick in pandas and numpy.

use std::io::Write;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use mtdata_dataset::pipeline::{IngestSettings, ingest};
use mtdata_synth::icub::{Format, SynthOptions, plan, write_sessions};
use mtdata_vocab::Vocab;

use super::median;

const CAMERA_PY: &str = include_str!("../../../bench/camera_nearest.py");

#[derive(Debug, clap::Args)]
pub struct CameraArgs {
    /// Synthetic sessions to write (about 4 s and 125 frames of 230 kB each).
    #[arg(long, default_value_t = 12, value_name = "N")]
    sessions: usize,
    /// Timed runs of each mode (after one warm-up); the median is reported.
    #[arg(long, default_value_t = 5, value_name = "N")]
    repeats: usize,
    /// Also time the nearest-frame pick in Python (pandas + numpy).
    #[arg(long)]
    compare: bool,
    /// Python interpreter for --compare.
    #[arg(long, default_value = "python3", value_name = "PATH")]
    python: String,
    /// Keep the sessions here instead of a temporary folder.
    #[arg(long, value_name = "DIR")]
    keep: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

pub fn run(args: CameraArgs) -> anyhow::Result<()> {
    if args.repeats == 0 || args.sessions == 0 {
        bail!("--repeats and --sessions must be at least 1");
    }
    let tmp = tempfile::tempdir().context("creating a temporary folder")?;
    let dir = args
        .keep
        .clone()
        .unwrap_or_else(|| tmp.path().join("sessions"));
    let vocab = Vocab::table3();
    let options = SynthOptions {
        verbs: Some(vec!["lift".into()]),
        objects: None,
        locations: 1,
        repeats: args.sessions.div_ceil(9),
        seed: 0,
        variation: 1.0,
    };
    let mut demos = plan(&vocab, &options)?;
    demos.truncate(args.sessions);
    write_sessions(&dir, &demos, Format::Yarp, true, false, None)?;
    let inputs: Vec<PathBuf> = demos.iter().map(|d| dir.join(&d.name)).collect();
    let mut results = Vec::new();
    for embed in [false, true] {
        let settings = IngestSettings {
            layout: Some("icub43-cam".into()),
            embed_images: embed,
            ..IngestSettings::default()
        };
        let mut runs = Vec::with_capacity(args.repeats);
        let mut raw_bytes = 0u64;
        let mut frames = 0usize;
        for k in 0..=args.repeats {
            let start = Instant::now();
            let ingested = ingest(&inputs, &settings, &mut |_| ControlFlow::Continue(()))?;
            let seconds = start.elapsed().as_secs_f64();
            let cams = ingested
                .summaries
                .iter()
                .flat_map(|s| &s.streams)
                .filter_map(|s| s.frames.as_ref().map(|f| (s.samples, f.raw_bytes)));
            (frames, raw_bytes) = cams.fold((0, 0), |(n, b), (s, r)| (n + s, b + r));
            if k > 0 {
                runs.push(seconds);
            }
        }
        results.push((embed, median(runs.clone()), runs, frames, raw_bytes));
    }
    let compare = if args.compare {
        Some(python(&args, &inputs)?)
    } else {
        None
    };
    let mut out = std::io::stdout().lock();
    let mb = |b: u64| b as f64 / 1e6;
    if args.json {
        let modes: Vec<serde_json::Value> = results
            .iter()
            .map(|(embed, median_s, runs, frames, bytes)| {
                serde_json::json!({
                    "embed_images": embed, "median_s": median_s, "runs_s": runs,
                    "frames": frames, "raw_mb": mb(*bytes), "mb_per_s": mb(*bytes) / median_s,
                })
            })
            .collect();
        let json = serde_json::json!({
            "sessions": args.sessions, "repeats": args.repeats, "mtdata": modes, "python": compare,
        });
        writeln!(out, "{json}")?;
        return Ok(());
    }
    let (_, _, _, frames, bytes) = results[0];
    writeln!(
        out,
        "{} sessions, {frames} camera frames of 320x240 RGB ({:.0} MB raw), with the 41 joints; median of {} runs, files in the page cache",
        args.sessions,
        mb(bytes),
        args.repeats
    )?;
    writeln!(
        out,
        "{:<44} {:>10} {:>12}",
        "ingest", "median_s", "MB/s frames"
    )?;
    for (embed, median_s, _, _, bytes) in &results {
        let label = if *embed {
            "mtdata --embed-images (PNG into the dataset)"
        } else {
            "mtdata (stamp + file per step)"
        };
        writeln!(
            out,
            "{label:<44} {median_s:>10.3} {:>12.0}",
            mb(*bytes) / median_s
        )?;
    }
    if let Some(py) = &compare {
        match py["median_s"].as_f64() {
            Some(s) => writeln!(
                out,
                "{:<44} {s:>10.3} {:>12.0}",
                format!(
                    "pandas {} + numpy nearest pick",
                    py["pandas"].as_str().unwrap_or("?")
                ),
                mb(bytes) / s
            )?,
            None => writeln!(out, "python: not measured: {}", py["error"])?,
        }
    }
    Ok(())
}

fn python(args: &CameraArgs, inputs: &[PathBuf]) -> anyhow::Result<serde_json::Value> {
    let repeats = args.repeats.to_string();
    let mut rest: Vec<&std::ffi::OsStr> = vec![repeats.as_ref()];
    rest.extend(inputs.iter().map(|p| p.as_os_str()));
    let out = super::python_script(&args.python, CAMERA_PY, &rest)?;
    serde_json::from_str(&out).context("reading the Python timings")
}
