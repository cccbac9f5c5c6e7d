//! `mtdata inspect`: every stream of a recording, before alignment.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::ingest::ReaderArg;
use mtdata_dataset::inspect::{
    ArraysInfo, DatasetInfo, InspectOptions, Inspection, StreamInfo, inspect,
};
use mtdata_ingest::ros::{ReaderChoice, TopicInfo};
use mtdata_ingest::yarp::ParseOptions;

/// List every stream of a recording, or describe a dataset or an array dataset.
///
/// For a yarp session: every stream's folder, port, type, samples, rate, duration, width,
/// gaps, dropped packets (seq jumps) and cut-off lines.
/// Given a .parquet dataset instead, list its sequences, channel ranges and each sequence's
/// sync report: per stream, its rate, stamp jitter, longest interval, dropped packets, largest
/// gap and, for picked streams (camera frames), the largest step-to-frame distance.
/// Given a ROS recording (.bag, .db3, .mcap, ROS2 bag folder), list its topics (one row
/// per topic, however many connections carry it), types, message counts, rates and
/// JointState joint names; a bag folder's counts are checked against its metadata.yaml.
///
/// Given an array dataset (paired text folders or stacked .npy splits), list its form, splits,
/// modalities with their columns, image stacks and an example description; arrays have no
/// stamps, so `ingest` gives them steps at the layout's rate.
///
/// Several inputs are listed one after the other, each under a `==> INPUT <==` line (as
/// `head` does); with --json, as an array.
///
/// Examples: mtdata inspect session/
///           mtdata inspect demo.bag
///           mtdata inspect dataset.parquet
///           mtdata inspect demos/*/
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct InspectArgs {
    /// A session folder (yarpdatadumper port folders at any depth), a ROS recording
    /// (.bag, .db3, .mcap, a bag folder or its metadata.yaml), or a .parquet dataset.
    #[arg(value_name = "INPUT", required = true)]
    inputs: Vec<PathBuf>,
    /// Count sample intervals longer than this as gaps, seconds.
    #[arg(long, default_value_t = 0.5, value_name = "S")]
    max_gap_s: f64,
    /// Skip malformed lines (counted) instead of reporting the first one.
    #[arg(long)]
    lenient: bool,
    /// ROS recordings: native (MCAP only) or python (rosbags); auto = native for .mcap files and MCAP bag folders.
    #[arg(long, value_enum, default_value_t = ReaderArg::Auto)]
    reader: ReaderArg,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
}

pub fn run(args: InspectArgs) -> anyhow::Result<()> {
    let options = InspectOptions {
        parse: ParseOptions {
            lenient: args.lenient,
            ..ParseOptions::default()
        },
        max_gap_s: args.max_gap_s,
        reader: match args.reader {
            ReaderArg::Auto => ReaderChoice::Auto,
            ReaderArg::Native => ReaderChoice::Native,
            ReaderArg::Python => ReaderChoice::Python,
        },
    };
    let mut out = std::io::stdout().lock();
    let many = args.inputs.len() > 1;
    let mut all = Vec::new();
    for (i, input) in args.inputs.iter().enumerate() {
        let found = inspect(input, &options)?;
        if args.json {
            all.push(found.to_json(input));
            continue;
        }
        if many {
            let gap = if i == 0 { "" } else { "\n" };
            writeln!(out, "{gap}==> {} <==", input.display())?;
        }
        match &found {
            Inspection::Dataset(info) => print_dataset(&mut out, input, info)?,
            Inspection::Bag(topics) => print_topics(&mut out, topics)?,
            Inspection::Session(rows) => print_streams(&mut out, rows, args.max_gap_s)?,
            Inspection::Arrays(info) => print_arrays(&mut out, info)?,
        }
    }
    if args.json {
        let json = if many {
            serde_json::Value::Array(all)
        } else {
            all.remove(0)
        };
        writeln!(out, "{}", serde_json::to_string_pretty(&json)?)?;
    }
    Ok(())
}

fn print_streams(out: &mut impl Write, rows: &[StreamInfo], max_gap_s: f64) -> anyhow::Result<()> {
    writeln!(
        out,
        "{:<20} {:<28} {:<8} {:>7} {:>8} {:>9} {:>6} {:>6} {:>11} {:>8} {:>7} {:>9} {:>9} {:>9}  notes",
        "folder",
        "port",
        "type",
        "samples",
        "rate_hz",
        "duration",
        "width",
        "stamps",
        "disconnects",
        "seq_jump",
        "dropped",
        "jitter_ms",
        "max_ms",
        "gap_s"
    )?;
    for r in rows {
        let mut notes = Vec::new();
        if r.spacing_gaps > 0 {
            notes.push(format!("{} intervals > {} s", r.spacing_gaps, max_gap_s));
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
            "{:<20} {:<28} {:<8} {:>7} {:>8} {:>8.2}s {:>6} {:>6} {:>11} {:>8} {:>7} {:>9} {:>9} {:>9}  {}",
            r.folder,
            r.port.as_deref().unwrap_or("?"),
            r.data_type,
            r.samples,
            r.sync.rate_hz.map_or("-".into(), |h| format!("{h:.1}")),
            r.duration_s,
            r.width.map_or("frames".into(), |w| w.to_string()),
            r.stamp_columns,
            r.disconnects,
            r.seq_jumps,
            r.sync.dropped_packets.map_or("-".into(), |d| d.to_string()),
            r.sync.jitter_ms.map_or("-".into(), |j| format!("{j:.2}")),
            r.sync
                .max_interval_ms
                .map_or("-".into(), |m| format!("{m:.1}")),
            r.sync
                .largest_gap_s
                .map_or("-".into(), |g| format!("{g:.3}")),
            notes.join("; ")
        )?;
    }
    Ok(())
}

