//! `mtdata inspect`: every stream of a recording, before alignment.

use std::io::Write;
use std::path::PathBuf;

use mtdata::inspect::{describe_dataset, inspect_yarp};
use mtdata_ingest::yarp::ParseOptions;

/// List every stream of a recording: folder, port, type, samples, rate,
/// duration, width, gaps, dropped packets (seq jumps) and cut-off lines.
/// Given a .parquet dataset instead, list its sequences and channel ranges.
///
/// Examples: mtdata inspect session/
///           mtdata inspect dataset.parquet
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// A session folder (yarpdatadumper port folders at any depth), or a .parquet dataset.
    #[arg(value_name = "INPUT")]
    input: PathBuf,
    /// Count sample intervals longer than this as gaps, seconds.
    #[arg(long, default_value_t = 0.5, value_name = "S")]
    max_gap_s: f64,
    /// Skip malformed lines (counted) instead of reporting the first one.
    #[arg(long)]
    lenient: bool,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.input.extension().is_some_and(|e| e == "parquet") {
        return dataset(&args);
    }
    let parse = ParseOptions {
        lenient: args.lenient,
        ..ParseOptions::default()
    };
    let rows = inspect_yarp(&args.input, &parse, args.max_gap_s)?;
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(
            out,
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({ "input": args.input, "streams": rows })
            )?
        )?;
        return Ok(());
    }
    writeln!(
        out,
        "{:<20} {:<28} {:<8} {:>7} {:>8} {:>9} {:>6} {:>6} {:>11} {:>8}  notes",
        "folder",
        "port",
        "type",
        "samples",
        "rate_hz",
        "duration",
        "width",
        "stamps",
        "disconnects",
        "seq_jump"
    )?;
    for r in &rows {
        let mut notes = Vec::new();
        if r.spacing_gaps > 0 {
            notes.push(format!(
                "{} intervals > {} s",
                r.spacing_gaps, args.max_gap_s
            ));
        }
        if let Some(line) = r.truncated_tail {
            notes.push(format!("cut-off last line {line}"));
        }
        if r.skipped > 0 {
            notes.push(format!("{} lines skipped", r.skipped));
        }
        if let Some(e) = &r.error {
            notes.push(format!("error: {e}"));
        }
        writeln!(
            out,
            "{:<20} {:<28} {:<8} {:>7} {:>8} {:>8.2}s {:>6} {:>6} {:>11} {:>8}  {}",
            r.folder,
            r.port.as_deref().unwrap_or("?"),
            r.data_type,
            r.samples,
            r.rate_hz.map_or("-".into(), |h| format!("{h:.1}")),
            r.duration_s,
            r.width.map_or("frames".into(), |w| w.to_string()),
            r.stamp_columns,
            r.disconnects,
            r.seq_jumps,
            notes.join("; ")
        )?;
    }
    Ok(())
}

fn dataset(args: &Args) -> anyhow::Result<()> {
    let info = describe_dataset(&args.input)?;
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&info)?)?;
        return Ok(());
    }
    writeln!(
        out,
        "{}: layout {}, {} Hz, {} sequences, {} channels",
        args.input.display(),
        info.layout.as_deref().unwrap_or("?"),
        info.rate_hz.as_deref().unwrap_or("?"),
        info.sequences.len(),
        info.channels.len()
    )?;
    writeln!(
        out,
        "{:<36} {:>6} {:>9}  command",
        "sequence", "steps", "duration"
    )?;
    for s in &info.sequences {
        writeln!(
            out,
            "{:<36} {:>6} {:>8.2}s  {}",
            s.sequence,
            s.steps,
            s.duration_s,
            s.command.as_deref().unwrap_or("-")
        )?;
    }
    writeln!(
        out,
        "{:<36} {:>12} {:>12} {:>12}",
        "channel", "min", "mean", "max"
    )?;
    for c in &info.channels {
        writeln!(
            out,
            "{:<36} {:>12.6} {:>12.6} {:>12.6}",
            c.name, c.min, c.mean, c.max
        )?;
    }
    Ok(())
}
