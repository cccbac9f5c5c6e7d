//! `mtdata bench parse --arrays`: a folder of per-sequence numeric text
//! files (`numpy.savetxt`'s `%.18e`, space separated, no header), read one
//! file at a time as `mtdata ingest` reads an array dataset, beside
//! `numpy.loadtxt` and `polars.read_csv` called once per file.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::Context;
use mtdata_ingest::array::{TextOptions, read_text};

use super::{ParseArgs, median, python_row, python_script, table_head};

const READ_ARRAYS_PY: &str = include_str!("../../../bench/read_arrays.py");

/// Rows per file and values per row: 100 steps of 40 channels, about
/// 100 kB a file in `%.18e`.
const ROWS: usize = 100;
const COLS: usize = 40;

pub(super) fn run(args: &ParseArgs) -> anyhow::Result<()> {
    let tmp = tempfile::tempdir().context("creating a temporary folder")?;
    let dir = args
        .keep
        .clone()
        .unwrap_or_else(|| tmp.path().join("arrays"));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let target = args.size_mb * 1_000_000;
    let mut bytes = 0usize;
    let mut files = Vec::new();
    while bytes < target {
        let text = mtdata_synth::samples::synth_savetxt(ROWS, COLS, files.len() as u64);
        let path = dir.join(format!("target{:06}.txt", files.len()));
        std::fs::write(&path, &text).with_context(|| format!("writing {}", path.display()))?;
        bytes += text.len();
        files.push(path);
    }
    let mb = bytes as f64 / 1e6;
    let options = TextOptions::default();
    let mut runs = Vec::with_capacity(args.repeats);
    let mut values = 0;
    for k in 0..=args.repeats {
        let start = Instant::now();
        values = 0;
        for path in &files {
            values += read_text(path, &options)?.values.len();
        }
        if k > 0 {
            runs.push(start.elapsed().as_secs_f64());
        }
    }
    let ours_s = median(runs.clone());
    let compare = if args.compare {
        let repeats = args.repeats.to_string();
        let out = python_script(
            &args.python,
            READ_ARRAYS_PY,
            &[dir.as_os_str(), repeats.as_ref()],
        )?;
        Some(
            serde_json::from_str::<serde_json::Value>(&out)
                .context("reading the Python timings")?,
        )
    } else {
        None
    };
    print(args, &files, mb, values, ours_s, &runs, compare.as_ref())
}

fn print(
    args: &ParseArgs,
    files: &[std::path::PathBuf],
    mb: f64,
    values: usize,
    ours_s: f64,
    runs: &[f64],
    compare: Option<&serde_json::Value>,
) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    let mbps = |s: f64| mb / s;
    if args.json {
        let json = serde_json::json!({
            "files": files.len(), "rows_per_file": ROWS, "cols": COLS, "total_mb": mb,
            "values": values, "repeats": args.repeats,
            "mtdata": { "median_s": ours_s, "runs_s": runs, "mb_per_s": mbps(ours_s), "threads": 1 },
            "python": compare,
        });
        writeln!(out, "{json}")?;
        return Ok(());
    }
    let folder = files
        .first()
        .and_then(|p| p.parent())
        .unwrap_or(Path::new("."));
    writeln!(
        out,
        "{} text files of {ROWS} rows x {COLS} values (numpy.savetxt %.18e), {mb:.1} MB in {}; one call per file, median of {} runs",
        files.len(),
        folder.display(),
        args.repeats
    )?;
    table_head(&mut out, mb, ours_s)?;
    let Some(py) = compare else {
        return Ok(());
    };
    for (name, label) in [("numpy", "numpy.loadtxt"), ("polars", "polars.read_csv")] {
        let entry = &py[name];
        if python_row(&mut out, label, entry, mb, ours_s)?
            && entry["values"].as_u64() != Some(values as u64)
        {
            writeln!(
                out,
                "  (it read {} values; mtdata read {values})",
                entry["values"]
            )?;
        }
    }
    Ok(())
}