fn print_dataset(out: &mut impl Write, input: &Path, info: &DatasetInfo) -> anyhow::Result<()> {
    writeln!(
        out,
        "{}: layout {}, {} Hz, {}, {}",
        input.display(),
        info.layout.as_deref().unwrap_or("?"),
        info.rate_hz.map_or("?".into(), |h| h.to_string()),
        super::report::plural(info.sequences.len(), "sequence", "sequences"),
        super::report::plural(info.channels.len(), "channel", "channels")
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
    print_sync(out, info)
}

/// Each sequence's sync report: per stream, over the sequence's span.
fn print_sync(out: &mut impl Write, info: &DatasetInfo) -> anyhow::Result<()> {
    if info.sync.is_empty() {
        if !info.sequences.is_empty() {
            writeln!(
                out,
                "no sync report: the dataset was not written by this version of `mtdata ingest`"
            )?;
        }
        return Ok(());
    }
    writeln!(
        out,
        "sync per sequence (rate: 1/median interval; jitter: sd of intervals; max: longest interval; \
         gap: largest interval; pick: largest step-to-sample distance, picked streams only)"
    )?;
    let rows = || {
        info.sync
            .iter()
            .flat_map(|r| r.streams.iter().map(move |s| (r, s)))
    };
    let seq_w = rows()
        .map(|(r, _)| r.sequence.len())
        .chain([8])
        .max()
        .unwrap_or(8);
    let group_w = rows()
        .map(|(_, s)| s.group.len())
        .chain([5])
        .max()
        .unwrap_or(5);
    let port_w = rows()
        .map(|(_, s)| s.port.len())
        .chain([4])
        .max()
        .unwrap_or(4);
    writeln!(
        out,
        "{:<seq_w$} {:<group_w$} {:<port_w$} {:>7} {:>8} {:>9} {:>8} {:>7} {:>7} {:>8}",
        "sequence",
        "group",
        "port",
        "samples",
        "rate_hz",
        "jitter_ms",
        "max_ms",
        "dropped",
        "gap_s",
        "pick_ms"
    )?;
    let f = |v: Option<f64>, p: usize| v.map_or("-".into(), |v| format!("{v:.p$}"));
    for (report, s) in rows() {
        writeln!(
            out,
            "{:<seq_w$} {:<group_w$} {:<port_w$} {:>7} {:>8} {:>9} {:>8} {:>7} {:>7} {:>8}",
            report.sequence,
            s.group,
            s.port,
            s.samples,
            f(s.sync.rate_hz, 1),
            f(s.sync.jitter_ms, 2),
            f(s.sync.max_interval_ms, 1),
            s.sync.dropped_packets.map_or("-".into(), |d| d.to_string()),
            f(s.sync.largest_gap_s, 3),
            f(s.pick_max_offset_ms, 2),
        )?;
    }
    Ok(())
}

fn print_topics(out: &mut impl Write, topics: &[TopicInfo]) -> anyhow::Result<()> {
    writeln!(
        out,
        "{:<44} {:<36} {:>8} {:>8} {:>9}  joints",
        "topic", "type", "messages", "rate_hz", "duration"
    )?;
    for t in topics {
        writeln!(
            out,
            "{:<44} {:<36} {:>8} {:>8} {:>8.2}s  {}",
            t.topic,
            t.msgtype,
            t.count,
            t.rate_hz.map_or("-".into(), |h| format!("{h:.1}")),
            t.duration_s,
            t.joint_names
                .as_ref()
                .map_or(String::new(), |n| n.join(", "))
        )?;
    }
    if topics.is_empty() {
        writeln!(out, "(no topics)")?;
    }
    Ok(())
}

/// An array dataset: form, "no stamps", splits, modalities, images, an example.
fn print_arrays(out: &mut impl Write, info: &ArraysInfo) -> std::io::Result<()> {
    writeln!(
        out,
        "array dataset ({} layout); no stamps: ingest puts step k at k / {} Hz (the layout's rate_hz)",
        info.form, info.rate_hz
    )?;
    for s in &info.splits {
        writeln!(
            out,
            "  split {}: {} sequences of {}-{} steps",
            s.split, s.sequences, s.min_steps, s.max_steps
        )?;
    }
    for (group, array, cols) in &info.modalities {
        writeln!(out, "  {group}: {cols} columns from `{array}`")?;
    }
    for (group, array, [h, w, c]) in &info.images {
        writeln!(out, "  {group}: frames of {h}x{w}x{c} from `{array}`")?;
    }
    if let Some(example) = &info.example {
        let words = info.words.map_or(String::new(), |(a, b)| {
            if a == b {
                format!("{a} words")
            } else {
                format!("{a}-{b} words")
            }
        });
        writeln!(
            out,
            "  descriptions of {words}, e.g. \"{}\"",
            example.join("\" = \"")
        )?;
    }
    Ok(())
}
